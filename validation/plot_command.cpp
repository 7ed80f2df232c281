#include "validation/plot_command.h"

#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <sstream>
#include <stdexcept>

#include "io/input_error.h"
#include "io/output_file.h"

namespace smasim::validation {

namespace {

namespace fs = std::filesystem;

constexpr const char* kPython = "/usr/bin/python3";

struct ChildResult {
  int exit_status = -1;  ///< the exit code, or -1 if killed or not started
  std::string standard_output;
};

/// Runs `argv` (no shell: file names are passed as they are), collecting its
/// standard output when `capture`; its standard error stays ours.
ChildResult run_child(const std::vector<std::string>& argv, bool capture) {
  int pipe_fds[2] = {-1, -1};
  if (capture && pipe(pipe_fds) != 0) throw std::runtime_error(std::string("pipe: ") + std::strerror(errno));
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error(std::string("fork: ") + std::strerror(errno));
  if (pid == 0) {
    if (capture) {
      dup2(pipe_fds[1], STDOUT_FILENO);
      close(pipe_fds[0]);
      close(pipe_fds[1]);
    }
    execv(args[0], args.data());
    _exit(127);
  }
  ChildResult result;
  if (capture) {
    close(pipe_fds[1]);
    char buffer[4096];
    ssize_t n = 0;
    while ((n = read(pipe_fds[0], buffer, sizeof buffer)) != 0) {
      if (n < 0 && errno == EINTR) continue;
      if (n < 0) break;
      result.standard_output.append(buffer, static_cast<std::size_t>(n));
    }
    close(pipe_fds[0]);
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (WIFEXITED(status)) result.exit_status = WEXITSTATUS(status);
  return result;
}

std::vector<std::string> script_arguments(const PlotOptions& o) {
  std::vector<std::string> argv{kPython, plot_script().string()};
  for (const fs::path& f : o.files) argv.push_back(f.string());
  if (!o.output_directory.empty()) argv.insert(argv.end(), {"-o", o.output_directory.string()});
  if (o.runs) argv.insert(argv.end(), {"--runs", *o.runs});
  argv.insert(argv.end(), {"--format", o.format});
  return argv;
}

}  // namespace

fs::path plot_script() {
  return fs::path(SMASIM_SOURCE_DIR) / "validation" / "plots" / "plot_file.py";
}

int run_plot_command(const PlotOptions& options, std::ostream& out, std::ostream& log) {
  if (options.files.empty()) throw io::InputError("smasim plot: no file given");
  std::vector<std::string> argv = script_arguments(options);
  std::vector<std::string> listing = argv;
  listing.push_back("--list-outputs");
  // One start of Python checks the inputs, lists the figures and that
  // matplotlib, h5py and numpy are there (its message says which is not).
  const ChildResult planned = run_child(listing, true);
  if (planned.exit_status == 2) return 2;  // the script said why (bad input)
  if (planned.exit_status == 127) {
    log << "smasim plot: cannot run " << kPython << " (scripts/setup.sh installs python3, "
        << "python3-matplotlib and python3-h5py)\n";
    return 1;
  }
  if (planned.exit_status != 0) {
    log << "smasim plot: " << plot_script().string() << " failed listing the figures (exit status "
        << planned.exit_status << ")\n";
    return 1;
  }
  std::vector<fs::path> outputs;
  std::istringstream lines(planned.standard_output);
  for (std::string line; std::getline(lines, line);)
    if (!line.empty()) outputs.emplace_back(line);
  if (!options.report.empty()) outputs.push_back(options.report);
  io::check_outputs(outputs, options.files, true);
  if (!options.report.empty()) argv.insert(argv.end(), {"--report", options.report.string()});
  out.flush();
  log.flush();
  const ChildResult drawn = run_child(argv, false);
  if (drawn.exit_status == 0) {
    out << "figures:";
    for (std::size_t i = 0; i + (options.report.empty() ? 0 : 1) < outputs.size(); ++i)
      out << " " << outputs[i].string();
    out << "\n";
    return 0;
  }
  if (drawn.exit_status == 2) return 2;
  log << "smasim plot: drawing failed (" << plot_script().string() << " exit status "
      << drawn.exit_status << ")\n";
  return 1;
}

}  // namespace smasim::validation
