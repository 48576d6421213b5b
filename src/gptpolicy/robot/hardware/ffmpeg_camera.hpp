// A camera read through FFmpeg (Debian's ffmpeg): a V4L2 device (or any FFmpeg input) decoded
// to RGB frames of the profile's size by a child process; a thread keeps the newest frame and
// when it arrived.
#pragma once

#include <sys/types.h>

#include <atomic>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "gptpolicy/robot/hardware/arm_driver.hpp"

namespace gptpolicy::robot::hardware {

class FfmpegCamera : public CameraSource {
 public:
  //! input: "/dev/video0" (read as V4L2), or any FFmpeg input after "-i" with its own format
  //! flags in input_args (tests use lavfi's testsrc). Throws std::runtime_error when FFmpeg
  //! does not start or sends no frame within timeout_s.
  FfmpegCamera(std::string input, int width, int height, std::vector<std::string> input_args = {},
               double timeout_s = 5.0);
  ~FfmpegCamera() override;
  std::string describe() const override { return "ffmpeg " + input_; }
  perception::Image grab(double& stamp_s) override;

 private:
  void read_frames();
  void shut_down();
  std::string input_;
  int width_, height_;
  pid_t pid_ = -1;
  int out_fd_ = -1;
  std::thread reader_;
  std::mutex mu_;
  perception::Image latest_;
  double stamp_s_ = 0.0;
  std::atomic<bool> ended_{false};
};

}  // namespace gptpolicy::robot::hardware
