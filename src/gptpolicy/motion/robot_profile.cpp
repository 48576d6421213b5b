#include "gptpolicy/motion/robot_profile.hpp"

#include <algorithm>
#include <fstream>
#include <set>
#include <stdexcept>

#include "gptpolicy/data_paths.hpp"

namespace gptpolicy::motion {
namespace {

using nlohmann::json;

std::filesystem::path profile_path(const std::string& name_or_path,
                                   const std::filesystem::path& relative_to) {
  std::filesystem::path p(name_or_path);
  if (p.extension() == ".json") return p.is_absolute() ? p : relative_to / p;
  return config_dir() / "robots" / (name_or_path + ".json");
}

void merge(json& base, const json& over) {
  for (const auto& [k, v] : over.items()) {
    if (v.is_object() && base.contains(k) && base[k].is_object()) merge(base[k], v);
    else base[k] = v;
  }
}

json resolve(const std::filesystem::path& file, std::set<std::string>& seen) {
  const std::string key = std::filesystem::weakly_canonical(file).string();
  if (seen.count(key)) throw std::runtime_error("robot profile: cyclic \"extends\" at " + key);
  seen.insert(key);
  std::ifstream in(file);
  if (!in) throw std::runtime_error("robot profile: cannot open " + file.string());
  json j = json::parse(in, nullptr, false);
  if (j.is_discarded() || !j.is_object())
    throw std::runtime_error("robot profile: " + file.string() + " is not a JSON object");
  if (!j.contains("extends")) return j;
  json base = resolve(profile_path(j["extends"].get<std::string>(), file.parent_path()), seen);
  j.erase("extends");
  merge(base, j);
  return base;
}

double number(const json& j, const char* section, const char* key, const std::string& file) {
  if (!j.contains(key) || !j[key].is_number())
    throw std::runtime_error("robot profile " + file + ": " + section + "." + key +
                             " must be a number");
  return j[key].get<double>();
}

Eigen::VectorXd per_joint(const json& v, int dof, const std::string& what) {
  Eigen::VectorXd out(dof);
  if (v.is_number()) {
    out.setConstant(v.get<double>());
  } else if (v.is_array() && static_cast<int>(v.size()) == dof) {
    for (int i = 0; i < dof; ++i) out[i] = v[i].get<double>();
  } else {
    throw std::runtime_error(what + " must be a number or " + std::to_string(dof) + " numbers");
  }
  if (!(out.array() > 0.0).all() || !out.allFinite())
    throw std::runtime_error(what + " must be positive and finite");
  return out;
}

}  // namespace

json resolve_profile_json(const std::filesystem::path& file) {
  std::set<std::string> seen;
  return resolve(file, seen);
}

RobotProfile load_robot_profile(const std::string& name_or_path) {
  const auto file = profile_path(name_or_path, std::filesystem::current_path());
  const std::string f = file.string();
  const json j = resolve_profile_json(file);
  RobotProfile p;
  p.resolved = j;
  try {
    p.name = j.at("name").get<std::string>();
    p.urdf = asset_dir() / j.at("urdf").get<std::string>();
    if (j.contains("mjcf")) p.mjcf = asset_dir() / j["mjcf"].get<std::string>();
    p.base_link = j.at("base_link").get<std::string>();
    p.tcp_link = j.at("tcp_link").get<std::string>();
    p.flange_link = j.value("flange_link", p.tcp_link);
  } catch (const json::exception& e) {
    throw std::runtime_error("robot profile " + f + ": " + e.what());
  }
  p.model = kinematics::ArmModel::from_urdf_file(p.urdf, p.base_link, p.tcp_link);
  const int dof = p.model.dof();
  const json& m = j.at("motion");
  auto& s = p.motion.sampling;
  s.rate_hz = number(m, "motion", "trajectory_rate_hz", f);
  s.translation_step_m = number(m, "motion", "translation_step_m", f);
  s.rotation_step_rad = number(m, "motion", "rotation_step_rad", f);
  s.linear_speed_mps = number(m, "motion", "tcp_linear_speed_mps", f);
  s.angular_speed_radps = number(m, "motion", "tcp_angular_speed_radps", f);
  for (double x : {s.rate_hz, s.translation_step_m, s.rotation_step_rad, s.linear_speed_mps,
                   s.angular_speed_radps})
    if (!(x > 0.0))
      throw std::runtime_error("robot profile " + f + ": sampling steps, speeds and rate must be > 0");
  auto& jl = p.motion.joint_limits;
  try {
    if (m.contains("joint_velocity_limit_radps")) {
      jl.velocity = per_joint(m["joint_velocity_limit_radps"], dof, "joint_velocity_limit_radps");
    } else {
      jl.velocity = per_joint(m.at("joint_velocity_sdk_radps"), dof, "joint_velocity_sdk_radps") *
                    m.value("joint_velocity_scale", 1.0);
    }
    jl.acceleration =
        per_joint(m.at("joint_acceleration_limit_radps2"), dof, "joint_acceleration_limit_radps2");
    jl.jerk = per_joint(m.at("joint_jerk_limit_radps3"), dof, "joint_jerk_limit_radps3");
  } catch (const std::exception& e) {
    throw std::runtime_error("robot profile " + f + ": motion." + e.what());
  }
  if (!(jl.velocity.array() > 0.0).all())
    throw std::runtime_error("robot profile " + f + ": joint velocity limits must be > 0");
  auto& ik = p.motion.ik;
  ik.numerical_tolerance_m = number(m, "motion", "ik_numerical_tolerance_m", f);
  ik.numerical_tolerance_rad = number(m, "motion", "ik_numerical_tolerance_rad", f);
  ik.execution_tolerance_m = number(m, "motion", "ik_execution_tolerance_m", f);
  ik.execution_tolerance_rad = number(m, "motion", "ik_execution_tolerance_rad", f);
  ik.max_iterations = static_cast<int>(m.value("ik_max_iterations", 100));
  p.motion.start_delay_s = number(m, "motion", "start_delay_s", f);
  p.motion.final_hold_s = number(m, "motion", "final_hold_s", f);
  p.motion.time_scale_margin = m.value("time_scale_margin", 1.001);
  p.motion.progress_rise_time_s = m.value("progress_rise_time_s", 0.25);
  p.motion.progress_jerk_time_s = m.value("progress_jerk_time_s", 0.08);
  p.motion.submission = m.value("submission", "interpolated_streaming");
  if (!(p.motion.progress_rise_time_s > 0.0) || !(p.motion.progress_jerk_time_s > 0.0) ||
      !(p.motion.time_scale_margin >= 1.0))
    throw std::runtime_error("robot profile " + f +
                             ": progress times must be > 0 and time_scale_margin >= 1");

  const json& st = j.at("settling");
  auto& r = p.settling;
  r.method = st.value("method", "span");
  if (r.method != "span" && r.method != "speed")
    throw std::runtime_error("robot profile " + f + ": settling.method must be span or speed");
  r.position_tolerance_rad = number(st, "settling", "position_tolerance_rad", f);
  r.min_window_s = st.value("min_window_s", 0.0);
  r.min_samples = st.value("min_samples", 10);
  r.max_span_rad = st.value("max_span_rad", 0.002);
  r.max_span_rate_radps = st.value("max_span_rate_radps", 0.05);
  r.max_speed_radps = st.value("max_speed_radps", 0.05);
  r.timeout_s = number(st, "settling", "timeout_s", f);
  if (j.contains("tracking_guard_rad") && j["tracking_guard_rad"].is_number())
    p.tracking_guard_rad = j["tracking_guard_rad"].get<double>();
  for (const auto& [arm, mount] : j.at("arms").items()) {
    auto pose = geometry::pose_from_xyzquat(
        mount.at("base_pose_xyzquat").get<std::vector<double>>());
    if (!pose)
      throw std::runtime_error("robot profile " + f + ": arms." + arm + ": " +
                               pose.error().message);
    p.arms.push_back({arm, *pose});
  }
  // Slot order left, right whatever the JSON order (nlohmann sorts keys; keep it explicit).
  std::stable_sort(p.arms.begin(), p.arms.end(),
                   [](const ArmMount& a, const ArmMount& b) { return a.name < b.name; });
  const auto home = j.value("home_joints", std::vector<double>(static_cast<size_t>(dof), 0.0));
  if (static_cast<int>(home.size()) != dof)
    throw std::runtime_error("robot profile " + f + ": home_joints needs " + std::to_string(dof) +
                             " numbers");
  p.home_joints = Eigen::Map<const Eigen::VectorXd>(home.data(), dof);
  const json gripper = j.value("gripper", json::object());
  p.gripper_opening_m = gripper.value("nominal_opening_m", 0.0);
  p.gripper_travel_m = gripper.value("finger_travel_m", 0.0);
  p.gripper_contact_margin_m = gripper.value("contact_margin_m", 0.0);
  return p;
}

}  // namespace gptpolicy::motion
