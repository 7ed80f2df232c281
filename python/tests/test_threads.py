"""Runs in threads give the results of runs in sequence (the GIL is released
while the C++ runs; nothing is shared between runs)."""
from concurrent.futures import ThreadPoolExecutor

import numpy as np

import smasim
from conftest import SCENARIOS


def test_threaded_runs_equal_sequential_runs():
    text = (SCENARIOS / "step_tdc.toml").read_text().replace("t_end = 100.0", "t_end = 10.0")
    scenarios = [smasim.Scenario.from_toml_text(text.replace("reference = 80.0", f"reference = {r}"),
                                                f"step_{r}.toml", SCENARIOS) for r in (40.0, 60.0, 80.0, 100.0)]
    sequential = [smasim.run(s) for s in scenarios]
    with ThreadPoolExecutor(max_workers=2) as pool:
        threaded = list(pool.map(smasim.run, scenarios * 2))
    for i, r in enumerate(threaded):
        ref = sequential[i % 4]
        for name in ("t", "theta", "u", "measured", "T"):
            np.testing.assert_array_equal(r.channels[name].view(np.uint64), ref.channels[name].view(np.uint64))
    assert len({float(r.measured[-1]) for r in sequential}) == 4


def test_the_gil_is_released_while_the_simulator_runs():
    """While a run goes on in another thread, this thread keeps running
    Python: its longest pause is a small part of the run. With the GIL held
    through the C++ call it would pause for the whole run."""
    import time
    s = smasim.Scenario.from_toml(SCENARIOS / "step_tdc.toml")
    with ThreadPoolExecutor(max_workers=1) as pool:
        pool.submit(int).result()  # the worker thread exists before the clock starts
        start = time.perf_counter()
        longest, last = 0.0, start
        future = pool.submit(smasim.run, s)
        while not future.done():
            now = time.perf_counter()
            longest, last = max(longest, now - last), now
        duration = time.perf_counter() - start
        longest = max(longest, time.perf_counter() - last)
    assert future.result().status == "completed"
    assert longest < 0.5 * duration, (longest, duration)
