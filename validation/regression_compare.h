#pragma once
/// Regression, stage compare: metrics and tangent-intersection temperatures
/// of one test, its HDF5 record, and `smasim compare`. Definitions:
/// validation/regression.h.
#include <cstddef>
#include <filesystem>
#include <optional>
#include <ostream>
#include <span>
#include <string>
#include <vector>

#include "io/measured_data.h"
#include "io/run_record.h"
#include "models/parameters.h"
#include "validation/regression_import.h"
#include "validation/regression_simulate.h"

namespace smasim::validation {

/// The (first) row of maximum temperature: the end of the heating branch.
std::size_t peak_row(std::span<const double> temperature_c);

/// Start and finish of one branch's transformation by tangent
/// intersection [°C]: heating (A_s, A_f), cooling (M_s, M_f).
struct TransformationTemperatures {
  double start_c;
  double finish_c;
};
TransformationTemperatures tangent_intersection(std::span<const double> temperature_c,
                                                std::span<const double> strain, bool heating);

struct ErrorMetrics {
  double rmse = 0.0;       ///< [-] (strain)
  double max_error = 0.0;  ///< max |ε_sim − ε_data| [-]
  double nrmse = 0.0;      ///< rmse / measured strain range of the test [-]
  std::size_t rows = 0;
};

struct BranchComparison {
  ErrorMetrics error;
  TransformationTemperatures data;   ///< from the measured strain
  TransformationTemperatures model;  ///< from the simulated strain
};

struct BranchResult {
  ThermalBranch branch;
  BranchComparison comparison;  ///< heating: (A_s, A_f), cooling: (M_s, M_f)
};

struct TestComparison {
  std::string name;
  std::string source;
  IsobaricSimulation simulation;
  std::vector<std::size_t> line;          ///< source line of each row
  std::vector<double> strain_measured;    ///< [-]
  std::vector<double> strain_simulated;   ///< ε_model + offset [-]
  std::vector<double> residual;           ///< ε_sim − ε_data [-]
  std::vector<double> stress_measured;    ///< [MPa], empty without a stress column
  double offset = 0.0;                    ///< c [-]
  double offset_reference = 0.0;          ///< c_ref = −ε_model at the hottest row [-]
  std::string offset_method;              ///< "closed-form least squares" | "fitted jointly" | …
  double strain_range = 0.0;              ///< max − min of the measured strain [-]
  std::size_t peak = 0;                   ///< row of maximum temperature
  ErrorMetrics all;
  /// Every heating (cooling) branch together: the error over all their
  /// rows; the temperatures the mean over the branches where the tangent
  /// method gives them (NaN where no branch does). With one heating and one
  /// cooling branch these are that branch's own.
  BranchComparison heating;  ///< temperatures: A_s, A_f
  BranchComparison cooling;  ///< temperatures: M_s, M_f
  /// Each branch of the test (thermal_branches) on its own, in row order.
  std::vector<BranchResult> branches;
};

/// Simulates and compares one test. Without `offset` it is fitted in closed
/// form (least squares); with it, that value is used (e.g. from `fit`).
TestComparison compare_test(const io::MeasuredTest& test, const models::PlantParameters& p,
                            const RegressionOptions& options, std::optional<double> offset = {},
                            std::string offset_method = {});

/// A comparison as the HDF5 group `group_path`: channels row, pseudo_time,
/// T, sigma, stress_measured, strain_measured, strain_simulated,
/// strain_model, residual, xi, branch (0 heating, 1 cooling), branch_index
/// (0-based position in `branches`; a turning row belongs to the branch
/// it ends); metrics as
/// io::Scalar (offset, offset_reference, rmse, max_error, nrmse and the
/// heating_/cooling_ ones, data_/model_ A_s, A_f, M_s, M_f, strain_range,
/// stress_used, process_changes); the solver statistics.
io::RunRecord to_record(const TestComparison& c, const std::string& group_path);

/// Prints one test's comparison (offsets, errors, temperatures) to `log`.
void print_comparison(std::ostream& log, const TestComparison& c);

struct CompareOptions {
  RegressionOptions regression;
  bool plots = true;  ///< draw <out stem>_overlay.png, _residuals.png beside `out`
};

/// `smasim compare DATA... --params P.toml -o OUT.h5`: every test of every
/// data path (dataset descriptions or bare text files, io::load_measured_data)
/// simulated with the parameter file `params` (an empty path: the embedded
/// defaults, MODEL.md §5), groups tests/<name> in `out`. Returns 0 when every
/// simulation completed, 1 otherwise (the file is then marked failed).
/// Throws io::InputError for bad data or parameter files (naming file,
/// line and column) and io::Hdf5Error when `out` cannot be written.
int run_compare(const std::vector<std::filesystem::path>& data, const std::filesystem::path& params,
                const std::filesystem::path& out, std::ostream& log);
int run_compare(const std::vector<std::filesystem::path>& data, const std::filesystem::path& params,
                const std::filesystem::path& out, const CompareOptions& options, std::ostream& log);

}  // namespace smasim::validation
