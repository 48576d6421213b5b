#include "gptpolicy/robot/robot.hpp"

namespace gptpolicy::robot {
namespace {

std::vector<double> vec(const Eigen::VectorXd& v) { return {v.data(), v.data() + v.size()}; }

}  // namespace

nlohmann::json Fault::to_json() const {
  nlohmann::json j = {{"code", code}, {"message", message}};
  if (!arm.empty()) j["arm"] = arm;
  return j;
}

nlohmann::json ArmExecution::to_json() const {
  const Eigen::Vector3d dxyz = measured_tcp.position - requested_tcp.position;
  return {{"arm", arm},
          {"moved", moved},
          {"requested_joints", vec(requested_joints)},
          {"submitted_joints", vec(submitted_joints)},
          {"measured_joints", vec(measured_joints)},
          {"joint_residuals", vec(requested_joints - measured_joints)},
          {"target_tcp_pose_xyzquat", geometry::to_xyzquat(requested_tcp)},
          {"measured_tcp_pose_xyzquat", geometry::to_xyzquat(measured_tcp)},
          {"xyz_error_m", {dxyz.x(), dxyz.y(), dxyz.z()}},
          {"translation_error_m", dxyz.norm()},
          {"rotation_error_rad", geometry::rotation_distance(requested_tcp, measured_tcp)},
          {"max_tracking_error_rad", max_tracking_error_rad},
          {"settle", settle.to_json()}};
}

nlohmann::json ExecutionReport::to_json() const {
  nlohmann::json arms_json = nlohmann::json::object();
  for (const auto& a : arms) arms_json[a.arm] = a.to_json();
  return {{"started_s", started_s}, {"finished_s", finished_s}, {"arms", arms_json}};
}

nlohmann::json GripperExecution::to_json() const {
  return {{"arm", arm},
          {"requested", requested ? nlohmann::json(*requested) : nlohmann::json(nullptr)},
          {"submitted", submitted},
          {"measured", measured},
          {"residual", residual},
          {"torque", torque},
          {"contact", contact}};
}

nlohmann::json GripperReport::to_json() const {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& a : arms) j[a.arm] = a.to_json();
  return j;
}

nlohmann::json BodyExecution::to_json() const {
  nlohmann::json req = nlohmann::json::object(), meas = nlohmann::json::object();
  for (size_t i = 0; i < joints.size(); ++i) {
    req[joints[i]] = requested[static_cast<Eigen::Index>(i)];
    meas[joints[i]] = measured[static_cast<Eigen::Index>(i)];
  }
  return {{"requested", req},
          {"measured", meas},
          {"max_tracking_error", max_tracking_error},
          {"settled", settled},
          {"started_s", started_s},
          {"finished_s", finished_s}};
}

safety::CollisionModel build_collision_model(const RobotProfile& profile,
                                             const safety::SafetySettings& settings) {
  std::vector<std::string> names;
  std::vector<geometry::Pose> mounts;
  for (const auto& m : profile.arms) {
    names.push_back(m.name);
    mounts.push_back(m.base_in_world);
  }
  return safety::CollisionModel::build(profile.model, profile.urdf, names, mounts, settings);
}

std::vector<geometry::Pose> Robot::arm_mounts() const {
  std::vector<geometry::Pose> out;
  for (const auto& m : profile().arms) out.push_back(m.base_in_world);
  return out;
}

Expected<BodyExecution, Fault> Robot::move_body(const std::vector<Eigen::VectorXd>&, double) {
  return unexpected(Fault{"invalid_command", "this robot has no mobile body", ""});
}

}  // namespace gptpolicy::robot
