// The progress line (simulation/progress.h) around work that fails: the
// terminal line must end with its newline whether the work finished or
// threw out of simulation::parallel_for (issue 13 §5).

#include <gtest/gtest.h>

#include <algorithm>
#include <sstream>
#include <stdexcept>
#include <string>

#include "simulation/parallel_for.h"
#include "simulation/progress.h"

using namespace smasim;

namespace {

std::size_t count(const std::string& text, char c) { return static_cast<std::size_t>(std::count(text.begin(), text.end(), c)); }

TEST(ProgressLine, WorkThatThrowsOutOfAPoolStillEndsTheLine) {
  for (const unsigned threads : {1u, 2u}) {
    SCOPED_TRACE(threads);
    std::ostringstream terminal;
    try {
      simulation::ProgressLine progress(terminal, "work", 8);
      simulation::parallel_for(8, threads, [&](std::size_t k) {
        if (k == 3) throw std::runtime_error("case 3 failed");
        progress.advance();
      });
      progress.done();
      ADD_FAILURE() << "the exception did not come out of parallel_for";
    } catch (const std::runtime_error& e) {
      EXPECT_STREQ(e.what(), "case 3 failed");
    }
    const std::string text = terminal.str();
    ASSERT_FALSE(text.empty());
    EXPECT_EQ(text.front(), '\r');
    EXPECT_EQ(text.back(), '\n') << text;  // what the error message will follow
    EXPECT_EQ(count(text, '\n'), 1u) << text;
    // The last line drawn is the state at the failure: fewer than 8 done.
    const std::string last = text.substr(text.rfind('\r') + 1);
    EXPECT_EQ(last.rfind("work: ", 0), 0u) << last;
    EXPECT_EQ(last.find("work: 8/8"), std::string::npos) << last;
    EXPECT_EQ(last.find("left"), std::string::npos) << "a final line has no estimate: " << last;
  }
}

TEST(ProgressLine, DoneAndThenTheDestructorEndTheLineOnce) {
  std::ostringstream terminal;
  {
    simulation::ProgressLine progress(terminal, "work", 2);
    progress.advance();
    progress.advance(true);
    progress.done();
  }
  const std::string text = terminal.str();
  EXPECT_EQ(count(text, '\n'), 1u) << text;
  const std::string last = text.substr(text.rfind('\r') + 1);
  EXPECT_EQ(last.rfind("work: 2/2 (100.0 %), 1 failed, ", 0), 0u) << last;
}

}  // namespace
