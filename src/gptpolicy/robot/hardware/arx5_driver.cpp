#include "gptpolicy/robot/hardware/arx5_driver.hpp"

#include <app/joint_controller.h>

#include <stdexcept>

namespace gptpolicy::robot::hardware {

namespace {

class Arx5Driver : public ArmDriver {
 public:
  Arx5Driver(const std::string& model, const std::string& can, double width)
      : controller_(model, can), can_(can), width_(width) {
    // The SDK's own 500 Hz loop sends the last command and keeps the state fresh.
    controller_.enable_background_send_recv();
  }
  std::string describe() const override { return "arx5 " + can_; }
  ArmReading read() override {
    const arx::JointState s = controller_.get_state();
    ArmReading r;
    r.q = s.pos;
    r.dq = s.vel;
    r.tau = s.torque;
    r.gripper = s.gripper_pos / width_;
    r.gripper_velocity = s.gripper_vel / width_;
    r.gripper_torque = s.gripper_torque;
    r.stamp_s = steady_seconds();
    return r;
  }
  void command(const Eigen::VectorXd& q, double gripper) override {
    arx::JointState c;
    c.pos = q;
    c.gripper_pos = gripper * width_;
    controller_.set_joint_cmd(c);
  }

 private:
  arx::Arx5JointController controller_;
  std::string can_;
  double width_;
};

}  // namespace

std::unique_ptr<ArmDriver> make_arx5_driver(const std::string& model, const std::string& can,
                                            double gripper_width_m) {
  return std::make_unique<Arx5Driver>(model, can, gripper_width_m);
}

bool have_arx5_driver() { return true; }

}  // namespace gptpolicy::robot::hardware
