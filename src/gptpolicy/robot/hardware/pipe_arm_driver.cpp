#include "gptpolicy/robot/hardware/pipe_arm_driver.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <stdexcept>

#include "gptpolicy/perception/child_process.hpp"
#include <cstring>

namespace gptpolicy::robot::hardware {

PipeArmDriver::PipeArmDriver(std::vector<std::string> args, int dof, double timeout_s)
    : args_(std::move(args)), dof_(dof), timeout_s_(timeout_s) {
  if (args_.empty()) throw std::runtime_error("pipe driver: no command");
  // A sidecar that died is an error of its driver, never a signal that ends the server.
  ::signal(SIGPIPE, SIG_IGN);
  int to_child[2], from_child[2];
  if (::pipe2(to_child, O_CLOEXEC) != 0 || ::pipe2(from_child, O_CLOEXEC) != 0)
    throw std::runtime_error("pipe driver: cannot make pipes");
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, to_child[0], 0);
  posix_spawn_file_actions_adddup2(&actions, from_child[1], 1);
  const int err = perception::spawn_in_own_group(args_, &actions, &pid_);
  posix_spawn_file_actions_destroy(&actions);
  ::close(to_child[0]);
  ::close(from_child[1]);
  in_fd_ = to_child[1];
  out_fd_ = from_child[0];
  if (err != 0) {
    ::close(in_fd_);
    ::close(out_fd_);
    pid_ = -1;
    throw std::runtime_error("pipe driver: cannot start " + args_[0] + ": " + std::strerror(err));
  }
  try {
    read();  // the sidecar is up and the arm answers
  } catch (...) {
    shut_down();
    throw;
  }
}

PipeArmDriver::~PipeArmDriver() { shut_down(); }

void PipeArmDriver::shut_down() {
  if (in_fd_ >= 0) ::close(in_fd_);  // end of input: the sidecar holds and exits
  if (out_fd_ >= 0) ::close(out_fd_);
  in_fd_ = out_fd_ = -1;
  if (pid_ > 0) {
    // A second to exit on its own (the arm keeps its last command), then it is killed.
    for (int i = 0; i < 100; ++i) {
      if (::waitpid(pid_, nullptr, WNOHANG) == pid_) {
        pid_ = -1;
        return;
      }
      ::usleep(10000);
    }
    ::kill(-pid_, SIGKILL);
    ::waitpid(pid_, nullptr, 0);
    pid_ = -1;
  }
}

std::string PipeArmDriver::describe() const {
  std::string s = "pipe";
  for (const auto& a : args_) s += " " + a;
  return s;
}

std::string PipeArmDriver::exchange(const std::string& line) {
  // After a timeout a late answer would be taken for the next one's: the driver is done.
  if (failed_) throw std::runtime_error(describe() + ": failed earlier (" + failure_ + ")");
  try {
    return exchange_once(line);
  } catch (const std::runtime_error& e) {
    failed_ = true;
    failure_ = e.what();
    throw;
  }
}

std::string PipeArmDriver::exchange_once(const std::string& line) {
  const std::string out = line + "\n";
  if (::write(in_fd_, out.data(), out.size()) != static_cast<ssize_t>(out.size()))
    throw std::runtime_error(describe() + ": the sidecar does not take commands (exited?)");
  const auto deadline = steady_seconds() + timeout_s_;
  for (;;) {
    const auto nl = buffer_.find('\n');
    if (nl != std::string::npos) {
      std::string reply = buffer_.substr(0, nl);
      buffer_.erase(0, nl + 1);
      return reply;
    }
    if (buffer_.size() > 65536) throw std::runtime_error(describe() + ": a line longer than 64 KiB");
    const double left = deadline - steady_seconds();
    if (left <= 0.0)
      throw std::runtime_error(describe() + ": no answer within " + std::to_string(timeout_s_) + " s");
    pollfd p{out_fd_, POLLIN, 0};
    if (::poll(&p, 1, static_cast<int>(left * 1000) + 1) <= 0) continue;
    char buf[4096];
    const ssize_t n = ::read(out_fd_, buf, sizeof buf);
    if (n <= 0) throw std::runtime_error(describe() + ": the sidecar exited");
    buffer_.append(buf, static_cast<size_t>(n));
  }
}

ArmReading PipeArmDriver::read() { return parse_arm_reading(exchange(R"({"op":"read"})"), dof_); }

void PipeArmDriver::command(const Eigen::VectorXd& q, double gripper) {
  nlohmann::json c = {{"op", "command"},
                      {"q", std::vector<double>(q.data(), q.data() + q.size())},
                      {"gripper", gripper}};
  const auto reply = nlohmann::json::parse(exchange(c.dump()), nullptr, false);
  const bool ok = reply.is_object() && reply.contains("ok") && reply["ok"].is_boolean() &&
                  reply["ok"].get<bool>();
  if (!ok)
    throw std::runtime_error(describe() + ": command refused: " +
                             (reply.is_discarded() ? std::string("not JSON") : reply.dump()));
}

}  // namespace gptpolicy::robot::hardware
