#!/usr/bin/python3
"""Compares two Google Benchmark JSON files (scripts/bench.sh): for every
benchmark in both, the median real time before and after, the ratio, and
the counters that changed (steps, max_dtheta_deg, ...). Google Benchmark's
own tools/compare.py is not packaged by Debian.

    bench_compare.py BEFORE.json AFTER.json
"""
import json
import sys


def medians(path):
    """name -> (real_time, unit, counters) of the median aggregate, or of
    the single run when there are no aggregates."""
    with open(path) as f:
        data = json.load(f)
    out = {}
    for b in data.get("benchmarks", []):
        if b.get("error_occurred"):
            continue
        name = b.get("run_name", b["name"])
        aggregate = b.get("aggregate_name")
        if aggregate not in (None, "median"):
            continue
        if aggregate is None and name in out:
            continue  # a repetition; the median aggregate wins when present
        counters = {k: v for k, v in b.items()
                    if k not in ("name", "run_name", "run_type", "aggregate_name", "aggregate_unit",
                                 "repetitions", "repetition_index", "threads", "iterations",
                                 "real_time", "cpu_time", "time_unit", "family_index",
                                 "per_family_instance_index", "label")
                    and isinstance(v, (int, float))}
        out[name] = (b["real_time"], b.get("time_unit", "ns"), counters)
    return out, data.get("context", {})


def main(argv):
    if len(argv) != 3:
        sys.stderr.write(__doc__)
        return 2
    before, ctx_b = medians(argv[1])
    after, ctx_a = medians(argv[2])
    print(f"before: {argv[1]} (load {ctx_b.get('load', '?')})")
    print(f"after:  {argv[2]} (load {ctx_a.get('load', '?')})")
    width = max([len(n) for n in after] + [9])
    print(f"{'benchmark':<{width}} {'before':>12} {'after':>12} {'after/before':>12}  changed counters")
    for name, (t_after, unit, c_after) in after.items():
        if name not in before:
            print(f"{name:<{width}} {'-':>12} {t_after:>10.4g}{unit:>2} {'new':>12}")
            continue
        t_before, unit_b, c_before = before[name]
        if unit_b != unit:
            print(f"{name:<{width}} units differ ({unit_b} vs {unit})")
            continue
        changed = []
        for k, v in c_after.items():
            if k in c_before and c_before[k] != v:
                changed.append(f"{k} {c_before[k]:.4g}->{v:.4g}")
        ratio = t_after / t_before if t_before > 0 else float("inf")
        print(f"{name:<{width}} {t_before:>10.4g}{unit:>2} {t_after:>10.4g}{unit:>2} {ratio:>12.3f}  "
              + ", ".join(changed))
    for name in before:
        if name not in after:
            print(f"{name:<{width}} (only before)")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
