#include "solver/dense_output_events.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace smasim::solver {

namespace {
constexpr double kEps = std::numeric_limits<double>::epsilon();
}  // namespace

SlopeProbe::SlopeProbe(const ReducedOde& ode)
    : x(ode.size(), 0.0), y(ode.full_size(), 0.0), yp(ode.full_size(), 0.0), g(ode.indicator_count(), 0.0) {}

int indicator_slopes(ReducedOde& ode, double t, std::span<const double> y, std::span<const double> yp,
                     std::span<const double> g, double into_step, SlopeProbe& probe,
                     std::vector<double>& slopes) {
  const double size = std::min(std::sqrt(kEps) * std::max(1.0, std::abs(t)), 0.25 * std::abs(into_step));
  const double t_probe = t + std::copysign(size, into_step);
  const double delta = t_probe - t;  // exactly representable step
  if (delta == 0.0) {
    std::fill(slopes.begin(), slopes.end(), 0.0);
    return 0;
  }
  ode.gather(y, probe.x);
  const auto index = ode.differential_indices();
  for (std::size_t k = 0; k < index.size(); ++k) probe.x[k] += delta * yp[index[k]];
  std::copy(y.begin(), y.end(), probe.y.begin());  // algebraic starting guess
  if (const int code = ode.complete(t_probe, probe.x, probe.y, probe.yp)) return code;
  if (const int code = ode.indicators(t_probe, probe.y, probe.yp, probe.g)) return code;
  for (std::size_t i = 0; i < slopes.size(); ++i) slopes[i] = (probe.g[i] - g[i]) / delta;
  return 0;
}

FlowSlopes::FlowSlopes(const ReducedOde& ode)
    : start(ode.indicator_count(), 0.0), end(ode.indicator_count(), 0.0), y_start(ode.full_size(), 0.0),
      yp_start(ode.full_size(), 0.0), probe(ode) {}

void FlowSlopes::step_from(std::span<const double> y, std::span<const double> yp) {
  if (start_valid) return;
  std::copy(y.begin(), y.end(), y_start.begin());
  std::copy(yp.begin(), yp.end(), yp_start.begin());
}

EventSearch search_dense_step(ReducedOde& ode, const DenseStep& step, FlowSlopes& slopes,
                              std::vector<std::string>& warnings) {
  EventLocationOptions location{.refinement = RootRefinement::illinois,
                                // 4 ulp of the step's times: the bracket as narrow as t resolves
                                .time_tolerance = 4.0 * kEps * std::max(std::abs(step.t_a), std::abs(step.t_b)),
                                .double_crossings = step.check};
  if (location.double_crossings != DoubleCrossingCheck::off && ode.indicator_count() > 0) {
    int code = 0;
    if (!slopes.start_valid)
      code = indicator_slopes(ode, step.t_a, slopes.y_start, slopes.yp_start, step.g_ref, step.t_b - step.t_a,
                              slopes.probe, slopes.start);
    if (code == 0)
      code = indicator_slopes(ode, step.t_b, step.y_end, step.yp_end, step.g_end, step.t_a - step.t_b,
                              slopes.probe, slopes.end);
    if (code < 0) {
      EventSearch failed;
      failed.code = code;
      failed.failed_in_check = true;
      return failed;
    }
    if (code > 0) {
      // The step itself succeeded: a recoverable failure off the solution
      // skips the check for this step, and says so.
      warnings.push_back(check_skipped_warning(step.integrator, step.t_a, step.t_b, ode.last_problem()));
      location.double_crossings = DoubleCrossingCheck::off;
    }
  }
  const bool checked = location.double_crossings != DoubleCrossingCheck::off;
  EventSearch search = locate_event(
      step.indicators_at,
      StepEnds{.t0 = step.t_a, .t1 = step.t_b, .g0 = step.g_ref, .g1 = step.g_end,
               .slope0 = checked ? std::span<const double>(slopes.start) : std::span<const double>(),
               .slope1 = checked ? std::span<const double>(slopes.end) : std::span<const double>()},
      location, step.keep);
  slopes.start_valid = checked;
  if (checked) slopes.start = slopes.end;
  if (location.double_crossings == DoubleCrossingCheck::warn)
    for (const HiddenPair& pair : search.hidden_pairs)
      warnings.push_back(hidden_pair_warning(step.integrator, ode.system().indicator_name(pair.indicator),
                                             step.t_a, step.t_b, pair.approach));
  if (search.check_skipped_code != 0) {
    warnings.push_back(check_skipped_warning(step.integrator, step.t_a, step.t_b, ode.last_problem()));
    slopes.start_valid = false;
  }
  return search;
}

}  // namespace smasim::solver
