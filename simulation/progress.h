#pragma once
/// A one-line progress display for long commands (issue 13 §5): done/total,
/// percent, elapsed time and an estimate of the time left, redrawn in
/// place (carriage return) at most ten times a second. The caller decides
/// whether to show one (on a terminal, not with -q: progress_on_terminal).
/// Thread-safe: the workers of a study may advance it.

#include <chrono>
#include <cstddef>
#include <mutex>
#include <ostream>
#include <string>

namespace smasim::simulation {

class ProgressLine {
 public:
  /// `already_done` of `total` were done before this process started (a
  /// resumed sweep): the estimate uses only the rate seen now.
  ProgressLine(std::ostream& out, std::string label, std::size_t total, std::size_t already_done = 0);
  /// Without done() (the work ended by an exception): the line as it
  /// stands, and the newline, so that the error printed next starts a
  /// line of its own instead of overwriting the progress.
  ~ProgressLine();
  ProgressLine(const ProgressLine&) = delete;
  ProgressLine& operator=(const ProgressLine&) = delete;
  /// `done` of total finished, `failed` of them failed.
  void update(std::size_t done, std::size_t failed);
  /// One more finished (and failed, when `failed`).
  void advance(bool failed = false);
  /// The final line, and a newline.
  void done();

 private:
  void draw(bool final);
  std::ostream& out_;
  std::string label_;
  std::size_t total_, start_done_, done_ = 0, failed_ = 0;
  std::chrono::steady_clock::time_point start_, last_draw_{};
  bool finished_ = false;
  std::mutex mutex_;
};

/// True when standard error is a terminal: where a progress line belongs
/// (piped or redirected output stays free of carriage returns).
bool progress_on_terminal();

}  // namespace smasim::simulation
