// The output file tells the truth about how it was made (issue 10, §5):
// solver settings as full-precision float64 attributes; the full text of
// every input, measured data by size and SHA-256, and the resolved
// parameter set under /inputs; and `smasim rerun`, which reproduces a
// `smasim run` output from the file alone, bit for bit.

#include <gtest/gtest.h>

#include <hdf5.h>
#include <sys/inotify.h>
#include <unistd.h>

#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "io/hdf5_file.h"
#include "io/input_record.h"
#include "simulation/parameter_file.h"
#include "io/toml_support.h"
#include "validation/hysteresis_study.h"
#include "simulation/provenance.h"
#include "validation/regression.h"
#include "simulation/scenario.h"
#include "simulation/simulation.h"

namespace fs = std::filesystem;
using namespace smasim;

namespace {

int run_command(const std::string& command, std::string& output) {
  output.clear();
  FILE* pipe = ::popen((command + " 2>&1").c_str(), "r");
  if (pipe == nullptr) return -1;
  char buffer[4096];
  std::size_t n = 0;
  while ((n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0) output.append(buffer, n);
  const int status = ::pclose(pipe);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string quoted(const fs::path& p) { return "'" + p.string() + "'"; }

void write_text(const fs::path& p, const std::string& text) { std::ofstream(p, std::ios::binary) << text; }

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

class ProvenanceTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir = fs::temp_directory_path() / ("smasim_provenance_" + std::string(info->name()) + "_" +
                                       std::to_string(::getpid()));
    fs::remove_all(dir);
    fs::create_directories(dir);
  }
  void TearDown() override { fs::remove_all(dir); }
  fs::path dir;
};

// ------------------------------------------------- numeric attributes ---

TEST_F(ProvenanceTest, SolverTolerancesAreFloat64AttributesBitForBit) {
  simulation::SolverSettings solver;
  solver.name = "rk4";
  solver.relative_tolerance = 1e-8;                 // "0.000000" with std::to_string
  solver.absolute_tolerance = 1.2345678901234567e-13;
  solver.fixed_step_s = 3e-7;                       // below 5e-7: "0.000000" too
  const fs::path file = dir / "tol.h5";
  {
    io::Hdf5Writer w = io::Hdf5Writer::create(file, simulation::file_header("# text\n", solver));
    w.finish();
  }
  const io::FileHeader h = io::read_header(file);
  for (const char* key : {"rtol", "atol", "step"}) EXPECT_EQ(h.attributes.count(key), 0u) << key;
  ASSERT_EQ(h.numeric_attributes.count("rtol"), 1u);
  ASSERT_EQ(h.numeric_attributes.count("atol"), 1u);
  ASSERT_EQ(h.numeric_attributes.count("step"), 1u);
  EXPECT_TRUE(same_bits(h.numeric_attributes.at("rtol"), 1e-8));
  EXPECT_TRUE(same_bits(h.numeric_attributes.at("atol"), 1.2345678901234567e-13));
  EXPECT_TRUE(same_bits(h.numeric_attributes.at("step"), 3e-7));

  // h5py, as a user's script reads it: float64, and repr() round-trips.
  if (std::system("/usr/bin/python3 -c 'import h5py' >/dev/null 2>&1") != 0)
    GTEST_SKIP() << "/usr/bin/python3 with h5py is missing (scripts/setup.sh installs python3-h5py)";
  const fs::path py = dir / "read.py";
  write_text(py,
             "import h5py, sys\n"
             "f = h5py.File(sys.argv[1], 'r')\n"
             "for k in ('rtol', 'atol', 'step'):\n"
             "    v = f.attrs[k]\n"
             "    print(k, v.dtype, repr(float(v)))\n");
  std::string out;
  ASSERT_EQ(run_command("/usr/bin/python3 " + quoted(py) + " " + quoted(file), out), 0) << out;
  EXPECT_NE(out.find("rtol float64 1e-08"), std::string::npos) << out;
  // Python's repr is the shortest text that reads back, as std::to_chars's.
  char atol_text[32];
  const auto atol_end = std::to_chars(atol_text, atol_text + sizeof atol_text, 1.2345678901234567e-13).ptr;
  EXPECT_NE(out.find("atol float64 " + std::string(atol_text, atol_end)), std::string::npos) << out;
  EXPECT_NE(out.find("step float64 3e-07"), std::string::npos) << out;
}

TEST_F(ProvenanceTest, NumericAttributeNamesAreChecked) {
  io::FileHeader h;
  h.attributes["x"] = "text";
  h.numeric_attributes["x"] = 1.0;
  EXPECT_THROW(io::Hdf5Writer::create(dir / "a.h5", h), io::Hdf5Error);
  io::FileHeader r;
  r.numeric_attributes["status"] = 1.0;
  EXPECT_THROW(io::Hdf5Writer::create(dir / "b.h5", r), io::Hdf5Error);
  EXPECT_FALSE(fs::exists(dir / "a.h5"));
  EXPECT_FALSE(fs::exists(dir / "b.h5"));
}

// ------------------------------------------------------------- inputs ---

TEST_F(ProvenanceTest, Sha256MatchesTheStandardTestVectors) {
  // FIPS 180-2, appendix B.1, and the empty message.
  EXPECT_EQ(io::sha256_hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(io::sha256_hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  write_text(dir / "abc.txt", "abc");
  const io::InputFile f = io::digest_input("d", "measured_data", dir / "abc.txt");
  EXPECT_FALSE(f.text_stored);
  EXPECT_EQ(f.size_bytes, 3u);
  EXPECT_EQ(f.sha256, io::sha256_hex("abc"));
  EXPECT_THROW(io::digest_input("d", "measured_data", dir / "nope.txt"), io::InputError);
}

TEST_F(ProvenanceTest, InputsRoundTripThroughTheFile) {
  io::FileHeader h;
  h.inputs.push_back(io::text_input("scenario", "scenario", "a/s.toml", "name = \"x\"\n# ünïcode\n"));
  h.inputs.push_back(io::text_input("empty", "gains", "g.toml", ""));
  write_text(dir / "data.txt", "T strain\n1 2\n");
  h.inputs.push_back(io::digest_input("measured_data", "measured_data", dir / "data.txt"));
  const fs::path file = dir / "in.h5";
  {
    io::Hdf5Writer w = io::Hdf5Writer::create(file, h);
    w.finish();
  }
  const io::FileHeader r = io::read_header(file);
  ASSERT_EQ(r.inputs.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(r.inputs[i].name, h.inputs[i].name);
    EXPECT_EQ(r.inputs[i].role, h.inputs[i].role);
    EXPECT_EQ(r.inputs[i].source, h.inputs[i].source);
    EXPECT_EQ(r.inputs[i].text, h.inputs[i].text);
    EXPECT_EQ(r.inputs[i].text_stored, h.inputs[i].text_stored);
    EXPECT_EQ(r.inputs[i].size_bytes, h.inputs[i].size_bytes);
    EXPECT_EQ(r.inputs[i].sha256, h.inputs[i].sha256);
  }
  EXPECT_EQ(r.inputs[2].size_bytes, 13u);
  // Not runs: /inputs has no status.
  EXPECT_TRUE(io::list_runs(file).empty());

  io::FileHeader twice;
  twice.inputs = {h.inputs[0], h.inputs[0]};
  EXPECT_THROW(io::Hdf5Writer::create(dir / "twice.h5", twice), io::Hdf5Error);
}

/// A scenario naming a parameter file and a gain file beside it.
struct ClosedLoopFiles {
  fs::path scenario, parameters, gains;
};

ClosedLoopFiles write_closed_loop(const fs::path& dir, const std::string& law = "tdc") {
  ClosedLoopFiles f{dir / "loop.toml", dir / "plant.toml", dir / "my_gains.toml"};
  models::PlantParameters p;
  p.rig.inertia = 4e-4;
  p.wire.heat_transfer_coefficient = 110.0;
  write_text(f.parameters, "# edited\n" + simulation::to_toml(p, "edited plant"));
  write_text(f.gains,
             "# hand-written gains\n[tdc]\nb_hat = 450.0\nzeta = 1.0\nomega_n = 2.5\n[smcte]\nphi = 2.0\n");
  write_text(f.scenario, "name = \"loop\"\nkind = \"actuator\"\nvariants = [\"modified\", \"original\"]\n"
                         "parameters = \"plant.toml\"\nt_end = 3.0\n"
                         "[controller]\nlaw = \"" + law + "\"\nreference = 60.0\nperiod = 0.05\n"
                         "gains = \"my_gains.toml\"\n"
                         "[controller.sensor]\nnoise_std = 0.05\nseed = 7\n"
                         "[solver]\nrtol = 1e-7\natol = 1e-9\n");
  return f;
}

const io::InputFile* input_named(const io::FileHeader& h, const std::string& name) {
  for (const io::InputFile& f : h.inputs)
    if (f.name == name) return &f;
  return nullptr;
}

TEST_F(ProvenanceTest, RunStoresEveryInputAndTheResolvedParameters) {
  const ClosedLoopFiles f = write_closed_loop(dir);
  const fs::path out = dir / "out.h5";
  std::string log;
  ASSERT_EQ(run_command(std::string(SMASIM_BINARY) + " run -q " + quoted(f.scenario) + " -o " + quoted(out), log), 0)
      << log;
  const io::FileHeader h = io::read_header(out);
  EXPECT_EQ(h.attributes.at("command"), "run");
  EXPECT_FALSE(h.attributes.at("build").empty());
  EXPECT_TRUE(same_bits(h.numeric_attributes.at("rtol"), 1e-7));
  EXPECT_TRUE(same_bits(h.numeric_attributes.at("atol"), 1e-9));

  const std::map<std::string, std::pair<std::string, fs::path>> expected{
      {"scenario", {"scenario", f.scenario}}, {"parameters", {"parameters", f.parameters}},
      {"gains", {"gains", f.gains}}};
  for (const auto& [name, role_path] : expected) {
    const io::InputFile* in = input_named(h, name);
    ASSERT_NE(in, nullptr) << name;
    const std::string text = io::read_input_file(role_path.second);
    EXPECT_EQ(in->role, role_path.first);
    EXPECT_EQ(in->source, role_path.second.string());
    EXPECT_EQ(in->text, text) << name;
    EXPECT_TRUE(in->text_stored);
    EXPECT_EQ(in->size_bytes, text.size());
    EXPECT_EQ(in->sha256, io::sha256_hex(text));
  }
  const io::InputFile* resolved = input_named(h, "resolved_parameters");
  ASSERT_NE(resolved, nullptr);
  // Every value used, defaults included: parses to the loaded set, bit for bit.
  EXPECT_EQ(simulation::to_toml(simulation::parse_parameters(resolved->text, "resolved")),
            simulation::to_toml(simulation::load_parameters(f.parameters)));
  EXPECT_NE(resolved->text.find("T_amb = 20"), std::string::npos) << "a default is listed";
}

TEST_F(ProvenanceTest, DefaultGainsAndParametersAreStoredToo) {
  const fs::path scenario = dir / "d.toml";
  write_text(scenario, "name = \"d\"\nt_end = 0.2\n[controller]\nlaw = \"tdc\"\n");
  std::string log;
  ASSERT_EQ(run_command(std::string(SMASIM_BINARY) + " run -q " + quoted(scenario) + " -o " + quoted(dir / "d.h5"), log),
            0)
      << log;
  const io::FileHeader h = io::read_header(dir / "d.h5");
  EXPECT_EQ(input_named(h, "parameters"), nullptr);  // none named
  const io::InputFile* gains = input_named(h, "gains");
  ASSERT_NE(gains, nullptr);
  EXPECT_EQ(gains->source, "embedded:data/gains/default.toml");
  EXPECT_EQ(gains->text, io::read_input_file(fs::path(SMASIM_SOURCE_DIR) / "data/gains/default.toml"));
  const io::InputFile* resolved = input_named(h, "resolved_parameters");
  ASSERT_NE(resolved, nullptr);
  EXPECT_EQ(simulation::to_toml(simulation::parse_parameters(resolved->text, "resolved")), simulation::to_toml(models::PlantParameters{}));
}

TEST_F(ProvenanceTest, CompareStoresDescriptionsAndDigestsOfTheMeasuredData) {
  const fs::path data = fs::path(SMASIM_SOURCE_DIR) / "data/measured/synthetic_isobaric";
  const fs::path params = data / "true_parameters.toml";
  const fs::path out = dir / "compare.h5";
  std::ostringstream log;
  ASSERT_EQ(validation::run_compare({data / "dataset.toml"}, params, out, {.plots = false}, log), 0) << log.str();
  const io::FileHeader h = io::read_header(out);
  EXPECT_EQ(h.attributes.at("command"), "compare");
  ASSERT_NE(input_named(h, "parameters"), nullptr);
  EXPECT_EQ(input_named(h, "parameters")->text, io::read_input_file(params));
  ASSERT_NE(input_named(h, "dataset_description"), nullptr);
  EXPECT_EQ(input_named(h, "dataset_description")->text, io::read_input_file(data / "dataset.toml"));
  std::vector<const io::InputFile*> measured;
  for (const io::InputFile& f : h.inputs)
    if (f.role == "measured_data") measured.push_back(&f);
  ASSERT_EQ(measured.size(), 3u);
  for (const io::InputFile* m : measured) {
    std::ifstream in(m->source, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_FALSE(m->text_stored);
    EXPECT_TRUE(m->text.empty());
    EXPECT_EQ(m->size_bytes, bytes.size()) << m->source;
    EXPECT_EQ(m->sha256, io::sha256_hex(bytes)) << m->source;
  }
  const io::InputFile* resolved = input_named(h, "resolved_parameters");
  ASSERT_NE(resolved, nullptr);
  EXPECT_EQ(simulation::to_toml(simulation::parse_parameters(resolved->text, "resolved")), simulation::to_toml(simulation::load_parameters(params)));
}

/// How often `file` is opened while `action` runs (inotify IN_OPEN; closes
/// are watched too, since inotify merges identical consecutive events).
int opens_of(const fs::path& file, const std::function<void()>& action) {
  const int fd = ::inotify_init1(IN_NONBLOCK | IN_CLOEXEC);
  if (fd < 0 || ::inotify_add_watch(fd, file.c_str(), IN_OPEN | IN_CLOSE) < 0) {
    ADD_FAILURE() << "inotify on " << file << ": " << std::strerror(errno);
    if (fd >= 0) ::close(fd);
    return -1;
  }
  action();
  int opens = 0;
  alignas(inotify_event) char buffer[4096];
  for (ssize_t n; (n = ::read(fd, buffer, sizeof buffer)) > 0;)
    for (char* at = buffer; at < buffer + n; at += sizeof(inotify_event) + reinterpret_cast<inotify_event*>(at)->len)
      if (reinterpret_cast<inotify_event*>(at)->mask & IN_OPEN) ++opens;
  ::close(fd);
  return opens;
}

TEST_F(ProvenanceTest, CompareAndFitReadEachInputOnceAndStoreWhatTheyParsed) {
  // Read once, parsed and stored from that one text: a file that changes
  // while the command runs cannot make the stored copy differ from what was
  // used (before: --params was read 3 times, a description 4 times).
  const fs::path data = fs::path(SMASIM_SOURCE_DIR) / "data/measured/synthetic_isobaric";
  for (const char* f : {"dataset.toml", "isobaric_50MPa.txt", "isobaric_150MPa.txt", "isobaric_200MPa.txt"})
    fs::copy_file(data / f, dir / f);
  const fs::path params = dir / "start.toml";
  fs::copy_file(data / "true_parameters.toml", params);
  std::string spec = io::read_input_file(fs::path(SMASIM_SOURCE_DIR) / "data/fit/default.toml");
  const std::string key = "max_iterations = 200";
  ASSERT_NE(spec.find(key), std::string::npos);
  spec.replace(spec.find(key), key.size(), "max_iterations = 1");  // the inputs matter here, not the fit
  write_text(dir / "fit.toml", spec);
  const std::string smasim = quoted(SMASIM_BINARY);
  std::string output;
  int status = -1;
  const int compare_opens = opens_of(params, [&] {
    status = run_command(smasim + " compare " + quoted(dir / "isobaric_50MPa.txt") + " --params " + quoted(params) +
                             " -o " + quoted(dir / "c.h5") + " --no-plots",
                         output);
  });
  ASSERT_EQ(status, 0) << output;
  EXPECT_EQ(compare_opens, 1);
  const int fit_opens = opens_of(params, [&] {
    status = run_command(smasim + " fit " + quoted(dir / "isobaric_50MPa.txt") + " --fit " + quoted(dir / "fit.toml") +
                             " --params " + quoted(params) + " -o " + quoted(dir / "f.h5") + " --params-out " +
                             quoted(dir / "fitted.toml") + " --no-plots",
                         output);
  });
  EXPECT_TRUE(status == 0 || status == 1) << output;  // 1: not converged in one iteration
  EXPECT_EQ(fit_opens, 1);
  // A description: read once by the output check (io::check_outputs needs
  // the data files it names), once to be parsed and stored.
  const int description_opens = opens_of(dir / "dataset.toml", [&] {
    status = run_command(smasim + " compare " + quoted(dir / "dataset.toml") + " -o " + quoted(dir / "d.h5") +
                             " --no-plots",
                         output);
  });
  ASSERT_EQ(status, 0) << output;
  EXPECT_EQ(description_opens, 2);
  for (const char* out : {"c.h5", "f.h5"}) {
    const io::FileHeader h = io::read_header(dir / out);
    ASSERT_NE(input_named(h, "parameters"), nullptr) << out;
    EXPECT_EQ(input_named(h, "parameters")->text, io::read_input_file(params)) << out;
  }
  const io::FileHeader d = io::read_header(dir / "d.h5");
  ASSERT_NE(input_named(d, "dataset_description"), nullptr);
  EXPECT_EQ(input_named(d, "dataset_description")->text, io::read_input_file(dir / "dataset.toml"));
  EXPECT_NE(d.scenario_text.find(io::read_input_file(dir / "dataset.toml")), std::string::npos);
}

TEST_F(ProvenanceTest, StudiesStoreTheirScenariosAndOneResolvedParameterSet) {
  std::ostringstream log;
  ASSERT_EQ(validation::run_hysteresis_study({.output_directory = dir, .plots = false}, log), 0) << log.str();
  const io::FileHeader h = io::read_header(dir / "hysteresis.h5");
  EXPECT_EQ(h.attributes.at("command"), "hysteresis");
  for (const char* name : {"major_loop", "minor_isobaric", "minor_actuator"}) {
    const io::InputFile* s = input_named(h, std::string("scenario_") + name);
    ASSERT_NE(s, nullptr) << name;
    EXPECT_EQ(s->source, std::string("embedded:data/scenarios/") + name + ".toml");
    EXPECT_EQ(s->text, io::read_input_file(fs::path(SMASIM_SOURCE_DIR) / "data/scenarios" / (std::string(name) + ".toml")));
  }
  // All three use the defaults: one copy, naming all three.
  int resolved = 0;
  for (const io::InputFile& f : h.inputs) resolved += f.role == "resolved_parameters";
  EXPECT_EQ(resolved, 1);
  const io::InputFile* r = input_named(h, "resolved_parameters");
  ASSERT_NE(r, nullptr);
  EXPECT_EQ(r->source, "resolved for scenario major_loop, scenario minor_isobaric, scenario minor_actuator");
  EXPECT_EQ(simulation::to_toml(simulation::parse_parameters(r->text, "resolved")), simulation::to_toml(models::PlantParameters{}));
}

// -------------------------------------------------------------- rerun ---

/// Every dataset and attribute of an HDF5 file, by path, as bytes that are
/// equal exactly when the values are bit for bit (strings as their text).
class Hdf5Contents {
 public:
  explicit Hdf5Contents(const fs::path& path) {
    const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    if (file < 0) throw std::runtime_error("cannot open " + path.string());
    read_attributes(file, "/");
    H5Ovisit(file, H5_INDEX_NAME, H5_ITER_INC, &Hdf5Contents::visit, this);
    H5Fclose(file);
  }
  std::map<std::string, std::string> datasets;    ///< path → content
  std::map<std::string, std::string> attributes;  ///< "path@name" → content

 private:
  static herr_t visit(hid_t root, const char* name, const H5O_info_t* info, void* self) {
    auto& c = *static_cast<Hdf5Contents*>(self);
    if (std::strcmp(name, ".") == 0) return 0;
    const hid_t object = H5Oopen(root, name, H5P_DEFAULT);
    c.read_attributes(object, name);
    if (info->type == H5O_TYPE_DATASET) c.datasets[name] = content(object, true);
    H5Oclose(object);
    return 0;
  }

  /// The raw bytes of a dataset or attribute, read in its own type (file
  /// type = little-endian native here); variable-length strings as text.
  static std::string content(hid_t object, bool dataset) {
    const hid_t type = dataset ? H5Dget_type(object) : H5Aget_type(object);
    const hid_t space = dataset ? H5Dget_space(object) : H5Aget_space(object);
    const auto points = static_cast<std::size_t>(H5Sget_simple_extent_npoints(space));
    std::string out = "class " + std::to_string(H5Tget_class(type)) + " size " + std::to_string(H5Tget_size(type)) +
                      " points " + std::to_string(points) + ": ";
    if (H5Tis_variable_str(type) > 0) {
      std::vector<char*> strings(points, nullptr);
      if (points > 0) dataset ? H5Dread(object, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, strings.data())
                              : H5Aread(object, type, strings.data());
      for (char* s : strings) out += std::string(s ? s : "") + '\0';
      if (points > 0) H5Dvlen_reclaim(type, space, H5P_DEFAULT, strings.data());
    } else {
      std::string bytes(points * H5Tget_size(type), '\0');
      if (points > 0) dataset ? H5Dread(object, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, bytes.data())
                              : H5Aread(object, type, bytes.data());
      out += bytes;
    }
    H5Sclose(space);
    H5Tclose(type);
    return out;
  }

  void read_attributes(hid_t object, const std::string& path) {
    H5O_info_t info;
    H5Oget_info2(object, &info, H5O_INFO_NUM_ATTRS);
    for (hsize_t i = 0; i < info.num_attrs; ++i) {
      const hid_t attr = H5Aopen_by_idx(object, ".", H5_INDEX_NAME, H5_ITER_INC, i, H5P_DEFAULT, H5P_DEFAULT);
      char name[256] = {};
      H5Aget_name(attr, sizeof name, name);
      attributes[path + "@" + name] = content(attr, false);
      H5Aclose(attr);
    }
  }
};

/// OUT.h5 and NEW.h5 hold the same datasets and attributes, bit for bit,
/// except what describes the act of writing (created) or the machine's
/// speed (stats/wall_time).
void expect_same_contents(const fs::path& a_path, const fs::path& b_path) {
  Hdf5Contents a(a_path), b(b_path);
  ASSERT_FALSE(a.datasets.empty());
  std::size_t compared = 0;
  for (const auto& [path, content] : a.datasets) {
    ASSERT_EQ(b.datasets.count(path), 1u) << path << " missing from " << b_path;
    if (path.size() >= 15 && path.compare(path.size() - 15, 15, "stats/wall_time") == 0) continue;
    EXPECT_TRUE(content == b.datasets.at(path)) << "dataset " << path << " differs";
    ++compared;
  }
  EXPECT_EQ(a.datasets.size(), b.datasets.size());
  for (const auto& [key, content] : a.attributes) {
    ASSERT_EQ(b.attributes.count(key), 1u) << key << " missing from " << b_path;
    if (key == "/@created") continue;
    EXPECT_TRUE(content == b.attributes.at(key)) << "attribute " << key << " differs";
  }
  EXPECT_EQ(a.attributes.size(), b.attributes.size());
  EXPECT_GT(compared, 10u);
}

TEST(Hdf5Contents, SeesAOneUlpDifferenceInADataset) {
  const fs::path dir = fs::temp_directory_path() / ("smasim_contents_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  for (const double last : {1.0, std::nextafter(1.0, 2.0)}) {
    io::RunRecord r;
    r.path = "run";
    r.channels = {{"t", "s", {0.0, last}}};
    io::Hdf5Writer w = io::Hdf5Writer::create(dir / (last == 1.0 ? "a.h5" : "b.h5"), io::FileHeader{});
    w.write_run(r);
    w.finish();
  }
  const Hdf5Contents a(dir / "a.h5"), b(dir / "b.h5");
  EXPECT_EQ(a.datasets.size(), b.datasets.size());
  EXPECT_FALSE(a.datasets.at("run/t") == b.datasets.at("run/t"));
  EXPECT_TRUE(a.datasets.at("run/events") == b.datasets.at("run/events"));
  fs::remove_all(dir);
}

/// run, delete every input, rerun, compare.
void expect_rerun_reproduces(const fs::path& dir, const std::vector<fs::path>& inputs) {
  const fs::path out = dir / "out.h5", again = dir / "again.h5";
  std::string log;
  ASSERT_EQ(run_command(std::string(SMASIM_BINARY) + " run -q " + quoted(inputs.front()) + " -o " + quoted(out), log),
            0)
      << log;
  for (const fs::path& p : inputs) ASSERT_TRUE(fs::remove(p)) << p;
  ASSERT_EQ(run_command(std::string(SMASIM_BINARY) + " rerun -q " + quoted(out) + " -o " + quoted(again), log), 0)
      << log;
  EXPECT_EQ(log.find("warning"), std::string::npos) << log;  // same binary: nothing differs
  expect_same_contents(out, again);
}

TEST_F(ProvenanceTest, RerunReproducesAnOpenLoopActuatorRunBitForBit) {
  const fs::path scenario = dir / "open.toml", params = dir / "p.toml";
  models::PlantParameters p;
  p.rig.spring_stiffness = 55.0;
  write_text(params, simulation::to_toml(p));
  write_text(scenario, "name = \"open\"\nvariants = [\"modified\", \"original\"]\nparameters = \"p.toml\"\n"
                       "t_end = 4.0\n[voltage]\ntimes = [0.0, 1.0, 2.5, 4.0]\nvalues = [0.0, 3.0, 3.0, 0.5]\n"
                       "[output]\ninterval = 0.02\n[solver]\nname = \"cvode\"\nrtol = 1e-7\n");
  expect_rerun_reproduces(dir, {scenario, params});
}

TEST_F(ProvenanceTest, RerunReproducesAClosedLoopRunBitForBit) {
  const ClosedLoopFiles f = write_closed_loop(dir);
  expect_rerun_reproduces(dir, {f.scenario, f.parameters, f.gains});
}

TEST_F(ProvenanceTest, RerunReproducesAMaterialPointRunBitForBit) {
  const fs::path scenario = dir / "point.toml";
  write_text(scenario, "name = \"point\"\nkind = \"material_point\"\nvariants = [\"modified\", \"original\"]\n"
                       "t_end = 3.0\n[temperature]\ntimes = [0.0, 1.0, 2.0, 3.0]\nvalues = [20.0, 80.0, 40.0, 10.0]\n"
                       "[stress]\ntimes = [0.0, 3.0]\nvalues = [150.0, 150.0]\n"
                       "[solver]\nname = \"rk4\"\nstep = 3e-4\n");
  expect_rerun_reproduces(dir, {scenario});
}

TEST_F(ProvenanceTest, RerunUsesTheStoredCopiesNotTheFilesOnDisk) {
  const ClosedLoopFiles f = write_closed_loop(dir);
  const fs::path out = dir / "out.h5", again = dir / "again.h5";
  std::string log;
  ASSERT_EQ(run_command(std::string(SMASIM_BINARY) + " run -q " + quoted(f.scenario) + " -o " + quoted(out), log), 0)
      << log;
  // Files of the same names, with other content: must not be read.
  write_text(f.gains, "[tdc]\nb_hat = 900.0\nzeta = 2.0\nomega_n = 1.0\n[smcte]\nphi = 9.0\n");
  models::PlantParameters other;
  other.rig.inertia = 9e-4;
  write_text(f.parameters, simulation::to_toml(other));
  ASSERT_EQ(run_command(std::string(SMASIM_BINARY) + " rerun -q " + quoted(out) + " -o " + quoted(again), log), 0)
      << log;
  expect_same_contents(out, again);
}

TEST_F(ProvenanceTest, RerunRefusesFilesNotWrittenByRun) {
  std::string log;
  const std::string rerun = std::string(SMASIM_BINARY) + " rerun ";
  // Not HDF5 at all.
  write_text(dir / "text.h5", "not hdf5\n");
  EXPECT_EQ(run_command(rerun + quoted(dir / "text.h5") + " -o " + quoted(dir / "n1.h5"), log), 2) << log;
  EXPECT_NE(log.find("text.h5"), std::string::npos) << log;
  // Missing.
  EXPECT_EQ(run_command(rerun + quoted(dir / "missing.h5") + " -o " + quoted(dir / "n2.h5"), log), 2) << log;
  // A study file (not `smasim run`).
  {
    io::FileHeader h = simulation::file_header("# study\n", {});
    h.attributes["command"] = "hysteresis";
    io::Hdf5Writer w = io::Hdf5Writer::create(dir / "study.h5", h);
    w.finish();
  }
  EXPECT_EQ(run_command(rerun + quoted(dir / "study.h5") + " -o " + quoted(dir / "n3.h5"), log), 2) << log;
  EXPECT_NE(log.find("was not written by `smasim run`"), std::string::npos) << log;
  EXPECT_NE(log.find("\"hysteresis\""), std::string::npos) << log;
  // A run file without stored inputs (as written before they were stored).
  {
    io::FileHeader h = simulation::file_header("name = \"x\"\n", {});
    h.attributes["command"] = "run";
    io::Hdf5Writer w = io::Hdf5Writer::create(dir / "old.h5", h);
    w.finish();
  }
  EXPECT_EQ(run_command(rerun + quoted(dir / "old.h5") + " -o " + quoted(dir / "n4.h5"), log), 2) << log;
  EXPECT_NE(log.find("holds no stored scenario"), std::string::npos) << log;
  // Stored inputs tampered with: the digest does not match.
  {
    io::FileHeader h = simulation::file_header("name = \"x\"\n", {});
    h.attributes["command"] = "run";
    io::InputFile s = io::text_input("scenario", "scenario", "x.toml", "name = \"x\"\n");
    s.text = "name = \"y\"\n";
    h.inputs.push_back(s);
    io::Hdf5Writer w = io::Hdf5Writer::create(dir / "tampered.h5", h);
    w.finish();
  }
  EXPECT_EQ(run_command(rerun + quoted(dir / "tampered.h5") + " -o " + quoted(dir / "n5.h5"), log), 2) << log;
  EXPECT_NE(log.find("does not match its recorded sha256"), std::string::npos) << log;
  for (const char* n : {"n1.h5", "n2.h5", "n3.h5", "n4.h5", "n5.h5"}) EXPECT_FALSE(fs::exists(dir / n)) << n;
}

TEST_F(ProvenanceTest, RerunRefusesToOverwriteTheFileItReads) {
  const fs::path scenario = dir / "s.toml";
  write_text(scenario, "name = \"s\"\nt_end = 0.5\n[voltage]\ntimes = [0.0, 0.5]\nvalues = [1.0, 1.0]\n");
  std::string log;
  ASSERT_EQ(run_command(std::string(SMASIM_BINARY) + " run -q " + quoted(scenario) + " -o " + quoted(dir / "o.h5"), log),
            0)
      << log;
  const auto before = fs::last_write_time(dir / "o.h5");
  EXPECT_EQ(run_command(std::string(SMASIM_BINARY) + " rerun " + quoted(dir / "o.h5") + " -o " + quoted(dir / "o.h5"), log),
            2)
      << log;
  EXPECT_EQ(fs::last_write_time(dir / "o.h5"), before);
}

}  // namespace
