#pragma once
/// Regression, stage import: from dataset descriptions to tests (the
/// format reader is io/measured_data.h), and what compare and fit share
/// around it (the parameter file, the checks, the output's header).
#include <cstddef>
#include <filesystem>
#include <optional>
#include <ostream>
#include <span>
#include <string>
#include <vector>

#include "io/actuator_dataset.h"
#include "io/measured_data.h"
#include "io/run_record.h"
#include "models/parameters.h"
#include "validation/regression_simulate.h"

namespace smasim::validation {

/// One monotone part of a test's temperature history: a heating or a
/// cooling branch. Consecutive branches share their turning row.
struct ThermalBranch {
  std::size_t first = 0;  ///< first row
  std::size_t last = 0;   ///< last row, inclusive (the turning row, or the test's last row)
  bool heating = true;
  std::size_t number = 1;  ///< 1-based among the branches of this direction: heating 1, cooling 1, heating 2, …
  std::size_t rows() const { return last - first + 1; }
};

/// A turn of the temperature counts when it moves back from the running
/// extremum of the branch by more than this fraction of the test's range
/// (max − min): thermocouple noise and a controller's overshoot do not
/// start a branch; a real reversal does.
inline constexpr double kTurnFraction = 0.05;

/// The branches of a temperature history (regression.h, "Branches"): the
/// first starts at row 0 and heats when the first temperature that differs
/// from row 0's by more than kTurnFraction of the range is above it, else
/// cools; each branch ends at its extremum (the first row of the maximum
/// for heating, of the minimum for cooling) once the temperature has turned
/// back from it by more than that; the last ends at the last row. Any
/// number of cycles, starting hot or cold. A history that never changes by
/// more than that is one heating branch. Empty for no rows.
std::vector<ThermalBranch> thermal_branches(std::span<const double> temperature_c);

/// "heating 1" or "cooling 2".
std::string branch_label(const ThermalBranch& b);

/// Every file `data` reads (for app/'s check that no output is an input):
/// each path, and for each dataset description (.toml) the data files its
/// tests name, resolved as io::load_dataset_description (an actuator
/// description: io::load_actuator_dataset_description) resolves them.
/// Throws io::InputError for a description that cannot be read.
std::vector<std::filesystem::path> measured_data_files(const std::vector<std::filesystem::path>& data);

/// measured_data_files and, in the same single read of each description,
/// which of them is an actuator dataset (kind = "actuator"; the last one
/// if several): what app/ needs to check the outputs and route the command.
struct MeasuredDataScan {
  std::vector<std::filesystem::path> files;
  std::optional<std::filesystem::path> actuator_dataset;
};
MeasuredDataScan scan_measured_data(const std::vector<std::filesystem::path>& data);

namespace detail {

/// The --params file of compare and fit, read once: the parameters are
/// parsed from, and the output stores, the same text (a file changed while
/// the command runs cannot make them differ).
struct StartParameters {
  std::filesystem::path path;  ///< empty: the embedded defaults (MODEL.md 5)
  std::string text;            ///< the file's text ("" for the defaults)
  models::PlantParameters values;
};

StartParameters read_start_parameters(const std::filesystem::path& params);

/// io::InputError unless every test is isobaric (and has a stress column
/// when the stress input is "measured").
void require_isobaric(const std::vector<io::MeasuredTest>& tests, const RegressionOptions& o);

/// The input texts an output header stores: parameter file, `extra` (the
/// fit specification), the dataset descriptions.
std::string input_texts(const io::MeasuredData& data, const StartParameters& params,
                        const std::string& extra);

/// What /inputs records of compare and fit: the parameter file, the fit
/// specification, each dataset description in full; each measured data
/// file by size and SHA-256 (up to kMaxTextDataBytes: too large to embed);
/// the parameters used.
std::vector<io::InputFile> regression_inputs(const io::MeasuredData& data, const StartParameters& params,
                                             const std::filesystem::path& fit_spec = {},
                                             const std::string& fit_text = {});

/// The same for an actuator dataset: the parameter file, the description
/// in full, each data file (input, output, temperature) by size and SHA-256.
std::vector<io::InputFile> actuator_regression_inputs(const io::ActuatorDataset& data,
                                                      const StartParameters& params,
                                                      const std::filesystem::path& fit_spec = {},
                                                      const std::string& fit_text = {});

io::FileHeader regression_header(const std::string& study, const std::string& texts,
                                 const RegressionOptions& o);

/// Draws <out stem>_overlay.png and _residuals.png beside `out`.
void plot(const std::filesystem::path& out, std::ostream& log);

}  // namespace detail

}  // namespace smasim::validation
