// An arm behind a sidecar process (docs/hardware.md, "sidecar protocol"): one JSON object per
// line on its stdin and stdout. {"op":"read"} -> {"q":[...],"dq":[...],"tau":[...],
// "gripper":x,"gripper_velocity":v,"gripper_torque":f}; {"op":"command","q":[...],"gripper":x}
// -> {"ok":true}. Every answer is checked (shape, finiteness) and must come within the timeout.
// This is how gptpolicy reaches I2RT's Python SDK for YAM (scripts/hardware/i2rt_arm.py).
#pragma once

#include <sys/types.h>

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "gptpolicy/robot/hardware/arm_driver.hpp"

namespace gptpolicy::robot::hardware {

//! Parses a sidecar's reading line for an arm of dof joints; throws std::runtime_error naming the
//! field (fuzz_bridge_message covers it).
ArmReading parse_arm_reading(const std::string& line, int dof);

class PipeArmDriver : public ArmDriver {
 public:
  //! Starts args (no shell) and waits for its first reading. Throws std::runtime_error.
  PipeArmDriver(std::vector<std::string> args, int dof, double timeout_s = 0.5);
  ~PipeArmDriver() override;
  std::string describe() const override;
  ArmReading read() override;
  void command(const Eigen::VectorXd& q, double gripper) override;

 private:
  std::string exchange(const std::string& line);
  std::string exchange_once(const std::string& line);
  void shut_down();
  bool failed_ = false;
  std::string failure_;
  std::vector<std::string> args_;
  int dof_;
  double timeout_s_;
  pid_t pid_ = -1;
  int in_fd_ = -1, out_fd_ = -1;
  std::string buffer_;
};

}  // namespace gptpolicy::robot::hardware
