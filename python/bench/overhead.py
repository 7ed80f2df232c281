"""Measures what the README reports for the Python package: smasim.run
against `smasim run` (major loop, closed-loop step), the cost per sample of
a controller written in Python, and the ThreadPoolExecutor speed-up for 16
closed-loop runs on 2 threads. Minimum of N repeats (the machine is shared).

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


def best(f):
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        f()
        times.append(time.perf_counter() - t0)
    return min(times)


def cli(path):
    subprocess.run([str(binary), "run", str(path), "-o", str(tmp / "cli.h5"), "-q"], check=True)


for name in ("major_loop", "step_tdc"):
    path = root / "data" / "scenarios" / f"{name}.toml"
    s = smasim.Scenario.from_toml(path)
    t_cli = best(lambda: cli(path))
    pairs = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        r = smasim.run(s)
        pairs.append((time.perf_counter() - t0, sum(run.stats["wall_time"] for run in r)))
    t_run, core = min(pairs)
    t_file = best(lambda: smasim.run(s).to_hdf5(tmp / "py.h5"))
    print(f"{name}: integrator wall_time {core * 1e3:.1f} ms; smasim run (process, HDF5) {t_cli * 1e3:.1f} ms; "
          f"smasim.run {t_run * 1e3:.1f} ms (+{(t_run - core) * 1e3:.1f} ms over the integrators); "
          f"smasim.run + to_hdf5 {t_file * 1e3:.1f} ms")

sys.path.insert(0, str(root / "python" / "tests"))
from test_controller import PythonTdc  # noqa: E402

step = smasim.Scenario.from_toml(root / "data" / "scenarios" / "step_tdc.toml")
samples = len(smasim.run(step).u)
t_cpp = best(lambda: smasim.run(step))
t_py = best(lambda: smasim.run(step, controller=PythonTdc(700.0, 1.0, 3.5, 0.05, 80.0)))
t_null = best(lambda: smasim.run(step, controller=lambda x, t, u: 10.0))
print(f"controller: C++ tdc {t_cpp * 1e3:.1f} ms, Python tdc {t_py * 1e3:.1f} ms over {samples} samples: "
      f"{(t_py - t_cpp) / samples * 1e6:.1f} us per sample (a constant lambda: {t_null * 1e3:.1f} ms)")

text = (root / "data" / "scenarios" / "step_tdc.toml").read_text()
scenarios = [smasim.Scenario.from_toml_text(text.replace("reference = 80.0", f"reference = {40 + 5 * k}"),
                                            f"step_{k}.toml", root / "data" / "scenarios") for k in range(16)]
t_seq = best(lambda: [smasim.run(s) for s in scenarios])


def threaded():
    with ThreadPoolExecutor(max_workers=2) as pool:
        list(pool.map(smasim.run, scenarios))


def cpu_s():
    u = resource.getrusage(resource.RUSAGE_SELF)
    return u.ru_utime + u.ru_stime


c0, w0 = cpu_s(), time.perf_counter()
threaded()
cpu_per_wall = (cpu_s() - c0) / (time.perf_counter() - w0)
t_thr = best(threaded)
print(f"16 closed-loop runs: sequential {t_seq:.2f} s, 2 threads {t_thr:.2f} s, speed-up {t_seq / t_thr:.2f}x; "
      f"process CPU time / wall time on 2 threads {cpu_per_wall:.2f} "
      f"(os.cpu_count() = {os.cpu_count()}, load average {os.getloadavg()[0]:.1f})")
