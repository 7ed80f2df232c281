#include "validation/tuning_study.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <optional>

#include "io/hdf5_file.h"
#include "io/output_file.h"
#include "simulation/gains_file.h"
#include "validation/hysteresis_study.h"
#include "simulation/parallel_for.h"
#include "simulation/progress.h"
#include "simulation/provenance.h"

namespace smasim::validation {

namespace {

simulation::ClosedLoopResult step(const models::PlantParameters& p, simulation::ControlLaw law, const simulation::ControllerGains& g) {
  simulation::ClosedLoopSettings s;
  s.law = law;
  s.gains = g;
  return simulation::simulate_closed_loop(p, models::KineticsVariant::modified, s);
}

double settle_time(const simulation::ClosedLoopResult& r) {
  return r.trajectory.driver.completed && r.measured_metrics.settled ? r.measured_metrics.t_settle_s
                                                                    : INFINITY;
}

}  // namespace

TuningResult tune_gains(const models::PlantParameters& p, const TuningGrid& grid,
                        std::ostream& log, const StudyExecution& execution) {
  TuningResult result;
  const double reference = simulation::ClosedLoopSettings{}.reference_deg;
  // Every grid point is an independent run into its own slot.
  const std::size_t nw = grid.omega_n.size();
  result.map.resize(grid.b_hat.size() * nw);
  simulation::parallel_for(result.map.size(), execution.threads, [&](std::size_t k) {
    simulation::ControllerGains g;
    g.b_hat = grid.b_hat[k / nw];
    g.zeta = 1.0;
    g.omega_n = grid.omega_n[k % nw];
    const simulation::ClosedLoopResult r = step(p, simulation::ControlLaw::tdc, g);
    const double peak = *std::max_element(r.theta_true_deg.begin(), r.theta_true_deg.end());
    result.map[k] = {g.b_hat, g.omega_n, r.trajectory.driver.completed,
                     r.trajectory.driver.completed && r.measured_metrics.settled, settle_time(r),
                     std::max(0.0, peak - reference)};
    if (execution.progress) execution.progress->advance(!r.trajectory.driver.completed);
  });
  // Settling time jumps between neighbouring gains (the inert gap of
  // MODEL.md §6), so a point is scored by the worst settling time of itself
  // and its grid neighbours: the chosen gains must not sit on a knife edge.
  auto at = [&](std::size_t ib, std::size_t iw) -> const TuningPoint& { return result.map[ib * nw + iw]; };
  const TuningPoint* best = nullptr;
  double best_score = INFINITY;
  for (std::size_t ib = 0; ib < grid.b_hat.size(); ++ib) {
    for (std::size_t iw = 0; iw < nw; ++iw) {
      const TuningPoint& point = at(ib, iw);
      if (!point.settled || point.overshoot_deg > grid.max_overshoot_fraction * reference) continue;
      double score = point.t_settle_s;
      if (ib > 0) score = std::max(score, at(ib - 1, iw).t_settle_s);
      if (ib + 1 < grid.b_hat.size()) score = std::max(score, at(ib + 1, iw).t_settle_s);
      if (iw > 0) score = std::max(score, at(ib, iw - 1).t_settle_s);
      if (iw + 1 < nw) score = std::max(score, at(ib, iw + 1).t_settle_s);
      if (score < best_score) {
        best_score = score;
        best = &point;
      }
    }
  }
  if (!best) {
    log << "tune: no TDC gains on the grid settle within the overshoot bound\n";
    return result;
  }
  result.found = true;
  result.chosen.b_hat = best->b_hat;
  result.chosen.zeta = 1.0;
  result.chosen.omega_n = best->omega_n;
  result.chosen_t_settle_s = best->t_settle_s;
  log << "tune: TDC b_hat = " << best->b_hat << ", omega_n = " << best->omega_n
      << " rad/s: T_settle = " << best->t_settle_s << " s (at most " << best_score
      << " s at its grid neighbours), overshoot " << best->overshoot_deg << " deg\n";

  // All Φ runs (the choice is the first that matches, in grid order).
  result.phi_t_settle_s.resize(grid.phi.size());
  simulation::parallel_for(grid.phi.size(), execution.threads, [&](std::size_t k) {
    simulation::ControllerGains g = result.chosen;
    g.phi = grid.phi[k];
    result.phi_t_settle_s[k] = settle_time(step(p, simulation::ControlLaw::smcte_bl, g));
    if (execution.progress) execution.progress->advance();
  });
  bool phi_found = false;
  for (std::size_t k = 0; k < grid.phi.size() && !phi_found; ++k) {
    const double t = result.phi_t_settle_s[k];
    if (t <= (1.0 + grid.phi_match_fraction) * result.chosen_t_settle_s) {
      result.chosen.phi = grid.phi[k];
      phi_found = true;
      log << "tune: SMCTE-BL phi = " << grid.phi[k] << " deg/s: T_settle = " << t << " s\n";
    }
  }
  if (!phi_found) {
    result.chosen.phi = grid.phi.back();
    log << "tune: no phi on the grid matches TDC; taking the widest, " << grid.phi.back() << "\n";
  }
  return result;
}

int run_tuning_study(const TuningStudyOptions& options, std::ostream& log) {
  const auto start = std::chrono::steady_clock::now();
  std::filesystem::create_directories(options.output_directory);
  const TuningGrid grid;
  std::optional<simulation::ProgressLine> progress;
  if (options.progress && simulation::progress_on_terminal())
    progress.emplace(std::cerr, "tune", grid.b_hat.size() * grid.omega_n.size() + grid.phi.size());
  const unsigned threads = study_threads(options.threads);
  const TuningResult r = tune_gains(models::PlantParameters{}, grid, log, {.threads = threads,
                                                                        .progress = progress ? &*progress : nullptr});
  if (progress) progress->done();

  const auto file = options.output_directory / "tune.h5";
  io::FileHeader header = simulation::file_header("# tuning study: TDC (b_hat, omega_n) grid at zeta = 1, "
                                      "80 deg step, default parameters (MODEL.md 5)\n",
                                      simulation::ClosedLoopSettings{}.solver);
  header.attributes["study"] = "gain tuning (paper 4.2)";
  header.attributes["command"] = "tune";
  simulation::InputList recorded;
  recorded.add_resolved_parameters(models::PlantParameters{}, "the tuning grid");
  header.inputs = recorded.files();
  io::Hdf5Writer writer = io::Hdf5Writer::create(file, header);
  io::RunRecord map;
  map.path = "tdc_map";
  std::vector<double> b, w, ts, ov, settled;
  for (const TuningPoint& p : r.map) {
    b.push_back(p.b_hat);
    w.push_back(p.omega_n);
    ts.push_back(p.t_settle_s);
    ov.push_back(p.overshoot_deg);
    settled.push_back(p.settled ? 1.0 : 0.0);
  }
  map.channels = {{"b_hat", "deg/s^2 per degC", b}, {"omega_n", "rad/s", w},
                  {"t_settle", "s (inf: not settled)", ts}, {"overshoot", "deg", ov},
                  {"settled", "1", settled}};
  map.metrics = {{"chosen_b_hat", r.chosen.b_hat, "deg/s^2 per degC"},
                 {"chosen_omega_n", r.chosen.omega_n, "rad/s"},
                 {"chosen_t_settle", r.chosen_t_settle_s, "s"},
                 {"max_overshoot", grid.max_overshoot_fraction * 80.0, "deg"}};
  map.failed = !r.found;
  if (!r.found) map.failure_message = "no gains satisfy the constraints";
  writer.write_run(map);
  io::RunRecord phi;
  phi.path = "smcte_bl_phi";
  phi.channels = {{"phi", "deg/s", grid.phi}, {"t_settle", "s (inf: not settled)", r.phi_t_settle_s}};
  phi.metrics = {{"chosen_phi", r.chosen.phi, "deg/s"}};
  writer.write_run(phi);
  writer.finish();

  const std::string provenance =
      "Controller gains for the 80 deg step of paper Table 1 on the default plant (MODEL.md 5).\n"
      "Produced by: smasim tune -o " + options.output_directory.string() + "\n" +
      "(" + simulation::version_string() + "): TDC with zeta = 1, the (b_hat, omega_n) of the grid whose\n"
      "worst settling time over itself and its grid neighbours is shortest, among those that\n"
      "settle with at most 5 % overshoot; phi the\n"
      "thinnest boundary layer whose SMCTE-BL settling time is within 10 % of TDC's.\n"
      "SMCTE, SMCTE-BL and relay gains follow from TDC's by paper Eq. 17 with phi; pid_tdc\n"
      "from TDC's by MODEL.md 3; pid_zn from the ultimate-gain search at run time.";
  io::write_text_file(options.output_directory / "gains.toml", simulation::gains_to_toml(r.chosen, provenance));
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  log << "wrote " << file.string() << " and gains.toml (" << r.map.size() + grid.phi.size()
      << " closed-loop runs on " << threads << (threads == 1 ? " thread, " : " threads, ") << std::setprecision(3)
      << wall << " s)\n";
  if (options.plots && draw_plots("plot_file.py", {file.string(), "-o", options.output_directory.string()}, log))
    log << "plots: tune.png in " << options.output_directory.string() << "\n";
  return r.found ? 0 : 1;
}

}  // namespace smasim::validation
