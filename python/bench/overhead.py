"""Measures what the README reports for the Python package: smasim.run
against `smasim run` (major loop, closed-loop step), the cost per sample of
a controller written in Python, and the ThreadPoolExecutor speed-up for 16
closed-loop runs on 2 threads. Minimum of N repeats; CPU times beside wall
times, because on a shared machine wall times say more about the others.

    PYTHONPATH=build/python /usr/bin/python3 python/bench/overhead.py [repeats]
"""
import os
import resource
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import smasim

root = Path(__file__).resolve().parents[2]
binary = Path(os.environ.get("SMASIM_BINARY", root / "build" / "app" / "smasim"))
repeats = int(sys.argv[1]) if len(sys.argv) > 1 else 5
tmp = Path(tempfile.mkdtemp())


def children_cpu():
    u = resource.getrusage(resource.RUSAGE_CHILDREN)
    return u.ru_utime + u.ru_stime


def process_cpu():
    u = resource.getrusage(resource.RUSAGE_SELF)
    return u.ru_utime + u.ru_stime


def best(f, cpu=time.thread_time):
    """min wall [s], min CPU [s] (of this thread, or what `cpu` counts)."""
    walls, cpus = [], []
    for _ in range(repeats):
        w, c = time.perf_counter(), cpu()
        f()
        walls.append(time.perf_counter() - w)
        cpus.append(cpu() - c)
    return min(walls), min(cpus)


def cli(path):
    subprocess.run([str(binary), "run", str(path), "-o", str(tmp / "cli.h5"), "-q"], check=True)


for name in ("major_loop", "step_tdc"):
    path = root / "data" / "scenarios" / f"{name}.toml"
    s = smasim.Scenario.from_toml(path)
    w_cli, c_cli = best(lambda: cli(path), children_cpu)
    w_run, c_run = best(lambda: smasim.run(s))
    w_file, c_file = best(lambda: smasim.run(s).to_hdf5(tmp / "py.h5"))
    core = min(sum(r.stats["wall_time"] for r in smasim.run(s)) for _ in range(repeats))
    print(f"{name}: `smasim run -q` {w_cli * 1e3:.0f} ms wall / {c_cli * 1e3:.0f} ms CPU; "
          f"smasim.run {w_run * 1e3:.0f} / {c_run * 1e3:.0f} ms (integrators' own wall_time {core * 1e3:.0f} ms); "
          f"smasim.run + to_hdf5 {w_file * 1e3:.0f} / {c_file * 1e3:.0f} ms")

sys.path.insert(0, str(root / "python" / "tests"))
from test_controller import PythonTdc  # noqa: E402

step = smasim.Scenario.from_toml(root / "data" / "scenarios" / "step_tdc.toml")
samples = len(smasim.run(step).u)
w_cpp, c_cpp = best(lambda: smasim.run(step))
w_py, c_py = best(lambda: smasim.run(step, controller=PythonTdc(700.0, 1.0, 3.5, 0.05, 80.0)))
print(f"controller on the 100 s step ({samples} samples, same trajectory): C++ tdc {w_cpp * 1e3:.0f} ms wall / "
      f"{c_cpp * 1e3:.0f} ms CPU, Python tdc {w_py * 1e3:.0f} / {c_py * 1e3:.0f} ms: "
      f"{(c_py - c_cpp) / samples * 1e6:.1f} us CPU per sample")

text = (root / "data" / "scenarios" / "step_tdc.toml").read_text()
scenarios = [smasim.Scenario.from_toml_text(text.replace("reference = 80.0", f"reference = {40 + 5 * k}"),
                                            f"step_{k}.toml", root / "data" / "scenarios") for k in range(16)]
pool = ThreadPoolExecutor(max_workers=2)
list(pool.map(int, range(4)))  # both worker threads exist before timing
w_seq, c_seq = best(lambda: [smasim.run(s) for s in scenarios], process_cpu)
w_thr, c_thr = best(lambda: list(pool.map(smasim.run, scenarios)), process_cpu)
print(f"16 closed-loop runs: sequential {w_seq:.2f} s wall ({c_seq:.2f} s CPU), 2 threads {w_thr:.2f} s wall "
      f"({c_thr:.2f} s CPU): speed-up {w_seq / w_thr:.2f}x "
      f"(os.cpu_count() = {os.cpu_count()}, load average {os.getloadavg()[0]:.1f})")
