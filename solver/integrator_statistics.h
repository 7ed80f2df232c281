#pragma once
/// One statistics record for every integrator (STYLE.md §6). SUNDIALS'
/// counters restart at each re-initialisation, so integrators add each
/// segment's counts into this record before re-initialising.

#include <ostream>
#include <string>
#include <vector>

namespace smasim::solver {

struct IntegratorStatistics {
  long steps = 0;
  long rejected_steps = 0;           ///< error-test failures
  long residual_evaluations = 0;     ///< residual or right-hand-side calls, incl. difference quotients
  long jacobian_evaluations = 0;
  long nonlinear_iterations = 0;
  long nonlinear_convergence_failures = 0;
  long indicator_evaluations = 0;    ///< root-function calls
  long root_stops = 0;               ///< returns at a located sign change
  long events = 0;                   ///< process (discrete-mode) changes
  long reinitializations = 0;
  long double_crossings = 0;         ///< hidden pairs inside one step found by the slope check (hidden_crossing.h)
  double wall_time_s = 0.0;

  IntegratorStatistics& operator+=(const IntegratorStatistics& o);
};

/// (name, value, units) rows in a fixed order, for tables and HDF5.
struct StatisticRow {
  std::string name;
  double value;
  std::string units;
};
std::vector<StatisticRow> rows(const IntegratorStatistics& s);

/// A SUNDIALS-example style table.
void print_table(std::ostream& out, const IntegratorStatistics& s);

}  // namespace smasim::solver
