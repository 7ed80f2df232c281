"""Bad input raises smasim.InputError with the command line's message;
misuse raises TypeError/ValueError; nothing half-done is returned."""
import numpy as np
import pytest

import smasim
from conftest import SCENARIOS, run_cli


def test_bad_scenario_file_has_the_cli_message(tmp_path):
    s = tmp_path / "bad.toml"
    s.write_text('name = "bad"\nt_end = 10.0\n[voltage]\ntimes = [0.0, 1.0]\nvalues = [0.0, 9.0]\n'
                 '[solver]\nname = "euler"\nrtol = 0.5\n')
    with pytest.raises(smasim.InputError) as e:
        smasim.Scenario.from_toml(s)
    text = str(e.value)
    assert "solver.name" in text and "solver.rtol" in text and "voltage.values[1]" in text
    cli = run_cli("run", str(s), "-o", str(tmp_path / "o.h5"))
    assert cli.returncode == 2
    assert text in cli.stderr
    assert not (tmp_path / "o.h5").exists()


def test_built_scenario_errors_name_the_key():
    with pytest.raises(smasim.InputError, match=r"<python>: solver\.rtol"):
        smasim.Scenario.build("x", 1.0, voltage=1.0, solver={"name": "ida", "rtol": 1.0})
    with pytest.raises(smasim.InputError, match=r"voltage\.times\[1\]"):
        smasim.Scenario.build("x", 1.0, voltage=(np.array([0.0, 0.0]), np.array([1.0, 2.0])))
    with pytest.raises(smasim.InputError, match=r"<python>: variants"):
        smasim.Scenario.build("x", 1.0, voltage=1.0, variants=["liang"])
    with pytest.raises(smasim.InputError, match="controller.gains"):
        smasim.Scenario.build("x", 1.0, controller={"law": "tdc", "gains": {"b_hat": -1.0, "zeta": 1.0, "omega_n": 1.0}})
    with pytest.raises(TypeError):
        smasim.Scenario.build("x", 1.0, voltage="high")


def test_missing_file():
    with pytest.raises(smasim.InputError, match="no_such.toml"):
        smasim.run("no_such.toml")


def test_controller_needs_a_closed_loop_and_a_callable():
    with pytest.raises(ValueError, match="closed-loop"):
        smasim.run(SCENARIOS / "minor_isobaric.toml", controller=lambda x, t, u: 0.0)
    short = smasim.Scenario.build("s", 1.0, controller={"law": "tdc"})
    with pytest.raises(TypeError, match="callable"):
        smasim.run(short, controller=3.0)


def test_controller_exceptions_reach_the_caller():
    short = smasim.Scenario.build("s", 1.0, controller={"law": "tdc"})

    def broken(x, t, u):
        if t > 0.5:
            raise ZeroDivisionError("law failed")
        return 1.0

    with pytest.raises(ZeroDivisionError, match="law failed"):
        smasim.run(short, controller=broken)
    with pytest.raises(ValueError, match="finite"):
        smasim.run(short, controller=lambda x, t, u: float("nan"))
    with pytest.raises(TypeError, match="number"):
        smasim.run(short, controller=lambda x, t, u: "hot")


def test_output_that_is_an_input_is_refused(tmp_path):
    s = tmp_path / "s.toml"
    s.write_text('name = "s"\nt_end = 1.0\n[voltage]\ntimes = [0.0]\nvalues = [1.0]\n')
    r = smasim.run(s)
    with pytest.raises(smasim.InputError):
        r.to_hdf5(s)
    assert s.read_text().startswith('name = "s"')


def test_a_failed_run_is_returned_with_its_message(tmp_path):
    """rk4 at 0.05 s on the stiff plant diverges (data/scenarios/README.md):
    the run comes back failed, with what it computed, as the CLI keeps it."""
    s = smasim.Scenario.build("stiff_rk4", 200.0, voltage=(np.array([0.0, 100.0, 200.0]), np.array([0.0, 4.0, 0.0])),
                              parameters=str(SCENARIOS.parent / "params" / "stiff.toml"),
                              solver={"name": "rk4", "step": 0.05})
    r = smasim.run(s)
    assert r.status == "failed" and not r.completed
    assert "diverged" in r.message
    assert 0 < r.t[-1] < 200.0
    r.to_hdf5(tmp_path / "failed.h5")
    back = smasim.load(tmp_path / "failed.h5")
    assert back["/"]["status"] == "failed" and not back["stiff_rk4/modified"].completed


def test_a_run_too_long_to_keep_in_memory_is_refused_before_it_starts():
    # 1e6 s at the default 0.05 s interval: 2e7 rows, within the file limit
    # of `smasim run` (which streams) but above the 1e7 the package keeps
    # in memory. Refused at once, with both ways around it.
    long = smasim.Scenario.build("long", 1e6, voltage=0.0)
    with pytest.raises(smasim.InputError) as e:
        smasim.run(long)
    text = str(e.value)
    assert "output.interval: the run stores 20000001 output rows" in text
    assert "; smasim.run keeps its rows in memory, at most 1e7" in text
    assert "`smasim run`, which streams" in text and "[output] every = 3 or more" in text
