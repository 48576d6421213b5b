#include "gptpolicy/protocol/envelope.hpp"

#include "gptpolicy/protocol/rounding.hpp"

namespace gptpolicy::protocol {

using nlohmann::json;

json arm_state_json(const ArmState& s) {
  json j = {
      {"joint_pos", s.joint_pos},
      {"joint_vel", s.joint_vel},
      {"joint_torque", s.joint_torque},
      {"tcp_pose_xyzrpy", geometry::to_xyzrpy(s.tcp)},
      {"tcp_pose_xyzquat", geometry::to_xyzquat(s.tcp)},
      {"gripper", s.gripper_m},
      {"gripper_normalized", s.gripper_normalized},
      {"gripper_command_normalized", s.gripper_command_normalized},
      {"gripper_vel", s.gripper_vel},
      {"gripper_torque", s.gripper_torque},
      {"stamp_s", s.stamp_s},
  };
  j["gravity_compensation"] =
      s.gravity_compensation ? json(*s.gravity_compensation) : json("unknown");
  round_floats(j);
  return j;
}

json build_envelope(const Observation& obs) {
  json images = json::array();
  for (const auto& im : obs.images)
    images.push_back({{"camera", im.camera},
                      {"id", im.id},
                      {"width", im.width},
                      {"height", im.height},
                      {"capture_s", im.capture_s}});
  json state = json::object();
  for (const auto& [name, arm] : obs.arms) state[name] = arm_state_json(arm);
  json extra = {{"env_step", obs.env_step}, {"interface", obs.interface}};
  if (obs.interfaces) extra["interfaces"] = *obs.interfaces;
  if (obs.body) extra["body"] = *obs.body;
  json j = {{"instruction", obs.instruction}, {"images", images}, {"state", state}, {"extra", extra}};
  if (obs.previous_result) j["previous_result"] = *obs.previous_result;
  round_floats(j);
  return j;
}

}  // namespace gptpolicy::protocol
