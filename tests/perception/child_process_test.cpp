// Child programs: output kept in bounded memory, a deadline, the interrupt, a missing program.
#include "gptpolicy/perception/child_process.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "gptpolicy/interrupt.hpp"

namespace gptpolicy::perception {
namespace {

TEST(ChildProcess, ReturnsStdoutStderrAndTheExitCode) {
  const auto run = run_program({"sh", "-c", "printf out; printf err >&2; exit 3"}, 100, 30.0);
  ASSERT_TRUE(run.started) << run.start_error;
  EXPECT_EQ(run.out.bytes, "out");
  EXPECT_FALSE(run.out.too_large);
  EXPECT_EQ(run.exit.stderr_text, "err");
  EXPECT_EQ(run.exit.code, 3);
  EXPECT_FALSE(run.exit.timed_out);
}

TEST(ChildProcess, PassesArgumentsWithoutAShell) {
  const auto run = run_program({"printf", "%s|", "a b", "$HOME", "*"}, 100, 30.0);
  EXPECT_EQ(run.out.bytes, "a b|$HOME|*|");
}

TEST(ChildProcess, StopsReadingAnEndlessStdoutAtItsLimit) {
  const auto run = run_program({"yes"}, 10000, 60.0);
  EXPECT_TRUE(run.out.too_large);
  EXPECT_LE(run.out.bytes.size(), 10001u);
  EXPECT_EQ(run.exit.code, -1);  // killed
}

TEST(ChildProcess, KeepsTheStartOfAFloodOfMessagesAndDrainsTheRest) {
  // 2 MB on stderr while stdout waits: a child blocked on a full stderr pipe would hang here.
  const auto run = run_program(
      {"sh", "-c", "head -c 2000000 /dev/zero | tr '\\0' x >&2; echo done"}, 100, 60.0, 1000);
  EXPECT_EQ(run.out.bytes, "done\n");
  EXPECT_EQ(run.exit.stderr_text.size(), 1000u);
  EXPECT_TRUE(run.exit.stderr_truncated);
  EXPECT_EQ(run.exit.code, 0);
}

TEST(ChildProcess, KillsAChildThatOutlivesItsDeadline) {
  const auto run = run_program({"sleep", "30"}, 100, 0.2);
  EXPECT_TRUE(run.exit.timed_out);
  EXPECT_EQ(run.exit.code, -1);
}

TEST(ChildProcess, KillsAChildThatHoldsStdoutOpenSilently) {
  // Reads wait on the pipe, not on the clock: the deadline must end them too.
  ChildProcess child({"sleep", "30"}, 0.2);
  ASSERT_TRUE(child.started());
  const auto r = child.read_stdout_exact(10);
  EXPECT_TRUE(r.bytes.empty());
  EXPECT_TRUE(child.finish().timed_out);
}

TEST(ChildProcess, EndsTheChildOnAnInterrupt) {
  interrupt::prepare();
  interrupt::clear();
  std::thread press([] {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    interrupt::request();
  });
  const auto run = run_program({"sleep", "30"}, 100, 60.0);
  press.join();
  interrupt::clear();
  EXPECT_TRUE(run.exit.interrupted || run.out.interrupted);
  EXPECT_FALSE(run.exit.timed_out);
}

TEST(ChildProcess, ReportsAProgramThatDoesNotExist) {
  const auto run = run_program({"gptpolicy-no-such-program"}, 100, 5.0);
  EXPECT_FALSE(run.started);
  EXPECT_NE(run.start_error.find("gptpolicy-no-such-program"), std::string::npos);
}

TEST(ChildProcess, ReadsExactlyTheBytesAskedFor) {
  ChildProcess child({"printf", "abcdefgh"}, 30.0);
  EXPECT_EQ(child.read_stdout_exact(3).bytes, "abc");
  EXPECT_EQ(child.read_stdout_exact(3).bytes, "def");
  EXPECT_EQ(child.read_stdout_exact(3).bytes, "gh");
  EXPECT_EQ(child.finish().code, 0);
}

}  // namespace
}  // namespace gptpolicy::perception
