#include "simulation/progress.h"

#include <unistd.h>

#include <cstdio>

namespace smasim::simulation {

namespace {
std::string seconds(double s) {
  char text[32];
  if (s < 120)
    std::snprintf(text, sizeof text, "%.1f s", s);
  else if (s < 7200)
    std::snprintf(text, sizeof text, "%d min %02d s", static_cast<int>(s / 60), static_cast<int>(s) % 60);
  else
    std::snprintf(text, sizeof text, "%.1f h", s / 3600);
  return text;
}
}  // namespace

ProgressLine::ProgressLine(std::ostream& out, std::string label, std::size_t total, std::size_t already_done)
    : out_(out), label_(std::move(label)), total_(total), start_done_(already_done), done_(already_done),
      start_(std::chrono::steady_clock::now()) {
  draw(false);
}

ProgressLine::~ProgressLine() {
  try {
    done();
  } catch (...) {
    // A stream that throws (exceptions() set) must not end the unwinding.
  }
}

void ProgressLine::update(std::size_t done, std::size_t failed) {
  std::lock_guard lock(mutex_);
  done_ = done;
  failed_ = failed;
  if (std::chrono::steady_clock::now() - last_draw_ >= std::chrono::milliseconds(100)) draw(false);
}

void ProgressLine::advance(bool failed) {
  std::lock_guard lock(mutex_);
  ++done_;
  failed_ += failed ? 1 : 0;
  if (std::chrono::steady_clock::now() - last_draw_ >= std::chrono::milliseconds(100)) draw(false);
}

void ProgressLine::done() {
  std::lock_guard lock(mutex_);
  if (finished_) return;
  draw(true);
  out_ << "\n" << std::flush;
  finished_ = true;
}

void ProgressLine::draw(bool final) {
  const auto now = std::chrono::steady_clock::now();
  last_draw_ = now;
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  const double percent = total_ ? 100.0 * static_cast<double>(done_) / static_cast<double>(total_) : 100.0;
  char head[128];
  std::snprintf(head, sizeof head, "%s: %zu/%zu (%.1f %%)", label_.c_str(), done_, total_, percent);
  std::string line = head;
  if (failed_) line += ", " + std::to_string(failed_) + " failed";
  line += ", " + seconds(elapsed) + " elapsed";
  const std::size_t now_done = done_ - start_done_;
  if (!final && now_done > 0 && done_ < total_)
    line += ", about " + seconds(elapsed / static_cast<double>(now_done) * static_cast<double>(total_ - done_)) +
            " left";
  // Pad over a longer previous line.
  out_ << "\r" << line << "   " << std::flush;
}

bool progress_on_terminal() { return ::isatty(STDERR_FILENO) != 0; }

}  // namespace smasim::simulation
