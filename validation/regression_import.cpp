/// Regression, stage import (regression_import.h).

#include "validation/regression_import.h"

#include <algorithm>
#include <cmath>

#include "simulation/parameter_file.h"
#include "io/toml_support.h"
#include "simulation/provenance.h"
#include "validation/hysteresis_study.h"
#include "validation/regression_actuator.h"
#include "validation/regression_support.h"

namespace smasim::validation {

namespace fs = std::filesystem;
using io::Quantity;
using namespace detail;

namespace {

std::string read_text_or_empty(const fs::path& p) {
  return p.empty() ? std::string{} : io::read_input_file(p);
}

}  // namespace

std::vector<ThermalBranch> thermal_branches(std::span<const double> t) {
  std::vector<ThermalBranch> out;
  const std::size_t n = t.size();
  if (n == 0) return out;
  const auto [lo, hi] = std::minmax_element(t.begin(), t.end());
  const double delta = kTurnFraction * (*hi - *lo);
  std::size_t count[2] = {0, 0};  // heating, cooling branches so far
  auto push = [&](std::size_t first, std::size_t last, bool heating) {
    out.push_back({first, last, heating, ++count[heating ? 0 : 1]});
  };
  // The row of the first maximum (heating) or minimum (cooling) of t over [from, to].
  auto extremum_of = [&](std::size_t from, std::size_t to, bool heating) {
    std::size_t best = from;
    for (std::size_t i = from + 1; i <= to; ++i)
      if (heating ? t[i] > t[best] : t[i] < t[best]) best = i;
    return best;
  };
  std::size_t start = 0;
  int direction = 0;         // +1 heating, −1 cooling, 0 not known yet
  std::size_t extremum = 0;  // the current branch's running extremum
  for (std::size_t i = 1; i < n; ++i) {
    if (direction == 0) {
      if (!(std::abs(t[i] - t[0]) > delta)) continue;
      direction = t[i] > t[0] ? +1 : -1;
      extremum = extremum_of(0, i, direction > 0);
      continue;
    }
    const bool heating = direction > 0;
    if (heating ? t[i] > t[extremum] : t[i] < t[extremum]) {
      extremum = i;
    } else if ((heating ? t[extremum] - t[i] : t[i] - t[extremum]) > delta) {
      push(start, extremum, heating);
      start = extremum;
      direction = -direction;
      extremum = extremum_of(start, i, !heating);
    }
  }
  push(start, n - 1, direction == 0 ? t[n - 1] >= t[0] : direction > 0);
  return out;
}

std::string branch_label(const ThermalBranch& b) {
  return std::string(b.heating ? "heating " : "cooling ") + std::to_string(b.number);
}

MeasuredDataScan scan_measured_data(const std::vector<fs::path>& data) {
  MeasuredDataScan scan;
  for (const fs::path& p : data) {
    scan.files.push_back(p);
    if (!io::is_dataset_description(p)) continue;
    // One read: the kind decides which reader parses the same text.
    const std::string text = io::read_input_file(p);
    if (is_actuator_description_text(text, p.string())) {
      scan.actuator_dataset = p;
      for (const io::ActuatorTestDescription& t :
           io::parse_actuator_dataset_description(text, p.string(), p.parent_path(),
                                                  io::actuator_dataset_options_from_environment())
               .tests) {
        scan.files.push_back(t.input.file);
        scan.files.push_back(t.output.file);
        if (t.temperature) scan.files.push_back(t.temperature->file);
      }
      continue;
    }
    for (const io::TestDescription& t : io::parse_dataset_description(text, p.string(), p.parent_path()).tests)
      scan.files.push_back(t.file);
  }
  return scan;
}

std::vector<fs::path> measured_data_files(const std::vector<fs::path>& data) {
  return scan_measured_data(data).files;
}

namespace detail {

StartParameters read_start_parameters(const fs::path& params) {
  StartParameters s{params, read_text_or_empty(params), {}};
  if (!params.empty()) s.values = simulation::parse_parameters(s.text, params.string());
  return s;
}

void require_isobaric(const std::vector<io::MeasuredTest>& tests, const RegressionOptions& o) {
  std::vector<std::string> problems;
  for (const io::MeasuredTest& t : tests) {
    if (t.kind != io::TestKind::isobaric)
      problems.push_back(io::input_problem(t.source, "", "compare and fit support isobaric tests only"));
    else if (o.stress == StressInput::measured && !t.has(Quantity::stress))
      problems.push_back(io::input_problem(t.source, "", "stress input \"measured\" needs a stress column"));
  }
  if (!problems.empty()) throw io::InputError(io::join(problems));
}

std::string input_texts(const io::MeasuredData& data, const StartParameters& params,
                        const std::string& extra) {
  std::string text = "# ---- parameters " + (params.path.empty() ? std::string("(embedded defaults, MODEL.md 5)") : params.path.string()) + "\n";
  text += params.text + "\n";
  if (!extra.empty()) text += extra + "\n";
  text += io::describe_sources(data.descriptions);
  return text;
}

std::vector<io::InputFile> regression_inputs(const io::MeasuredData& data, const StartParameters& params,
                                             const fs::path& fit_spec, const std::string& fit_text) {
  simulation::InputList inputs;
  if (!params.path.empty()) inputs.add_text("parameters", "parameters", params.path.string(), params.text);
  if (!fit_spec.empty()) inputs.add_text("fit_specification", "fit_specification", fit_spec.string(), fit_text);
  for (const io::DatasetDescription& d : data.descriptions)
    if (io::is_dataset_description(d.source))
      inputs.add_text("dataset_description", "dataset_description", d.source, d.text);
  for (const io::MeasuredTest& t : data.tests) inputs.add_digest("measured_data", "measured_data", t.source);
  inputs.add_resolved_parameters(params.values, fit_spec.empty() ? "every test" : "the start of the fit");
  return inputs.files();
}

std::vector<io::InputFile> actuator_regression_inputs(const io::ActuatorDataset& data,
                                                      const StartParameters& params, const fs::path& fit_spec,
                                                      const std::string& fit_text) {
  simulation::InputList inputs;
  if (!params.path.empty()) inputs.add_text("parameters", "parameters", params.path.string(), params.text);
  if (!fit_spec.empty()) inputs.add_text("fit_specification", "fit_specification", fit_spec.string(), fit_text);
  inputs.add_text("dataset_description", "dataset_description", data.description.source, data.description.text);
  for (const io::ActuatorTest& t : data.tests) {
    inputs.add_digest("measured_data", "measured_data", t.source.input.file);
    inputs.add_digest("measured_data", "measured_data", t.source.output.file);
    if (t.source.temperature) inputs.add_digest("measured_data", "measured_data", t.source.temperature->file);
  }
  inputs.add_resolved_parameters(params.values, fit_spec.empty() ? "every test" : "the start of the fit");
  return inputs.files();
}

io::FileHeader regression_header(const std::string& study, const std::string& texts,
                                 const RegressionOptions& o) {
  io::FileHeader h = simulation::file_header(texts, o.solver);
  h.attributes["study"] = study;
  h.attributes["command"] = study;
  h.attributes["stress_input"] = std::string(to_string(o.stress));
  h.attributes["variant"] = std::string(models::to_string(o.variant));
  return h;
}

void plot(const fs::path& out, std::ostream& log) {
  const fs::path dir = out.parent_path().empty() ? fs::path(".") : out.parent_path();
  const std::string stem = out.stem().string();
  if (draw_plots("plot_file.py", {out.string(), "-o", dir.string()}, log))
    log << "plots: " << (dir / (stem + "_overlay.png")).string() << ", "
        << (dir / (stem + "_residuals.png")).string() << "\n";
}

}  // namespace detail

}  // namespace smasim::validation
