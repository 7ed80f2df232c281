"""The studies from Python return what their commands compute."""
import numpy as np
import pytest

import smasim
from conftest import SOURCE

DATASET = SOURCE / "data" / "measured" / "synthetic_isobaric" / "dataset.toml"


def test_compare_at_the_true_parameters_leaves_only_the_noise():
    """The synthetic tests were made by this model at known parameters plus
    N(0, 1e-4) strain noise: the RMSE there is the noise."""
    truth = smasim.Parameters.from_toml(DATASET.parent / "true_parameters.toml")
    tests = smasim.compare(DATASET, parameters=truth)
    assert sorted(tests) == ["sigma_150MPa", "sigma_200MPa", "sigma_50MPa"]
    for name, t in tests.items():
        assert t.completed
        assert 0.5e-4 < t.metrics["rmse"] < 2e-4, name
        np.testing.assert_allclose(t.residual, t.strain_simulated - t.strain_measured, atol=1e-15)
    default = smasim.compare(DATASET)
    assert all(default[n].metrics["rmse"] > 10 * tests[n].metrics["rmse"] for n in tests)


def test_compare_refuses_unknown_kinetics():
    with pytest.raises(ValueError):
        smasim.compare(DATASET, kinetics="liang")


def test_hysteresis_table(tmp_path):
    r = smasim.hysteresis(tmp_path)
    assert r.status == 0 and (tmp_path / "hysteresis.h5").exists()
    m = r.table["major_loop/modified"]
    assert abs(m["ma_start_T"] - 45.4) < 0.1 and abs(m["stroke"] - 113.9) < 0.1
    assert r.runs["minor_isobaric/original"].metrics["max_xi_jump"] > 0.05
