#include "gptpolicy/robot/hardware/hardware_robot.hpp"

#include <chrono>
#include <cmath>
#include <stdexcept>
#include <thread>

#include "gptpolicy/interrupt.hpp"
#include "gptpolicy/motion/settle.hpp"

namespace gptpolicy::robot::hardware {

namespace {

void sleep_until_s(double t) {
  const double left = t - steady_seconds();
  if (left > 0) std::this_thread::sleep_for(std::chrono::duration<double>(left));
}

Fault fault(const std::string& code, const std::string& message, const std::string& arm = "") {
  return Fault{code, message, arm};
}

//! What the monitor sees of one tick: the measured joints (arm-arm contacts are not sensed).
safety::TickMeasurement tick_of(double t, const std::vector<ArmReading>& r) {
  safety::TickMeasurement m;
  m.time_s = t;
  for (const auto& x : r) m.joints.push_back(x.q);
  m.arm_arm_contacts = -1;
  return m;
}

}  // namespace

HardwareRobot::HardwareRobot(RobotProfile profile, std::vector<std::unique_ptr<ArmDriver>> arms,
                             std::vector<std::unique_ptr<CameraSource>> cameras)
    : profile_(std::move(profile)), arms_(std::move(arms)), cameras_(std::move(cameras)) {
  if (profile_.body) throw std::invalid_argument("hardware: a mobile body has no driver here");
  if (arms_.size() != profile_.arms.size())
    throw std::invalid_argument("hardware: " + std::to_string(profile_.arms.size()) +
                                " arms in the profile, " + std::to_string(arms_.size()) + " drivers");
  if (cameras_.size() != profile_.cameras.size())
    throw std::invalid_argument("hardware: the profile names " + std::to_string(profile_.cameras.size()) +
                                " cameras, " + std::to_string(cameras_.size()) + " sources given");
  for (const auto& c : profile_.cameras)
    if (!profile_.camera_calibration || !profile_.camera_calibration->find(c))
      throw std::invalid_argument("hardware: camera " + c +
                                  " has no calibration (the profile's camera_calibration file)");
  for (const auto& a : profile_.arms) names_.push_back(a.name);
  t0_ = steady_seconds();
  // Hold where the arms are: the first targets are what they measure.
  for (const auto& r : read_all()) {
    target_.push_back(r.q);
    gripper_.push_back(r.gripper);
  }
}

HardwareRobot::~HardwareRobot() = default;

std::vector<ArmReading> HardwareRobot::read_all() {
  std::vector<ArmReading> out;
  for (size_t i = 0; i < arms_.size(); ++i) {
    ArmReading r = arms_[i]->read();
    if (r.q.size() != profile_.model.dof())
      throw std::runtime_error(arms_[i]->describe() + ": " + std::to_string(r.q.size()) +
                               " joints, the profile has " + std::to_string(profile_.model.dof()));
    out.push_back(std::move(r));
  }
  return out;
}

std::vector<ArmMeasurement> HardwareRobot::measure() {
  std::vector<ArmMeasurement> out;
  const auto readings = read_all();
  for (size_t i = 0; i < readings.size(); ++i) {
    const auto& r = readings[i];
    ArmMeasurement m;
    m.arm = names_[i];
    m.joint_pos = r.q;
    m.joint_vel = r.dq;
    m.joint_torque = r.tau;
    m.tcp = profile_.model.fk(r.q);  // the profile's calibrated model (tcp_offset_xyzquat)
    m.gripper_normalized = r.gripper;
    m.gripper_m = r.gripper * profile_.gripper_opening_m;
    m.gripper_command_normalized = gripper_[i];
    m.gripper_velocity = r.gripper_velocity;
    m.gripper_torque = r.gripper_torque;
    m.gripper_contact = std::abs(r.gripper - gripper_[i]) > 0.05 && std::abs(r.gripper_velocity) < 0.02;
    m.stamp_s = r.stamp_s - t0_;
    out.push_back(std::move(m));
  }
  return out;
}

std::vector<CameraFrame> HardwareRobot::capture() {
  const auto arms = measure();
  std::vector<CameraFrame> out;
  for (size_t i = 0; i < cameras_.size(); ++i) {
    CameraFrame f;
    f.camera = profile_.cameras[i];
    double stamp = 0.0;
    f.image = cameras_[i]->grab(stamp);
    f.capture_s = stamp - t0_;
    const auto* cal = profile_.camera_calibration->find(f.camera);
    // Wrist cameras follow their arm: the mount's pose at the measured joints.
    geometry::Pose mount = geometry::Pose::identity();
    for (size_t a = 0; a < names_.size(); ++a)
      if (names_[a] == cal->arm)
        mount = cal->mount == perception::CalibratedCamera::Mount::arm_tcp
                    ? profile_.arms[a].base_in_world * arms[a].tcp
                    : profile_.arms[a].base_in_world;
    f.model = cal->at(mount);
    f.model.name = f.camera;
    out.push_back(std::move(f));
  }
  return out;
}

std::optional<Fault> HardwareRobot::check_plan(const motion::Plan& plan,
                                               const std::vector<ArmReading>& r) const {
  if (!plan.accepted) return fault("invalid_trajectory", "the plan was not accepted");
  if (plan.arms.size() != arms_.size()) return fault("invalid_trajectory", "one plan per arm is needed");
  if (profile_.motion.max_playback_s > 0.0 &&
      plan.start_delay_s + plan.duration_s + plan.final_hold_s > profile_.motion.max_playback_s)
    return fault("invalid_trajectory", "the plan (its final hold included) is longer than max_playback_s");
  const auto& lim = profile_.model.limits();
  const auto& vmax = profile_.motion.joint_limits.velocity;
  for (size_t i = 0; i < plan.arms.size(); ++i) {
    const auto& a = plan.arms[i];
    if (!a.moves) continue;
    if ((a.joints.front() - r[i].q).cwiseAbs().maxCoeff() > 0.05)
      return fault("invalid_trajectory", "the plan does not start where the arm is", names_[i]);
    for (size_t k = 0; k < a.joints.size(); ++k) {
      if (!a.joints[k].allFinite() || !profile_.model.within_limits(a.joints[k]))
        return fault("invalid_trajectory", "sample " + std::to_string(k) + " is outside the joint limits", names_[i]);
      if (k == 0) continue;
      const double dt = a.times[k] - a.times[k - 1];
      for (int j = 0; j < a.joints[k].size(); ++j)
        if (std::abs(a.joints[k][j] - a.joints[k - 1][j]) > 1.05 * vmax[j] * dt + 1e-9)
          return fault("invalid_trajectory", "joint " + std::to_string(j + 1) + " is faster than its limit at sample " +
                                                 std::to_string(k), names_[i]);
    }
    (void)lim;
  }
  return std::nullopt;
}

Expected<ExecutionReport, Fault> HardwareRobot::execute(const motion::Plan& plan) {
  std::vector<ArmReading> r;
  try {
    r = read_all();
  } catch (const std::exception& e) {
    return unexpected(fault("tracking_fault", e.what()));
  }
  if (auto f = check_plan(plan, r)) return unexpected(*f);
  ExecutionReport report;
  report.started_s = now();
  const double tick = 1.0 / profile_.motion.sampling.rate_hz;
  const double end = plan.start_delay_s + plan.duration_s + plan.final_hold_s;
  const double start = steady_seconds();
  std::vector<double> max_err(arms_.size(), 0.0);
  const auto hold_here = [&](const std::vector<ArmReading>& at) {
    for (size_t i = 0; i < arms_.size(); ++i) {
      target_[i] = at[i].q;
      arms_[i]->command(target_[i], gripper_[i]);
    }
  };
  try {
    for (int k = 0;; ++k) {
      const double t = k * tick;
      for (size_t i = 0; i < arms_.size(); ++i)
        if (plan.arms[i].moves) target_[i] = motion::joints_at(plan.arms[i], std::max(0.0, t - plan.start_delay_s));
      for (size_t i = 0; i < arms_.size(); ++i) arms_[i]->command(target_[i], gripper_[i]);
      sleep_until_s(start + t + tick);
      r = read_all();
      if (monitor_)
        if (auto iv = monitor_->check(tick_of(now(), r))) {
          hold_here(r);
          report.safety_stop = *iv;
          break;
        }
      for (size_t i = 0; i < arms_.size(); ++i) {
        const double e = (target_[i] - r[i].q).cwiseAbs().maxCoeff();
        max_err[i] = std::max(max_err[i], e);
        if (profile_.tracking_guard_rad && e > *profile_.tracking_guard_rad) {
          hold_here(r);
          return unexpected(fault("tracking_fault", "tracking error " + std::to_string(e) + " rad over the guard", names_[i]));
        }
      }
      if (interrupt::requested()) {
        hold_here(r);
        return unexpected(fault("interrupted", "the operator interrupted the motion"));
      }
      if (t >= end) break;
    }
    // Settling by the profile's rule, fed at the trajectory rate.
    std::vector<std::unique_ptr<motion::SettleDetector>> settle;
    for (size_t i = 0; i < arms_.size(); ++i)
      settle.push_back(plan.arms[i].moves && !report.safety_stop
                           ? std::make_unique<motion::SettleDetector>(profile_.settling, plan.arms[i].joints.back())
                           : nullptr);
    const double s0 = steady_seconds();
    for (bool pending = true; pending;) {
      pending = false;
      r = read_all();
      // Still watched while it settles: the monitor (and the server's feedback), an interrupt.
      if (monitor_) monitor_->observe(tick_of(now(), r));
      if (interrupt::requested()) {
        hold_here(r);
        return unexpected(fault("interrupted", "the operator interrupted the motion"));
      }
      for (size_t i = 0; i < arms_.size(); ++i)
        if (settle[i] && !settle[i]->decided()) {
          settle[i]->add(steady_seconds() - s0, r[i].q, r[i].dq);
          pending = pending || !settle[i]->decided();
        }
      if (pending) sleep_until_s(steady_seconds() + tick);
    }
    for (size_t i = 0; i < arms_.size(); ++i) {
      ArmExecution e;
      e.arm = names_[i];
      e.moved = plan.arms[i].moves;
      e.requested_joints = e.moved ? plan.arms[i].joints.back() : target_[i];
      e.submitted_joints = target_[i];
      e.measured_joints = r[i].q;
      e.requested_tcp = profile_.model.fk(e.requested_joints);
      e.measured_tcp = profile_.model.fk(r[i].q);
      e.max_tracking_error_rad = max_err[i];
      if (settle[i]) e.settle = settle[i]->report();
      report.arms.push_back(std::move(e));
    }
  } catch (const std::exception& ex) {
    return unexpected(fault("tracking_fault", std::string("an arm stopped answering: ") + ex.what()));
  }
  report.finished_s = now();
  return report;
}

void HardwareRobot::observe_for(double seconds) {
  const double tick = 1.0 / profile_.motion.sampling.rate_hz;
  const double end = steady_seconds() + seconds;
  while (steady_seconds() < end && !interrupt::requested()) {
    for (size_t i = 0; i < arms_.size(); ++i) arms_[i]->command(target_[i], gripper_[i]);
    sleep_until_s(std::min(end, steady_seconds() + tick));
    const auto r = read_all();
    if (monitor_) monitor_->observe(tick_of(now(), r));
  }
}

Expected<GripperReport, Fault> HardwareRobot::set_gripper(const std::vector<std::optional<double>>& openings) {
  if (openings.size() != arms_.size()) return unexpected(fault("invalid_command", "one opening per arm"));
  for (size_t i = 0; i < openings.size(); ++i) {
    if (openings[i] && !(*openings[i] >= 0.0 && *openings[i] <= 1.0))
      return unexpected(fault("invalid_command", "an opening is in [0, 1]", names_[i]));
    if (openings[i]) gripper_[i] = *openings[i];
  }
  try {
    observe_for(1.0);  // the fingers' travel
    if (interrupt::requested()) {
      stop();
      return unexpected(fault("interrupted", "the operator interrupted the gripper"));
    }
    const auto r = read_all();
    GripperReport out;
    for (size_t i = 0; i < arms_.size(); ++i)
      out.arms.push_back({names_[i], openings[i], gripper_[i], r[i].gripper, gripper_[i] - r[i].gripper,
                          r[i].gripper_torque, std::abs(gripper_[i] - r[i].gripper) > 0.05});
    return out;
  } catch (const std::exception& e) {
    return unexpected(fault("tracking_fault", e.what()));
  }
}

void HardwareRobot::hold(double seconds) { observe_for(seconds); }

void HardwareRobot::stop() {
  try {
    const auto r = read_all();
    for (size_t i = 0; i < arms_.size(); ++i) {
      target_[i] = r[i].q;
      gripper_[i] = r[i].gripper;  // the fingers stop where they are too
      arms_[i]->command(target_[i], gripper_[i]);
    }
  } catch (const std::exception&) {
    // An arm that does not answer keeps its own last command (the vendors' timeouts hold it).
  }
}

}  // namespace gptpolicy::robot::hardware
