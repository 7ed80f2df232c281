"""smasim.Parameters: the defaults, files, dicts, attribute access, and the
command line's checks and messages."""
import pytest

import smasim
from conftest import SOURCE, run_cli


def test_default_equals_the_shipped_default_file():
    p = smasim.Parameters.from_toml(SOURCE / "data" / "params" / "default.toml")
    assert p == smasim.Parameters.default()
    assert p.material.A_s == 34.5 and p.rig.V_max == 4.0 and p.wire.diameter == 150e-6


def test_dict_and_attributes_agree_and_round_trip():
    p = smasim.Parameters.from_dict({"material": {"A_s": 40.0}, "rig.K": 60})
    q = smasim.Parameters.default()
    q.material.A_s = 40.0
    q.rig.K = 60.0
    assert p == q
    assert smasim.Parameters.from_dict(p.to_dict()) == p
    assert smasim.Parameters.from_toml_text(p.to_toml()) == p
    assert p.to_dict()["material"]["A_s"] == 40.0


def test_unknown_key_is_refused_naming_it():
    with pytest.raises(smasim.InputError, match=r"<dict>: material\.A_x"):
        smasim.Parameters.from_dict({"material": {"A_x": 1.0}})


def test_violated_constraint_has_the_cli_message(tmp_path):
    """The same text as `smasim run` prints for a parameter file with C_A < Theta."""
    bad = tmp_path / "bad.toml"
    bad.write_text("[material]\nC_A = 0.1\nA_f = 20.0\n")
    with pytest.raises(smasim.InputError) as e:
        smasim.Parameters.from_toml(bad)
    message = str(e.value)
    assert "material.C_A" in message and "material.A_f" in message
    scenario = tmp_path / "s.toml"
    scenario.write_text('name = "s"\nparameters = "bad.toml"\nt_end = 1.0\n[voltage]\ntimes = [0.0]\nvalues = [1.0]\n')
    cli = run_cli("run", str(scenario), "-o", str(tmp_path / "o.h5"))
    assert cli.returncode == 2
    assert message in cli.stderr  # the parameter file's own messages, verbatim
    with pytest.raises(smasim.InputError) as e2:
        smasim.Scenario.from_toml(scenario)
    assert str(e2.value) in cli.stderr


def test_invalid_attribute_value_is_refused_at_use():
    p = smasim.Parameters.default()
    p.material.M_s = 1.0  # below M_f = 9
    with pytest.raises(smasim.InputError, match=r"smasim\.Parameters: material\.M"):
        p.validate()
    with pytest.raises(smasim.InputError):
        smasim.run(SOURCE / "data" / "scenarios" / "minor_isobaric.toml", parameters=p)


def test_docstrings_give_units():
    assert "[MPa]" in smasim.MaterialParameters.E.__doc__
    assert "[degC]" in smasim.run.__doc__ and "[deg]" in smasim.run.__doc__


def test_run_with_other_parameters_checks_the_scenario_again(tmp_path):
    """parameters= re-reads the scenario with them: the major loop's 4 V is
    refused on a rig with V_max = 3 V, as a file naming such a parameter
    file would be; otherwise the run uses them and its file reruns."""
    from conftest import SCENARIOS
    p = smasim.Parameters.default()
    p.rig.V_max = 3.0
    with pytest.raises(smasim.InputError, match=r"major_loop\.toml: voltage\.values\[1\]"):
        smasim.run(SCENARIOS / "major_loop.toml", parameters=p)
    p.rig.V_max = 4.0
    p.material.A_s = 36.0
    r = smasim.run(SCENARIOS / "minor_actuator.toml", parameters=p)
    assert r.scenario.parameters == p and r.scenario.parameters != smasim.Parameters.default()
    r.to_hdf5(tmp_path / "p.h5")
    cli = run_cli("rerun", str(tmp_path / "p.h5"), "-o", str(tmp_path / "again.h5"), "-q")
    assert cli.returncode == 0, cli.stderr
    again = smasim.load(tmp_path / "again.h5")["minor_actuator/modified"]
    assert (again.theta == r["modified"].theta).all()
