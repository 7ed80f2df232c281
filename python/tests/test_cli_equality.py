"""smasim.run computes what `smasim run` writes, bit for bit, and
Result.to_hdf5 writes the same file (only `created` and wall_time differ)."""
import h5py
import numpy as np
import pytest

import smasim
from conftest import SCENARIOS

SHIPPED = ["major_loop", "minor_isobaric", "minor_actuator", "step_tdc"]


def bits(a):
    """The bit pattern of a float64 array (NaN-safe bitwise comparison)."""
    return np.ascontiguousarray(a, dtype=np.float64).view(np.uint64)


def assert_group_equal(run, group):
    datasets = {k for k, v in group.items() if isinstance(v, h5py.Dataset) and k != "events"}
    assert datasets == set(run.channels), group.name
    for name in datasets:
        np.testing.assert_array_equal(bits(run.channels[name]), bits(group[name][()]), err_msg=f"{group.name}/{name}")
        assert run.units[name] == group[name].attrs["units"].decode() if isinstance(
            group[name].attrs["units"], bytes) else group[name].attrs["units"]
    events = group["events"][()] if "events" in group else np.zeros(0)
    assert len(run.events) == len(events)
    for field in ("t", "xi_before", "xi_after", "memory_after"):
        np.testing.assert_array_equal(bits(run.events[field]), bits(events[field]))
    for field in ("indicator", "from", "to"):
        assert [str(x) for x in run.events[field]] == [x.decode() if isinstance(x, bytes) else x for x in events[field]]
    stats = {k: v[()] for k, v in group["stats"].items()}
    assert set(stats) == set(run.stats) and stats["steps"] > 0
    for name, value in stats.items():
        if name != "wall_time":
            assert run.stats[name] == value, name
    metrics = {k: v[()] for k, v in group["metrics"].items()}
    assert set(metrics) == set(run.metrics)
    for name, value in metrics.items():
        assert bits(np.array([run.metrics[name]]))[0] == bits(np.array([value]))[0], name
        assert bits(np.array([group.attrs[name]]))[0] == bits(np.array([value]))[0], name


@pytest.mark.parametrize("name", SHIPPED)
def test_arrays_equal_the_cli_file_bit_for_bit(name, cli_run):
    path = SCENARIOS / f"{name}.toml"
    result = smasim.run(path)
    assert result.status == "completed"
    with h5py.File(cli_run(path), "r") as f:
        for variant, run in result.runs.items():
            assert run.path == f"{name}/{variant}"
            assert_group_equal(run, f[run.path])


def test_to_hdf5_writes_the_cli_file(cli_run, tmp_path):
    path = SCENARIOS / "minor_isobaric.toml"
    out = tmp_path / "py.h5"
    smasim.run(path).to_hdf5(out)
    with h5py.File(cli_run(path), "r") as cli, h5py.File(out, "r") as py:
        assert set(cli.attrs) == set(py.attrs)
        for k in cli.attrs:
            if k != "created":
                assert cli.attrs[k] == py.attrs[k], k
        names = []
        cli.visit(names.append)
        py_names = []
        py.visit(py_names.append)
        assert names == py_names
        for n in names:
            if isinstance(cli[n], h5py.Dataset) and n.split("/")[-1] not in ("events", "wall_time"):
                np.testing.assert_array_equal(cli[n][()], py[n][()], err_msg=n)
            assert set(cli[n].attrs) == set(py[n].attrs), n
            for k in cli[n].attrs:
                if k != "wall_time":
                    np.testing.assert_array_equal(cli[n].attrs[k], py[n].attrs[k], err_msg=f"{n}@{k}")


def test_load_reads_back_what_to_hdf5_wrote(tmp_path):
    result = smasim.run(SCENARIOS / "major_loop.toml")
    result.to_hdf5(tmp_path / "r.h5")
    back = smasim.load(tmp_path / "r.h5")
    assert back["/"]["command"] == "run"
    for variant, run in result.runs.items():
        other = back[run.path]
        for name, values in run.channels.items():
            np.testing.assert_array_equal(bits(values), bits(other.channels[name]))
        assert list(run.events["t"]) == list(other.events["t"])
        assert other.stats["steps"] == run.stats["steps"] and other.completed


def test_built_scenario_equals_the_file_it_mirrors():
    """Scenario.build with numpy inputs gives the major loop of major_loop.toml."""
    built = smasim.Scenario.build(
        "major_loop", 200.0, voltage=(np.array([0.0, 100.0, 200.0]), np.array([0.0, 4.0, 0.0]), "linear"),
        variants=["modified", "original"], output_interval=0.1,
        solver={"name": "ida", "rtol": 1e-8, "atol": 1e-10})
    a = smasim.run(built)
    b = smasim.run(SCENARIOS / "major_loop.toml")
    for v in ("modified", "original"):
        for name in ("t", "theta", "T", "xi", "sigma", "V"):
            np.testing.assert_array_equal(bits(a[v].channels[name]), bits(b[v].channels[name]))
    assert "# built by the smasim Python package" in a.scenario.text


def test_major_loop_physics():
    """MODEL.md 6: M->A from 45.4 degC, stroke 113.9 deg, 4 events (Liang)."""
    r = smasim.run(SCENARIOS / "major_loop.toml")["modified"]
    assert r.units["T"] == "degC" and r.units["theta"] == "rad"
    assert len(r.events) == 4
    assert abs((r.theta.max() - r.theta.min()) * 180 / np.pi - 113.9) < 0.1
    ma = r.events[(r.events["from"] == "none") & (r.events["to"] == "MA")]
    assert len(ma) == 1
    i = np.flatnonzero((r.t == ma["t"][0]) & (r.row_kind == 2))[0]
    assert abs(r.T[i] - 45.4) < 0.1


def test_a_scenario_built_in_python_reruns_from_its_file(tmp_path):
    """The built scenario's text and its virtual parameter and gain files are
    stored in /inputs, so `smasim rerun` reproduces the run from the file alone."""
    from conftest import run_cli
    p = smasim.Parameters.default()
    p.rig.K = 55.0
    s = smasim.Scenario.build("py_step", 5.0, parameters=p,
                              controller={"law": "smcte_bl", "reference": 60.0,
                                          "gains": {"b_hat": 700.0, "zeta": 1.0, "omega_n": 3.5, "phi": 300.0}})
    assert s.parameters == p
    out = tmp_path / "py.h5"
    r = smasim.run(s)
    r.to_hdf5(out)
    cli = run_cli("rerun", str(out), "-o", str(tmp_path / "again.h5"), "-q")
    assert cli.returncode == 0, cli.stderr
    again = smasim.load(tmp_path / "again.h5")["py_step/modified"]
    for name in ("t", "theta", "u", "measured"):
        np.testing.assert_array_equal(bits(again.channels[name]), bits(r.channels[name]))
