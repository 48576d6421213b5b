#include "gptpolicy/safety/base_check.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include <Eigen/Geometry>

namespace gptpolicy::safety {
namespace {

using Vec2 = Eigen::Vector2d;

// Distance from point p to the oriented rectangle (centre c, axes u v, half extents h).
double point_rect(const Vec2& p, const Vec2& c, const Vec2& u, const Vec2& v, const Vec2& h) {
  const Vec2 d = p - c;
  const double dx = std::max(0.0, std::abs(d.dot(u)) - h.x());
  const double dy = std::max(0.0, std::abs(d.dot(v)) - h.y());
  return std::hypot(dx, dy);
}

std::array<Vec2, 4> corners(const Vec2& c, const Vec2& u, const Vec2& v, const Vec2& h) {
  return {c + h.x() * u + h.y() * v, c - h.x() * u + h.y() * v, c - h.x() * u - h.y() * v,
          c + h.x() * u - h.y() * v};
}

double segment_segment(const Vec2& a0, const Vec2& a1, const Vec2& b0, const Vec2& b1) {
  const auto point_seg = [](const Vec2& p, const Vec2& s0, const Vec2& s1) {
    const Vec2 d = s1 - s0;
    const double t = std::clamp((p - s0).dot(d) / std::max(d.squaredNorm(), 1e-18), 0.0, 1.0);
    return (s0 + t * d - p).norm();
  };
  return std::min({point_seg(a0, b0, b1), point_seg(a1, b0, b1), point_seg(b0, a0, a1),
                   point_seg(b1, a0, a1)});
}

// Two oriented rectangles: 0 when they overlap (separating axis test), else the smallest
// edge-to-edge distance.
double rect_rect(const Vec2& c1, const Vec2& u1, const Vec2& v1, const Vec2& h1, const Vec2& c2,
                 const Vec2& u2, const Vec2& v2, const Vec2& h2) {
  const Vec2 d = c2 - c1;
  bool separated = false;
  for (const Vec2& axis : {u1, v1, u2, v2}) {
    const double r1 = h1.x() * std::abs(u1.dot(axis)) + h1.y() * std::abs(v1.dot(axis));
    const double r2 = h2.x() * std::abs(u2.dot(axis)) + h2.y() * std::abs(v2.dot(axis));
    if (std::abs(d.dot(axis)) > r1 + r2) separated = true;
  }
  if (!separated) return 0.0;
  const auto a = corners(c1, u1, v1, h1), b = corners(c2, u2, v2, h2);
  double best = INFINITY;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j)
      best = std::min(best, segment_segment(a[i], a[(i + 1) % 4], b[j], b[(j + 1) % 4]));
  return best;
}

}  // namespace

std::optional<double> base_obstacle_distance(const BaseFootprint& base, const Eigen::Vector3d& pose,
                                             const Obstacle& o) {
  const Eigen::Matrix3d r = o.pose.orientation.toRotationMatrix();
  // Vertical extent of the obstacle in the world.
  double half_z = 0.0;
  if (o.shape == Obstacle::Shape::box)
    half_z = r.row(2).cwiseAbs().dot(o.half_extents);
  else if (o.shape == Obstacle::Shape::sphere)
    half_z = o.radius_m;
  else
    half_z = 0.5 * o.length_m * std::abs(r(2, 2)) + o.radius_m * std::hypot(r(2, 0), r(2, 1));
  const double z = o.pose.position.z();
  if (z - half_z >= base.height_m || z + half_z <= 0.0) return std::nullopt;

  const Vec2 c(pose.x(), pose.y());
  const Vec2 u(std::cos(pose.z()), std::sin(pose.z())), v(-u.y(), u.x());
  const Vec2 oc = o.pose.position.head<2>();
  if (o.shape != Obstacle::Shape::box) {
    const double radius = o.radius_m;
    return std::max(0.0, point_rect(oc, c, u, v, base.half_extents) - radius);
  }
  const Eigen::Vector3d ox = r.col(0);
  const double yaw = std::atan2(ox.y(), ox.x());
  const Vec2 ou(std::cos(yaw), std::sin(yaw)), ov(-ou.y(), ou.x());
  return rect_rect(c, u, v, base.half_extents, oc, ou, ov, o.half_extents.head<2>());
}

std::optional<BaseContact> check_base_path(const BaseFootprint& base,
                                           const std::vector<Eigen::Vector3d>& poses,
                                           const std::vector<Obstacle>& obstacles,
                                           double margin_m) {
  for (size_t k = 0; k < poses.size(); ++k)
    for (const auto& o : obstacles) {
      if (o.attached) continue;  // the robot's own body moves with the base
      const auto d = base_obstacle_distance(base, poses[k], o);
      if (d && *d < margin_m) return BaseContact{static_cast<int>(k), o.name, *d};
    }
  return std::nullopt;
}

}  // namespace gptpolicy::safety
