#include "gptpolicy/sim/hand_gestures.hpp"

#include <mujoco/mujoco.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "gptpolicy/sim/sim_robot.hpp"

namespace gptpolicy::sim {
namespace {

// One primitive of a gesture in the hand frame: a capsule from a to b, or a box at a with half
// sizes b.
struct GestureGeom {
  std::string name;
  bool box = false;
  Eigen::Vector3d a = Eigen::Vector3d::Zero(), b = Eigen::Vector3d::Zero();
  double radius = 0.0075;
  bool shade = false;  // the forearm, a little darker
};

constexpr double kFinger = 0.0075;  // finger radius (the grasping hand's)

GestureGeom capsule(std::string name, Eigen::Vector3d a, Eigen::Vector3d b,
                    double radius = kFinger) {
  return {std::move(name), false, a, b, radius, false};
}

// Index along the finger to the origin (its tip), the other three curled under the palm's
// front edge, the thumb tucked under the index's base, the forearm behind the palm.
std::vector<GestureGeom> pointing_hand() {
  const std::string p = kPointGeomPrefix;
  std::vector<GestureGeom> g;
  g.push_back({p + "palm", true, {-0.125, -0.024, 0.002}, {0.042, 0.036, 0.012}, 0.0, false});
  g.push_back(capsule(p + "index", {-0.084, 0, 0}, {-kFinger, 0, 0}));
  const double curled_y[] = {-0.019, -0.036, -0.052};
  for (int i = 0; i < 3; ++i) {
    const double y = curled_y[i];
    const std::string n = p + "finger" + std::to_string(i + 2);
    g.push_back(capsule(n + "_base", {-0.086, y, 0.0}, {-0.070, y, -0.021}));
    g.push_back(capsule(n + "_tip", {-0.070, y, -0.021}, {-0.094, y, -0.029}));
  }
  g.push_back(capsule(p + "thumb", {-0.142, 0.014, -0.006}, {-0.097, 0.004, -0.021}, 0.0085));
  GestureGeom arm = capsule(p + "forearm", {-0.168, -0.024, 0.004}, {-0.44, -0.024, 0.05}, 0.032);
  arm.shade = true;
  g.push_back(arm);
  return g;
}

constexpr double kRingRadius = 0.021;  // the ring's centre line: a hole of 2.7 cm inside

Eigen::Vector3d on_ring(double degrees) {
  const double a = degrees * M_PI / 180.0;
  return {kRingRadius * std::cos(a), kRingRadius * std::sin(a), 0.0};
}

// The ring (index curled onto the thumb) round the origin in the palm's plane, the palm beside
// it on +y, the three other fingers fanned out along +x and tilted up out of the palm.
std::vector<GestureGeom> ok_hand() {
  const std::string p = kOkGeomPrefix;
  std::vector<GestureGeom> g;
  g.push_back({p + "palm", true, {-0.064, 0.042, -0.002}, {0.042, 0.036, 0.011}, 0.0, false});
  for (int k = 0; k < 8; ++k)
    g.push_back(
        capsule(p + "ring" + std::to_string(k), on_ring(45.0 * k), on_ring(45.0 * (k + 1))));
  g.push_back(capsule(p + "index_base", {-0.024, 0.012, 0.0}, on_ring(120.0)));
  g.push_back(capsule(p + "thumb", {-0.092, 0.008, -0.004}, on_ring(225.0), 0.009));
  const double base_y[] = {0.024, 0.044, 0.064}, fan_deg[] = {8.0, 21.0, 34.0},
               length[] = {0.074, 0.069, 0.057};
  const double tilt = 12.0 * M_PI / 180.0;  // the fingers rise out of the palm's plane
  for (int i = 0; i < 3; ++i) {
    const double f = fan_deg[i] * M_PI / 180.0;
    const Eigen::Vector3d from(-0.024, base_y[i], 0.0);
    const Eigen::Vector3d dir(std::cos(f) * std::cos(tilt), std::sin(f) * std::cos(tilt),
                              std::sin(tilt));
    g.push_back(capsule(p + "finger" + std::to_string(i + 3), from, from + length[i] * dir));
  }
  GestureGeom arm = capsule(p + "forearm", {-0.108, 0.042, -0.004}, {-0.37, 0.05, -0.06}, 0.032);
  arm.shade = true;
  g.push_back(arm);
  return g;
}

std::string num(double v) {
  std::ostringstream ss;
  ss.precision(6);
  ss << v;
  return ss.str();
}

std::string vec3(const Eigen::Vector3d& v) {
  return num(v.x()) + " " + num(v.y()) + " " + num(v.z());
}

bool starts_with(const char* name, const char* prefix) {
  return name && std::string_view(name).rfind(prefix, 0) == 0;
}

HandGesture gesture_of_geom(const mjModel* m, int g) {
  const char* name = mj_id2name(m, mjOBJ_GEOM, g);
  if (starts_with(name, kPointGeomPrefix)) return HandGesture::point;
  if (starts_with(name, kOkGeomPrefix)) return HandGesture::ok;
  return HandGesture::grasp;
}

int hand_body(const mjModel* m) {
  const int b = mj_name2id(m, mjOBJ_BODY, kHumanHandBody);
  if (b < 0 || m->body_mocapid[b] < 0)
    throw std::runtime_error("hand gestures: the scene has no mocap body \"" +
                             std::string(kHumanHandBody) + "\" (human_hand_xml)");
  return b;
}

// The hand's geoms, checked to include the gestures' own.
std::pair<int, int> hand_geoms(const mjModel* m) {
  const int b = hand_body(m);
  const int first = m->body_geomadr[b], count = m->body_geomnum[b];
  bool point = false, ok = false;
  for (int g = first; g < first + count; ++g) {
    point = point || gesture_of_geom(m, g) == HandGesture::point;
    ok = ok || gesture_of_geom(m, g) == HandGesture::ok;
  }
  if (!point || !ok)
    throw std::runtime_error(
        "hand gestures: the scene's hand has no gesture geoms (human_hand_xml with gestures)");
  return {first, count};
}

double min_jerk(double u) {
  u = std::clamp(u, 0.0, 1.0);
  return u * u * u * (10.0 - 15.0 * u + 6.0 * u * u);
}

}  // namespace

const char* gesture_name(HandGesture gesture) {
  switch (gesture) {
    case HandGesture::grasp:
      return "grasp";
    case HandGesture::point:
      return "point";
    case HandGesture::ok:
      return "ok";
  }
  return "grasp";
}

std::string gesture_geoms_xml() {
  std::string x;
  for (const auto& set : {pointing_hand(), ok_hand()})
    for (const auto& g : set) {
      const char* rgba = g.shade ? kHumanSkinShadeRgba : kHumanSkinRgba;
      x += "<geom name=\"" + g.name + "\"";
      if (g.box)
        x += " type=\"box\" pos=\"" + vec3(g.a) + "\" size=\"" + vec3(g.b) + "\"";
      else
        x += " type=\"capsule\" fromto=\"" + vec3(g.a) + " " + vec3(g.b) + "\" size=\"" +
             num(g.radius) + "\"";
      // Hidden until shown: not drawn (group), touching nothing (contype/conaffinity).
      x += " rgba=\"" + std::string(rgba) + "\" group=\"" + std::to_string(kHiddenGestureGroup) +
           "\" contype=\"0\" conaffinity=\"0\" friction=\"1 0.01 0.001\" condim=\"4\" "
           "mass=\"0.05\"/>\n";
    }
  return x;
}

void set_hand_gesture(SimRobot& robot, HandGesture gesture) {
  // MuJoCo 2.2.2 keeps geom_group and the contact bits in mjModel; this model is the robot's.
  mjModel* m = const_cast<mjModel*>(robot.model());
  const auto [first, count] = hand_geoms(m);
  for (int g = first; g < first + count; ++g) {
    const bool shown = gesture_of_geom(m, g) == gesture;
    m->geom_group[g] = shown ? 0 : kHiddenGestureGroup;
    m->geom_contype[g] = shown ? 1 : 0;
    m->geom_conaffinity[g] = shown ? 1 : 0;
  }
}

HandGesture hand_gesture(const SimRobot& robot) {
  const mjModel* m = robot.model();
  const auto [first, count] = hand_geoms(m);
  for (int g = first; g < first + count; ++g)
    if (m->geom_group[g] != kHiddenGestureGroup) return gesture_of_geom(m, g);
  return HandGesture::grasp;
}

std::vector<int> shown_hand_geoms(const SimRobot& robot) {
  const mjModel* m = robot.model();
  const int b = hand_body(m);
  std::vector<int> out;
  for (int g = m->body_geomadr[b]; g < m->body_geomadr[b] + m->body_geomnum[b]; ++g)
    if (m->geom_group[g] != kHiddenGestureGroup) out.push_back(g);
  return out;
}

void set_hand_pose(SimRobot& robot, const HandKeyframe& pose) {
  const int mocap = robot.model()->body_mocapid[hand_body(robot.model())];
  const Eigen::Quaterniond q = hand_orientation(pose.yaw, pose.pitch);
  mjData* d = robot.data();
  for (int i = 0; i < 3; ++i) d->mocap_pos[3 * mocap + i] = pose.position[i];
  d->mocap_quat[4 * mocap + 0] = q.w();
  d->mocap_quat[4 * mocap + 1] = q.x();
  d->mocap_quat[4 * mocap + 2] = q.y();
  d->mocap_quat[4 * mocap + 3] = q.z();
}

HandKeyframe pointing_pose(const Eigen::Vector3d& fingertip, const Eigen::Vector3d& target) {
  const Eigen::Vector3d d = target - fingertip;
  HandKeyframe k;
  k.position = fingertip;
  k.yaw = std::atan2(d.y(), d.x());
  // hand_orientation tilts the fingers down by a positive pitch.
  k.pitch = std::atan2(-d.z(), d.head<2>().norm());
  return k;
}

std::vector<HandHullSphere> gesture_hull(HandGesture gesture) {
  if (gesture == HandGesture::grasp)
    // The grasping hand of human_hand_xml: palm, fingers and the forearm's axis.
    return {{{0.0, 0.0, 0.03}, 0.06},
            {{-0.12, 0.0, 0.09}, 0.07},
            {{-0.24, 0.0, 0.13}, 0.07},
            {{-0.34, 0.0, 0.17}, 0.04}};
  std::vector<HandHullSphere> out;
  for (const auto& g : gesture == HandGesture::point ? pointing_hand() : ok_hand()) {
    if (g.box) {
      // Cells about as long as the box is thin, each covered by its own bounding sphere.
      const double thin = g.b.minCoeff();
      const Eigen::Vector3i n(static_cast<int>(std::ceil(g.b.x() / thin)),
                              static_cast<int>(std::ceil(g.b.y() / thin)),
                              static_cast<int>(std::ceil(g.b.z() / thin)));
      const Eigen::Vector3d cell = g.b.cwiseQuotient(n.cast<double>());
      for (int i = 0; i < n.x(); ++i)
        for (int j = 0; j < n.y(); ++j)
          for (int k = 0; k < n.z(); ++k) {
            const Eigen::Vector3d c(-g.b.x() + (2 * i + 1) * cell.x(),
                                    -g.b.y() + (2 * j + 1) * cell.y(),
                                    -g.b.z() + (2 * k + 1) * cell.z());
            out.push_back({g.a + c, cell.norm()});
          }
      continue;
    }
    // Spheres along the capsule no farther apart than its radius cover it within 1.2 radii.
    const double length = (g.b - g.a).norm();
    const int n = std::max(1, static_cast<int>(std::ceil(length / g.radius)));
    for (int i = 0; i <= n; ++i)
      out.push_back({g.a + (g.b - g.a) * (static_cast<double>(i) / n), 1.2 * g.radius});
  }
  return out;
}

HandKeyframe blend_hand_poses(const HandKeyframe& from, const HandKeyframe& to, double u) {
  const double s = min_jerk(u);
  HandKeyframe p = to;
  p.position = from.position + s * (to.position - from.position);
  p.yaw = from.yaw + s * std::remainder(to.yaw - from.yaw, 2.0 * M_PI);
  p.pitch = from.pitch + s * (to.pitch - from.pitch);
  return p;
}

}  // namespace gptpolicy::sim
