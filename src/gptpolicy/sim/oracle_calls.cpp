#include "gptpolicy/sim/oracle_calls.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <nlohmann/json.hpp>

#include "gptpolicy/sim/sim_robot.hpp"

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
      entry[arm_names[a]] =
          static_cast<int>(a) == arm
              ? json{{"pose_xyzquat", {p.x(), p.y(), p.z(), q[0], q[1], q[2], q[3]}}}
              : json(nullptr);
    seq.push_back(entry);
  }
  if (seq.size() == 1)
    return json{{"name", "move_to"}, {"arguments", {{"target", seq[0]}, {"note", note}}}}.dump();
  return json{{"name", "move_eef_chunk"}, {"arguments", {{"poses", seq}, {"note", note}}}}.dump();
}

std::string single_arm_pose_call(const std::vector<std::string>& arm_names, int arm,
                                 const std::vector<geometry::Pose>& poses,
                                 const std::string& note) {
  json seq = json::array();
  for (const auto& p : poses) {
    json entry = json::object();
    for (std::size_t a = 0; a < arm_names.size(); ++a)
      entry[arm_names[a]] = static_cast<int>(a) == arm
                                ? json{{"pose_xyzquat", geometry::to_xyzquat(p)}}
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

std::string wait_call(const std::string& note) {
  return json{{"name", "locate_point"},
              {"arguments", {{"camera", "top"}, {"pixel_xy", {8, 8}}, {"note", note}}}}
      .dump();
}

std::string done_call(const std::string& summary, const std::string& hindsight) {
  return json{{"name", "done"}, {"arguments", {{"summary", summary}, {"hindsight", hindsight}}}}
      .dump();
}

std::string give_up_call(const std::string& reason, const std::string& hindsight) {
  // hindsight is a required field of give_up (it may be empty).
  return json{{"name", "give_up"}, {"arguments", {{"reason", reason}, {"hindsight", hindsight}}}}
      .dump();
}

double pad_reach_below_tcp(const SimRobot& robot, const std::string& arm) {
  const mjModel* m = robot.model();
  const mjData* d = const_cast<SimRobot&>(robot).data();
  const int pad = mj_name2id(m, mjOBJ_GEOM, (arm + "_pad_a").c_str());
  const int tcp = mj_name2id(m, mjOBJ_SITE, (arm + "_tcp").c_str());
  if (pad < 0 || tcp < 0) return 0.02;
  using Rotation = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>;
  const Rotation pr(d->geom_xmat + 9 * pad), tr(d->site_xmat + 9 * tcp);
  const Eigen::Vector3d pc(d->geom_xpos + 3 * pad), tc(d->site_xpos + 3 * tcp);
  const Eigen::Vector3d half(m->geom_size + 3 * pad);
  double below = -1.0;
  for (int c = 0; c < 8; ++c) {
    const Eigen::Vector3d corner(c & 1 ? half.x() : -half.x(), c & 2 ? half.y() : -half.y(),
                                 c & 4 ? half.z() : -half.z());
    below = std::max(below, (tr.transpose() * (pc + pr * corner - tc)).z());
  }
  return below;
}

double oracle_param(const json& params, const char* key, double fallback) {
  if (!params.is_object()) return fallback;
  const auto it = params.find(key);
  return it != params.end() && it->is_number() && std::isfinite(it->get<double>())
             ? it->get<double>()
             : fallback;
}

}  // namespace gptpolicy::sim
