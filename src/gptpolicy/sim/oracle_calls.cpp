#include "gptpolicy/sim/oracle_calls.hpp"

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

namespace gptpolicy::sim {

using nlohmann::json;

std::array<double, 4> tool_down_quat(double yaw) {
  const Eigen::Quaterniond q =
      Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::Quaterniond(0, 0, 1, 0);
  return {q.x(), q.y(), q.z(), q.w()};
}

std::string single_arm_move_call(const std::vector<std::string>& arm_names, int arm,
                                 const std::vector<Eigen::Vector4d>& poses,
                                 const std::string& note) {
  json seq = json::array();
  for (const auto& p : poses) {
    const auto q = tool_down_quat(p.w());
    json entry = json::object();
    for (std::size_t a = 0; a < arm_names.size(); ++a)
      entry[arm_names[a]] = static_cast<int>(a) == arm
                                ? json{{"pose_xyzquat", {p.x(), p.y(), p.z(), q[0], q[1], q[2], q[3]}}}
                                : json(nullptr);
    seq.push_back(entry);
  }
  if (seq.size() == 1)
    return json{{"name", "move_to"}, {"arguments", {{"target", seq[0]}, {"note", note}}}}.dump();
  return json{{"name", "move_eef_chunk"}, {"arguments", {{"poses", seq}, {"note", note}}}}.dump();
}

std::string single_arm_gripper_call(const std::vector<std::string>& arm_names, int arm,
                                    double opening, const std::string& note) {
  json positions = json::object();
  for (std::size_t a = 0; a < arm_names.size(); ++a)
    positions[arm_names[a]] = static_cast<int>(a) == arm ? json(opening) : json(nullptr);
  return json{{"name", "set_gripper"}, {"arguments", {{"positions", positions}, {"note", note}}}}
      .dump();
}

}  // namespace gptpolicy::sim
