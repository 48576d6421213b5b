#include "gptpolicy/perception/child_process.hpp"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>

#include "gptpolicy/interrupt.hpp"

extern char** environ;

namespace gptpolicy::perception {
namespace {

void close_fd(int& fd) {
  if (fd >= 0) ::close(fd);
  fd = -1;
}

}  // namespace

int spawn_in_own_group(const std::vector<std::string>& args,
                       const posix_spawn_file_actions_t* actions, pid_t* pid) {
  if (args.empty()) return EINVAL;
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  posix_spawnattr_setpgroup(&attr, 0);
  sigset_t none, defaults;
  sigemptyset(&none);
  sigemptyset(&defaults);
  sigaddset(&defaults, SIGPIPE);
  sigaddset(&defaults, SIGINT);
  posix_spawnattr_setsigmask(&attr, &none);
  posix_spawnattr_setsigdefault(&attr, &defaults);
  posix_spawnattr_setflags(&attr,
                           POSIX_SPAWN_SETPGROUP | POSIX_SPAWN_SETSIGMASK | POSIX_SPAWN_SETSIGDEF);
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  const int rc = posix_spawnp(pid, argv[0], actions, &attr, argv.data(), environ);
  posix_spawnattr_destroy(&attr);
  return rc;
}

ChildProcess::ChildProcess(const std::vector<std::string>& args, double timeout_s,
                           std::size_t stderr_limit)
    : stderr_limit_(stderr_limit) {
  if (args.empty()) {
    start_error_ = "no program given";
    return;
  }
  int out[2] = {-1, -1}, err[2] = {-1, -1};
  if (::pipe2(out, O_CLOEXEC) != 0 || ::pipe2(err, O_CLOEXEC) != 0) {
    start_error_ = std::string("cannot make a pipe: ") + std::strerror(errno);
    close_fd(out[0]);
    close_fd(out[1]);
    return;
  }
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_adddup2(&actions, out[1], 1);
  posix_spawn_file_actions_adddup2(&actions, err[1], 2);
  // Its own process group: a Ctrl+C at the terminal reaches us, and we end the child.
  pid_t pid = -1;
  const int rc = spawn_in_own_group(args, &actions, &pid);
  posix_spawn_file_actions_destroy(&actions);
  close_fd(out[1]);
  close_fd(err[1]);
  if (rc != 0) {
    start_error_ = "cannot start " + args[0] + ": " + std::strerror(rc);
    close_fd(out[0]);
    close_fd(err[0]);
    return;
  }
  pid_ = pid;
  stdout_fd_ = out[0];
  stderr_fd_ = err[0];
  stderr_thread_ = std::thread([this] {
    constexpr std::size_t chunk = std::size_t{64} << 10;
    for (;;) {
      const BoundedRead r = read_bounded(stderr_fd_, chunk);
      const std::size_t room = stderr_limit_ - std::min(stderr_limit_, stderr_text_.size());
      stderr_text_.append(r.bytes, 0, std::min(room, r.bytes.size()));
      if (r.bytes.size() > room) stderr_truncated_ = true;
      // Not too_large: the pipe reached its end (or failed); otherwise keep draining.
      if (!r.too_large || r.interrupted || r.error != 0) break;
    }
  });
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                            std::chrono::duration<double>(std::max(0.0, timeout_s)));
  watchdog_ = std::thread([this, deadline] {
    std::unique_lock lock(mutex_);
    while (!exited_.load()) {
      if (interrupt::requested()) {
        interrupted_ = true;
        ::kill(-pid_, SIGKILL);
        return;
      }
      if (std::chrono::steady_clock::now() >= deadline) {
        timed_out_ = true;
        ::kill(-pid_, SIGKILL);
        return;
      }
      wake_.wait_for(lock, std::chrono::milliseconds(20));
    }
  });
}

ChildProcess::~ChildProcess() {
  if (started() && !finished_) {
    kill();
    finish();
  }
  close_fd(stdout_fd_);
  close_fd(stderr_fd_);
}

BoundedRead ChildProcess::read_stdout(std::size_t limit) {
  if (stdout_fd_ < 0) return {};
  return read_bounded(stdout_fd_, limit);
}

BoundedRead ChildProcess::read_stdout_exact(std::size_t n) {
  // read_bounded stops once it holds more than its limit: with n - 1 that is exactly n bytes.
  return read_stdout(n > 0 ? n - 1 : 0);
}

void ChildProcess::kill() {
  if (!started() || finished_) return;
  std::lock_guard lock(mutex_);
  if (!exited_.load()) ::kill(-pid_, SIGKILL);
}

ChildProcess::Exit ChildProcess::finish() {
  Exit e;
  if (!started() || finished_) return e;
  finished_ = true;
  close_fd(stdout_fd_);
  // Wait for the exit without reaping, so the pid stays ours while the watchdog may kill it.
  siginfo_t info{};
  while (::waitid(P_PID, static_cast<id_t>(pid_), &info, WEXITED | WNOWAIT) != 0 &&
         errno == EINTR) {
  }
  {
    std::lock_guard lock(mutex_);
    exited_ = true;
    wake_.notify_all();
  }
  if (watchdog_.joinable()) watchdog_.join();
  int status = 0;
  while (::waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
  }
  if (stderr_thread_.joinable()) stderr_thread_.join();
  close_fd(stderr_fd_);
  e.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  e.timed_out = timed_out_.load();
  e.interrupted = interrupted_.load();
  e.stderr_text = std::move(stderr_text_);
  e.stderr_truncated = stderr_truncated_;
  return e;
}

ProgramRun run_program(const std::vector<std::string>& args, std::size_t stdout_limit,
                       double timeout_s, std::size_t stderr_limit) {
  ProgramRun run;
  ChildProcess child(args, timeout_s, stderr_limit);
  run.started = child.started();
  run.start_error = child.start_error();
  if (!run.started) return run;
  run.out = child.read_stdout(stdout_limit);
  if (run.out.too_large || run.out.interrupted) child.kill();
  run.exit = child.finish();
  return run;
}

}  // namespace gptpolicy::perception
