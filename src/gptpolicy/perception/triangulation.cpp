#include "gptpolicy/perception/triangulation.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

namespace gptpolicy::perception {

std::string_view to_string(TriangulationStatus s) {
  switch (s) {
    case TriangulationStatus::valid:
      return "valid";
    case TriangulationStatus::parallel:
      return "parallel";
    case TriangulationStatus::behind_camera:
      return "behind_camera";
    case TriangulationStatus::low_parallax:
      return "low_parallax";
    case TriangulationStatus::rays_apart:
      return "rays_apart";
  }
  return "parallel";
}

Triangulation triangulate_midpoint(const Ray& a, const Ray& b, const TriangulationLimits& limits) {
  Triangulation out;
  const double na = a.direction.norm(), nb = b.direction.norm();
  if (!(na > 0.0) || !(nb > 0.0) || !std::isfinite(na) || !std::isfinite(nb)) return out;
  const Eigen::Vector3d da = a.direction / na, db = b.direction / nb;
  out.parallax_rad = std::acos(std::clamp(da.dot(db), -1.0, 1.0));
  // Closest points a.origin + s da and b.origin + t db: the normal equations of |p(s) - q(t)|^2.
  const Eigen::Vector3d w = a.origin - b.origin;
  const double c = da.dot(db), d = da.dot(w), e = db.dot(w);
  const double den = 1.0 - c * c;
  if (den < 1e-12) return out;
  const double s = (c * e - d) / den, t = (e - c * d) / den;
  const Eigen::Vector3d pa = a.origin + s * da, pb = b.origin + t * db;
  out.midpoint = 0.5 * (pa + pb);
  out.gap_m = (pa - pb).norm();
  out.depth_a = s;
  out.depth_b = t;
  if (s <= 0.0 || t <= 0.0)
    out.status = TriangulationStatus::behind_camera;
  else if (out.parallax_rad <= limits.min_parallax_rad)
    out.status = TriangulationStatus::low_parallax;
  else if (out.gap_m >= limits.max_gap_m)
    out.status = TriangulationStatus::rays_apart;
  else
    out.status = TriangulationStatus::valid;
  return out;
}

}  // namespace gptpolicy::perception
