#include "gptpolicy/robot/bridge/preflight.hpp"

#include <cmath>
#include <sstream>

namespace gptpolicy::robot::bridge {

bool PreflightReport::ok() const {
  for (const auto& c : checks)
    if (!c.ok) return false;
  return !checks.empty();
}

nlohmann::json PreflightReport::to_json() const {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& c : checks) out.push_back({{"check", c.name}, {"ok", c.ok}, {"detail", c.detail}});
  return {{"ok", ok()}, {"checks", out}};
}

namespace {

std::string fmt(double v) {
  std::ostringstream s;
  s.precision(4);
  s << v;
  return s.str();
}

void joint_checks(const RobotProfile& p, const std::vector<ArmMeasurement>& arms,
                  const PreflightLimits& lim, PreflightReport& r) {
  const auto& limits = p.model.limits();
  PreflightCheck joints{"joint_limits", true, ""};
  PreflightCheck tcp{"tcp_calibration", true, ""};
  for (const auto& a : arms) {
    for (int j = 0; j < a.joint_pos.size(); ++j) {
      const double q = a.joint_pos[j];
      if (q < limits.lower[j] || q > limits.upper[j]) {
        joints.ok = false;
        joints.detail += a.arm + " joint " + std::to_string(j + 1) + " at " + fmt(q) +
                         " rad is outside [" + fmt(limits.lower[j]) + ", " + fmt(limits.upper[j]) +
                         "]; ";
      }
    }
    // The server's TCP must be where this side's model puts it: the same URDF, the same offset.
    const geometry::Pose fk = p.model.fk(a.joint_pos);
    const double dm = (fk.position - a.tcp.position).norm();
    const double dr = geometry::rotation_distance(fk, a.tcp);
    if (dm > lim.tcp_tolerance_m || dr > lim.tcp_tolerance_rad) {
      tcp.ok = false;
      tcp.detail += a.arm + ": the reported TCP is " + fmt(1000 * dm) + " mm and " + fmt(dr) +
                    " rad from the profile's FK of its joints; ";
    }
  }
  if (joints.ok) joints.detail = "every joint of " + std::to_string(arms.size()) + " arms inside the URDF limits";
  if (tcp.ok) tcp.detail = "reported TCPs agree with the profile's model within " + fmt(1000 * lim.tcp_tolerance_m) + " mm";
  r.checks.push_back(joints);
  r.checks.push_back(tcp);
}

}  // namespace

PreflightReport preflight(RemoteRobot& robot, const PreflightLimits& lim) {
  PreflightReport r;
  const auto& p = robot.profile();
  const auto& w = robot.welcome();
  r.checks.push_back({"protocol", true,
                      std::string(kProtocolName) + " version " + std::to_string(w.version) + ", server " +
                          w.server + ", session " + w.session});
  r.checks.push_back({"profile", true,
                      p.name + ": " + std::to_string(p.arms.size()) + " arms of " +
                          std::to_string(p.model.dof()) + " joints, " + std::to_string(p.cameras.size()) +
                          " cameras" + (p.body ? ", a mobile body" : "")});
  std::vector<ArmMeasurement> arms;
  try {
    arms = robot.measure();
    r.checks.push_back({"state", true, "measured, robot clock " + fmt(robot.now()) + " s"});
  } catch (const std::exception& e) {
    r.checks.push_back({"state", false, e.what()});
    return r;
  }
  joint_checks(p, arms, lim, r);
  if (!p.body) {
    PreflightCheck mounts{"base_calibration", true, ""};
    const auto m = robot.arm_mounts();
    for (size_t i = 0; i < m.size() && i < p.arms.size(); ++i) {
      const double d = (m[i].position - p.arms[i].base_in_world.position).norm();
      const double a = geometry::rotation_distance(m[i], p.arms[i].base_in_world);
      if (d > lim.mount_tolerance_m || a > 0.01) {
        mounts.ok = false;
        mounts.detail += p.arms[i].name + " base is " + fmt(1000 * d) + " mm from the profile's; ";
      }
    }
    if (mounts.ok) mounts.detail = "arm bases where the profile mounts them";
    r.checks.push_back(mounts);
  }
  std::vector<double> last(p.cameras.size(), -1e300);
  std::vector<PreflightCheck> cams;
  for (const auto& c : p.cameras) cams.push_back({"camera:" + c, true, ""});
  for (int k = 0; k < std::max(1, lim.captures); ++k) {
    std::vector<CameraFrame> frames;
    try {
      frames = robot.capture();
    } catch (const std::exception& e) {
      r.checks.push_back({"cameras", false, e.what()});
      return r;
    }
    for (size_t i = 0; i < frames.size() && i < cams.size(); ++i) {
      const auto& f = frames[i];
      auto& c = cams[i];
      const auto& m = f.model;
      if (f.image.width != p.image_width || f.image.height != p.image_height) {
        c.ok = false;
        c.detail = "image " + std::to_string(f.image.width) + "x" + std::to_string(f.image.height) +
                   ", the profile says " + std::to_string(p.image_width) + "x" + std::to_string(p.image_height);
      } else if (f.image.contrast() < lim.min_contrast) {
        c.ok = false;
        c.detail = "a blank image (contrast " + fmt(f.image.contrast()) + "): covered, dark or not streaming";
      } else if (!(m.cx > 0 && m.cx < m.width && m.cy > 0 && m.cy < m.height) ||
                 m.fx < 0.2 * m.width || m.fx > 20.0 * m.width) {
        c.ok = false;
        c.detail = "implausible intrinsics fx " + fmt(m.fx) + ", principal point (" + fmt(m.cx) + ", " +
                   fmt(m.cy) + ")";
      } else if (k > 0 && !(f.capture_s > last[i])) {
        c.ok = false;
        c.detail = "the capture time did not advance between two captures: a frozen stream";
      } else if (c.ok) {
        c.detail = std::to_string(f.image.width) + "x" + std::to_string(f.image.height) + ", fx " +
                   fmt(m.fx) + ", contrast " + fmt(f.image.contrast()) + ", at " +
                   fmt(m.world_from_camera.position.x()) + " " + fmt(m.world_from_camera.position.y()) + " " +
                   fmt(m.world_from_camera.position.z()) + " m";
      }
      last[i] = f.capture_s;
    }
    // Time must pass between the captures of a live stream; a hold of 0 s moves nothing.
    if (k + 1 < lim.captures) {
      try {
        robot.hold(0.1);
      } catch (const std::exception& e) {
        r.checks.push_back({"hold", false, e.what()});
        return r;
      }
    }
  }
  for (auto& c : cams) r.checks.push_back(c);
  return r;
}

}  // namespace gptpolicy::robot::bridge
