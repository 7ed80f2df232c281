// The ranges data/scenarios/README.md documents are the ranges the scenario
// reader enforces (issue 10, §3): every numeric key of its tables is read
// from the README itself, and at each bound the value just inside is
// accepted (parse_scenario and check_runnable, which builds what a run
// builds before it starts) and the value just outside is refused, naming
// the key. A range changed in the code but not in the README, or the other
// way round, fails here. Then the closed-loop keys at their documented
// extremes run through the binary: exit 0, never bad input found late.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "io/input_error.h"
#include "io/toml_support.h"
#include "simulation/scenario.h"
#include "simulation/scenario_run.h"

namespace fs = std::filesystem;
using namespace smasim;

namespace {

/// One numeric key of the README: its table ("" top level, "controller",
/// "controller.sensor", "output", "solver", "events"), name, interval.
struct DocumentedRange {
  std::string table;
  std::string key;
  bool integer = false;
  std::optional<double> low, high;  ///< nullopt: symbolic (t_end, V_max), not tested
  bool low_open = false, high_open = false;
  std::string row;  ///< the README line, for messages

  std::string path() const { return table.empty() ? key : table + "." + key; }
};

std::optional<double> bound(std::string text) {
  // The README writes minus signs as U+2212.
  const std::string minus = "\xE2\x88\x92";
  if (text.rfind(minus, 0) == 0) text = "-" + text.substr(minus.size());
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (end == text.c_str() || *end != '\0') return std::nullopt;
  return v;
}

std::vector<std::string> cells(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream s(line.substr(1));
  for (std::string c; std::getline(s, c, '|');) {
    const auto first = c.find_first_not_of(' '), last = c.find_last_not_of(' ');
    out.push_back(first == std::string::npos ? "" : c.substr(first, last - first + 1));
  }
  return out;
}

std::vector<DocumentedRange> documented_ranges() {
  std::ifstream in(fs::path(SMASIM_SOURCE_DIR) / "data" / "scenarios" / "README.md");
  std::vector<DocumentedRange> out;
  std::string section;  // the table a heading introduces; "-" for tables not read here
  const std::regex interval(R"(^([\[(])([^,\]]+), ([^\])]+)([\])]))");
  const std::regex sub_table(R"(^`\[([a-z.]+)\]` `([a-z_]+)`$)");
  const std::regex plain_key(R"(^`([a-z_]+)`$)");
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("## ", 0) == 0) {
      std::smatch m;
      static const std::regex heading(R"(^## `\[([a-z]+)\]`)");
      if (line == "## Top level") section = "";
      else if (std::regex_search(line, m, heading)) section = m[1];
      else section = "-";
      continue;
    }
    if (section == "-" || line.rfind("| `", 0) != 0) continue;
    const std::vector<std::string> c = cells(line);
    if (c.size() < 4 || (c[1] != "number" && c[1] != "integer")) continue;
    DocumentedRange r;
    r.row = line;
    r.integer = c[1] == "integer";
    std::smatch m;
    if (std::regex_match(c[0], m, sub_table)) {
      r.table = m[1];
      r.key = m[2];
    } else if (std::regex_match(c[0], m, plain_key)) {
      r.table = section;
      r.key = m[1];
    } else {
      continue;
    }
    if (!std::regex_search(c[3], m, interval)) continue;
    r.low_open = m[1] == "(";
    r.high_open = m[4] == ")";
    r.low = bound(m[2]);
    r.high = bound(m[3]);
    out.push_back(r);
  }
  return out;
}

/// A scenario that uses the key: a closed loop for [controller] keys (on
/// the linear PWM rig with its gains per metre for the metre keys, `_m`),
/// an open loop otherwise, with t_end = 1 s (or the value itself).
std::string scenario_with(const DocumentedRange& r, const std::string& value) {
  const bool closed_loop = r.table.rfind("controller", 0) == 0;
  const bool metres = closed_loop && r.key.ends_with("_m");
  const std::string data = std::string(SMASIM_SOURCE_DIR) + "/data/";
  std::string top = "name = \"ranges\"\n";
  if (metres) top += "parameters = \"" + data + "params/linear_pwm.toml\"\n";
  std::string tables = closed_loop ? "[controller]\nlaw = \"tdc\"\n" : "[voltage]\ntimes = [0]\nvalues = [1.0]\n";
  if (metres) tables += "gains = \"" + data + "gains/linear_pwm.toml\"\n";
  if (metres && r.key != "reference_m") tables += "reference_m = 0.008\n";
  if (r.path() == "t_end") {
    // The work limits of a long run (at most 1e8 output rows).
    top += "t_end = " + value + "\n";
    tables += "[output]\ninterval = " + value + "\n";
  } else {
    top += "t_end = 1.0\n";
  }
  if (r.table.empty() && r.key != "t_end") top += r.key + " = " + value + "\n";
  if (r.table == "controller") tables += r.key + " = " + value + "\n";
  if (!r.table.empty() && r.table != "controller") tables += "[" + r.table + "]\n" + r.key + " = " + value + "\n";
  // A step or maximum step only counts for the solver that uses it.
  if (r.path() == "solver.step") tables += "name = \"rk4\"\n";
  return top + tables;
}

std::string format(double v, bool integer) {
  if (integer) return std::to_string(static_cast<long long>(v));
  return io::format_float(v);
}

/// Empty when the scenario is accepted, else the error text.
std::string problems_of(const std::string& text) {
  try {
    const simulation::Scenario s = simulation::parse_scenario(text, "ranges.toml", fs::temp_directory_path());
    simulation::check_runnable(s);
    return "";
  } catch (const io::InputError& e) {
    return e.what();
  }
}

double outside(double bound, bool integer, double direction) {
  if (integer) return bound + direction;
  return bound + direction * std::max(std::abs(bound) * 1e-6, 1e-9);
}

TEST(DocumentedRanges, TheReadmeDocumentsTheKeysThisTestNeeds) {
  std::vector<std::string> paths;
  for (const DocumentedRange& r : documented_ranges()) paths.push_back(r.path());
  for (const char* needed :
       {"t_end", "controller.reference", "controller.reference_m", "controller.period",
        "controller.sensor.resolution", "controller.sensor.noise_std", "controller.sensor.resolution_m",
        "controller.sensor.noise_std_m", "controller.sensor.seed", "solver.rtol", "solver.atol",
        "solver.max_steps", "solver.max_step", "solver.step", "events.max_events_in_window",
        "events.window", "output.interval"})
    EXPECT_NE(std::find(paths.begin(), paths.end(), needed), paths.end()) << needed;
}

TEST(DocumentedRanges, EveryDocumentedBoundIsTheEnforcedBound) {
  for (const DocumentedRange& r : documented_ranges()) {
    SCOPED_TRACE(r.row);
    if (r.low) {
      const double inside = r.low_open ? *r.low : outside(*r.low, r.integer, -1.0);
      const std::string refused = problems_of(scenario_with(r, format(inside, r.integer)));
      EXPECT_NE(refused.find("ranges.toml: " + r.path() + ":"), std::string::npos)
          << r.path() << " = " << format(inside, r.integer) << " must be refused, got: " << refused;
      if (!r.low_open) {
        const std::string accepted = problems_of(scenario_with(r, format(*r.low, r.integer)));
        EXPECT_EQ(accepted, "") << r.path() << " = " << format(*r.low, r.integer) << " is documented as allowed";
      }
    }
    if (r.high) {
      const double beyond = r.high_open ? *r.high : outside(*r.high, r.integer, +1.0);
      const std::string refused = problems_of(scenario_with(r, format(beyond, r.integer)));
      EXPECT_NE(refused.find("ranges.toml: " + r.path() + ":"), std::string::npos)
          << r.path() << " = " << format(beyond, r.integer) << " must be refused, got: " << refused;
      if (!r.high_open) {
        const std::string accepted = problems_of(scenario_with(r, format(*r.high, r.integer)));
        EXPECT_EQ(accepted, "") << r.path() << " = " << format(*r.high, r.integer) << " is documented as allowed";
      }
    }
  }
}

/// Runs `smasim run` on `text`; returns the exit code, stderr in `err`.
int run_binary(const std::string& text, std::string& err) {
  const fs::path dir = fs::temp_directory_path() / ("smasim_ranges_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::ofstream(dir / "s.toml") << text;
  const std::string command = std::string(SMASIM_BINARY) + " run '" + (dir / "s.toml").string() + "' -o '" +
                              (dir / "out.h5").string() + "' -q 2> '" + (dir / "err.txt").string() + "'";
  const int rc = std::system(command.c_str());
  std::ifstream in(dir / "err.txt");
  std::ostringstream s;
  s << in.rdbuf();
  err = s.str();
  fs::remove_all(dir);
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

// The closed loop at the extremes the README allows runs to its end: a
// period of 0.2 s … 1 s used to be refused by the inner loop only when the
// run had started ("tracking time must exceed half the period"), after the
// output file existed.
TEST(DocumentedRanges, ClosedLoopRunsAtTheDocumentedExtremes) {
  const std::string head = "name = \"extreme\"\nt_end = 3.0\n[controller]\nlaw = \"tdc\"\n";
  for (const std::string& setting :
       {std::string("period = 0.2\n"), std::string("period = 1.0\n"), std::string("reference = 180.0\n"),
        std::string("reference = 1e-3\n"), std::string("law = \"smcte_bl\"\nperiod = 1.0\n"),
        std::string("[controller.sensor]\nresolution = 10.0\nnoise_std = 10.0\nseed = 4294967295\n")}) {
    std::string text = head + setting;
    // `law` appears twice when the setting names its own.
    if (setting.rfind("law", 0) == 0) text = "name = \"extreme\"\nt_end = 3.0\n[controller]\n" + setting;
    std::string err;
    EXPECT_EQ(run_binary(text, err), 0) << setting << err;
  }
}

}  // namespace
