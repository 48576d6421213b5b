// Runs the real binary: `gptpolicy protocol validate` reads stdin and answers on stdout.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>

#include "support/run_binary.hpp"

namespace {

gptpolicy::testing::CommandResult run(const std::string& args, const std::string& input) {
  return gptpolicy::testing::run_binary(args, input);
}

// Heap cap for the child: a reader that buffers an endless stream dies instead of hanging.
constexpr rlim_t kChildDataLimit = rlim_t{512} << 20;

//! `gptpolicy protocol validate --max-bytes N` with stdin_fd as its standard input; stdout
//! captured. The child's heap is capped so that the test ends whatever the reader does.
gptpolicy::testing::CommandResult validate_from_fd(int stdin_fd, std::size_t max_bytes) {
  int out[2];
  if (::pipe(out) != 0) return {-1, ""};
  const std::string limit = std::to_string(max_bytes);
  const pid_t pid = ::fork();
  if (pid == 0) {
    const rlimit cap{kChildDataLimit, kChildDataLimit};
    ::setrlimit(RLIMIT_DATA, &cap);
    ::dup2(stdin_fd, STDIN_FILENO);
    ::dup2(out[1], STDOUT_FILENO);
    ::close(out[0]);
    ::close(out[1]);
    ::execl(GPTPOLICY_BINARY, GPTPOLICY_BINARY, "protocol", "validate", "--max-bytes",
            limit.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  ::close(out[1]);
  std::string text;
  char buf[4096];
  ssize_t n;
  while ((n = ::read(out[0], buf, sizeof buf)) > 0) text.append(buf, static_cast<size_t>(n));
  ::close(out[0]);
  int status = 0;
  ::waitpid(pid, &status, 0);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status), text};
}

//! Writes bytes (repeated `repeat` times; forever when repeat < 0) into a pipe the child reads;
//! stops at EPIPE, when the child has exited or closed stdin.
gptpolicy::testing::CommandResult validate_through_pipe(const std::string& chunk, long repeat,
                                                        std::size_t max_bytes,
                                                        std::size_t* written = nullptr) {
  std::signal(SIGPIPE, SIG_IGN);
  int in[2];
  if (::pipe(in) != 0) return {-1, ""};
  std::atomic<std::size_t> total{0};
  std::thread writer([&] {
    for (long i = 0; repeat < 0 || i < repeat; ++i) {
      std::size_t off = 0;
      while (off < chunk.size()) {
        const ssize_t n = ::write(in[1], chunk.data() + off, chunk.size() - off);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) {
          ::close(in[1]);
          return;
        }
        off += static_cast<std::size_t>(n);
        total += static_cast<std::size_t>(n);
      }
    }
    ::close(in[1]);
  });
  const auto r = validate_from_fd(in[0], max_bytes);
  ::close(in[0]);  // the child is gone: the writer's next write fails with EPIPE
  writer.join();
  if (written) *written = total;
  return r;
}

TEST(ProtocolValidate, PrintsTheNormalizedCallAndExitsZero) {
  const auto r =
      run("protocol validate",
          "```json\n{\"name\": \"move_to\", \"arguments\": {\"target\": {\"left\": null, "
          "\"right\": {\"pose_xyzrpy\": [0.3, 0, 0.2, 0, 0, 0]}}, \"note\": \"go\"}}\n```");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["name"], "move_to");
  EXPECT_EQ(j["arguments"]["target"]["right"]["pose_xyzquat"],
            nlohmann::json({0.3, 0, 0.2, 0, 0, 0, 1.0}));
  EXPECT_EQ(r.out.find('\n'), r.out.size() - 1) << "one JSON object on one line";
}

TEST(ProtocolValidate, PrintsErrorObjectAndExitsOne) {
  const auto r = run("protocol validate", "I think we should move.");
  EXPECT_EQ(r.exit_code, 1);
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["error"], "malformed_json");
  EXPECT_FALSE(j["message"].get<std::string>().empty());
}

TEST(ProtocolValidate, EmbodimentSelectsTheCatalog) {
  const std::string single_reply =
      R"({"name": "set_gripper", "arguments": {"gripper": 0.2, "note": "close"}})";
  EXPECT_EQ(run("protocol validate --embodiment single", single_reply).exit_code, 0);
  const auto r = run("protocol validate", single_reply);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(nlohmann::json::parse(r.out)["error"], "unexpected_field");
  EXPECT_EQ(run("protocol validate --embodiment tri", single_reply).exit_code, 2);
}

TEST(ProtocolValidate, OversizedInputIsTooLarge) {
  const auto r = run("protocol validate --max-bytes 100", std::string(5000, ' ') + "{}");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(nlohmann::json::parse(r.out)["error"], "too_large");
}

TEST(ProtocolValidate, TwoMebibyteDoneReplyThroughAPipeIsTooLarge) {
  const std::string reply = R"({"name":"done","arguments":{"summary":")" +
                            std::string(2 << 20, 'a') + R"(","hindsight":""}})";
  const auto r = validate_through_pipe(reply, 1, 1 << 20);
  ASSERT_EQ(r.exit_code, 1) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["error"], "too_large");
  EXPECT_NE(j["message"].get<std::string>().find("1048576"), std::string::npos) << j;
}

TEST(ProtocolValidate, EndlessStreamThroughAPipeIsRefusedAndTheReaderStops) {
  std::size_t written = 0;
  const auto r = validate_through_pipe(std::string(65536, 'a'), -1, 1 << 20, &written);
  ASSERT_EQ(r.exit_code, 1) << r.out;
  EXPECT_EQ(nlohmann::json::parse(r.out)["error"], "too_large");
  // The writer stopped because the reader went away, not because the heap cap killed it.
  EXPECT_GT(written, std::size_t{1} << 20);
  EXPECT_LT(written, kChildDataLimit);
}

// stdin is read with read(2), unbuffered: the shared file offset shows exactly what was consumed.
TEST(ProtocolValidate, StdinIsReadUnbufferedAndExactlyToTheLimitPlusOne) {
  const auto path = gptpolicy::testing::temp_file(
      "unbuffered", std::string(5000, ' ') + R"({"name": "done", "arguments": {}})");
  const int fd = ::open(path.c_str(), O_RDONLY);
  ASSERT_GE(fd, 0);
  const auto r = validate_from_fd(fd, 100);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(nlohmann::json::parse(r.out)["error"], "too_large");
  EXPECT_EQ(::lseek(fd, 0, SEEK_CUR), 101) << "read past limit + 1 bytes: buffered";
  ::close(fd);

  const std::string ok = R"({"name": "done", "arguments": {"summary": "s", "hindsight": ""}})";
  std::filesystem::remove(path);
  const auto small = gptpolicy::testing::temp_file("unbuffered", ok);
  const int fd2 = ::open(small.c_str(), O_RDONLY);
  ASSERT_GE(fd2, 0);
  EXPECT_EQ(validate_from_fd(fd2, 1 << 20).exit_code, 0);
  EXPECT_EQ(::lseek(fd2, 0, SEEK_CUR), static_cast<off_t>(ok.size()));
  ::close(fd2);
  std::filesystem::remove(small);
}

TEST(ProtocolCatalog, PrintsSevenToolsWithoutExtensionKeys) {
  const auto r = run("protocol catalog", "");
  ASSERT_EQ(r.exit_code, 0);
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j.size(), 7u);
  EXPECT_EQ(r.out.find("x-"), std::string::npos);
}

}  // namespace
