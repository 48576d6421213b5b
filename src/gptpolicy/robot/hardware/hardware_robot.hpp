// The robot side of real arms (issue 18, docs/hardware.md): a Robot over one ArmDriver per arm
// and one CameraSource per profile camera, in real time. It checks every plan again (limits,
// speed, start), streams it at the profile's trajectory rate, reads the arms at every tick for the
// run-time monitor and the tracking guard, decides settling by the profile's rule, and holds on
// any fault, intervention or interrupt. Camera models come from the profile's calibration file.
#pragma once

#include <memory>
#include <vector>

#include "gptpolicy/robot/hardware/arm_driver.hpp"
#include "gptpolicy/robot/robot.hpp"

namespace gptpolicy::robot::hardware {

class HardwareRobot : public Robot {
 public:
  //! One driver per profile arm (slot order), one camera per profile camera (its order). A
  //! profile with cameras needs a camera_calibration naming each. Throws std::invalid_argument.
  HardwareRobot(RobotProfile profile, std::vector<std::unique_ptr<ArmDriver>> arms,
                std::vector<std::unique_ptr<CameraSource>> cameras);
  ~HardwareRobot() override;

  const RobotProfile& profile() const override { return profile_; }
  const std::vector<std::string>& arm_names() const override { return names_; }
  double now() const override { return steady_seconds() - t0_; }
  std::vector<ArmMeasurement> measure() override;
  std::vector<CameraFrame> capture() override;
  Expected<ExecutionReport, Fault> execute(const motion::Plan& plan) override;
  Expected<GripperReport, Fault> set_gripper(const std::vector<std::optional<double>>& openings) override;
  void hold(double seconds) override;
  void stop() override;
  void set_safety_monitor(safety::RuntimeMonitor* monitor) override { monitor_ = monitor; }

 private:
  std::vector<ArmReading> read_all();
  //! Every arm to its target at the trajectory rate for seconds, watching like a motion does.
  void observe_for(double seconds);
  std::optional<Fault> check_plan(const motion::Plan& plan, const std::vector<ArmReading>& r) const;
  RobotProfile profile_;
  std::vector<std::string> names_;
  std::vector<std::unique_ptr<ArmDriver>> arms_;
  std::vector<std::unique_ptr<CameraSource>> cameras_;
  std::vector<Eigen::VectorXd> target_;
  std::vector<double> gripper_;
  safety::RuntimeMonitor* monitor_ = nullptr;
  double t0_ = 0.0;
};

}  // namespace gptpolicy::robot::hardware
