#pragma once
/// `smasim paper`: everything the paper shows, from the embedded defaults:
/// the hysteresis runs (Figs. 3–4), the 80° step responses of the six
/// controllers (Figs. 6–9), their phase plots and limit cycles (Fig. 10)
/// and Table 1 (MODEL.md §4 metrics) beside the paper's values. One file,
/// DIR/paper.h5, plus PNGs and DIR/table1.txt.

#include <filesystem>
#include <ostream>
#include <string>
#include <vector>

namespace smasim::validation {

/// The figures `smasim paper` draws: the hysteresis study's, then the
/// closed-loop ones (validation/plots/paper.py).
std::vector<std::string> paper_figure_files();

struct PaperStudyOptions {
  std::filesystem::path output_directory;
  bool plots = true;
  /// The independent runs (hysteresis runs, the ultimate-gain search with
  /// the pid_zn loop after it, the other five loops) run on this many
  /// threads; the file and the table are the same for any number
  /// (validation/parallel_runs.h). 0: default_study_threads().
  unsigned threads = 0;
};

/// 0 when every run completed, 1 otherwise (the file is then marked failed).
int run_paper_study(const PaperStudyOptions& options, std::ostream& log);

}  // namespace smasim::validation
