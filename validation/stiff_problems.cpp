#include "validation/stiff_problems.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include "solver/hybrid_driver.h"
#include "solver/ida_integrator.h"  // the idaRoberts_dns replay is IDA's on purpose
#include "solver/integrator_registry.h"

namespace smasim::validation {

double mixed_significant_digits(std::span<const double> y, std::span<const double> ref,
                                double atol_over_rtol) {
  if (y.size() != ref.size() || y.empty())
    throw std::invalid_argument("mixed_significant_digits: y and ref must have the same, non-zero size");
  double worst = 0.0;
  for (std::size_t i = 0; i < y.size(); ++i) {
    if (!std::isfinite(y[i])) return std::nan("");
    worst = std::max(worst, std::abs(y[i] - ref[i]) / (atol_over_rtol + std::abs(ref[i])));
  }
  return worst == 0.0 ? std::numeric_limits<double>::infinity() : -std::log10(worst);
}

namespace {
template <std::size_t N>
bool all_finite(std::span<const double> f) {
  for (std::size_t i = 0; i < N; ++i)
    if (!std::isfinite(f[i])) return false;
  return true;
}
}  // namespace

// ---------------------------------------------------------------------------
// HIRES

bool Hires::rhs(double, std::span<const double> y, std::span<double> f) const {
  f[0] = -1.71 * y[0] + 0.43 * y[1] + 8.32 * y[2] + 0.0007;
  f[1] = 1.71 * y[0] - 8.75 * y[1];
  f[2] = -10.03 * y[2] + 0.43 * y[3] + 0.035 * y[4];
  f[3] = 8.32 * y[1] + 1.71 * y[2] - 1.12 * y[3];
  f[4] = -1.745 * y[4] + 0.43 * y[5] + 0.43 * y[6];
  f[5] = -280.0 * y[5] * y[7] + 0.69 * y[3] + 1.71 * y[4] - 0.43 * y[5] + 0.69 * y[6];
  f[6] = 280.0 * y[5] * y[7] - 1.81 * y[6];
  f[7] = -280.0 * y[5] * y[7] + 1.81 * y[6];
  return all_finite<n>(f);
}

void Hires::rhs_jacobian(double, std::span<const double> y, std::span<double> df) const {
  std::fill(df.begin(), df.end(), 0.0);
  auto J = [&](std::size_t row, std::size_t col) -> double& { return df[row * n + col]; };
  J(0, 0) = -1.71, J(0, 1) = 0.43, J(0, 2) = 8.32;
  J(1, 0) = 1.71, J(1, 1) = -8.75;
  J(2, 2) = -10.03, J(2, 3) = 0.43, J(2, 4) = 0.035;
  J(3, 1) = 8.32, J(3, 2) = 1.71, J(3, 3) = -1.12;
  J(4, 4) = -1.745, J(4, 5) = 0.43, J(4, 6) = 0.43;
  J(5, 3) = 0.69, J(5, 4) = 1.71, J(5, 5) = -280.0 * y[7] - 0.43, J(5, 6) = 0.69,
  J(5, 7) = -280.0 * y[5];
  J(6, 5) = 280.0 * y[7], J(6, 6) = -1.81, J(6, 7) = 280.0 * y[5];
  J(7, 5) = -280.0 * y[7], J(7, 6) = 1.81, J(7, 7) = -280.0 * y[5];
}

// ---------------------------------------------------------------------------
// ROBER

bool Rober::rhs(double, std::span<const double> y, std::span<double> f) const {
  f[0] = -0.04 * y[0] + 1e4 * y[1] * y[2];
  f[2] = 3e7 * y[1] * y[1];
  f[1] = 0.04 * y[0] - 1e4 * y[1] * y[2] - f[2];
  return all_finite<n>(f);
}

void Rober::rhs_jacobian(double, std::span<const double> y, std::span<double> df) const {
  df[0] = -0.04, df[1] = 1e4 * y[2], df[2] = 1e4 * y[1];
  df[3] = 0.04, df[4] = -1e4 * y[2] - 6e7 * y[1], df[5] = -1e4 * y[1];
  df[6] = 0.0, df[7] = 6e7 * y[1], df[8] = 0.0;
}

// ---------------------------------------------------------------------------
// Van der Pol (vdpolm)

bool VanDerPol::rhs(double, std::span<const double> y, std::span<double> f) const {
  f[0] = y[1];
  f[1] = mu * (1.0 - y[0] * y[0]) * y[1] - y[0];
  return all_finite<n>(f);
}

void VanDerPol::rhs_jacobian(double, std::span<const double> y, std::span<double> df) const {
  df[0] = 0.0, df[1] = 1.0;
  df[2] = -2.0 * mu * y[0] * y[1] - 1.0, df[3] = mu * (1.0 - y[0] * y[0]);
}

// ---------------------------------------------------------------------------
// The Robertson DAE of idaRoberts_dns

std::vector<double> RobertsonDae::absolute_tolerances(double rtol) {
  return {1e-14 * rtol, 1e-14 * rtol, 1e-2 * rtol};
}

std::vector<double> RobertsonDae::example_output_times() {
  std::vector<double> t;
  double tout = 0.4;
  for (int k = 0; k < 12; ++k, tout *= 10.0) t.push_back(tout);
  return t;
}

const std::vector<std::array<double, 3>>& RobertsonDae::example_outputs() {
  // LLNL/sundials examples/ida/serial/idaRoberts_dns.out, the rows at 0.4·10^k.
  static const std::vector<std::array<double, 3>> rows = {
      {9.8517e-01, 3.3864e-05, 1.4794e-02}, {9.0553e-01, 2.2406e-05, 9.4452e-02},
      {7.1579e-01, 9.1838e-06, 2.8420e-01}, {4.5044e-01, 3.2218e-06, 5.4956e-01},
      {1.8320e-01, 8.9444e-07, 8.1680e-01}, {3.8992e-02, 1.6221e-07, 9.6101e-01},
      {4.9369e-03, 1.9842e-08, 9.9506e-01}, {5.1674e-04, 2.0684e-09, 9.9948e-01},
      {5.2009e-05, 2.0805e-10, 9.9995e-01}, {5.2012e-06, 2.0805e-11, 9.9999e-01},
      {5.1850e-07, 2.0740e-12, 1.0000e+00}, {4.8641e-08, 1.9456e-13, 1.0000e+00}};
  return rows;
}

const std::vector<long>& RobertsonDae::example_steps() {
  static const std::vector<long> nst = {29, 43, 68, 95, 126, 161, 202, 250, 293, 325, 348, 362};
  return nst;
}

void RobertsonDae::differential_ids(std::span<double> ids) const {
  ids[0] = ids[1] = 1.0;
  ids[2] = 0.0;
}

int RobertsonDae::residual(double, std::span<const double> y, std::span<const double> yp,
                           std::span<double> r) const {
  r[0] = -0.04 * y[0] + 1e4 * y[1] * y[2];
  r[1] = -r[0] - 3e7 * y[1] * y[1] - yp[1];
  r[0] -= yp[0];
  r[2] = y[0] + y[1] + y[2] - 1.0;
  return std::isfinite(r[0]) && std::isfinite(r[1]) && std::isfinite(r[2]) ? 0 : 1;
}

int RobertsonDae::jacobian(double, double cj, std::span<const double> y, std::span<const double>,
                           std::span<double> jac) const {
  // The residual as written in idaRoberts_dns (r0 = f0 − y0', r1 = f1 − y1',
  // r2 = y0 + y1 + y2 − 1), its Jacobian column by column.
  jac[0] = -0.04 - cj, jac[1] = 0.04, jac[2] = 1.0;
  jac[3] = 1e4 * y[2], jac[4] = -1e4 * y[2] - 6e7 * y[1] - cj, jac[5] = 1.0;
  jac[6] = 1e4 * y[1], jac[7] = -1e4 * y[1], jac[8] = 1.0;
  return 0;
}

std::string RobertsonDae::indicator_name(std::size_t i) const {
  return i == 0 ? "y1-1e-4" : "y3-0.01";
}

int RobertsonDae::indicators(double, std::span<const double> y, std::span<const double>,
                             std::span<double> g) const {
  g[0] = y[0] - 1e-4;
  g[1] = y[2] - 0.01;
  return 0;
}

void RobertsonDae::initial_state(double, std::span<double> y, std::span<double> yp) {
  y[0] = 1.0, y[1] = 0.0, y[2] = 0.0;
  yp[0] = -0.04, yp[1] = 0.04, yp[2] = 0.0;
  roots_.clear();
}

ProblemUpdate RobertsonDae::handle_event(double t, std::span<double>, std::span<double>,
                                         std::span<const int> root_directions) {
  for (std::size_t i = 0; i < root_directions.size(); ++i)
    if (root_directions[i] != 0) roots_.push_back({t, static_cast<int>(i), root_directions[i]});
  return {};
}

int RobertsonDae::complete_state(double, std::span<double> y, std::span<double> yp) const {
  y[2] = 1.0 - y[0] - y[1];
  const double reaction = -0.04 * y[0] + 1e4 * y[1] * y[2];
  yp[0] = reaction;
  yp[1] = -reaction - 3e7 * y[1] * y[1];
  yp[2] = -yp[0] - yp[1];
  return std::isfinite(yp[0]) && std::isfinite(yp[1]) && std::isfinite(y[2]) ? 0 : 1;
}

// ---------------------------------------------------------------------------
// Running

namespace {
/// An implicit method (stiff problems need one).
bool applies_to_stiff(const solver::IntegratorChoice& c) { return solver::capabilities_of(c).implicit; }
}  // namespace

std::vector<std::string> problem_names() { return {"hires", "rober", "vdpolm", "roberts_dae"}; }

std::vector<std::string> applicable_solvers(const std::string& problem) {
  const bool all = problem == "hires" || problem == "vdpolm";
  if (all || problem == "rober" || problem == "roberts_dae") {
    std::vector<std::string> labels;
    for (const std::string& label : solver::integrator_labels()) {
      const solver::IntegratorChoice c = solver::parse_integrator_label(label);
      if (!solver::needs_split(c) && (all || applies_to_stiff(c))) labels.push_back(label);
    }
    return labels;
  }
  throw std::invalid_argument("unknown problem \"" + problem + "\"");
}

namespace {

/// atol = η·rtol unless given.
std::vector<double> absolute_tolerances(const ProblemSolverSettings& s, double eta) {
  if (!s.absolute_tolerances.empty()) return s.absolute_tolerances;
  return {eta * s.relative_tolerance};
}

template <class Problem>
ProblemResult run(Problem& problem, double eta, const ProblemSolverSettings& s) {
  ProblemResult r;
  r.problem = Problem::name();
  r.settings = s;
  const solver::DriverOptions driver{.t_start = 0.0,
                                     .t_end = Problem::t_end,
                                     .output_interval = Problem::t_end,
                                     .sample_period = 0.0,
                                     .chattering = {}};
  auto observe = [&](double, std::span<const double> y, std::span<const double>, int,
                     solver::RowKind) { r.y_end.assign(y.begin(), y.end()); };
  solver::DaeAdapter<Problem> view(problem);
  const std::vector<double> atol = absolute_tolerances(s, eta);
  const auto start = std::chrono::steady_clock::now();
  solver::DriverResult d;
  const solver::IntegratorSettings settings{.relative_tolerance = s.relative_tolerance,
                                            .absolute_tolerances = atol,
                                            .max_steps_per_call = s.max_steps_per_call,
                                            .fixed_step = s.step_s,
                                            .method = s.method};
  std::unique_ptr<solver::AnyIntegrator> integrator;
  try {
    integrator = solver::make_integrator(s.name, view, settings);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string(e.what()) + " (for the problems)");
  } catch (const solver::SolverSetupError& e) {
    // Settings the integrator refuses: a failed run with the reason, as a
    // failure during the run is.
    r.message = e.what();
    r.scd = std::nan("");
    return r;
  }
  d = solver::run_hybrid(problem, *integrator, driver, observe);
  r.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  r.completed = d.completed;
  r.message = d.message;
  r.t_reached = d.t_reached;
  r.statistics = d.statistics;
  return r;
}

}  // namespace

namespace {
ProblemResult solve(const std::string& problem, const ProblemSolverSettings& settings,
                    std::span<const double> roberts_reference_final);
}  // namespace

ProblemResult solve_problem(const std::string& problem, const ProblemSolverSettings& settings,
                            std::span<const double> roberts_reference_final) {
  return solve(problem, settings, roberts_reference_final);
}

namespace {
ProblemResult solve(const std::string& problem, const ProblemSolverSettings& settings,
                    std::span<const double> roberts_reference_final) {
  auto finish_ode = [](ProblemResult r, std::span<const double> reference, double eta) {
    r.scd = r.completed && r.y_end.size() == reference.size()
                ? mixed_significant_digits(r.y_end, reference, eta)
                : std::nan("");
    return r;
  };
  if (problem == "hires") {
    Hires p;
    return finish_ode(run(p, Hires::atol_over_rtol, settings), Hires::reference, Hires::atol_over_rtol);
  }
  if (problem == "rober") {
    Rober p;
    return finish_ode(run(p, Rober::atol_over_rtol, settings), Rober::reference, Rober::atol_over_rtol);
  }
  if (problem == "vdpolm") {
    VanDerPol p;
    return finish_ode(run(p, VanDerPol::atol_over_rtol, settings), VanDerPol::reference,
                      VanDerPol::atol_over_rtol);
  }
  if (problem == "roberts_dae") {
    RobertsonDae p;
    // y1 and y2 at 4e10 are 4.9e-8 and 1.9e-13: η = 1e-14 keeps them relative.
    constexpr double eta = 1e-14;
    ProblemSolverSettings s = settings;
    if (s.absolute_tolerances.empty()) s.absolute_tolerances = RobertsonDae::absolute_tolerances(s.relative_tolerance);
    ProblemResult r = run(p, eta, s);
    r.roots = p.roots();
    r.scd = std::nan("");
    if (r.completed && roberts_reference_final.size() == r.y_end.size())
      r.scd = mixed_significant_digits(r.y_end, roberts_reference_final, eta);
    return r;
  }
  throw std::invalid_argument("unknown problem \"" + problem + "\"");
}
}  // namespace

RobertsExampleReplay replay_ida_roberts_example() {
  RobertsExampleReplay out;
  RobertsonDae system;
  solver::DaeAdapter<RobertsonDae> view(system);
  solver::IdaIntegrator ida(view, {.relative_tolerance = RobertsonDae::example_rtol,
                                   .absolute_tolerances = {RobertsonDae::example_atol.begin(),
                                                           RobertsonDae::example_atol.end()}});
  std::array<double, 3> y{}, yp{};
  system.initial_state(0.0, y, yp);
  ida.reinitialize(0.0, y, yp);
  // The example sets no stop time; a stop time beyond its last internal
  // step (4.12e10) leaves IDA's steps exactly as the example's.
  constexpr double t_stop = 1e12;
  for (const double tout : RobertsonDae::example_output_times()) {
    for (;;) {
      const solver::StepResult step = ida.advance(tout, t_stop);
      if (step.outcome == solver::StepOutcome::failure) {
        out.message = step.message;
        out.roots = system.roots();
        return out;
      }
      if (step.outcome == solver::StepOutcome::root) {
        std::array<double, 3> yr{}, ypr{};
        std::copy(ida.y().begin(), ida.y().end(), yr.begin());
        system.handle_event(step.t, yr, ypr, step.root_directions);
        continue;
      }
      break;
    }
    std::array<double, 3> row{};
    std::copy(ida.y().begin(), ida.y().end(), row.begin());
    out.t.push_back(tout);
    out.y.push_back(row);
    out.steps.push_back(ida.statistics().steps);
  }
  out.roots = system.roots();
  out.completed = true;
  return out;
}

}  // namespace smasim::validation
