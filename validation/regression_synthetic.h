#pragma once
/// Regression, stage synthetic data: the dataset of data/measured/synthetic_isobaric.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "models/parameters.h"

namespace smasim::validation {

/// The known parameters of data/measured/synthetic_isobaric: MODEL.md §5
/// defaults with a Flexinol-like material (see the .cpp and the dataset's
/// README for the values).
models::PlantParameters synthetic_isobaric_parameters();

inline constexpr std::uint64_t kSyntheticSeed = 5;

struct SyntheticTest {
  std::string name;
  std::string file;              ///< file name inside the directory
  double nominal_stress_mpa = 0;
  double true_offset = 0;        ///< c = −ε_model at the hottest row [-]
};

/// Writes the synthetic isobaric dataset into `dir` (created if needed):
/// isobaric_{50,150,200}MPa.txt in the flexinol-isobaric text format
/// (header "Temperature Strain Stress", °C, fraction relative to the hot
/// state, MPa; 499 rows, 30 → 140 → 30 °C), dataset.toml, true_parameters.toml
/// and README.md. Each test: T_k on a 30 → 140 °C ramp (166 rows) and back
/// (333 rows) plus N(0, 0.05 °C) jitter; the model (simulate_isobaric, IDA,
/// nominal stress, modified kinetics) driven by exactly these T_k at the
/// nominal stress; strain = ε_model − ε_model(hottest row) + N(0, 1e-4);
/// stress column = nominal + N(0, 3 MPa) (a load cell's noise; the model
/// saw the nominal stress). Gaussian numbers: Box–Muller on std::mt19937_64
/// seeded with `seed` (both fully specified, so reproducible anywhere).
std::vector<SyntheticTest> write_synthetic_isobaric_dataset(const std::filesystem::path& dir,
                                                            std::uint64_t seed = kSyntheticSeed);

/// The known parameters of data/measured/synthetic_hot_start: MODEL.md §5
/// defaults with a high-temperature (NiTiHf-like) material, bands at
/// 190-230 °C (M) and 240-280 °C (A).
models::PlantParameters synthetic_hot_start_parameters();

/// The rows per leg of data/measured/synthetic_hot_start.
inline constexpr std::size_t kHotStartLegRows = 40;

/// Writes the hot-start dataset into `dir`: hot_start_{100,200,300}MPa.txt,
/// each 4·leg_rows + 1 rows (161 as shipped), T = 340 → 140 → 340 → 140 →
/// 340 °C (leg_rows rows per leg; more rows make the large dataset the fit
/// benchmark times, bench/bench_fits.cpp) plus
/// N(0, 0.05 °C) jitter, made as write_synthetic_isobaric_dataset makes
/// its tests (model at the nominal stress, here started by the rule the
/// data implies, from_hot; strain and stress noise as there); and
/// dataset.toml, true_parameters.toml, README.md.
std::vector<SyntheticTest> write_synthetic_hot_start_dataset(const std::filesystem::path& dir,
                                                             std::uint64_t seed = kSyntheticSeed,
                                                             std::size_t leg_rows = kHotStartLegRows);

}  // namespace smasim::validation
