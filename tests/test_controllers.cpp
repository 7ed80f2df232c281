// The main controllers, the angle sensor and the oscillation analysis
// (MODEL.md §2 "Angle sensor", §3; paper Eq. 9–17) on synthetic sequences:
// no plant, so the identities of MODEL.md §3 are checked as exact algebra.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <tuple>
#include <vector>

#include "controllers/angle_sensor.h"
#include "controllers/oscillation.h"
#include "controllers/pid.h"
#include "controllers/proportional.h"
#include "controllers/relay.h"
#include "controllers/smcte.h"
#include "controllers/tdc.h"

using namespace smasim::controllers;

namespace {

constexpr double kPeriod = 0.05;     // L [s]
constexpr double kReference = 80.0;  // the paper's step [deg]

/// A damped oscillation towards the reference, x(0) = 0: what a closed
/// loop might measure (not quantized, so the algebra is exact).
std::vector<double> damped_approach(std::size_t samples = 400) {
  std::vector<double> x(samples);
  for (std::size_t k = 0; k < samples; ++k) {
    const double t = static_cast<double>(k) * kPeriod;
    x[k] = kReference * (1.0 - std::exp(-0.8 * t) * std::cos(3.0 * t));
  }
  return x;
}

std::vector<double> run(SampledController& c, const std::vector<double>& x) {
  std::vector<double> u;
  for (double xk : x) u.push_back(c.update(xk, kReference));
  return u;
}

void expect_same_sequence(const std::vector<double>& a, const std::vector<double>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k < a.size(); ++k)
    EXPECT_NEAR(a[k], b[k], 1e-9 * std::max(1.0, std::abs(b[k]))) << "sample " << k;
}

}  // namespace

// MODEL.md §3: summing TDC's increments is the I-PD PID with pid_tdc gains.
TEST(Controllers, IpdPidWithTdcGainsEqualsTdcWhileUnclamped) {
  const auto x = damped_approach();
  for (const auto& [b_hat, zeta, omega_n] :
       {std::tuple{350.0, 1.0, 2.75}, std::tuple{200.0, 0.7, 4.0}, std::tuple{50.0, 1.5, 1.2}}) {
    Tdc tdc({.b_hat = b_hat, .zeta = zeta, .omega_n = omega_n});
    Pid pid({.gains = pid_tdc_gains(b_hat, zeta, omega_n, kPeriod), .form = PidForm::i_pd});
    const auto u_tdc = run(tdc, x);
    const auto u_pid = run(pid, x);
    expect_same_sequence(u_pid, u_tdc);
    EXPECT_GT(*std::max_element(u_tdc.begin(), u_tdc.end()), 1.0);  // a non-trivial sequence
    EXPECT_FALSE(tdc.state().clamped);
  }
}

// Eq. 17: inside the boundary layer smcte_bl is TDC.
TEST(Controllers, SmcteBoundaryLayerWithEq17GainsEqualsTdcInsideTheLayer) {
  const auto x = damped_approach();
  for (const double zeta : {1.0, 1.3}) {
    const double b_hat = 350.0, omega_n = 2.75, phi = 1e4;
    const SmcteGains g = smcte_gains_from_tdc(zeta, omega_n, phi);
    Tdc tdc({.b_hat = b_hat, .zeta = zeta, .omega_n = omega_n});
    Smcte smcte({.b_hat = b_hat, .lambda = g.lambda, .k = g.k, .phi = g.phi});
    EXPECT_EQ(smcte.name(), "smcte_bl");
    double largest = 0.0;
    std::vector<double> u_tdc, u_smcte;
    for (double xk : x) {
      u_tdc.push_back(tdc.update(xk, kReference));
      u_smcte.push_back(smcte.update(xk, kReference));
      largest = std::max(largest, std::abs(smcte.state().sliding_variable / phi));
    }
    EXPECT_LE(largest, 1.0) << "the sequence left the boundary layer: the test proves nothing";
    EXPECT_GT(largest, 0.01);  // but it did use the layer's linear part
    expect_same_sequence(u_smcte, u_tdc);
  }
}

// MODEL.md §3: the parallel form adds the proportional kick K_p·r at the step.
TEST(Controllers, ParallelPidDiffersFromIpdByTheProportionalKick) {
  const auto x = damped_approach();
  ASSERT_EQ(x.front(), 0.0);
  const PidGains gains = pid_tdc_gains(350.0, 1.0, 2.75, kPeriod);
  Pid parallel({.gains = gains, .form = PidForm::parallel, .label = "pid_tdc"});
  Pid ipd({.gains = gains, .form = PidForm::i_pd});
  EXPECT_EQ(parallel.name(), "pid_tdc");
  const auto u_par = run(parallel, x);
  const auto u_ipd = run(ipd, x);
  const double kick = gains.kp * kReference;  // K_p (r − x_0), x_0 = 0
  EXPECT_NEAR(u_par[0] - u_ipd[0], kick, 1e-9 * kick);
  // Without the clamp the offset stays: both have the same I and D terms.
  for (std::size_t k = 0; k < x.size(); ++k)
    EXPECT_NEAR(u_par[k] - u_ipd[k], kick, 1e-9 * kick) << "sample " << k;
  // The first sample has no derivative kick (e_{−1} = e_0): P + I·L only.
  EXPECT_NEAR(u_par[0], gains.kp * kReference + gains.ki * kReference * kPeriod, 1e-12);
}

// MODEL.md §2: the output is clamped and the clamped value is u(t − L).
TEST(Controllers, TdcBuildsOnTheClampedCommand) {
  const auto x = damped_approach();
  const double b_hat = 350.0, zeta = 1.0, omega_n = 2.75, u_min = 0.0, u_max = 2.0;
  Tdc tdc({.b_hat = b_hat, .zeta = zeta, .omega_n = omega_n,
           .sampling = {.period_s = kPeriod, .u_min = u_min, .u_max = u_max}});
  double u_prev = 0.0;  // u_{−1}
  bool hit_max = false, hit_min = false;
  for (std::size_t k = 0; k < x.size(); ++k) {
    const double x1 = k >= 1 ? x[k - 1] : x[0];
    const double x2 = k >= 2 ? x[k - 2] : x[0];
    const double accel = (x[k] - 2.0 * x1 + x2) / (kPeriod * kPeriod);
    const double e = kReference - x[k], e_dot = -(x[k] - x1) / kPeriod;
    const double unclamped =
        u_prev + (-accel + 2.0 * zeta * omega_n * e_dot + omega_n * omega_n * e) / b_hat;
    const double expected = std::clamp(unclamped, u_min, u_max);
    const double u = tdc.update(x[k], kReference);
    ASSERT_NEAR(u, expected, 1e-12) << "sample " << k;
    ASSERT_GE(u, u_min);
    ASSERT_LE(u, u_max);
    EXPECT_EQ(tdc.state().previous_command, u);
    EXPECT_EQ(tdc.state().clamped, unclamped != expected);
    hit_max |= unclamped > u_max;
    hit_min |= unclamped < u_min;
    u_prev = expected;  // the clamped value, not the unclamped one
  }
  EXPECT_TRUE(hit_max);
  EXPECT_TRUE(hit_min);
}

TEST(Controllers, EveryLawStaysInsideItsLimits) {
  const auto x = damped_approach();
  const SamplingOptions limits{.period_s = kPeriod, .u_min = 0.0, .u_max = 1.5};
  Tdc tdc({.sampling = limits});
  Smcte smcte({.boundary_layer = false, .sampling = limits});
  Smcte smcte_bl({.phi = 5.0, .sampling = limits});
  Relay relay({.k = 200.0, .sampling = limits});
  Pid pid({.gains = pid_tdc_gains(350.0, 1.0, 2.75, kPeriod), .sampling = limits});
  Proportional p({.gain = 0.5, .sampling = limits});
  for (SampledController* c : std::initializer_list<SampledController*>{
           &tdc, &smcte, &smcte_bl, &relay, &pid, &p}) {
    for (double u : run(*c, x)) {
      EXPECT_GE(u, 0.0) << c->name();
      EXPECT_LE(u, 1.5) << c->name();
    }
    EXPECT_EQ(c->period_s(), kPeriod);
  }
  EXPECT_EQ(p.update(80.0 - 2.0, kReference), 1.0);  // u = K e inside the limits
}

// Conditional integration: the integral does not grow while the output is
// held at the clamp by an error that drives further into it.
TEST(Controllers, PidDoesNotWindUpAtTheClamp) {
  const PidGains gains{.kp = 0.013, .ki = 0.05, .kd = 0.0};
  const SamplingOptions limits{.period_s = kPeriod, .u_min = 0.0, .u_max = 2.0};
  Pid with({.gains = gains, .sampling = limits});
  Pid without({.gains = gains, .conditional_integration = false, .sampling = limits});
  // 10 s far below the reference: P = 0.8 °C, the integral drives the output into u_max.
  for (int k = 0; k < 200; ++k) {
    with.update(0.0, kReference);
    without.update(0.0, kReference);
  }
  EXPECT_NEAR(with.state().previous_command, 2.0, 1e-12);
  // With: the integral holds exactly what puts the output on the clamp.
  const double proportional = gains.kp * kReference, step = kReference * kPeriod;
  EXPECT_NEAR(with.state().integral_deg_s, (2.0 - proportional) / gains.ki, 1e-9);
  EXPECT_NEAR(without.state().integral_deg_s, 200 * step, 1e-9);
  // An error of the other sign pulls out of the clamp: integrated at once.
  const double before = with.state().integral_deg_s;
  with.update(kReference + 1.0, kReference);
  without.update(kReference + 1.0, kReference);
  EXPECT_NEAR(with.state().integral_deg_s, before - kPeriod, 1e-12);
  // At zero error the protected output is inside the limits, the wound-up one is not.
  EXPECT_LT(with.update(kReference, kReference), 2.0);
  EXPECT_EQ(without.update(kReference, kReference), 2.0);

  // P alone beyond the limit: nothing is integrated. The same at u_min.
  Pid strong({.gains = {.kp = 0.1, .ki = 0.05}, .sampling = limits});
  for (int k = 0; k < 20; ++k) EXPECT_EQ(strong.update(0.0, kReference), 2.0);
  EXPECT_EQ(strong.state().integral_deg_s, 0.0);
  for (int k = 0; k < 20; ++k) EXPECT_EQ(strong.update(2.0 * kReference, kReference), 0.0);
  EXPECT_EQ(strong.state().integral_deg_s, 0.0);
}

// Eq. 10 with sgn: the switching term adds exactly ±k/b̂ per sample and
// flips with s, so a signal crossing s = 0 makes the command chatter.
TEST(Controllers, SmcteWithoutBoundaryLayerSwitchesByPlusMinusKOverBhat) {
  std::vector<double> x;
  for (int k = 0; k < 200; ++k)
    x.push_back(kReference + 2.0 * std::sin(2.0 * std::numbers::pi * k * kPeriod / 1.3));
  const double b_hat = 350.0, lambda = 2.75, k_gain = 40.0;
  Smcte with_k({.b_hat = b_hat, .lambda = lambda, .k = k_gain, .boundary_layer = false});
  Smcte without_k({.b_hat = b_hat, .lambda = lambda, .k = 0.0, .boundary_layer = false});
  EXPECT_EQ(with_k.name(), "smcte");
  double prev_with = 0.0, prev_without = 0.0;
  int flips = 0;
  double prev_switch = 0.0;
  for (double xk : x) {
    const double u1 = with_k.update(xk, kReference);
    const double u0 = without_k.update(xk, kReference);
    const double switching = (u1 - prev_with) - (u0 - prev_without);
    const double s = with_k.state().sliding_variable;
    EXPECT_NEAR(switching, sgn(s) * k_gain / b_hat, 1e-12);
    if (prev_switch != 0.0 && switching * prev_switch < 0) ++flips;
    prev_switch = switching;
    prev_with = u1;
    prev_without = u0;
  }
  EXPECT_GE(flips, 10);  // ~2 per 1.3 s period over 10 s
}

TEST(Controllers, RelayStepsByKOverBhatAndHoldsAtSZero) {
  Relay relay({.b_hat = 350.0, .lambda = 2.75, .k = 35.0});
  // s = 0 exactly (x = x_d, at rest): sgn(0) = 0, the command does not move.
  for (int k = 0; k < 5; ++k) EXPECT_EQ(relay.update(kReference, kReference), 0.0);
  relay.reset();
  EXPECT_DOUBLE_EQ(relay.update(0.0, kReference), 0.1);  // s = λ·80 > 0: +k/b̂
  EXPECT_DOUBLE_EQ(relay.update(0.0, kReference), 0.2);
  EXPECT_DOUBLE_EQ(relay.update(90.0, kReference), 0.1);  // s < 0: −k/b̂
  EXPECT_EQ(relay.state().samples, 3);
}

TEST(Controllers, Eq17Gains) {
  const SmcteGains one = smcte_gains_from_tdc(1.0, 2.75, 3.0);
  EXPECT_DOUBLE_EQ(one.lambda, 2.75);
  EXPECT_DOUBLE_EQ(one.k / one.phi, 2.75);
  EXPECT_DOUBLE_EQ(one.phi, 3.0);
  for (const double zeta : {1.25, 3.0, 100.0}) {
    const double omega_n = 2.0;
    const SmcteGains g = smcte_gains_from_tdc(zeta, omega_n, 0.5);
    EXPECT_NEAR(g.lambda + g.k / g.phi, 2.0 * zeta * omega_n, 1e-12 * zeta);
    EXPECT_NEAR(g.lambda * g.k / g.phi, omega_n * omega_n, 1e-12);
    EXPECT_LT(g.lambda, g.k / g.phi);  // λ the slower root (smcte.h says why)
  }
  EXPECT_THROW(smcte_gains_from_tdc(0.99, 2.75, 1.0), std::invalid_argument);
  EXPECT_THROW(smcte_gains_from_tdc(0.7, 2.75, 1.0), std::invalid_argument);
  EXPECT_THROW(smcte_gains_from_tdc(1.0, 2.75, 0.0), std::invalid_argument);
}

TEST(Controllers, PidGainRules) {
  const PidGains zn = ziegler_nichols_pid(2.0, 4.0);
  EXPECT_DOUBLE_EQ(zn.kp, 1.2);  // 0.6 K_u
  EXPECT_DOUBLE_EQ(zn.ki, 0.6);  // K_p / (P_u/2)
  EXPECT_DOUBLE_EQ(zn.kd, 0.6);  // K_p · P_u/8
  EXPECT_THROW(ziegler_nichols_pid(0.0, 4.0), std::invalid_argument);
  const PidGains tdc = pid_tdc_gains(350.0, 1.0, 2.75, 0.05);
  EXPECT_DOUBLE_EQ(tdc.kp, 2.0 * 2.75 / (350.0 * 0.05));
  EXPECT_DOUBLE_EQ(tdc.ki, 2.75 * 2.75 / (350.0 * 0.05));
  EXPECT_DOUBLE_EQ(tdc.kd, 1.0 / (350.0 * 0.05));
}

TEST(Controllers, OptionsAreValidated) {
  EXPECT_THROW(Tdc({.b_hat = 0.0}), std::invalid_argument);
  EXPECT_THROW(Tdc({.sampling = {.period_s = 0.0}}), std::invalid_argument);
  EXPECT_THROW(Tdc({.sampling = {.u_min = 1.0, .u_max = 0.0}}), std::invalid_argument);
  EXPECT_THROW(Smcte({.phi = 0.0}), std::invalid_argument);
  EXPECT_NO_THROW(Smcte({.phi = 0.0, .boundary_layer = false}));
  EXPECT_THROW(Relay({.lambda = -1.0}), std::invalid_argument);
  EXPECT_THROW(Pid({.gains = {.kp = std::nan("")}}), std::invalid_argument);
}

/// The message of the std::invalid_argument `f` throws.
template <class F>
std::string invalid_argument_message(F&& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(nothing thrown)";
}

TEST(Controllers, OptionMessagesPrintTheValueExactly) {
  // std::to_string printed all three as "-0.000000" or "0.000000".
  EXPECT_NE(invalid_argument_message([] { Tdc({.sampling = {.period_s = -1e-8}}); }).find("got -1e-08"),
            std::string::npos);
  EXPECT_NE(invalid_argument_message([] { Tdc({.sampling = {.u_min = 3e-7, .u_max = 2e-7}}); })
                .find("[3e-07, 2e-07]"),
            std::string::npos);
  EXPECT_NE(invalid_argument_message([] { Tdc({.b_hat = -2.5e-9}); }).find("got -2.5e-09"), std::string::npos);
}

TEST(Controllers, ResetRestoresTheInitialState) {
  const auto x = damped_approach(50);
  Tdc tdc({});
  const auto first = run(tdc, x);
  tdc.reset();
  EXPECT_EQ(tdc.state().samples, 0);
  EXPECT_EQ(run(tdc, x), first);
}

// ---- oscillation analysis (Ziegler–Nichols search) ----

namespace {

/// offset + A e^{σt} sin(2πt/P + φ) with σ = ln(ratio)/P, sampled at L for `duration`.
std::vector<double> oscillation(double ratio_per_period, double period, double duration,
                                double offset = 5.0, double amplitude = 10.0) {
  std::vector<double> e;
  const double sigma = std::log(ratio_per_period) / period;
  for (double t = 0.0; t <= duration; t += kPeriod)
    e.push_back(offset + amplitude * std::exp(sigma * (t - duration / 2)) *
                             std::sin(2.0 * std::numbers::pi * t / period + 0.4));
  return e;
}

}  // namespace

TEST(Oscillation, ClassifiesAndTimesSyntheticSinusoids) {
  struct Case {
    double ratio, period;
    OscillationClass expected;
  };
  for (const Case& c : {Case{1.3, 2.3, OscillationClass::growing},
                        Case{1.15, 3.1, OscillationClass::growing},
                        Case{0.7, 2.3, OscillationClass::decaying},
                        Case{0.85, 1.7, OscillationClass::decaying},
                        Case{1.0, 2.3, OscillationClass::sustained},
                        Case{1.0, 0.9, OscillationClass::sustained},
                        Case{1.05, 4.2, OscillationClass::sustained}}) {
    const auto e = oscillation(c.ratio, c.period, 60.0);
    const OscillationAnalysis a = analyze_oscillation(e, kPeriod);
    EXPECT_EQ(a.classification, c.expected) << "ratio " << c.ratio << ": got "
                                            << to_string(a.classification);
    EXPECT_NEAR(a.period_s, c.period, 0.01 * c.period) << "ratio " << c.ratio;
    EXPECT_NEAR(a.mean_amplitude_ratio, c.ratio, 0.02) << "period " << c.period;
    EXPECT_GE(a.peaks, 5u);
  }
}

TEST(Oscillation, QuantizedSustainedOscillationAndNoOscillation) {
  // A limit cycle of ±0.5° measured by the 12-bit sensor: flat tops.
  AngleSensor sensor;
  std::vector<double> e;
  for (double t = 0.0; t <= 60.0; t += kPeriod)
    e.push_back(sensor.measure(2.0 + 0.5 * std::sin(2.0 * std::numbers::pi * t / 1.9)));
  const OscillationAnalysis a = analyze_oscillation(e, kPeriod);
  EXPECT_EQ(a.classification, OscillationClass::sustained);
  EXPECT_NEAR(a.period_s, 1.9, 0.019);
  EXPECT_NEAR(a.last_amplitude, 0.5, 0.05);

  // The same with sensor noise of 10 % of the amplitude: the swing threshold
  // (20 % of the range) keeps noise wiggles from counting as extrema.
  AngleSensor noisy({.noise_std_deg = 0.05, .seed = 3});
  std::vector<double> en;
  for (double t = 0.0; t <= 60.0; t += kPeriod)
    en.push_back(noisy.measure(2.0 + 0.5 * std::sin(2.0 * std::numbers::pi * t / 1.9)));
  const OscillationAnalysis n = analyze_oscillation(en, kPeriod);
  EXPECT_EQ(n.classification, OscillationClass::sustained) << to_string(n.classification);
  EXPECT_NEAR(n.period_s, 1.9, 0.019);

  std::vector<double> overdamped;
  for (double t = 0.0; t <= 60.0; t += kPeriod) overdamped.push_back(80.0 * std::exp(-t / 3.0));
  EXPECT_EQ(analyze_oscillation(overdamped, kPeriod).classification, OscillationClass::none);
  EXPECT_EQ(analyze_oscillation(std::vector<double>(100, 1.0), kPeriod).classification,
            OscillationClass::none);
  EXPECT_THROW(analyze_oscillation(overdamped, 0.0), std::invalid_argument);
}

// ---- angle sensor (MODEL.md §2) ----

TEST(AngleSensor, QuantizesToTheNearestMultipleOfTheResolution) {
  AngleSensor sensor;
  const double q = 360.0 / 4096.0;
  EXPECT_EQ(sensor.options().resolution_deg, q);
  for (double angle = -10.0; angle < 120.0; angle += 0.0137) {
    const double m = sensor.measure(angle);
    EXPECT_NEAR(m / q, std::round(m / q), 1e-9);
    EXPECT_LE(std::abs(m - angle), 0.5 * q + 1e-12);
  }
  EXPECT_EQ(sensor.measure(0.0), 0.0);
  EXPECT_EQ(sensor.noise_draws(), 0u);  // noise-free: draws nothing
  AngleSensor ideal({.resolution_deg = 0.0});
  EXPECT_EQ(ideal.measure(1.234567), 1.234567);
}

TEST(AngleSensor, NoiseIsReproducibleFromTheSeed) {
  const AngleSensorOptions options{.noise_std_deg = 0.3, .seed = 7};
  AngleSensor a(options), b(options), c({.noise_std_deg = 0.3, .seed = 8});
  std::vector<double> sa, sb, sc;
  for (int k = 0; k < 1000; ++k) {
    sa.push_back(a.measure(40.0));
    sb.push_back(b.measure(40.0));
    sc.push_back(c.measure(40.0));
  }
  EXPECT_EQ(sa, sb);
  EXPECT_NE(sa, sc);
  EXPECT_EQ(a.seed(), 7u);
  EXPECT_EQ(a.noise_draws(), 1000u);
  a.reset();
  std::vector<double> again;
  for (int k = 0; k < 1000; ++k) again.push_back(a.measure(40.0));
  EXPECT_EQ(again, sa);
}

TEST(AngleSensor, NoiseStatistics) {
  const double sigma = 0.5;
  AngleSensor sensor({.resolution_deg = 0.0, .noise_std_deg = sigma, .seed = 42});
  const int n = 100000;
  double sum = 0.0, sum2 = 0.0;
  for (int k = 0; k < n; ++k) {
    const double d = sensor.measure(10.0) - 10.0;
    sum += d;
    sum2 += d * d;
  }
  const double mean = sum / n;
  const double std_dev = std::sqrt(sum2 / n - mean * mean);
  EXPECT_LE(std::abs(mean), 0.02 * sigma);
  EXPECT_NEAR(std_dev, sigma, 0.02 * sigma);
  EXPECT_THROW(AngleSensor({.noise_std_deg = -1.0}), std::invalid_argument);
}
