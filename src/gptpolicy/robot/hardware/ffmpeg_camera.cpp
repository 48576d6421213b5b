#include "gptpolicy/robot/hardware/ffmpeg_camera.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstring>
#include <stdexcept>

#include "gptpolicy/perception/child_process.hpp"

namespace gptpolicy::robot::hardware {

FfmpegCamera::FfmpegCamera(std::string input, int width, int height,
                           std::vector<std::string> input_args, double timeout_s)
    : input_(std::move(input)), width_(width), height_(height) {
  std::vector<std::string> args = {"ffmpeg", "-nostdin", "-loglevel", "error"};
  if (input_args.empty() && input_.rfind("/dev/video", 0) == 0) input_args = {"-f", "v4l2"};
  for (auto& a : input_args) args.push_back(a);
  const std::string size = std::to_string(width_) + "x" + std::to_string(height_);
  args.insert(args.end(), {"-i", input_, "-vf", "scale=" + std::to_string(width_) + ":" +
                                                    std::to_string(height_),
                           "-f", "rawvideo", "-pix_fmt", "rgb24", "-"});
  int out[2];
  if (::pipe2(out, O_CLOEXEC) != 0) throw std::runtime_error("camera " + input_ + ": cannot make a pipe");
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_adddup2(&actions, out[1], 1);
  const int err = perception::spawn_in_own_group(args, &actions, &pid_);
  posix_spawn_file_actions_destroy(&actions);
  ::close(out[1]);
  out_fd_ = out[0];
  if (err != 0) {
    ::close(out_fd_);
    pid_ = -1;
    throw std::runtime_error("camera " + input_ + ": cannot start ffmpeg: " + std::strerror(err));
  }
  reader_ = std::thread([this] { read_frames(); });
  const double deadline = steady_seconds() + timeout_s;
  while (steady_seconds() < deadline) {
    {
      std::lock_guard lock(mu_);
      if (!latest_.empty()) return;
    }
    if (ended_.load()) break;
    ::usleep(10000);
  }
  shut_down();  // the child and the reader end before the error leaves
  throw std::runtime_error("camera " + input_ + ": no frame of " + size + " within " +
                           std::to_string(timeout_s) + " s");
}

FfmpegCamera::~FfmpegCamera() { shut_down(); }

void FfmpegCamera::shut_down() {
  if (pid_ > 0) ::kill(-pid_, SIGKILL);
  if (reader_.joinable()) reader_.join();
  if (out_fd_ >= 0) ::close(out_fd_);
  out_fd_ = -1;
  if (pid_ > 0) ::waitpid(pid_, nullptr, 0);
  pid_ = -1;
}

void FfmpegCamera::read_frames() {
  const size_t frame = static_cast<size_t>(width_) * static_cast<size_t>(height_) * 3u;
  std::vector<std::uint8_t> buf(frame);
  for (;;) {
    size_t got = 0;
    while (got < frame) {
      const ssize_t n = ::read(out_fd_, buf.data() + got, frame - got);
      if (n <= 0) {
        ended_.store(true);
        return;
      }
      got += static_cast<size_t>(n);
    }
    std::lock_guard lock(mu_);
    latest_.width = width_;
    latest_.height = height_;
    latest_.rgb = buf;
    stamp_s_ = steady_seconds();
  }
}

perception::Image FfmpegCamera::grab(double& stamp_s) {
  std::lock_guard lock(mu_);
  if (ended_.load() && steady_seconds() - stamp_s_ > 1.0)
    throw std::runtime_error("camera " + input_ + ": the stream ended");
  stamp_s = stamp_s_;
  return latest_;
}

}  // namespace gptpolicy::robot::hardware
