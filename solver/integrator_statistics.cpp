#include "solver/integrator_statistics.h"

#include <iomanip>

namespace smasim::solver {

IntegratorStatistics& IntegratorStatistics::operator+=(const IntegratorStatistics& o) {
  steps += o.steps;
  rejected_steps += o.rejected_steps;
  residual_evaluations += o.residual_evaluations;
  jacobian_evaluations += o.jacobian_evaluations;
  nonlinear_iterations += o.nonlinear_iterations;
  nonlinear_convergence_failures += o.nonlinear_convergence_failures;
  indicator_evaluations += o.indicator_evaluations;
  root_stops += o.root_stops;
  events += o.events;
  reinitializations += o.reinitializations;
  double_crossings += o.double_crossings;
  wall_time_s += o.wall_time_s;
  return *this;
}

std::vector<StatisticRow> rows(const IntegratorStatistics& s) {
  auto count = [](long v) { return static_cast<double>(v); };
  return {{"steps", count(s.steps), "1"},
          {"rejected_steps", count(s.rejected_steps), "1"},
          {"residual_evaluations", count(s.residual_evaluations), "1"},
          {"jacobian_evaluations", count(s.jacobian_evaluations), "1"},
          {"nonlinear_iterations", count(s.nonlinear_iterations), "1"},
          {"nonlinear_convergence_failures", count(s.nonlinear_convergence_failures), "1"},
          {"indicator_evaluations", count(s.indicator_evaluations), "1"},
          {"root_stops", count(s.root_stops), "1"},
          {"events", count(s.events), "1"},
          {"reinitializations", count(s.reinitializations), "1"},
          {"double_crossings", count(s.double_crossings), "1"},
          {"wall_time", s.wall_time_s, "s"}};
}

void print_table(std::ostream& out, const IntegratorStatistics& s) {
  const std::ios::fmtflags flags = out.flags();
  const std::streamsize precision = out.precision();
  for (const StatisticRow& r : rows(s)) {
    out << "  " << std::left << std::setw(32) << r.name << std::right;
    if (r.units == "s")
      out << std::setw(12) << std::fixed << std::setprecision(4) << r.value << " s\n";
    else
      out << std::setw(12) << static_cast<long>(r.value) << "\n";
  }
  out.flags(flags);
  out.precision(precision);
}

}  // namespace smasim::solver
