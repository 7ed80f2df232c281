#pragma once
/// SUNDIALS IDA (variable-order BDF for F(t, y, y') = 0) with a dense direct
/// linear solver and root finding on the system's indicators.
///
/// The Jacobian is the system's analytic one when it provides it, IDA's
/// difference quotients otherwise. Counters are accumulated across
/// re-initialisations (IDAReInit resets IDA's own).

#include <memory>
#include <span>
#include <string>
#include <vector>

#include "solver/hybrid_system.h"
#include "solver/integrator_statistics.h"
#include "solver/setup_error.h"
#include "solver/step_result.h"

namespace smasim::solver {

struct IdaOptions {
  double relative_tolerance = 1e-8;
  /// One absolute tolerance per component, or a single value for all.
  std::vector<double> absolute_tolerances = {1e-10};
  long max_steps_per_call = 50000;  ///< IDA's mxstep between two outputs
  double max_step = 0.0;            ///< 0: no limit [s]
  int max_order = 5;
};

class IdaIntegrator {
 public:
  IdaIntegrator(const DaeView& system, const IdaOptions& options);
  ~IdaIntegrator();
  IdaIntegrator(const IdaIntegrator&) = delete;
  IdaIntegrator& operator=(const IdaIntegrator&) = delete;

  static constexpr const char* name() { return "ida"; }

  /// Starts (or restarts, after a discrete change) at t from a consistent
  /// (y, y'). The first call initialises IDA, later ones re-initialise it.
  void reinitialize(double t, std::span<const double> y, std::span<const double> yp);
  /// Integrates towards t_out without passing t_stop (≥ t_out), stopping
  /// early at the first root.
  StepResult advance(double t_out, double t_stop);
  /// The state at the time of the last return.
  std::span<const double> y() const;
  std::span<const double> yp() const;
  double t() const { return t_; }

  /// Totals over all segments so far, including the current one.
  IntegratorStatistics statistics() const;

  struct Impl;

 private:
  void accumulate_segment();
  std::unique_ptr<Impl> impl_;
  double t_ = 0.0;
};

}  // namespace smasim::solver
