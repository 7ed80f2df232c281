#pragma once
/// Regression, stage import: from dataset descriptions to tests (the
/// format reader is io/measured_data.h), and what compare and fit share
/// around it (the parameter file, the checks, the output's header).
#include <filesystem>
#include <ostream>
#include <string>
#include <vector>

#include "io/measured_data.h"
#include "io/run_record.h"
#include "models/parameters.h"
#include "validation/regression_simulate.h"

namespace smasim::validation {

/// Every file `data` reads (for app/'s check that no output is an input):
/// each path, and for each dataset description (.toml) the data files its
/// tests name, resolved as io::load_dataset_description resolves them.
/// Throws io::InputError for a description that cannot be read.
std::vector<std::filesystem::path> measured_data_files(const std::vector<std::filesystem::path>& data);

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

io::FileHeader regression_header(const std::string& study, const std::string& texts,
                                 const RegressionOptions& o);

/// Draws <out stem>_overlay.png and _residuals.png beside `out`.
void plot(const std::filesystem::path& out, std::ostream& log);

}  // namespace detail

}  // namespace smasim::validation
