// `smasim plot` (validation/plot_command.h, validation/plots/plot_file.py):
// every figure from files these tests write with the CLI, the plotted data
// read back (--report) equal to the HDF5 datasets, the other formats, a
// failed run's file, foreign and non-HDF5 files, overlays and --runs.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "io/hdf5_file.h"
#include "tests/shared_data.h"

namespace {

namespace fs = std::filesystem;
using namespace smasim;

const fs::path kSource = SMASIM_SOURCE_DIR;

std::string read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

struct Outcome {
  int status = -1;
  std::string out, err;
};

/// Runs `smasim args…` to completion, collecting stdout and stderr.
Outcome smasim(const std::vector<std::string>& args, const fs::path& scratch) {
  const fs::path out = scratch / "stdout.txt", err = scratch / "stderr.txt";
  const pid_t pid = fork();
  if (pid == 0) {
    std::vector<std::string> copy = args;
    std::string binary = SMASIM_BINARY;
    std::vector<char*> argv{binary.data()};
    for (std::string& a : copy) argv.push_back(a.data());
    argv.push_back(nullptr);
    if (!std::freopen(out.c_str(), "w", stdout) || !std::freopen(err.c_str(), "w", stderr)) _exit(126);
    ::execv(SMASIM_BINARY, argv.data());
    _exit(127);
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  Outcome o{WIFEXITED(status) ? WEXITSTATUS(status) : -1, read(out), read(err)};
  fs::remove(out);
  fs::remove(err);
  return o;
}

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

/// One line of a --report: a drawn line of a figure.
struct ReportLine {
  std::string figure, ylabel, label;
  int axes = 0;
  std::size_t points = 0;
  double x0 = 0, x1 = 0, y0 = 0, y1 = 0;
};

std::vector<ReportLine> read_report(const fs::path& p) {
  std::vector<ReportLine> lines;
  std::istringstream in(read(p));
  for (std::string row; std::getline(in, row);) {
    std::vector<std::string> f;
    std::istringstream cells(row);
    for (std::string c; std::getline(cells, c, '\t');) f.push_back(c);
    if (f.size() != 9) ADD_FAILURE() << "bad report row: " << row;
    if (f.size() != 9) continue;
    lines.push_back({fs::path(f[0]).filename().string(), f[2], f[3], std::stoi(f[1]),
                     static_cast<std::size_t>(std::stoul(f[4])), std::stod(f[5]), std::stod(f[6]),
                     std::stod(f[7]), std::stod(f[8])});
  }
  return lines;
}

/// The report lines of `figure` labelled `label` whose axes' y label starts with `ylabel`.
std::vector<ReportLine> find(const std::vector<ReportLine>& report, const std::string& figure,
                             const std::string& label, const std::string& ylabel) {
  std::vector<ReportLine> out;
  for (const ReportLine& l : report)
    if (l.figure == figure && l.label == label && l.ylabel.rfind(ylabel, 0) == 0) out.push_back(l);
  return out;
}

const std::vector<double>& channel(const io::RunRecord& r, const std::string& name) {
  for (const io::Channel& c : r.channels)
    if (c.name == name) return c.values;
  throw std::runtime_error("no channel " + name);
}

/// The line plots `y_name` (times `scale`) against `x_name` of `run`, all of it.
void expect_line_is(const ReportLine& l, const io::RunRecord& run, const std::string& x_name,
                    const std::string& y_name, double scale = 1.0) {
  const std::vector<double>& x = channel(run, x_name);
  const std::vector<double>& y = channel(run, y_name);
  ASSERT_EQ(l.points, x.size()) << l.figure << " " << l.label << " " << y_name;
  EXPECT_EQ(l.x0, x.front());
  EXPECT_EQ(l.x1, x.back());
  EXPECT_DOUBLE_EQ(l.y0, scale * y.front());
  EXPECT_DOUBLE_EQ(l.y1, scale * y.back());
}

bool is_png(const fs::path& p) { return fs::file_size(p) > 1000 && read(p).substr(0, 8) == "\x89PNG\r\n\x1a\n"; }

std::set<std::string> names(const fs::path& dir) {
  std::set<std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) out.insert(e.path().filename().string());
  return out;
}

/// Files written once for the whole suite with the CLI itself: the isobaric
/// minor loops (material point, both variants), a 25 s closed loop, the
/// same closed loop failing early (max_evaluations), the hysteresis study;
/// and one `smasim plot` of the first three overlaid (drawing is what costs:
/// the tests share it).
class PlotCommand : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("smasim_plot_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    python_ok_ = std::system("/usr/bin/python3 -c 'import matplotlib, h5py' >/dev/null 2>&1") == 0;
    ASSERT_EQ(smasim({"run", (kSource / "data/scenarios/minor_isobaric.toml").string(), "-q", "-o",
                      (dir_ / "mi.h5").string()}, dir_).status, 0);
    std::string loop = read(kSource / "data/scenarios/step_tdc.toml");
    loop.replace(loop.find("t_end = 100.0"), 13, "t_end = 25.0");
    std::ofstream(dir_ / "loop.toml") << loop;
    ASSERT_EQ(smasim({"run", (dir_ / "loop.toml").string(), "-q", "-o", (dir_ / "loop.h5").string()}, dir_).status, 0);
    std::ofstream(dir_ / "fails.toml") << loop << "\n[solver]\nmax_evaluations = 3000\n";
    ASSERT_EQ(smasim({"run", (dir_ / "fails.toml").string(), "-q", "-o", (dir_ / "fails.h5").string()}, dir_).status, 1);
    ASSERT_EQ(smasim({"hysteresis", "--no-plots", "-o", (dir_ / "hyst").string()}, dir_).status, 0);
    if (!python_ok_) return;
    overlay_ = dir_ / "overlay";
    overlay_outcome_ = smasim({"plot", (dir_ / "mi.h5").string(), (dir_ / "loop.h5").string(),
                               (dir_ / "fails.h5").string(), "-o", overlay_.string(), "--report",
                               (dir_ / "overlay.tsv").string()}, dir_);
    overlay_report_ = read_report(dir_ / "overlay.tsv");
  }
  static void TearDownTestSuite() {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  void SetUp() override {
    if (!python_ok_) GTEST_SKIP() << "/usr/bin/python3 with matplotlib and h5py is not available";
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    out_ = dir_ / info->name();
    fs::create_directories(out_);
  }

  static inline fs::path dir_, overlay_;
  static inline bool python_ok_ = false;
  static inline Outcome overlay_outcome_;
  static inline std::vector<ReportLine> overlay_report_;
  fs::path out_;
};

constexpr const char* kBase = "mi+loop+fails";

TEST_F(PlotCommand, SeveralFilesGiveEveryRunFigureOverlaidOneLinePerRun) {
  ASSERT_EQ(overlay_outcome_.status, 0) << overlay_outcome_.err;
  std::set<std::string> expected;
  for (const char* f : {"_time.png", "_loop.png", "_point_time.png", "_point_loop.png", "_closed_loop.png",
                        "_limit_cycle.png"})
    expected.insert(kBase + std::string(f));
  EXPECT_EQ(names(overlay_), expected);
  EXPECT_TRUE(contains(overlay_outcome_.out, "figures: " + (overlay_ / (kBase + std::string("_time.png"))).string()))
      << overlay_outcome_.out;
  for (const std::string& f : expected) EXPECT_TRUE(is_png(overlay_ / f)) << f;
  // Legend: <file stem>:<run path>; each run in the figures of its kind only.
  std::map<std::string, std::set<std::string>> figures_of;
  for (const ReportLine& l : overlay_report_)
    if (!l.label.empty()) figures_of[l.label].insert(l.figure);
  const std::set<std::string> point{kBase + std::string("_point_time.png"), kBase + std::string("_point_loop.png")};
  EXPECT_EQ(figures_of["mi:minor_isobaric/modified"], point);
  EXPECT_EQ(figures_of["mi:minor_isobaric/original"], point);
  for (const char* run : {"loop:step_tdc/modified", "fails:step_tdc/modified"}) {
    EXPECT_EQ(figures_of[run], (std::set<std::string>{kBase + std::string("_time.png"), kBase + std::string("_loop.png"),
                                                      kBase + std::string("_limit_cycle.png")})) << run;
    EXPECT_EQ(figures_of[run + std::string(" measured")],
              (std::set<std::string>{kBase + std::string("_closed_loop.png")})) << run;
  }
}

TEST_F(PlotCommand, MaterialPointFiguresPlotTheRunsData) {
  const std::vector<ReportLine>& report = overlay_report_;
  const std::string time_figure = kBase + std::string("_point_time.png");
  const std::string loop_figure = kBase + std::string("_point_loop.png");
  for (const char* variant : {"modified", "original"}) {
    const std::string path = std::string("minor_isobaric/") + variant;
    const std::string label = "mi:" + path;
    const io::RunRecord run = io::read_run(dir_ / "mi.h5", path);
    const auto xi_t = find(report, time_figure, label, "martensite");
    ASSERT_EQ(xi_t.size(), 1u) << path;
    expect_line_is(xi_t[0], run, "t", "xi");
    const auto strain_t = find(report, time_figure, label, "strain");
    ASSERT_EQ(strain_t.size(), 1u);
    expect_line_is(strain_t[0], run, "t", "strain", 100.0);
    const auto sigma_t = find(report, time_figure, label, "stress");
    ASSERT_EQ(sigma_t.size(), 1u);
    expect_line_is(sigma_t[0], run, "t", "sigma");
    const auto xi_T = find(report, loop_figure, label, "martensite");
    ASSERT_EQ(xi_T.size(), 1u);
    expect_line_is(xi_T[0], run, "T", "xi");
  }
  // The original kinetics' ξ jumps (MODEL.md §6) are drawn as bars from ξ
  // before to ξ after at the change's time; the modified has none.
  const io::RunRecord original = io::read_run(dir_ / "mi.h5", "minor_isobaric/original");
  std::size_t jumps = 0;
  for (const io::EventRow& e : original.events) {
    if (std::abs(e.xi_after - e.xi_before) <= 1e-9) continue;
    ++jumps;
    bool drawn = false;
    for (const ReportLine& l : report)
      drawn |= l.figure == time_figure && l.points == 2 && l.x0 == e.t && l.x1 == e.t &&
               l.y0 == e.xi_before && l.y1 == e.xi_after;
    EXPECT_TRUE(drawn) << "jump at t = " << e.t;
  }
  EXPECT_GE(jumps, 1u);
}

TEST_F(PlotCommand, ClosedLoopFiguresPlotTheSamplesAndTheLast20Seconds) {
  const std::vector<ReportLine>& report = overlay_report_;
  const io::RunRecord run = io::read_run(dir_ / "loop.h5", "step_tdc/modified");
  const std::string closed = kBase + std::string("_closed_loop.png");
  const auto measured = find(report, closed, "loop:step_tdc/modified measured", "angle");
  ASSERT_EQ(measured.size(), 1u);
  expect_line_is(measured[0], run, "t_sample", "measured");
  const auto reference = find(report, closed, "loop:step_tdc/modified reference", "angle");
  ASSERT_EQ(reference.size(), 1u);
  expect_line_is(reference[0], run, "t_sample", "reference");
  const auto voltage = find(report, kBase + std::string("_time.png"), "loop:step_tdc/modified", "voltage");
  ASSERT_EQ(voltage.size(), 1u);
  expect_line_is(voltage[0], run, "t", "V");
  const auto angle_T = find(report, kBase + std::string("_loop.png"), "loop:step_tdc/modified", "angle");
  ASSERT_EQ(angle_T.size(), 1u);
  expect_line_is(angle_T[0], run, "T", "theta_deg");
  // The limit cycle: the last 20 s of the error on the true angle.
  const std::vector<double>& ts = channel(run, "t_sample");
  const std::vector<double>& theta = channel(run, "theta_sample_deg");
  const std::vector<double>& ref = channel(run, "reference");
  std::size_t first = 0;
  while (ts[first] < ts.back() - 20.0) ++first;
  const auto cycle = find(report, kBase + std::string("_limit_cycle.png"), "loop:step_tdc/modified",
                          "error on the true angle");
  ASSERT_EQ(cycle.size(), 1u);
  EXPECT_EQ(cycle[0].points, ts.size() - first);
  EXPECT_EQ(cycle[0].x0, ts[first]);
  EXPECT_EQ(cycle[0].x1, ts.back());
  EXPECT_DOUBLE_EQ(cycle[0].y0, ref[first] - theta[first]);
  EXPECT_DOUBLE_EQ(cycle[0].y1, ref.back() - theta.back());
}

TEST_F(PlotCommand, FailedRunIsPlottedAsFarAsComputedAndSaysWhereItStopped) {
  const io::RunRecord run = io::read_run(dir_ / "fails.h5", "step_tdc/modified");
  ASSERT_TRUE(run.failed);
  const double stop = channel(run, "t").back();
  ASSERT_LT(stop, 25.0);
  const std::string& out = overlay_outcome_.err;
  EXPECT_TRUE(contains(out, "fails.h5:step_tdc/modified: failed, plotted as far as computed")) << out;
  std::ostringstream where;
  where.precision(9);
  where << "stopped at t = " << stop << " s";
  EXPECT_TRUE(contains(out, where.str())) << out << " expected " << where.str();
  EXPECT_TRUE(contains(out, run.failure_message)) << out;
  EXPECT_FALSE(contains(out, "loop.h5:step_tdc/modified: failed")) << out;
  const auto theta = find(overlay_report_, kBase + std::string("_time.png"), "fails:step_tdc/modified", "angle");
  ASSERT_EQ(theta.size(), 1u);
  expect_line_is(theta[0], run, "t", "theta_deg");
}

TEST_F(PlotCommand, StudyFileRedrawsTheStudysOwnFigures) {
  const fs::path file = dir_ / "hyst" / "hysteresis.h5";
  const Outcome o = smasim({"plot", file.string(), "-o", out_.string(), "--report", (out_ / "r.tsv").string()}, dir_);
  ASSERT_EQ(o.status, 0) << o.err;
  EXPECT_EQ(names(out_),
            (std::set<std::string>{"major_loop.png", "minor_loops.png", "kinetics_comparison.png", "r.tsv"}));
  EXPECT_TRUE(is_png(out_ / "major_loop.png"));
  EXPECT_TRUE(is_png(out_ / "minor_loops.png"));
  const std::vector<ReportLine> report = read_report(out_ / "r.tsv");
  const auto major = find(report, "major_loop.png", "modified Liang model (IDA)", "angle");
  ASSERT_EQ(major.size(), 1u);
  expect_line_is(major[0], io::read_run(file, "major_loop/modified"), "T", "theta_deg");
  const auto minor = find(report, "minor_loops.png", "original Liang", "martensite");
  ASSERT_EQ(minor.size(), 2u);  // the material point and the actuator
  expect_line_is(minor[0], io::read_run(file, "minor_isobaric/original"), "T", "xi");
  expect_line_is(minor[1], io::read_run(file, "minor_actuator/original"), "T", "xi");
  // The comparison page draws every law the file holds, each from its own
  // group: Tanaka's continuous law on the major loop and both minor loops.
  EXPECT_TRUE(is_png(out_ / "kinetics_comparison.png"));
  const auto tanaka_major = find(report, "kinetics_comparison.png", "Tanaka continuous", "angle");
  ASSERT_EQ(tanaka_major.size(), 1u);
  expect_line_is(tanaka_major[0], io::read_run(file, "major_loop/tanaka"), "T", "theta_deg");
  const auto tanaka_minor = find(report, "kinetics_comparison.png", "Tanaka original", "martensite");
  ASSERT_EQ(tanaka_minor.size(), 2u);
  expect_line_is(tanaka_minor[0], io::read_run(file, "minor_isobaric/tanaka_original"), "T", "xi");
  expect_line_is(tanaka_minor[1], io::read_run(file, "minor_actuator/tanaka_original"), "T", "xi");
}

TEST_F(PlotCommand, PaperCompareAndFitFilesRedrawTheirStudysFigures) {
  // The study commands draw through plot_file.py on their own file, so
  // `smasim plot FILE` re-draws a study's figures under its names; here from
  // files written with --no-plots. Every figure must plot data (report lines
  // with points), and a re-drawn step response must be the run's own angle.
  const fs::path paper_dir = out_ / "paper";
  ASSERT_EQ(smasim({"paper", "--no-plots", "-o", paper_dir.string()}, dir_).status, 0);
  const fs::path synthetic = kSource / "data/measured/synthetic_isobaric/dataset.toml";
  const fs::path compared = out_ / "cmp.h5";
  ASSERT_EQ(smasim({"compare", synthetic.string(), "--no-plots", "-o", compared.string()}, dir_).status, 0);
  // One iteration is enough for a fit file (it is written, marked not converged).
  std::string spec = read(kSource / "data/fit/default.toml");
  const std::string key = "max_iterations = 200";
  ASSERT_NE(spec.find(key), std::string::npos);
  spec.replace(spec.find(key), key.size(), "max_iterations = 1");
  std::ofstream(out_ / "fit.toml") << spec;
  const fs::path fitted = out_ / "fit.h5";
  (void)smasim({"fit", synthetic.string(), "--fit", (out_ / "fit.toml").string(), "-o", fitted.string(),
                "--params-out", (out_ / "fitted.toml").string(), "--no-plots"},
               dir_);
  ASSERT_TRUE(fs::exists(fitted));

  const std::vector<std::pair<fs::path, std::set<std::string>>> cases = {
      {paper_dir / "paper.h5",
       {"major_loop.png", "minor_loops.png", "kinetics_comparison.png", "step_responses.png", "phase_plots.png",
        "limit_cycles.png"}},
      {compared, {"cmp_overlay.png", "cmp_residuals.png"}},
      {fitted, {"fit_overlay.png", "fit_residuals.png"}}};
  for (const auto& [file, figures] : cases) {
    const fs::path figures_dir = out_ / ("figures_" + file.stem().string());
    const fs::path report_path = out_ / (file.stem().string() + ".tsv");
    const Outcome o = smasim({"plot", file.string(), "-o", figures_dir.string(), "--report", report_path.string()}, dir_);
    ASSERT_EQ(o.status, 0) << file << ": " << o.err;
    EXPECT_EQ(names(figures_dir), figures) << file;
    const std::vector<ReportLine> report = read_report(report_path);
    for (const std::string& figure : figures) {
      EXPECT_TRUE(is_png(figures_dir / figure)) << figure;
      std::size_t points = 0;
      for (const ReportLine& l : report)
        if (l.figure == figure) points += l.points;
      EXPECT_GT(points, 10u) << figure << " plots no data";
    }
  }
  // TDC's step response is its run's measured angle at the samples, all of it.
  const auto tdc = find(read_report(out_ / "paper.tsv"), "step_responses.png", "TDC", "measured angle");
  ASSERT_EQ(tdc.size(), 1u);
  expect_line_is(tdc[0], io::read_run(paper_dir / "paper.h5", "tdc"), "t_sample", "measured");
}

TEST_F(PlotCommand, RunsSelectsByPatternAndPdfAndSvgAreWrittenAtomically) {
  for (const std::string format : {"pdf", "svg"}) {
    const Outcome o = smasim({"plot", (dir_ / "mi.h5").string(), "-o", out_.string(), "--runs", "*/original",
                              "--format", format, "--report", (out_ / (format + ".tsv")).string()}, dir_);
    ASSERT_EQ(o.status, 0) << o.err;
    const std::string text = read(out_ / ("mi_point_time." + format));
    EXPECT_TRUE(format == "pdf" ? text.rfind("%PDF", 0) == 0 : contains(text, "<svg")) << format;
    std::set<std::string> labels;
    for (const ReportLine& l : read_report(out_ / (format + ".tsv")))
      if (!l.label.empty()) labels.insert(l.label);
    EXPECT_EQ(labels, (std::set<std::string>{"minor_isobaric/original"}));
  }
  // Only the figures: no temporaries (safe_save's .partial names) are left.
  EXPECT_EQ(names(out_), (std::set<std::string>{"mi_point_loop.pdf", "mi_point_loop.svg", "mi_point_time.pdf",
                                                "mi_point_time.svg", "pdf.tsv", "svg.tsv"}));
  const Outcome none = smasim({"plot", (dir_ / "mi.h5").string(), "-o", out_.string(), "--runs", "nothing*"}, dir_);
  EXPECT_EQ(none.status, 2);
  EXPECT_TRUE(contains(none.err, "no run group matches --runs 'nothing*'")) << none.err;
  EXPECT_TRUE(contains(none.err, "minor_isobaric/modified")) << none.err;
}

TEST_F(PlotCommand, ForeignHdf5AndNonHdf5FilesAreRefusedWithNothingWritten) {
  const fs::path foreign = out_ / "foreign.h5";
  const hid_t file = H5Fcreate(foreign.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  const hsize_t n = 3;
  const double values[3] = {1, 2, 3};
  const hid_t space = H5Screate_simple(1, &n, nullptr);
  const hid_t group = H5Gcreate2(file, "run", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  const hid_t set = H5Dcreate2(group, "t", H5T_IEEE_F64LE, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  H5Dwrite(set, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values);
  H5Dclose(set);
  H5Gclose(group);
  H5Sclose(space);
  H5Fclose(file);
  std::ofstream(out_ / "notes.h5") << "not HDF5\n";
  const Outcome f = smasim({"plot", foreign.string(), "-o", out_.string()}, dir_);
  EXPECT_EQ(f.status, 2);
  EXPECT_TRUE(contains(f.err, foreign.string() + ": an HDF5 file not written by smasim")) << f.err;
  const Outcome t = smasim({"plot", (out_ / "notes.h5").string(), "-o", out_.string()}, dir_);
  EXPECT_EQ(t.status, 2);
  EXPECT_TRUE(contains(t.err, "notes.h5: not an HDF5 file")) << t.err;
  // A good file beside a bad one: still nothing is drawn.
  const Outcome mixed = smasim({"plot", (dir_ / "mi.h5").string(), foreign.string(), "-o", out_.string()}, dir_);
  EXPECT_EQ(mixed.status, 2);
  const Outcome missing = smasim({"plot", (out_ / "absent.h5").string()}, dir_);
  EXPECT_EQ(missing.status, 2);
  EXPECT_TRUE(contains(missing.err, "absent.h5: no such file")) << missing.err;
  EXPECT_EQ(names(out_), (std::set<std::string>{"foreign.h5", "notes.h5"}));
}

TEST_F(PlotCommand, AFigureNeverReplacesAnInput) {
  // The figure's name is a symbolic link to the input, and then a hard link.
  fs::copy_file(dir_ / "mi.h5", out_ / "in.h5");
  const std::string before = read(out_ / "in.h5");
  fs::create_symlink("in.h5", out_ / "in_point_time.png");
  Outcome o = smasim({"plot", (out_ / "in.h5").string()}, dir_);
  EXPECT_EQ(o.status, 2) << o.err;
  fs::remove(out_ / "in_point_time.png");
  fs::create_hard_link(out_ / "in.h5", out_ / "in_point_loop.png");
  o = smasim({"plot", (out_ / "in.h5").string()}, dir_);
  EXPECT_EQ(o.status, 2) << o.err;
  EXPECT_TRUE(contains(o.err, "in.h5")) << o.err;
  EXPECT_EQ(read(out_ / "in.h5"), before);
  EXPECT_EQ(names(out_), (std::set<std::string>{"in.h5", "in_point_loop.png"}));
}

TEST_F(PlotCommand, ActuatorCompareFileIsDrawnInMillimetresAgainstTime) {
  // An actuator dataset's compare file (the linear PWM rig: displacement in
  // m) gets its own overlay and residual figures, the output in mm against
  // time: the measured line is the file's output_measured × 1e3, all of it.
  SMASIM_REQUIRE_SHARED_DATA(shared, "actuator-linear-pwm", "SensorInput_Step01.mat");
  const fs::path compared = out_ / "pwm.h5";
  ASSERT_EQ(smasim({"compare", (kSource / "data/measured/actuator_linear_pwm/dataset.toml").string(), "--params",
                    (kSource / "data/params/linear_pwm.toml").string(), "--no-plots", "-o", compared.string()},
                   dir_)
                .status,
            0);
  const fs::path figures_dir = out_ / "figures_pwm";
  const fs::path report_path = out_ / "pwm.tsv";
  const Outcome o = smasim({"plot", compared.string(), "-o", figures_dir.string(), "--report", report_path.string()}, dir_);
  ASSERT_EQ(o.status, 0) << o.err;
  EXPECT_EQ(names(figures_dir), (std::set<std::string>{"pwm_overlay.png", "pwm_residuals.png"}));
  const std::vector<ReportLine> report = read_report(report_path);
  for (const char* test : {"Step01", "Step02", "Ramp01"}) {
    SCOPED_TRACE(test);
    const io::RunRecord run = io::read_run(compared, std::string("tests/") + test);
    const auto measured = find(report, "pwm_overlay.png", "measured", "output [mm]");
    ASSERT_EQ(measured.size(), 3u);
    bool drawn = false;
    for (const ReportLine& l : measured)
      if (l.points == channel(run, "t").size() &&
          std::abs(l.y1 - 1e3 * channel(run, "output_measured").back()) <= 1e-9 &&
          std::abs(l.x1 - channel(run, "t").back()) <= 1e-9) {
        expect_line_is(l, run, "t", "output_measured", 1e3);
        drawn = true;
      }
    EXPECT_TRUE(drawn) << "no overlay line is this test's measured output in mm";
  }
  std::size_t residual_points = 0;
  for (const ReportLine& l : report)
    if (l.figure == "pwm_residuals.png") residual_points += l.points;
  EXPECT_GT(residual_points, 1000u);
}

}  // namespace
