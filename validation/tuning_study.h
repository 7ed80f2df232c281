#pragma once
/// `smasim tune`: the gain-tuning study (paper §4.2 and its ref. [10]).
/// TDC with ζ = 1 on a grid of (b̂, ω_n), each run the 80° step of Table 1;
/// among the runs that settle with an overshoot of at most
/// `max_overshoot_fraction`, the gains whose worst settling time over
/// themselves and their four grid neighbours is shortest are chosen
/// (settling time jumps between neighbouring gains, MODEL.md §6). SMCTE-BL
/// is then tuned by comparison with TDC (paper §4.2): Eq. 17 gives λ and k
/// from TDC's gains for a boundary layer Φ, and the thinnest Φ on a grid
/// whose settling time is within `phi_match_fraction` of TDC's is chosen
/// (inside the layer the two laws are identical; a thin layer is the
/// point of a sliding mode). Writes DIR/tune.h5, DIR/gains.toml, DIR/tune.png.

#include <filesystem>
#include <ostream>
#include <vector>

#include "simulation/closed_loop.h"
#include "validation/parallel_runs.h"

namespace smasim::validation {

struct TuningGrid {
  std::vector<double> b_hat{150, 200, 250, 300, 350, 400, 450, 500, 550, 600, 700, 800};
  std::vector<double> omega_n{1.5, 1.75, 2.0, 2.25, 2.5, 2.75, 3.0, 3.25, 3.5, 3.75, 4.0};
  std::vector<double> phi{10, 25, 50, 100, 150, 200, 250, 300, 400, 500};
  double max_overshoot_fraction = 0.05;  ///< of the 80° step
  double phi_match_fraction = 0.10;
};

struct TuningPoint {
  double b_hat, omega_n;
  bool completed, settled;
  double t_settle_s;       ///< on the measured angle
  double overshoot_deg;    ///< max θ − r (true angle), ≥ 0
};

struct TuningResult {
  std::vector<TuningPoint> map;
  bool found = false;
  simulation::ControllerGains chosen;  ///< b_hat, zeta = 1, omega_n, phi
  double chosen_t_settle_s = 0;
  std::vector<double> phi_t_settle_s;  ///< per grid Φ, SMCTE-BL settling time
};

/// The grid runs and then the Φ runs, each set on `execution.threads`
/// threads (validation/parallel_runs.h); the result and the log are the
/// same for any number of threads, bit for bit.
TuningResult tune_gains(const models::PlantParameters& p, const TuningGrid& grid,
                        std::ostream& log, const StudyExecution& execution = {});

struct TuningStudyOptions {
  std::filesystem::path output_directory;
  bool plots = true;
  unsigned threads = 0;   ///< 0: the machine's cores (default_study_threads)
  bool progress = true;   ///< a progress line on stderr when it is a terminal
};
int run_tuning_study(const TuningStudyOptions& options, std::ostream& log);

}  // namespace smasim::validation
