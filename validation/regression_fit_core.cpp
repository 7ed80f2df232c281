/// Regression, stage fit: the parts the isobaric and the actuator fits
/// share (regression_fit_core.h).

#include "validation/regression_fit_core.h"

#include "simulation/parallel_for.h"

#include <algorithm>
#include <chrono>
#include <iterator>
#include <memory>
#include <optional>
#include <initializer_list>
#include <tuple>

namespace smasim::validation::detail {

namespace {

constexpr double kDefaultCUpper = 100.0;

}  // namespace

const std::vector<ParameterInfo>& parameter_table() {
  using P = models::PlantParameters;
  using G = ParameterGroup;
  using L = models::LoadKind;
  // Default bounds of the thermal and rig parameters: wide physical ranges
  // (a fit specification narrows them to its rig).
  static const std::vector<ParameterInfo> table{
      {"E", "MPa", [](P& p) -> double& { return p.material.youngs_modulus_mpa; }, 1e3, 100.0, 1e6},
      {"eps_L", "1", [](P& p) -> double& { return p.material.max_recoverable_strain; }, 1e-2, 1e-3, 0.2},
      {"Theta", "MPa/degC", [](P& p) -> double& { return p.material.thermal_coefficient_mpa_per_c; }, 0.1, 0.0, 10.0},
      {"M_f", "degC", [](P& p) -> double& { return p.material.martensite_finish_c; }, 10.0, -150.0, 600.0},
      {"M_s", "degC", [](P& p) -> double& { return p.material.martensite_start_c; }, 10.0, -150.0, 600.0},
      {"A_s", "degC", [](P& p) -> double& { return p.material.austenite_start_c; }, 10.0, -150.0, 600.0},
      {"A_f", "degC", [](P& p) -> double& { return p.material.austenite_finish_c; }, 10.0, -150.0, 600.0},
      {"C_M", "MPa/degC", [](P& p) -> double& { return p.material.stress_influence_m_mpa_per_c; }, 1.0, 0.0, kDefaultCUpper},
      {"C_A", "MPa/degC", [](P& p) -> double& { return p.material.stress_influence_a_mpa_per_c; }, 1.0, 0.0, kDefaultCUpper},
      {"h", "W/(m^2 K)", [](P& p) -> double& { return p.wire.heat_transfer_coefficient; }, 10.0, 1.0, 1e4, G::thermal},
      {"c_p", "J/(kg K)", [](P& p) -> double& { return p.wire.specific_heat; }, 100.0, 50.0, 5000.0, G::thermal},
      {"r_e", "Ohm/m", [](P& p) -> double& { return p.wire.resistance_per_length; }, 1.0, 1e-3, 1e4, G::thermal},
      {"T_amb", "degC", [](P& p) -> double& { return p.rig.ambient_temperature_c; }, 1.0, -60.0, 100.0, G::thermal},
      {"stiffness", "N/m", [](P& p) -> double& { return p.load.stiffness; }, 10.0, 0.0, 1e6, G::rig, L::linear},
      {"preload", "N", [](P& p) -> double& { return p.load.preload; }, 1.0, 0.0, 1e5, G::rig, L::linear},
      {"damping", "N s/m", [](P& p) -> double& { return p.load.damping; }, 0.1, 0.0, 1e5, G::rig, L::linear},
      {"K", "N/m", [](P& p) -> double& { return p.rig.spring_stiffness; }, 10.0, 0.0, 1e6, G::rig, L::rotary},
      {"sigma_0", "MPa", [](P& p) -> double& { return p.rig.preload_stress_mpa; }, 10.0, 0.0, 2000.0, G::rig, L::rotary},
      {"rho", "N m s/rad", [](P& p) -> double& { return p.rig.damping; }, 1e-3, 0.0, 100.0, G::rig, L::rotary},
  };
  return table;
}

const ParameterInfo* find_parameter(std::string_view name) {
  for (const ParameterInfo& p : parameter_table())
    if (p.name == name) return &p;
  return nullptr;
}

std::string parameter_names() {
  std::string s;
  for (const ParameterInfo& p : parameter_table()) s += (s.empty() ? "" : ", ") + std::string(p.name);
  return s;
}

bool central_difference_jacobian(const Layout& layout, const double* x, const std::vector<double>& model,
                                 const ModelRun& run, int threads, double* jacobian) {
  const std::size_t n = model.size(), m = layout.size();
  // 2m perturbed runs (x ± h e_j), in parallel.
  std::vector<std::vector<double>> runs(2 * m);
  std::vector<char> ok(2 * m, 0);
  std::vector<double> steps(m);
  for (std::size_t j = 0; j < m; ++j) steps[j] = layout.step(x, j);
  simulation::parallel_for(2 * m, static_cast<unsigned>(threads), [&](std::size_t task) {
    const std::size_t j = task / 2;
    std::vector<double> xp(x, x + m);
    xp[j] += task % 2 == 0 ? steps[j] : -steps[j];
    try {
      ok[task] = run(xp.data(), runs[task]);
    } catch (const std::exception&) {
      ok[task] = 0;
    }
  });
  for (std::size_t j = 0; j < m; ++j) {
    const bool up = ok[2 * j], down = ok[2 * j + 1];
    const std::vector<double>&plus = runs[2 * j], &minus = runs[2 * j + 1];
    const double h = steps[j];
    if (!up && !down) return false;
    for (std::size_t i = 0; i < n; ++i)
      jacobian[i * m + j] = up && down ? (plus[i] - minus[i]) / (2 * h)
                            : up       ? (plus[i] - model[i]) / h
                                       : (model[i] - minus[i]) / h;
  }
  return true;
}

namespace {

/// The unknowns at a bound of the box whose cost gradient points out of it
/// (lower bound: ∂cost/∂z_j > 0; upper: < 0), in index order: g = Σ J_kᵀ r_k
/// over every test's cost function at (x, offsets), the derivative one-sided
/// at the bound (central_difference_jacobian). Nothing is evaluated unless
/// some unknown is at a bound; nothing is returned when an evaluation fails.
std::optional<std::vector<int>> outward_bounds(const Layout& layout, const std::vector<double>& x,
                                const std::vector<double>& offsets,
                                const std::vector<std::unique_ptr<ceres::CostFunction>>& costs, bool fit_offsets) {
  const std::size_t m = layout.size();
  std::vector<int> side(m, 0);  // -1 at the lower bound, +1 at the upper
  bool any = false;
  for (std::size_t j = 0; j < m; ++j) {
    const double lo = layout.lower(j), hi = layout.upper(j), tol = 1e-9 * (hi - lo);
    side[j] = x[j] - lo <= tol ? -1 : hi - x[j] <= tol ? 1 : 0;
    any = any || side[j] != 0;
  }
  std::vector<int> out;
  if (!any) return out;
  std::vector<double> g(m, 0.0);
  for (std::size_t k = 0; k < costs.size(); ++k) {
    const ceres::CostFunction& f = *costs[k];
    const auto n = static_cast<std::size_t>(f.num_residuals());
    std::vector<double> r(n), jac(n * m);
    std::vector<const double*> parameters{x.data()};
    if (fit_offsets) parameters.push_back(&offsets[k]);
    std::vector<double*> jacobians{jac.data()};
    if (fit_offsets) jacobians.push_back(nullptr);
    if (!f.Evaluate(parameters.data(), r.data(), jacobians.data())) return std::nullopt;
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t j = 0; j < m; ++j) g[j] += jac[i * m + j] * r[i];
  }
  for (std::size_t j = 0; j < m; ++j)
    if ((side[j] < 0 && g[j] > 0) || (side[j] > 0 && g[j] < 0)) out.push_back(static_cast<int>(j));
  return out;
}

}  // namespace

FitResult solve_fit(const FitSpecification& spec, const Layout& layout, std::vector<FitBlock> blocks_in,
                    const std::string& offset_units, const std::string& method, bool costly_jacobian,
                    std::ostream* progress, std::vector<double>& x, std::vector<double>& offsets) {
  x = layout.initial();
  offsets.assign(blocks_in.size(), 0.0);
  for (std::size_t k = 0; k < blocks_in.size(); ++k) offsets[k] = blocks_in[k].initial_offset;
  // The cost functions stay ours: each round of the active-set loop below
  // builds its own ceres::Problem over them.
  std::vector<std::unique_ptr<ceres::CostFunction>> costs;
  for (FitBlock& b : blocks_in) costs.emplace_back(b.cost);
  const std::size_t m = layout.size();
  // The problem with the unknowns `held` fixed (a SubsetManifold of x).
  auto make_problem = [&](const std::vector<int>& held) {
    ceres::Problem::Options po;
    po.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    auto problem = std::make_unique<ceres::Problem>(po);
    problem->AddParameterBlock(x.data(), static_cast<int>(x.size()));
    for (std::size_t j = 0; j < m; ++j) {
      problem->SetParameterLowerBound(x.data(), static_cast<int>(j), layout.lower(j));
      problem->SetParameterUpperBound(x.data(), static_cast<int>(j), layout.upper(j));
    }
    if (!held.empty()) {
      if (held.size() == m)
        problem->SetParameterBlockConstant(x.data());
      else
        problem->SetManifold(x.data(), new ceres::SubsetManifold(static_cast<int>(m), held));
    }
    for (std::size_t k = 0; k < blocks_in.size(); ++k) {
      std::vector<double*> blocks{x.data()};
      if (spec.fit_offsets) {
        problem->AddParameterBlock(&offsets[k], 1);
        problem->SetParameterLowerBound(&offsets[k], 0, spec.offset_lower);
        problem->SetParameterUpperBound(&offsets[k], 0, spec.offset_upper);
        blocks.push_back(&offsets[k]);
      }
      problem->AddResidualBlock(costs[k].get(), nullptr, blocks);
    }
    return problem;
  };

  const std::vector<double> initial_offsets = offsets;
  FitResult result;
  ProgressCallback callback(result.cost_history, progress);
  ceres::Solver::Options options;
  options.minimizer_type = ceres::TRUST_REGION;
  options.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  options.linear_solver_type = ceres::DENSE_QR;
  options.function_tolerance = spec.function_tolerance;
  options.gradient_tolerance = spec.gradient_tolerance;
  options.parameter_tolerance = spec.parameter_tolerance;
  options.max_num_consecutive_invalid_steps = 20;
  // With bounds, Ceres follows every trust-region step with a projected
  // Armijo line search along it. Its default cubic interpolation evaluates
  // the gradient, i.e. the whole Jacobian, at every trial point: through
  // IDA 2m + 1 simulations per test for a value that needs one (measured on
  // the PWM actuator fit: a rejected step cost 15 s instead of 1.5 s).
  // Quadratic interpolation needs the cost there and the known slope at the
  // start only. The closed-form path's exact Jacobian costs about one
  // evaluation, so it keeps the cubic one (and its results as they were).
  if (costly_jacobian) options.line_search_interpolation_type = ceres::QUADRATIC;
  // One thread: the closed-form path evaluates a test in milliseconds, and
  // Ceres' multi-threaded evaluation would sum the cost in a varying order
  // (a fit must give the same digits on every run). The IDA path runs its
  // 2m perturbed simulations in parallel inside each test's Jacobian.
  options.num_threads = 1;
  options.logging_type = ceres::SILENT;
  options.minimizer_progress_to_stdout = false;
  options.callbacks.push_back(&callback);
  if (progress)
    *progress << "fit: " << layout.size() << " unknowns + "
              << (spec.fit_offsets ? blocks_in.size() : 0) << " offsets over " << blocks_in.size()
              << " tests, Levenberg-Marquardt (Ceres), "
              << method << "\n";

  // Active set. Ceres treats a bound by projecting its unconstrained step
  // onto the box (ceres-solver issue #187). When the optimum has an unknown
  // at a bound whose gradient points out of the box, the Gauss-Newton step
  // keeps pushing it out and moves the others as if it had gone there; the
  // projected step is then poor, is rejected or cut short, and the fit
  // creeps (tens of iterations) or stops on its parameter tolerance short of
  // the optimum (measured on the PWM actuator fit with Theta at 0). So when
  // Ceres stops with unknowns at a bound, those whose cost gradient points
  // outward (the KKT sign) are held there and the others solved again from
  // that point; a held unknown whose gradient turns inward is released.
  // Until the set no longer changes (a fit with nothing at a bound runs
  // once, as before).
  // Each round starts afresh (Ceres' initial trust region): the radius a
  // stalled round ends with is tiny, and would stop the next one on its
  // parameter tolerance at once.
  constexpr int kMaxRounds = 4;
  std::vector<int> held;
  std::unique_ptr<ceres::Problem> problem;
  ceres::Solver::Summary summary;
  int iterations_left = spec.max_iterations;
  double solve_time = 0.0;
  bool set_unconfirmed = false;
  for (int round = 0;; ++round) {
    problem = make_problem(held);
    options.max_num_iterations = iterations_left;
    const auto solve_start = std::chrono::steady_clock::now();
    ceres::Solve(options, problem.get(), &summary);
    solve_time += std::chrono::duration<double>(std::chrono::steady_clock::now() - solve_start).count();
    if (round == 0) result.initial_cost = summary.initial_cost;
    const int steps = summary.num_successful_steps + summary.num_unsuccessful_steps;
    result.iterations += steps;
    result.successful_steps += summary.num_successful_steps;
    iterations_left -= steps;
    if (summary.termination_type != ceres::CONVERGENCE) break;
    const std::optional<std::vector<int>> active = outward_bounds(layout, x, offsets, costs, spec.fit_offsets);
    if (!active || *active == held) break;
    if (iterations_left <= 0 || round + 1 == kMaxRounds) {
      // Ceres converged on a set of held unknowns that the KKT signs do not
      // confirm, and no round is left to solve on the right one: not an optimum.
      set_unconfirmed = true;
      break;
    }
    std::vector<int> added, released;
    std::set_difference(active->begin(), active->end(), held.begin(), held.end(), std::back_inserter(added));
    std::set_difference(held.begin(), held.end(), active->begin(), active->end(), std::back_inserter(released));
    held = *active;
    for (const int j : held) {  // exactly on its bound (Ceres' projection puts it there)
      const auto u = static_cast<std::size_t>(j);
      x[u] = x[u] - layout.lower(u) <= layout.upper(u) - x[u] ? layout.lower(u) : layout.upper(u);
    }
    if (progress) {
      auto names = [&](const std::vector<int>& set) {
        std::string list;
        for (const int j : set) list += (list.empty() ? "" : ", ") + layout.unknowns()[static_cast<std::size_t>(j)].label;
        return list;
      };
      *progress << "fit: ";
      if (!added.empty()) *progress << "held at its bound (the cost's gradient points out of the box): " << names(added) << "; ";
      if (!released.empty()) *progress << "released (its gradient points into the box): " << names(released) << "; ";
      *progress << "solving on\n";
    }
    if (held.size() == m && !spec.fit_offsets) break;  // nothing left to solve
  }
  result.solve_time_s = solve_time;
  for (const int j : held) result.held_at_bound.push_back(layout.unknowns()[static_cast<std::size_t>(j)].label);

  result.final_cost = summary.final_cost;
  result.converged = summary.termination_type == ceres::CONVERGENCE && !set_unconfirmed;
  result.termination = std::string(ceres::TerminationTypeToString(summary.termination_type)) + ": " + summary.message;
  if (set_unconfirmed)
    result.termination += " (not converged: at this point the cost's gradient points out of the box at a bound "
                          "other than the held ones, and the iteration or round limit allows no further solve)";
  if (!held.empty()) {
    std::string names;
    for (const std::string& n : result.held_at_bound) names += (names.empty() ? "" : ", ") + n;
    result.termination += " (with " + names + " held at its bound: the cost's gradient points out of the box there)";
  }
  result.report = summary.BriefReport();
  for (const FitBlock& t : blocks_in) result.residual_count += t.rows;
  const std::size_t n_spec = spec.parameters.size(), n_off = spec.fit_offsets ? blocks_in.size() : 0;
  result.parameter_count = layout.size() + n_off;
  result.sigma2 = result.residual_count > result.parameter_count
                      ? 2.0 * result.final_cost / static_cast<double>(result.residual_count - result.parameter_count)
                      : kNaN;
  result.parameters = layout.parameters(x.data());

  // Covariance of the unknowns (x, offsets) at the optimum, mapped to the
  // physical parameters: Cov_phys = σ² A C Aᵀ.
  const std::size_t nz = layout.size() + n_off, nphys = n_spec + n_off;
  std::vector<double> cov_phys(nphys * nphys, kNaN);
  const auto cov_start = std::chrono::steady_clock::now();
  {
    ceres::Covariance::Options co;
    co.algorithm_type = ceres::DENSE_SVD;
    co.num_threads = options.num_threads;
    ceres::Covariance covariance(co);
    // The covariance of every unknown, the held ones too (their
    // curvature as if free), as a fit without a held unknown has it.
    if (!held.empty()) problem = make_problem({});
    std::vector<const double*> blocks{x.data()};
    for (std::size_t k = 0; k < n_off; ++k) blocks.push_back(&offsets[k]);
    std::vector<std::pair<const double*, const double*>> pairs;
    for (std::size_t a = 0; a < blocks.size(); ++a)
      for (std::size_t b = a; b < blocks.size(); ++b) pairs.emplace_back(blocks[a], blocks[b]);
    std::vector<double> c(nz * nz, kNaN);
    if (covariance.Compute(pairs, problem.get()) && covariance.GetCovarianceMatrix(blocks, c.data())) {
      std::vector<double> a(nphys * nz, 0.0);
      const std::vector<double> ax = layout.jacobian();
      for (std::size_t i = 0; i < n_spec; ++i)
        for (std::size_t j = 0; j < layout.size(); ++j) a[i * nz + j] = ax[i * layout.size() + j];
      for (std::size_t k = 0; k < n_off; ++k) a[(n_spec + k) * nz + layout.size() + k] = 1.0;
      for (std::size_t i = 0; i < nphys; ++i)
        for (std::size_t j = 0; j < nphys; ++j) {
          double s = 0;
          for (std::size_t p = 0; p < nz; ++p)
            for (std::size_t q = 0; q < nz; ++q) s += a[i * nz + p] * c[p * nz + q] * a[j * nz + q];
          cov_phys[i * nphys + j] = result.sigma2 * s;
        }
    } else {
      result.covariance_message =
          "ceres::Covariance could not be computed (the Jacobian at the optimum is rank deficient: "
          "some parameter is not identified by these data); standard errors are NaN";
    }
  }
  result.covariance_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - cov_start).count();

  auto near_bound = [](double v, double lo, double hi) {
    const double tol = 1e-6 * (hi - lo);
    return v - lo <= tol || hi - v <= tol;
  };
  for (std::size_t i = 0; i < n_spec; ++i) {
    const FitParameter& f = spec.parameters[i];
    const ParameterInfo* info = find_parameter(f.name);
    const double value = info->get(result.parameters);
    result.values.push_back({f.name, std::string(info->units), f.initial, value,
                             std::sqrt(cov_phys[i * nphys + i]), near_bound(value, f.lower, f.upper)});
  }
  // A width at its lower bound (min_band_width) is also "at a bound".
  for (std::size_t j = 0; j < layout.size(); ++j) {
    const auto& u = layout.unknowns()[j];
    if (u.base < 0 || !near_bound(layout.value(x.data(), j), u.lower, u.upper)) continue;
    for (FittedValue& v : result.values)
      if (v.name == u.info->name) v.at_bound = true;
  }
  for (std::size_t k = 0; k < n_off; ++k) {
    result.values.push_back({"offset." + blocks_in[k].name, offset_units, initial_offsets[k], offsets[k],
                             std::sqrt(cov_phys[(n_spec + k) * nphys + n_spec + k]),
                             near_bound(offsets[k], spec.offset_lower, spec.offset_upper)});
  }
  result.correlation.assign(nphys * nphys, kNaN);
  for (std::size_t i = 0; i < nphys; ++i)
    for (std::size_t j = 0; j < nphys; ++j)
      result.correlation[i * nphys + j] =
          cov_phys[i * nphys + j] / std::sqrt(cov_phys[i * nphys + i] * cov_phys[j * nphys + j]);

  return result;
}

io::RunRecord fit_record(const FitResult& r, const FitSpecification& spec, const std::string& text,
                         const std::string& model_path, const std::string& derivatives) {
  io::RunRecord fit;
  fit.path = "fit";
  std::vector<double> initial, value, error;
  std::string order;
  for (const FittedValue& v : r.values) {
    fit.metrics.push_back({v.name, v.value, v.units});
    fit.metrics.push_back({v.name + "_stderr", v.standard_error, v.units});
    fit.metrics.push_back({v.name + "_initial", v.initial, v.units});
    initial.push_back(v.initial);
    value.push_back(v.value);
    error.push_back(v.standard_error);
    order += (order.empty() ? "" : ",") + v.name;
  }
  fit.channels = {{"initial", "(see attribute parameter_order)", initial},
                  {"value", "(see attribute parameter_order)", value},
                  {"standard_error", "(see attribute parameter_order)", error},
                  {"correlation", "1 (row-major, parameter_order x parameter_order)", r.correlation},
                  {"cost_history", "1 (Ceres cost 1/2 sum r^2 at each iteration)", r.cost_history}};
  for (auto [name, v, units] : std::initializer_list<std::tuple<const char*, double, const char*>>{
           {"initial_cost", r.initial_cost, "1"},
           {"final_cost", r.final_cost, "1"},
           {"sigma", std::sqrt(r.sigma2), "1"},
           {"residual_count", static_cast<double>(r.residual_count), "1"},
           {"parameter_count", static_cast<double>(r.parameter_count), "1"},
           {"iterations", static_cast<double>(r.iterations), "1"},
           {"successful_steps", static_cast<double>(r.successful_steps), "1"},
           {"converged", r.converged ? 1.0 : 0.0, "1"},
           {"solve_time", r.solve_time_s, "s"},
           {"covariance_time", r.covariance_time_s, "s"},
           {"wall_time", r.wall_time_s, "s"}})
    fit.metrics.push_back({name, v, units});
  fit.attributes["parameter_order"] = order;
  fit.attributes["termination"] = r.termination;
  std::string held;
  for (const std::string& n : r.held_at_bound) held += (held.empty() ? "" : ",") + n;
  fit.attributes["held_at_bound"] = held;  // the active set's unknowns (solve_fit), "" for none
  fit.attributes["report"] = r.report;
  fit.attributes["covariance"] = r.covariance_message.empty()
                                     ? "ceres::Covariance (dense SVD) at the optimum, scaled by sigma^2 = 2 cost/(N-p)"
                                     : r.covariance_message;
  fit.attributes["model_path"] = model_path;
  fit.attributes["derivatives"] = derivatives;
  fit.attributes["parametrisation"] =
      "A_s and A_f - A_s, M_f and M_s - M_f when both ends of a band are fitted (width >= "
      "min_band_width); C_A, C_M >= Theta + margin; infeasible steps are failed evaluations";
  std::string from_data;
  for (const auto& [name, v] : r.from_data) from_data += (from_data.empty() ? "" : ", ") + name + " = " + general(v, 8);
  fit.attributes["initial_values"] =
      from_data.empty() ? "the parameter file's values and the specification's `initial` entries"
                        : "estimated from the data ([start] from_data, estimate_start_from_data): " + from_data +
                              "; every other value from the parameter file or `initial`";
  fit.attributes["parameters_out"] = text;
  fit.attributes["specification"] = spec.text;
  fit.failed = !r.converged;
  if (fit.failed) fit.failure_message = "Ceres did not converge: " + r.termination;
  return fit;
}

}  // namespace smasim::validation::detail
