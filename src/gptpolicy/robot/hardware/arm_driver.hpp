// The typed seam between gptpolicy and a vendor's arm or camera (docs/hardware.md): one joint
// position command and one reading per control tick. Drivers: the ARX X5 SDK (arx5_driver,
// built only where the SDK is installed), a sidecar process speaking JSON lines (pipe_arm_driver:
// I2RT's Python SDK for YAM, scripts/hardware/i2rt_arm.py), and V4L2 cameras through FFmpeg.
#pragma once

#include <string>

#include <Eigen/Core>

#include "gptpolicy/perception/image.hpp"

namespace gptpolicy::robot::hardware {

//! One reading of an arm, in the URDF's joint order and units (rad, rad/s, N m).
struct ArmReading {
  Eigen::VectorXd q, dq, tau;
  double gripper = 0.0;  //!< normalized opening, 0 closed .. 1 open
  double gripper_velocity = 0.0;
  double gripper_torque = 0.0;
  double stamp_s = 0.0;  //!< the driver's clock (steady, s)
};

class ArmDriver {
 public:
  virtual ~ArmDriver() = default;
  virtual std::string describe() const = 0;  //!< "arx5 can0", "pipe python3 ..."
  //! The latest reading. Throws std::runtime_error when the arm does not answer.
  virtual ArmReading read() = 0;
  //! Joint position target and gripper opening for this tick (already checked by the caller).
  virtual void command(const Eigen::VectorXd& q, double gripper) = 0;
};

class CameraSource {
 public:
  virtual ~CameraSource() = default;
  virtual std::string describe() const = 0;
  //! The newest frame and when it arrived (steady clock, s). Throws std::runtime_error when the
  //! stream has stopped.
  virtual perception::Image grab(double& stamp_s) = 0;
};

//! The steady clock in seconds (the hardware robot's clock).
double steady_seconds();

}  // namespace gptpolicy::robot::hardware
