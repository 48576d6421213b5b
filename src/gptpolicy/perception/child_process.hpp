// A program run as a child process (posix_spawnp, arguments as a vector, no shell) with its
// output read through pipes in bounded memory, a time limit and the operator interrupt: a
// decoder that hangs or floods its output is killed, never waited on for ever.
#pragma once

#include <spawn.h>
#include <sys/types.h>

#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "gptpolicy/bounded_read.hpp"

namespace gptpolicy::perception {

//! posix_spawnp of args (no shell) with the given file actions, in a process group of its own
//! (a Ctrl+C at the terminal reaches gptpolicy, which decides what the child does) and with
//! SIGPIPE and SIGINT at their defaults and no signal blocked. 0 or the errno of the failure.
int spawn_in_own_group(const std::vector<std::string>& args,
                       const posix_spawn_file_actions_t* actions, pid_t* pid);

//! A running child: stdin from /dev/null, stdout a pipe read by the caller, stderr drained by a
//! thread that keeps its first stderr_limit bytes. A watchdog kills the child's process group
//! at the deadline or on an interrupt, which ends every pending read with end-of-file.
class ChildProcess {
 public:
  ChildProcess(const std::vector<std::string>& args, double timeout_s,
               std::size_t stderr_limit = std::size_t{64} << 10);
  ~ChildProcess();  //!< kills and reaps a child still running
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  bool started() const { return pid_ > 0; }
  const std::string& start_error() const { return start_error_; }

  //! read_bounded on the child's stdout: to its end or until more than limit bytes arrived.
  BoundedRead read_stdout(std::size_t limit);
  //! Exactly n bytes of stdout, or fewer at its end (n > 0).
  BoundedRead read_stdout_exact(std::size_t n);

  struct Exit {
    int code = -1;  //!< exit status; -1 when killed by a signal or never started
    bool timed_out = false;
    bool interrupted = false;
    std::string stderr_text;        //!< the first stderr_limit bytes
    bool stderr_truncated = false;  //!< more was written (and discarded)
  };
  //! Closes stdout (a child still writing gets SIGPIPE), waits for the exit and the stderr
  //! thread. Call once.
  Exit finish();
  //! Ends the child now (SIGKILL to its process group); finish() still reaps it.
  void kill();

 private:
  pid_t pid_ = -1;
  int stdout_fd_ = -1;
  int stderr_fd_ = -1;
  std::string start_error_;
  std::size_t stderr_limit_;
  std::string stderr_text_;
  bool stderr_truncated_ = false;
  std::mutex mutex_;  //!< held by whoever kills, so a kill never reaches a reaped pid
  std::condition_variable wake_;
  std::atomic<bool> exited_{false};  //!< set before the child is reaped: the watchdog stops
  std::atomic<bool> timed_out_{false};
  std::atomic<bool> interrupted_{false};
  std::thread stderr_thread_;
  std::thread watchdog_;
  bool finished_ = false;
};

//! The result of a child run to its end with its whole stdout kept (at most stdout_limit + 1).
struct ProgramRun {
  bool started = false;
  std::string start_error;
  BoundedRead out;
  ChildProcess::Exit exit;
};

ProgramRun run_program(const std::vector<std::string>& args, std::size_t stdout_limit,
                       double timeout_s, std::size_t stderr_limit = std::size_t{64} << 10);

}  // namespace gptpolicy::perception
