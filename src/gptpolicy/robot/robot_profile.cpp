#include "gptpolicy/robot/robot_profile.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <set>
#include <stdexcept>

#include "gptpolicy/data_paths.hpp"
#include "gptpolicy/perception/camera_calibration.hpp"

namespace gptpolicy::robot {
namespace {

using nlohmann::json;

std::filesystem::path profile_path(const std::string& name_or_path,
                                   const std::filesystem::path& relative_to) {
  std::filesystem::path p(name_or_path);
  if (p.extension() == ".json") return p.is_absolute() ? p : relative_to / p;
  return config_dir() / "robots" / (name_or_path + ".json");
}

json resolve(const std::filesystem::path& file, std::set<std::string>& seen,
             const std::string& extended_by) {
  const std::string key = std::filesystem::weakly_canonical(file).string();
  if (seen.count(key))
    throw std::runtime_error("robot profile " + extended_by + ": \"extends\" loops back to " + key);
  seen.insert(key);
  std::ifstream in(file);
  if (!in)
    throw std::runtime_error("robot profile: cannot open " + file.string() +
                             (extended_by.empty() ? "" : " (extended by " + extended_by + ")"));
  json j = json::parse(in, nullptr, false);
  if (j.is_discarded() || !j.is_object())
    throw std::runtime_error("robot profile " + file.string() + ": not a JSON object");
  if (!j.contains("extends")) return j;
  if (!j["extends"].is_string() || j["extends"].get_ref<const std::string&>().empty())
    throw std::runtime_error("robot profile " + file.string() +
                             ": extends must be a profile name or a .json path");
  json base = resolve(profile_path(j["extends"].get<std::string>(), file.parent_path()), seen,
                      file.string());
  j.erase("extends");
  base.merge_patch(j);
  return base;
}

// Typed reads of the merged profile: every failure names the file and the field.
class Fields {
 public:
  Fields(const json& root, std::string file) : root_(root), file_(std::move(file)) {}

  [[noreturn]] void fail(const std::string& field, const std::string& what) const {
    throw std::runtime_error("robot profile " + file_ + ": " + field + " " + what);
  }
  const json* find(const json& obj, const std::string& section, const char* key) const {
    if (!obj.is_object()) fail(section, "must be an object");
    return obj.contains(key) && !obj[key].is_null() ? &obj[key] : nullptr;
  }
  std::string path(const std::string& section, const char* key) const {
    return section.empty() ? key : section + "." + key;
  }
  const json& section_of(const json& obj, const std::string& parent, const char* key) const {
    const json* v = find(obj, parent, key);
    if (!v || !v->is_object()) fail(path(parent, key), "must be an object");
    return *v;
  }
  const json& section(const char* key) const {
    const json* v = find(root_, "", key);
    if (!v || !v->is_object()) fail(key, "must be an object");
    return *v;
  }
  std::string string(const json& obj, const std::string& section, const char* key,
                     const std::optional<std::string>& fallback = std::nullopt) const {
    const json* v = find(obj, section, key);
    if (!v && fallback) return *fallback;
    if (!v || !v->is_string() || v->get_ref<const std::string&>().empty())
      fail(path(section, key), "must be a non-empty string");
    return v->get<std::string>();
  }
  double number(const json& obj, const std::string& section, const char* key,
                std::optional<double> fallback = std::nullopt) const {
    const json* v = find(obj, section, key);
    if (!v && fallback) return *fallback;
    if (!v || !v->is_number() || !std::isfinite(v->get<double>()))
      fail(path(section, key), "must be a finite number");
    return v->get<double>();
  }
  double positive(const json& obj, const std::string& section, const char* key,
                  std::optional<double> fallback = std::nullopt) const {
    const double x = number(obj, section, key, fallback);
    if (!(x > 0.0)) fail(path(section, key), "must be > 0");
    return x;
  }
  double non_negative(const json& obj, const std::string& section, const char* key,
                      std::optional<double> fallback = std::nullopt) const {
    const double x = number(obj, section, key, fallback);
    if (!(x >= 0.0)) fail(path(section, key), "must be >= 0");
    return x;
  }
  int count(const json& obj, const std::string& section, const char* key, int fallback) const {
    const json* v = find(obj, section, key);
    if (!v) return fallback;
    if (!v->is_number_unsigned() || v->get<std::uint64_t>() < 1 ||
        v->get<std::uint64_t>() > 1000000)
      fail(path(section, key), "must be an integer from 1 to 1000000");
    return static_cast<int>(v->get<std::uint64_t>());
  }
  //! A number for every joint, or one array of dof numbers; each positive and finite.
  Eigen::VectorXd per_joint(const json& obj, const std::string& section, const char* key,
                            int dof) const {
    const json* v = find(obj, section, key);
    const std::string field = path(section, key);
    Eigen::VectorXd out(dof);
    if (v && v->is_number()) {
      out.setConstant(v->get<double>());
    } else if (v && v->is_array() && static_cast<int>(v->size()) == dof) {
      for (int i = 0; i < dof; ++i) {
        if (!(*v)[i].is_number()) fail(field, "must hold numbers only");
        out[i] = (*v)[i].get<double>();
      }
    } else {
      fail(field, "must be a number or " + std::to_string(dof) + " numbers");
    }
    if (!out.allFinite() || !(out.array() > 0.0).all()) fail(field, "must be positive and finite");
    return out;
  }
  std::vector<double> numbers(const json& v, const std::string& field, size_t n) const {
    if (!v.is_array() || v.size() != n) fail(field, "must be " + std::to_string(n) + " numbers");
    std::vector<double> out;
    for (const auto& x : v) {
      if (!x.is_number() || !std::isfinite(x.get<double>()))
        fail(field, "must be " + std::to_string(n) + " finite numbers");
      out.push_back(x.get<double>());
    }
    return out;
  }

 private:
  const json& root_;
  std::string file_;
};

// The "body" section of a mobile embodiment (issue 14): joints from the URDF chains world ->
// attach_link -> head_link, their speeds and home values, the arm mount chains, the footprint.
MobileBody parse_body(const Fields& in, const json& b, const RobotProfile& p) {
  MobileBody out;
  if (!b.is_object()) in.fail("body", "must be an object");
  out.mjcf = asset_dir() / in.string(b, "body", "mjcf");
  out.attach_link = in.string(b, "body", "attach_link");
  const std::string root = in.string(b, "body", "root_link", std::string("world"));
  const auto chain = [&](const std::string& from, const std::string& to) {
    try {
      return kinematics::ArmModel::from_urdf_file(p.urdf, from, to);
    } catch (const std::exception& e) {
      in.fail("body", e.what());
    }
  };
  std::vector<kinematics::ArmModel> parts{chain(root, out.attach_link)};
  if (const json* head = in.find(b, "body", "head_link"); head)
    parts.push_back(chain(out.attach_link, in.string(b, "body", "head_link")));
  const json& speeds = in.section_of(b, "body", "speeds");
  const json* home = in.find(b, "body", "home");
  const auto known = [&](const json* obj, const std::string& field) {
    if (!obj) return;
    if (!obj->is_object()) in.fail(field, "must be an object of body joint names");
    for (const auto& [key, value] : obj->items()) {
      bool found = key.rfind("$comment", 0) == 0;
      for (const auto& part : parts)
        for (const auto& n : part.joint_names()) found = found || n == key;
      if (!found) in.fail(field + "." + key, "is not a joint of the body");
    }
  };
  known(&speeds, "body.speeds");
  known(home, "body.home");
  for (const auto& part : parts)
    for (int i = 0; i < part.dof(); ++i) {
      BodyJoint bj;
      bj.name = part.joint_names()[static_cast<size_t>(i)];
      bj.lower = part.limits().lower[i];
      bj.upper = part.limits().upper[i];
      bj.continuous = bj.name == "base_yaw";
      bj.speed = in.positive(speeds, "body.speeds", bj.name.c_str());
      bj.home = home ? in.number(*home, "body.home", bj.name.c_str(), 0.0) : 0.0;
      if (!(bj.home >= bj.lower && bj.home <= bj.upper))
        in.fail("body.home." + bj.name, "must lie within the joint's URDF range");
      out.joints.push_back(bj);
    }
  for (const char* name : {"base_x", "base_y", "base_yaw"})
    if (out.index(name) < 0)
      in.fail("body", std::string("the chain to attach_link needs a joint named ") + name);
  for (const auto& arm : p.arms) {
    auto c = chain(root, arm.base_link);
    std::vector<int> idx;
    for (const auto& n : c.joint_names()) {
      const int k = out.index(n);
      if (k < 0) in.fail("arms." + arm.name + ".base_link", "its chain has joint " + n +
                                                                " outside the body's joints");
      idx.push_back(k);
    }
    const auto fixed = chain(out.attach_link, arm.base_link);
    if (fixed.dof() != 0)
      in.fail("arms." + arm.name + ".base_link",
              "must be fixed to body.attach_link (the chain between them has joints)");
    out.mount_in_attach.push_back(fixed.fk(Eigen::VectorXd::Zero(0)));
    out.mount_chains.push_back(std::move(c));
    out.mount_joints.push_back(std::move(idx));
  }
  const json& fp = in.section_of(b, "body", "base_footprint");
  const auto half = in.numbers(fp.contains("half_extents") ? fp["half_extents"] : json(),
                               "body.base_footprint.half_extents", 2);
  out.base_half_extents = Eigen::Vector2d(half[0], half[1]);
  if (!(out.base_half_extents.array() > 0.0).all())
    in.fail("body.base_footprint.half_extents", "must be positive");
  out.base_height_m = in.positive(fp, "body.base_footprint", "height_m");
  out.max_base_translation_m = in.positive(b, "body", "max_base_translation_m");
  out.max_base_rotation_rad = in.positive(b, "body", "max_base_rotation_rad");
  out.rate_hz = in.positive(b, "body", "rate_hz", 50.0);
  if (const json* self = in.find(b, "body", "self_obstacles")) {
    if (!self->is_array()) in.fail("body.self_obstacles", "must be a list of boxes and spheres");
    for (std::size_t k = 0; k < self->size(); ++k) {
      const std::string f = "body.self_obstacles[" + std::to_string(k) + "]";
      const json& o = (*self)[k];
      safety::Obstacle ob;
      ob.name = in.string(o, f, "name");
      const std::string shape = in.string(o, f, "shape");
      auto pose = geometry::pose_from_xyzquat(in.numbers(
          o.is_object() && o.contains("pose_xyzquat") ? o["pose_xyzquat"] : json(),
          f + ".pose_xyzquat", 7));
      if (!pose) in.fail(f + ".pose_xyzquat", pose.error().message);
      if (shape == "box") {
        ob.shape = safety::Obstacle::Shape::box;
        const auto h = in.numbers(o.contains("half_extents") ? o["half_extents"] : json(),
                                  f + ".half_extents", 3);
        ob.half_extents = Eigen::Vector3d(h[0], h[1], h[2]);
        if (!(ob.half_extents.array() > 0).all()) in.fail(f + ".half_extents", "must be positive");
      } else if (shape == "sphere") {
        ob.shape = safety::Obstacle::Shape::sphere;
        ob.radius_m = in.positive(o, f, "radius_m");
      } else {
        in.fail(f + ".shape", "must be box or sphere");
      }
      ob.attached = out.mount_in_attach.front().inverse() * *pose;
      out.self_obstacles.push_back(std::move(ob));
    }
  }
  return out;
}

}  // namespace

int MobileBody::index(const std::string& joint) const {
  for (size_t i = 0; i < joints.size(); ++i)
    if (joints[i].name == joint) return static_cast<int>(i);
  return -1;
}

Eigen::VectorXd MobileBody::home() const {
  Eigen::VectorXd q(static_cast<Eigen::Index>(joints.size()));
  for (size_t i = 0; i < joints.size(); ++i) q[static_cast<Eigen::Index>(i)] = joints[i].home;
  return q;
}

geometry::Pose MobileBody::mount(size_t arm, const Eigen::VectorXd& b) const {
  const auto& idx = mount_joints.at(arm);
  Eigen::VectorXd q(static_cast<Eigen::Index>(idx.size()));
  for (size_t k = 0; k < idx.size(); ++k) q[static_cast<Eigen::Index>(k)] = b[idx[k]];
  return mount_chains[arm].fk(q);
}

json resolve_profile_json(const std::filesystem::path& file) {
  std::set<std::string> seen;
  return resolve(file, seen, "");
}

RobotProfile load_robot_profile(const std::string& name_or_path) {
  const auto file = profile_path(name_or_path, std::filesystem::current_path());
  return parse_robot_profile(resolve_profile_json(file), file);
}

RobotProfile parse_robot_profile(const json& j, const std::filesystem::path& file) {
  const std::string f = file.string();
  if (!j.is_object()) throw std::runtime_error("robot profile " + f + ": must be an object");
  const Fields in(j, f);
  RobotProfile p;
  p.resolved = j;
  p.name = in.string(j, "", "name");
  p.urdf = asset_dir() / in.string(j, "", "urdf");
  if (const json* mjcf = in.find(j, "", "mjcf")) {
    if (!mjcf->is_string()) in.fail("mjcf", "must be a path relative to assets/");
    p.mjcf = asset_dir() / mjcf->get<std::string>();
  }
  p.base_link = in.string(j, "", "base_link");
  p.tcp_link = in.string(j, "", "tcp_link");
  p.flange_link = in.string(j, "", "flange_link", p.tcp_link);
  try {
    if (const json* off = in.find(j, "", "tcp_offset_xyzquat")) {
      // A calibrated TCP (docs/hardware.md): its pose on the flange replaces the URDF's.
      std::vector<double> v;
      if (off->is_array())
        for (const auto& x : *off)
          if (x.is_number()) v.push_back(x.get<double>());
      auto pose = geometry::pose_from_xyzquat(v);
      if (!off->is_array() || v.size() != off->size() || !pose)
        in.fail("tcp_offset_xyzquat", "must be the TCP's pose on the flange [x, y, z, qx, qy, qz, qw]");
      if (pose->position.norm() > 0.5) in.fail("tcp_offset_xyzquat", "is more than 0.5 m from the flange");
      p.model = kinematics::ArmModel::from_urdf_file(p.urdf, p.base_link, p.flange_link)
                    .with_tool(*pose, p.tcp_link);
    } else {
      p.model = kinematics::ArmModel::from_urdf_file(p.urdf, p.base_link, p.tcp_link);
    }
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    if (what.rfind("robot profile ", 0) == 0) throw;
    throw std::runtime_error("robot profile " + f + ": urdf: " + what);
  }
  const int dof = p.model.dof();

  const json& m = in.section("motion");
  auto& s = p.motion.sampling;
  s.rate_hz = in.positive(m, "motion", "trajectory_rate_hz");
  s.translation_step_m = in.positive(m, "motion", "translation_step_m");

  const std::string metric =
      in.string(m, "motion", "sampling_metric", std::string("euclidean"));
  if (metric != "euclidean" && metric != "per_axis_rot6d")
    in.fail("motion.sampling_metric", "must be euclidean or per_axis_rot6d");
  s.per_axis_rot6d = metric == "per_axis_rot6d";
  s.rotation_step_rad = s.per_axis_rot6d ? in.positive(m, "motion", "rotation_step_rad", 0.035)
                                         : in.positive(m, "motion", "rotation_step_rad");
  if (s.per_axis_rot6d) {
    // One sample per tick: the speeds are the steps at the rate (paper, Robot Configurations).
    s.rotation_step_rot6d = in.positive(m, "motion", "rotation_step_rot6d");
    s.linear_speed_mps = in.positive(m, "motion", "tcp_linear_speed_mps",
                                     s.translation_step_m * s.rate_hz);
    s.angular_speed_radps = in.positive(m, "motion", "tcp_angular_speed_radps",
                                        s.rotation_step_rad * s.rate_hz);
  } else {
    s.linear_speed_mps = in.positive(m, "motion", "tcp_linear_speed_mps");
    s.angular_speed_radps = in.positive(m, "motion", "tcp_angular_speed_radps");
  }
  auto& jl = p.motion.joint_limits;
  if (in.find(m, "motion", "joint_velocity_limit_radps") &&
      in.find(m, "motion", "joint_velocity_cap_radps"))
    in.fail("motion.joint_velocity_cap_radps",
            "and motion.joint_velocity_limit_radps cannot both be given");
  if (in.find(m, "motion", "joint_velocity_limit_radps"))
    jl.velocity = in.per_joint(m, "motion", "joint_velocity_limit_radps", dof);
  else if (in.find(m, "motion", "joint_velocity_cap_radps"))
    jl.velocity = p.model.limits().velocity;  // capped below
  else
    jl.velocity = in.per_joint(m, "motion", "joint_velocity_sdk_radps", dof) *
                  in.positive(m, "motion", "joint_velocity_scale", 1.0);
  // Morphi Kino: min(cap, URDF velocity) per joint (paper's table).
  if (in.find(m, "motion", "joint_velocity_cap_radps"))
    jl.velocity = p.model.limits().velocity.cwiseMin(
        in.positive(m, "motion", "joint_velocity_cap_radps"));
  if (!jl.velocity.allFinite() || !(jl.velocity.array() > 0.0).all())
    in.fail("motion.joint_velocity_cap_radps", "needs a positive URDF velocity on every joint");
  // Absent with the per-axis/rot6d metric: no acceleration or jerk limit after IK (Morphi
  // Kino, paper's table). Other profiles must give both.
  const auto unbounded = [&](const char* key) {
    return in.find(m, "motion", key) || !s.per_axis_rot6d
               ? in.per_joint(m, "motion", key, dof)
               : Eigen::VectorXd::Constant(dof, INFINITY).eval();
  };
  jl.acceleration = unbounded("joint_acceleration_limit_radps2");
  jl.jerk = unbounded("joint_jerk_limit_radps3");
  auto& ik = p.motion.ik;
  ik.numerical_tolerance_m = in.positive(m, "motion", "ik_numerical_tolerance_m");
  ik.numerical_tolerance_rad = in.positive(m, "motion", "ik_numerical_tolerance_rad");
  ik.execution_tolerance_m = in.positive(m, "motion", "ik_execution_tolerance_m");
  ik.execution_tolerance_rad = in.positive(m, "motion", "ik_execution_tolerance_rad");
  ik.max_iterations = in.count(m, "motion", "ik_max_iterations", 100);
  ik.null_space_gain = in.non_negative(m, "motion", "ik_null_space_gain", 0.0);
  p.motion.start_delay_s = in.non_negative(m, "motion", "start_delay_s");
  p.motion.final_hold_s = in.non_negative(m, "motion", "final_hold_s");
  p.motion.time_scale_margin = in.number(m, "motion", "time_scale_margin", 1.001);
  if (!(p.motion.time_scale_margin >= 1.0)) in.fail("motion.time_scale_margin", "must be >= 1");
  p.motion.progress_rise_time_s = in.positive(m, "motion", "progress_rise_time_s", 0.25);
  p.motion.progress_jerk_time_s = in.positive(m, "motion", "progress_jerk_time_s", 0.08);
  p.motion.seed_limit_tolerance_rad =
      in.non_negative(m, "motion", "seed_limit_tolerance_rad", 0.05);
  p.motion.max_joint_step_rad = in.non_negative(m, "motion", "max_joint_step_rad", 0.0);
  p.motion.max_reference_duration_s = in.non_negative(m, "motion", "max_reference_duration_s", 0.0);
  p.motion.max_playback_s = in.non_negative(m, "motion", "max_playback_s", 0.0);
  if (const json* one = in.find(m, "motion", "one_arm_per_call")) {
    if (!one->is_boolean()) in.fail("motion.one_arm_per_call", "must be true or false");
    p.one_arm_per_call = one->get<bool>();
  }
  p.motion.submission = in.string(m, "motion", "submission", std::string("interpolated_streaming"));
  if (p.motion.submission != "interpolated_streaming" &&
      p.motion.submission != "timestamped_trajectory")
    in.fail("motion.submission", "must be interpolated_streaming or timestamped_trajectory");

  const json& st = in.section("settling");
  auto& r = p.settling;
  const auto method =
      motion::settle_method_from_string(in.string(st, "settling", "method", std::string("span")));
  if (!method) in.fail("settling.method", "must be span, speed or final_hold");
  r.method = *method;
  r.position_tolerance_rad = in.positive(st, "settling", "position_tolerance_rad");
  r.min_window_s = in.non_negative(st, "settling", "min_window_s", 0.0);
  r.min_samples = in.count(st, "settling", "min_samples", 10);
  r.max_span_rad = in.positive(st, "settling", "max_span_rad", 0.002);
  r.max_span_rate_radps = in.positive(st, "settling", "max_span_rate_radps", 0.05);
  r.max_speed_radps = in.positive(st, "settling", "max_speed_radps", 0.05);
  r.timeout_s = in.positive(st, "settling", "timeout_s");
  if (in.find(j, "", "tracking_guard_rad"))
    p.tracking_guard_rad = in.positive(j, "", "tracking_guard_rad");

  const json* body = in.find(j, "", "body");
  const json& arms = in.section("arms");
  for (const auto& [arm, mount] : arms.items()) {
    const std::string field = "arms." + arm;
    if (body) {
      // On a mobile body the mount comes from the URDF chain to the arm's base link.
      if (!mount.is_object() || !mount.contains("base_link"))
        in.fail(field, "needs \"base_link\" (the URDF link of the arm's base) on a mobile body");
      p.arms.push_back({arm, {}, in.string(mount, field, "base_link")});
      continue;
    }
    if (!mount.is_object() || !mount.contains("base_pose_xyzquat"))
      in.fail(field, "needs \"base_pose_xyzquat\"");
    auto pose = geometry::pose_from_xyzquat(
        in.numbers(mount["base_pose_xyzquat"], field + ".base_pose_xyzquat", 7));
    if (!pose) in.fail(field + ".base_pose_xyzquat", pose.error().message);
    p.arms.push_back({arm, *pose, {}});
  }
  if (p.arms.empty()) in.fail("arms", "needs at least one arm");
  // Slot order left, right whatever the JSON order (nlohmann sorts keys; keep it explicit).
  std::stable_sort(p.arms.begin(), p.arms.end(),
                   [](const ArmMount& a, const ArmMount& b) { return a.name < b.name; });
  if (body) {
    p.body = parse_body(in, *body, p);
    const Eigen::VectorXd b = p.body->home();
    for (size_t i = 0; i < p.arms.size(); ++i) p.arms[i].base_in_world = p.body->mount(i, b);
  }
  p.scene = in.string(j, "", "scene", std::string("tabletop"));
  if (p.scene.find('/') != std::string::npos || p.scene.find("..") != std::string::npos)
    in.fail("scene", "must be the name of a file in assets/scenes/");
  if (const json* cams = in.find(j, "", "cameras")) {
    if (!cams->is_object()) in.fail("cameras", "must be an object {names, width, height}");
    if (const json* names = in.find(*cams, "cameras", "names")) {
      if (!names->is_array() || names->empty()) in.fail("cameras.names", "must be camera names");
      p.cameras.clear();
      for (const auto& n : *names) {
        if (!n.is_string() || n.get_ref<const std::string&>().empty())
          in.fail("cameras.names", "must hold non-empty strings");
        p.cameras.push_back(n.get<std::string>());
      }
    }
    p.image_width = in.count(*cams, "cameras", "width", 640);
    p.image_height = in.count(*cams, "cameras", "height", 480);
    if (p.image_width > 4096 || p.image_height > 4096)
      in.fail("cameras", "width and height must be at most 4096");
  }
  if (const json* tools = in.find(j, "", "tools")) {
    if (!tools->is_array()) in.fail("tools", "must be a list of embodiment tool names");
    for (const auto& t : *tools) {
      if (!t.is_string()) in.fail("tools", "must hold tool names");
      p.tools.push_back(t.get<std::string>());
    }
    // The body tools drive a mobile body; a fixed rig cannot offer them.
    for (const auto& t : p.tools)
      if ((t == "move_base" || t == "turn_head" || t == "move_waist") && !p.body)
        in.fail("tools", t + " needs a \"body\" section (a mobile embodiment)");
  }
  if (const json* note = in.find(j, "", "prompt_note")) {
    if (!note->is_string()) in.fail("prompt_note", "must be a string");
    p.prompt_note = note->get<std::string>();
  }
  const json* home = in.find(j, "", "home_joints");
  const auto q = home ? in.numbers(*home, "home_joints", static_cast<size_t>(dof))
                      : std::vector<double>(static_cast<size_t>(dof), 0.0);
  p.home_joints = Eigen::Map<const Eigen::VectorXd>(q.data(), dof);
  if (const json* g = in.find(j, "", "gripper")) {
    if (!g->is_object()) in.fail("gripper", "must be an object");
    p.gripper_opening_m = in.non_negative(*g, "gripper", "nominal_opening_m", 0.0);
    p.gripper_travel_m = in.non_negative(*g, "gripper", "finger_travel_m", 0.0);
    p.gripper_contact_margin_m = in.non_negative(*g, "gripper", "contact_margin_m", 0.0);
  }
  const json* safety = in.find(j, "", "safety");
  p.safety = safety::parse_safety_settings(safety ? *safety : json(), "robot profile " + f);
  if (p.body)
    for (const auto& o : p.body->self_obstacles) {
      for (const auto& other : p.safety.obstacles)
        if (other.name == o.name)
          in.fail("body.self_obstacles", "name \"" + o.name + "\" is already an obstacle's");
      p.safety.obstacles.push_back(o);
    }
  // A real robot's camera calibration (issue 17); the simulator's cameras are exact.
  if (const json* cal = in.find(j, "", "camera_calibration")) {
    if (!cal->is_string() || cal->get_ref<const std::string&>().empty())
      in.fail("camera_calibration", "must be the path of a calibration file (docs/geometry.md)");
    std::filesystem::path path = cal->get<std::string>();
    if (path.is_relative()) path = file.parent_path() / path;
    std::vector<std::string> arms;
    for (const auto& a : p.arms) arms.push_back(a.name);
    try {
      p.camera_calibration = perception::load_camera_calibration(path, arms);
    } catch (const std::exception& e) {
      in.fail("camera_calibration", e.what());
    }
  }
  return p;
}

}  // namespace gptpolicy::robot
