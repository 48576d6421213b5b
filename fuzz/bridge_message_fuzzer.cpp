// Any byte string as a message read from the robot bridge (issue 18), by either side: the
// message parser and every typed parser of the protocol on its body, for a fixed bimanual rig
// and a mobile one, and an arm sidecar's reading lines. Each either refuses with ProtocolError or returns a value of the robot's
// shape with finite numbers; never a crash, another exception or undefined behaviour.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "gptpolicy/robot/bridge/protocol.hpp"
#include "gptpolicy/robot/hardware/pipe_arm_driver.hpp"

namespace {

using namespace gptpolicy::robot::bridge;

bool finite(const Eigen::VectorXd& v, int n) { return v.size() == n && v.allFinite(); }

void check_shape(const nlohmann::json& body, const RobotShape& shape) {
  const auto n = static_cast<int>(shape.dof);
  const auto arms = shape.arms.size();
  try {
    const auto p = parse_plan(body.contains("plan") ? body["plan"] : body, shape);
    if (p.arms.size() != arms) __builtin_trap();
    for (const auto& a : p.arms) {
      if (a.moves != !a.times.empty() || a.times.size() != a.joints.size()) __builtin_trap();
      for (size_t k = 0; k < a.times.size(); ++k) {
        if (!finite(a.joints[k], n) || !std::isfinite(a.times[k])) __builtin_trap();
        if (k > 0 && !(a.times[k] > a.times[k - 1])) __builtin_trap();
        if (a.times[k] > p.duration_s + 1e-9) __builtin_trap();
      }
    }
  } catch (const ProtocolError&) {
  }
  try {
    const auto s = parse_state(body, shape);
    if (s.arms.size() != arms || s.mounts.size() != arms) __builtin_trap();
    for (const auto& a : s.arms)
      if (!finite(a.joint_pos, n) || std::abs(a.tcp.orientation.norm() - 1.0) > 1e-9) __builtin_trap();
    if (!shape.body_joints.empty() && (!s.body || !finite(s.body->position, static_cast<int>(shape.body_joints.size()))))
      __builtin_trap();
  } catch (const ProtocolError&) {
  }
  try {
    const auto f = parse_frames(body, shape);
    if (f.frames.size() != shape.cameras.size()) __builtin_trap();
    for (const auto& h : f.frames)
      if (h.bytes == 0 || h.bytes > kMaxBinaryBytes || !(h.model.fx > 0.0) || h.width != h.model.width)
        __builtin_trap();
  } catch (const ProtocolError&) {
  }
  try {
    const auto fb = parse_feedback(body, shape);
    for (const auto& q : fb.measured)
      if (!finite(q, n)) __builtin_trap();
  } catch (const ProtocolError&) {
  }
  try {
    const auto r = parse_execution(body.contains("report") ? body["report"] : body, shape);
    if (r.arms.size() != arms) __builtin_trap();
    (void)r.to_json().dump();
  } catch (const ProtocolError&) {
  }
  try {
    const auto g = parse_gripper(body.contains("report") ? body["report"] : body, shape);
    (void)g.to_json().dump();
  } catch (const ProtocolError&) {
  }
  try {
    const auto o = parse_openings(body, shape);
    for (const auto& x : o)
      if (x && !(*x >= 0.0 && *x <= 1.0)) __builtin_trap();
  } catch (const ProtocolError&) {
  }
  try {
    const auto b = parse_body_request(body, shape);
    if (b.references.empty() || !(b.rate_hz > 0.0)) __builtin_trap();
  } catch (const ProtocolError&) {
  }
  try {
    (void)parse_body_execution(body.contains("execution") ? body["execution"] : body, shape).to_json().dump();
  } catch (const ProtocolError&) {
  }
  try {
    (void)parse_mounts(body.contains("mounts") ? body["mounts"] : body, shape);
  } catch (const ProtocolError&) {
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const RobotShape rig = [] {
    RobotShape s;
    s.arms = {"left", "right"};
    s.dof = 6;
    s.cameras = {"top", "left_wrist", "right_wrist"};
    return s;
  }();
  static const RobotShape mobile = [] {
    RobotShape s;
    s.arms = {"left", "right"};
    s.dof = 7;
    s.cameras = {"head", "chest", "left_wrist", "right_wrist"};
    s.body_joints = {"base_x", "base_y", "base_yaw", "waist", "head_pan", "head_tilt"};
    return s;
  }();
  // An arm sidecar's reading line (hardware/pipe_arm_driver.hpp) for a 6- and a 7-joint arm.
  for (int dof : {6, 7}) {
    try {
      const auto r = gptpolicy::robot::hardware::parse_arm_reading(
          std::string(reinterpret_cast<const char*>(data), size), dof);
      if (!finite(r.q, dof) || !finite(r.dq, dof) || !finite(r.tau, dof) || !std::isfinite(r.gripper))
        __builtin_trap();
    } catch (const std::runtime_error&) {
    }
  }
  Message m;
  try {
    m = parse_message(std::string_view(reinterpret_cast<const char*>(data), size));
  } catch (const ProtocolError&) {
    return 0;
  }
  if (m.type.empty() && !m.body.contains("type")) __builtin_trap();
  const auto& b = m.body;
  try {
    (void)parse_hello(b);
  } catch (const ProtocolError&) {
  }
  try {
    const auto w = parse_welcome(b);
    if (w.arms.empty() || w.mounts.size() != w.arms.size() || !w.profile.is_object()) __builtin_trap();
  } catch (const ProtocolError&) {
  }
  try {
    const auto f = parse_fault(b.contains("fault") ? b["fault"] : b);
    if (f.code.empty()) __builtin_trap();
  } catch (const ProtocolError&) {
  }
  try {
    (void)parse_counters(b.contains("monitor") ? b["monitor"] : b);
  } catch (const ProtocolError&) {
  }
  try {
    const auto c = parse_task_check(b.contains("check") ? b["check"] : b);
    if (!(c.progress >= 0.0 && c.progress <= 1.0)) __builtin_trap();
  } catch (const ProtocolError&) {
  }
  try {
    (void)parse_messages(b);
  } catch (const ProtocolError&) {
  }
  try {
    (void)number_field(b, "seconds", "hold");
  } catch (const ProtocolError&) {
  }
  check_shape(b, rig);
  check_shape(b, mobile);
  return 0;
}
