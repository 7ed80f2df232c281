/// Regression, stage compare (regression_compare.h; definitions in regression.h).

#include "validation/regression_compare.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>

#include "io/hdf5_file.h"
#include "io/output_file.h"
#include "validation/regression_import.h"
#include "validation/regression_support.h"

namespace smasim::validation {

namespace fs = std::filesystem;
using io::Quantity;
using namespace detail;

namespace {

/// The transformation tangent must be this many times steeper than the
/// baselines (else the branch shows no transformation: NaN temperatures).
constexpr double kMinTangentSteepness = 3.0;

}  // namespace

// ============================================================= compare ===

std::size_t peak_row(std::span<const double> temperature_c) {
  return static_cast<std::size_t>(std::max_element(temperature_c.begin(), temperature_c.end()) -
                                  temperature_c.begin());
}

namespace {

/// ε = a + b·T.
struct Line {
  double a = kNaN;
  double b = kNaN;
  bool ok() const { return std::isfinite(a) && std::isfinite(b); }
  double at(double t) const { return a + b * t; }
};

/// Least-squares line through the selected points; horizontal at their
/// mean when they span less than `min_span` or are fewer than `min_points`.
template <class Select>
Line fit_line(std::span<const double> t, std::span<const double> e, Select&& select,
              std::size_t min_points, double min_span, bool allow_horizontal) {
  double st = 0, se = 0, stt = 0, ste = 0;
  std::size_t count = 0;
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (!select(i)) continue;
    st += t[i];
    se += e[i];
    stt += t[i] * t[i];
    ste += t[i] * e[i];
    lo = std::min(lo, t[i]);
    hi = std::max(hi, t[i]);
    ++count;
  }
  if (count == 0) return {};
  const double nn = static_cast<double>(count);
  if (count < min_points || hi - lo < min_span) {
    if (!allow_horizontal) return {};
    return {se / nn, 0.0};
  }
  const double mt = st / nn, me = se / nn;
  const double var = stt / nn - mt * mt;
  if (!(var > 0)) return allow_horizontal ? Line{me, 0.0} : Line{};
  const double b = (ste / nn - mt * me) / var;
  return {me - b * mt, b};
}

double intersect(const Line& l1, const Line& l2) {
  if (!l1.ok() || !l2.ok() || l1.b == l2.b) return kNaN;
  return (l2.a - l1.a) / (l1.b - l2.b);
}

ErrorMetrics error_metrics(std::span<const double> residual, double range) {
  ErrorMetrics m;
  double sum = 0;
  for (double r : residual) {
    sum += r * r;
    m.max_error = std::max(m.max_error, std::abs(r));
    if (!std::isfinite(r)) m.max_error = kNaN;
  }
  m.rows = residual.size();
  m.rmse = residual.empty() ? kNaN : std::sqrt(sum / static_cast<double>(residual.size()));
  m.nrmse = range > 0 ? m.rmse / range : kNaN;
  return m;
}

}  // namespace

TransformationTemperatures tangent_intersection(std::span<const double> t, std::span<const double> e,
                                                bool heating) {
  const TransformationTemperatures none{kNaN, kNaN};
  if (t.size() != e.size() || t.size() < 6) return none;
  if (std::any_of(e.begin(), e.end(), [](double v) { return !std::isfinite(v); })) return none;
  const auto [lo_it, hi_it] = std::minmax_element(e.begin(), e.end());
  const double lo = *lo_it, range = *hi_it - *lo_it;
  if (!(range > 0)) return none;
  std::vector<double> f(e.size());
  for (std::size_t i = 0; i < e.size(); ++i) f[i] = (e[i] - lo) / range;

  const Line tangent = fit_line(t, e, [&](std::size_t i) { return f[i] >= 0.25 && f[i] <= 0.75; },
                                2, 1e-9, false);
  if (!tangent.ok() || tangent.b == 0.0) return none;
  const double t_mid = (lo + 0.5 * range - tangent.a) / tangent.b;
  const Line cold = fit_line(t, e, [&](std::size_t i) { return f[i] >= 0.9 && t[i] < t_mid; }, 3, 1.0, true);
  const Line hot = fit_line(t, e, [&](std::size_t i) { return f[i] <= 0.1 && t[i] > t_mid; }, 3, 1.0, true);
  const double t_cold = intersect(tangent, cold), t_hot = intersect(tangent, hot);
  if (!std::isfinite(t_cold) || !std::isfinite(t_hot) || !(t_cold < t_hot)) return none;
  // A transformation, not a thermal slope: the tangent clearly steeper than
  // both baselines, and both intersections inside the branch's range.
  if (!(std::abs(tangent.b) >= kMinTangentSteepness * std::max(std::abs(cold.b), std::abs(hot.b))))
    return none;
  const auto [t_lo, t_hi] = std::minmax_element(t.begin(), t.end());
  const double margin = 0.02 * (*t_hi - *t_lo);
  if (t_cold < *t_lo - margin || t_hot > *t_hi + margin) return none;
  return heating ? TransformationTemperatures{t_cold, t_hot} : TransformationTemperatures{t_hot, t_cold};
}

TestComparison compare_test(const io::MeasuredTest& test, const models::PlantParameters& p,
                            const RegressionOptions& options, std::optional<double> offset,
                            std::string offset_method) {
  TestComparison c;
  c.name = test.name;
  c.source = test.source;
  c.simulation = simulate_isobaric(test, p, options);
  c.line = test.line;
  c.strain_measured = test.column(Quantity::strain);
  if (test.has(Quantity::stress)) c.stress_measured = test.column(Quantity::stress);
  const std::vector<double>& temperature = test.column(Quantity::temperature);
  const std::vector<double>& model = c.simulation.strain_model;
  const std::size_t n = test.rows();
  c.peak = peak_row(temperature);
  c.offset_reference = -model[c.peak];
  if (offset) {
    c.offset = *offset;
    c.offset_method = offset_method.empty() ? "given" : offset_method;
  } else {
    double sum = 0;
    for (std::size_t i = 0; i < n; ++i) sum += c.strain_measured[i] - model[i];
    c.offset = sum / static_cast<double>(n);
    c.offset_method = "closed-form least squares (mean of data - model)";
  }
  c.strain_simulated.resize(n);
  c.residual.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    c.strain_simulated[i] = model[i] + c.offset;
    c.residual[i] = c.strain_simulated[i] - c.strain_measured[i];
  }
  const auto [lo, hi] = std::minmax_element(c.strain_measured.begin(), c.strain_measured.end());
  c.strain_range = *hi - *lo;
  const std::span<const double> res(c.residual), T(temperature), data(c.strain_measured),
      sim(c.strain_simulated);
  c.all = error_metrics(res, c.strain_range);
  // Each branch on its own, then every heating (cooling) branch together.
  for (const ThermalBranch& b : thermal_branches(T)) {
    BranchResult r{b, {}};
    r.comparison.error = error_metrics(res.subspan(b.first, b.rows()), c.strain_range);
    r.comparison.data = tangent_intersection(T.subspan(b.first, b.rows()), data.subspan(b.first, b.rows()), b.heating);
    r.comparison.model = tangent_intersection(T.subspan(b.first, b.rows()), sim.subspan(b.first, b.rows()), b.heating);
    c.branches.push_back(r);
  }
  for (const bool heating : {true, false}) {
    BranchComparison& all = heating ? c.heating : c.cooling;
    std::vector<double> rows;
    double sums[4] = {0, 0, 0, 0};
    int counts[2] = {0, 0};
    for (const BranchResult& r : c.branches) {
      if (r.branch.heating != heating) continue;
      rows.insert(rows.end(), res.begin() + static_cast<std::ptrdiff_t>(r.branch.first),
                  res.begin() + static_cast<std::ptrdiff_t>(r.branch.last + 1));
      for (int which = 0; which < 2; ++which) {
        const TransformationTemperatures& tt = which == 0 ? r.comparison.data : r.comparison.model;
        if (!std::isfinite(tt.start_c)) continue;
        sums[2 * which] += tt.start_c;
        sums[2 * which + 1] += tt.finish_c;
        ++counts[which];
      }
    }
    all.error = error_metrics(rows, c.strain_range);
    auto average = [&](int which) {
      return counts[which] == 0 ? TransformationTemperatures{kNaN, kNaN}
                                : TransformationTemperatures{sums[2 * which] / counts[which],
                                                             sums[2 * which + 1] / counts[which]};
    };
    all.data = average(0);
    all.model = average(1);
  }
  return c;
}

io::RunRecord to_record(const TestComparison& c, const std::string& group_path) {
  io::RunRecord rec;
  rec.path = group_path;
  const std::size_t n = c.strain_measured.size();
  std::vector<double> row(c.line.begin(), c.line.end()), branch(n, 0.0), branch_index(n, 0.0);
  for (std::size_t j = c.branches.size(); j-- > 0;) {  // backwards: a turning row keeps the branch it ends
    const ThermalBranch& b = c.branches[j].branch;
    for (std::size_t i = b.first; i <= b.last && i < n; ++i) {
      branch[i] = b.heating ? 0.0 : 1.0;
      branch_index[i] = static_cast<double>(j);
    }
  }
  rec.channels = {
      {"row", "1 (line of the data file; HDF5: row)", row},
      {"pseudo_time", "s (row index, t_k = k)", c.simulation.pseudo_time_s},
      {"T", "degC", c.simulation.temperature_c},
      {"sigma", "MPa (as simulated)", c.simulation.sigma_mpa},
      {"strain_measured", "1", c.strain_measured},
      {"strain_simulated", "1 (model + offset)", c.strain_simulated},
      {"strain_model", "1 (relative to the model reference sigma_0, T_amb, xi = 1)",
       c.simulation.strain_model},
      {"residual", "1 (simulated - measured)", c.residual},
      {"xi", "1", c.simulation.xi},
      {"branch", "1 (0 heating, 1 cooling; a turning row belongs to the branch it ends)", branch},
      {"branch_index", "1 (0-based branch in row order, see attribute branches)", branch_index},
  };
  if (!c.stress_measured.empty()) rec.channels.push_back({"stress_measured", "MPa", c.stress_measured});
  auto metric = [&](std::string name, double v, std::string units) {
    rec.metrics.push_back({std::move(name), v, std::move(units)});
  };
  metric("offset", c.offset, "1");
  metric("offset_reference", c.offset_reference, "1");
  metric("strain_range", c.strain_range, "1");
  metric("stress_used", c.simulation.stress_used_mpa, "MPa");
  metric("peak_row", static_cast<double>(c.peak), "1");
  metric("process_changes", static_cast<double>(c.simulation.process_changes), "1");
  for (const auto& [prefix, e] : {std::pair<std::string, const ErrorMetrics*>{"", &c.all},
                                  {"heating_", &c.heating.error},
                                  {"cooling_", &c.cooling.error}}) {
    metric(prefix + "rmse", e->rmse, "1");
    metric(prefix + "max_error", e->max_error, "1");
    metric(prefix + "nrmse", e->nrmse, "1");
  }
  metric("data_A_s", c.heating.data.start_c, "degC");
  metric("data_A_f", c.heating.data.finish_c, "degC");
  metric("data_M_s", c.cooling.data.start_c, "degC");
  metric("data_M_f", c.cooling.data.finish_c, "degC");
  metric("model_A_s", c.heating.model.start_c, "degC");
  metric("model_A_f", c.heating.model.finish_c, "degC");
  metric("model_M_s", c.cooling.model.start_c, "degC");
  metric("model_M_f", c.cooling.model.finish_c, "degC");
  // Per branch: heating_1_rmse, heating_1_data_A_s, cooling_2_model_M_f, …
  metric("branch_count", static_cast<double>(c.branches.size()), "1");
  std::string branches;
  for (const BranchResult& r : c.branches) {
    const ThermalBranch& b = r.branch;
    std::string prefix = branch_label(b);
    prefix[7] = '_';
    prefix += '_';
    const char* start = b.heating ? "A_s" : "M_s";
    const char* finish = b.heating ? "A_f" : "M_f";
    metric(prefix + "first_row", static_cast<double>(b.first), "1");
    metric(prefix + "last_row", static_cast<double>(b.last), "1");
    metric(prefix + "rmse", r.comparison.error.rmse, "1");
    metric(prefix + "max_error", r.comparison.error.max_error, "1");
    metric(prefix + "nrmse", r.comparison.error.nrmse, "1");
    metric(prefix + "data_" + start, r.comparison.data.start_c, "degC");
    metric(prefix + "data_" + finish, r.comparison.data.finish_c, "degC");
    metric(prefix + "model_" + start, r.comparison.model.start_c, "degC");
    metric(prefix + "model_" + finish, r.comparison.model.finish_c, "degC");
    branches += (branches.empty() ? "" : "; ") + branch_label(b) + ": rows " + std::to_string(b.first) + "-" +
                std::to_string(b.last);
  }
  rec.attributes["branches"] = branches;  for (const solver::StatisticRow& s : solver::rows(c.simulation.driver.statistics))
    rec.stats.push_back({s.name, s.value, s.units});
  rec.attributes["name"] = c.name;
  rec.attributes["source"] = c.source;
  rec.attributes["stress_input"] = c.simulation.stress_note;
  rec.attributes["offset_method"] = c.offset_method;
  rec.attributes["pseudo_time"] = "row index: t_k = k s (the kinetics are rate-independent)";
  rec.attributes["initial_phase_source"] = c.simulation.initial_phase_source;
  rec.attributes["initial_state"] =
      "the initial phase rule at the first row's temperature and stress, re-evaluated there" +
      (c.simulation.start_note.empty() ? std::string() : "; " + c.simulation.start_note);
  rec.attributes.insert(c.simulation.initial_state_attributes.begin(),
                        c.simulation.initial_state_attributes.end());
  rec.attributes["transformation_temperatures"] =
      "tangent intersection: LS tangent through 25-75 % of the branch's strain range, baselines "
      "through >= 90 % (cold) and <= 10 % (hot)";
  rec.failed = !c.simulation.driver.completed;
  rec.failure_message = c.simulation.driver.message;
  return rec;
}

void print_comparison(std::ostream& log, const TestComparison& c) {
  const IsobaricSimulation& s = c.simulation;
  log << c.name << " (" << c.source << "): " << c.strain_measured.size() << " rows, stress "
      << s.stress_note << ", "
      << (s.completed() ? "completed" : "FAILED: " + s.driver.message) << ", "
      << s.process_changes << " process changes\n";
  if (!s.start_note.empty()) log << "  note: " << s.start_note << "\n";
  log << "  strain offset c = " << fixed(c.offset, 6) << " (" << c.offset_method
      << "); c_ref = -model strain at the hottest row (" << fixed(s.temperature_c[c.peak], 1)
      << " degC) = " << fixed(c.offset_reference, 6) << "\n";
  log << "  strain error     RMSE        max         NRMSE\n";
  for (const auto& [label, e] : {std::pair<const char*, const ErrorMetrics*>{"all    ", &c.all},
                                 {"heating", &c.heating.error},
                                 {"cooling", &c.cooling.error}})
    log << "    " << label << "    " << std::scientific << std::setprecision(3) << e->rmse
        << "   " << e->max_error << std::defaultfloat << "   " << fixed(100.0 * e->nrmse, 2)
        << " %\n";
  log << "  tangent-intersection temperatures [degC]   data     model\n";
  auto row = [&](const char* name, double d, double m) {
    log << "    " << name << "                                   " << std::setw(7) << fixed(d, 1)
        << "  " << std::setw(7) << fixed(m, 1) << "\n";
  };
  row("A_s", c.heating.data.start_c, c.heating.model.start_c);
  row("A_f", c.heating.data.finish_c, c.heating.model.finish_c);
  row("M_s", c.cooling.data.start_c, c.cooling.model.start_c);
  row("M_f", c.cooling.data.finish_c, c.cooling.model.finish_c);
  // One heating and one cooling branch in that order: the table above says it all.
  const bool one_cycle = c.branches.size() == 2 && c.branches[0].branch.heating;
  if (one_cycle) return;
  log << "  initial phase: " << s.initial_phase_source << "\n";
  log << "  per branch        rows        RMSE        data start/finish   model start/finish [degC]\n";
  for (const BranchResult& r : c.branches) {
    const BranchComparison& b = r.comparison;
    log << "    " << std::left << std::setw(12) << branch_label(r.branch) << std::right << std::setw(5)
        << r.branch.first << "-" << std::left << std::setw(5) << r.branch.last << std::right << "  "
        << std::scientific << std::setprecision(3) << b.error.rmse << std::defaultfloat << "   "
        << std::setw(7) << fixed(b.data.start_c, 1) << " " << std::setw(7) << fixed(b.data.finish_c, 1)
        << "     " << std::setw(7) << fixed(b.model.start_c, 1) << " " << std::setw(7)
        << fixed(b.model.finish_c, 1) << "\n";
  }
}

int run_compare(const std::vector<fs::path>& data, const fs::path& params, const fs::path& out,
                std::ostream& log) {
  return run_compare(data, params, out, CompareOptions{}, log);
}

int run_compare(const std::vector<fs::path>& data, const fs::path& params, const fs::path& out,
                const CompareOptions& options, std::ostream& log) {
  const StartParameters start = read_start_parameters(params);
  const models::PlantParameters& p = start.values;
  const io::MeasuredData measured = io::read_measured_data(data);
  const std::vector<io::MeasuredTest>& tests = measured.tests;
  require_isobaric(tests, options.regression);
  io::FileHeader header = regression_header("compare", input_texts(measured, start, ""), options.regression);
  header.inputs = regression_inputs(measured, start);
  io::Hdf5Writer writer = io::Hdf5Writer::create(out, header);
  int status = 0;
  log << "compare: " << tests.size() << " tests, parameters "
      << (params.empty() ? std::string("(embedded defaults)") : params.string()) << "\n";
  for (const io::MeasuredTest& t : tests) {
    const TestComparison c = compare_test(t, p, options.regression);
    print_comparison(log, c);
    if (!c.simulation.completed()) status = 1;
    writer.write_run(to_record(c, "tests/" + t.name));
  }
  writer.finish();
  log << "wrote " << out.string() << (status ? " (marked failed)" : "") << "\n";
  if (options.plots) plot(out, log);
  return status;
}

}  // namespace smasim::validation
