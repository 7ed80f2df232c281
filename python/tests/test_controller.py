"""A controller written in Python runs in the closed loop exactly where the
C++ laws run: TDC reimplemented in Python (paper Eq. 16) gives the C++
TDC's command sequence bit for bit."""
import numpy as np

import smasim
from conftest import SCENARIOS


class PythonTdc:
    """Eq. 16 with the sample estimates of controllers/sampled_controller.h,
    in the same floating-point order as controllers/tdc.cpp."""

    def __init__(self, b_hat, zeta, omega_n, period_s, reference_deg):
        self.b, self.z, self.w, self.L, self.r = b_hat, zeta, omega_n, period_s, reference_deg
        self.reset()

    def reset(self):
        self.x1 = self.x2 = None
        self.calls = 0

    def __call__(self, x, t, u_prev):
        if self.x1 is None:
            self.x1 = self.x2 = x
        L = self.L
        rate = (x - self.x1) / L
        acc = (x - 2.0 * self.x1 + self.x2) / (L * L)
        e = self.r - x
        bracket = -acc + 2.0 * self.z * self.w * -rate + self.w * self.w * e
        self.x2, self.x1 = self.x1, x
        assert abs(t - self.calls * L) < 1e-12
        self.calls += 1
        return u_prev + bracket / self.b


def step_scenario(t_end):
    text = (SCENARIOS / "step_tdc.toml").read_text().replace("t_end = 100.0", f"t_end = {t_end}")
    return smasim.Scenario.from_toml_text(text, "step_tdc_short.toml", SCENARIOS)


def test_python_tdc_reproduces_the_cpp_tdc():
    s = step_scenario(20.0)
    cpp = smasim.run(s)
    law = PythonTdc(700.0, 1.0, 3.5, 0.05, 80.0)  # data/gains/default.toml
    py = smasim.run(s, controller=law)
    assert cpp.status == py.status == "completed"
    assert law.calls == len(cpp.u) == 400
    np.testing.assert_array_equal(py.u.view(np.uint64), cpp.u.view(np.uint64))
    np.testing.assert_array_equal(py.theta.view(np.uint64), cpp.theta.view(np.uint64))
    assert py.metrics == cpp.metrics
    assert py.attributes["controller"] == "python" and cpp.attributes["controller"] == "tdc"
    # The step is a step: it settles near 80 deg.
    assert abs(cpp.measured[-1] - 80.0) < 1.0


def test_commands_are_clamped_as_for_every_law():
    s = step_scenario(2.0)
    r = smasim.run(s, controller=lambda x, t, u: 1e6)
    assert r.u.max() < 1e6 and np.all(r.u == r.u[0]) and r.u[0] > 0  # u_max = T_max - T_amb
    r = smasim.run(s, controller=lambda x, t, u: -5.0)
    assert np.all(r.u == 0.0)


def test_on_a_linear_load_the_law_sees_metres_and_reproduces_the_cpp_tdc():
    # data/scenarios/linear_pwm_tdc.toml: the slider's displacement step of
    # 8 mm; the Python law gets the measured displacement in m (10 um
    # quanta) and the per-metre gains of data/gains/linear_pwm.toml.
    text = (SCENARIOS / "linear_pwm_tdc.toml").read_text().replace("t_end = 30.0", "t_end = 5.0")
    s = smasim.Scenario.from_toml_text(text, "linear_short.toml", SCENARIOS)
    c = s.controller
    assert c["output_unit"] == "m" and c["reference"] == 0.008 and c["sensor_resolution"] == 1e-5
    cpp = smasim.run(s)
    seen = []
    law = PythonTdc(0.05, 1.0, 3.0, 0.05, 0.008)

    def recording(x, t, u):
        seen.append(x)
        return law(x, t, u)

    py = smasim.run(s, controller=recording)
    assert cpp.status == py.status == "completed"
    np.testing.assert_array_equal(py.u.view(np.uint64), cpp.u.view(np.uint64))
    quanta = np.asarray(seen) / 1e-5
    np.testing.assert_allclose(quanta, np.round(quanta), atol=1e-6)
    assert 0.0 <= min(seen) and max(seen) < 0.02  # metres, not mm or degrees


def test_on_the_rotary_load_the_controller_dict_says_degrees():
    c = step_scenario(2.0).controller
    assert c["output_unit"] == "deg" and c["reference"] == 80.0
    assert c["sensor_resolution"] == 360.0 / 4096.0
