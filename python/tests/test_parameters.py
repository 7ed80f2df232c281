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
