#pragma once
/// `smasim plot`: figures from smasim HDF5 files after the fact, through the
/// one plotting path validation/plots/plot_file.py (which every study command
/// uses too). The figures a file gets and their names are the script's
/// (its docstring, README "Plotting").

#include <filesystem>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

namespace smasim::validation {

struct PlotOptions {
  std::vector<std::filesystem::path> files;  ///< smasim HDF5 files, at least one
  std::filesystem::path output_directory;    ///< empty: the first file's directory
  std::optional<std::string> runs;           ///< fnmatch pattern on run group paths
  std::string format = "png";                ///< png, pdf or svg
  std::filesystem::path report;              ///< optional TSV of the plotted lines (tests)
};

/// Plots; returns 0 when every figure was written, 2 on bad input (a file
/// that is missing, not HDF5 or not smasim's, no run matching `runs`; the
/// script's message is on stderr; nothing written), 1 when Python with
/// matplotlib and h5py is missing or drawing failed. Before drawing, the
/// figure paths are checked against the input files (io::check_outputs:
/// throws io::InputError, so a figure never replaces an input).
/// The paths written go to `out`; problems, and which runs failed and where
/// they stopped, to `log`.
int run_plot_command(const PlotOptions& options, std::ostream& out, std::ostream& log);

/// The path of validation/plots/plot_file.py in the source tree.
std::filesystem::path plot_script();

}  // namespace smasim::validation
