// Midpoint triangulation of two viewing rays: the point halfway between their closest points,
// valid only in front of both cameras, with enough parallax and rays that nearly meet.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string_view>

namespace gptpolicy::perception {

struct Ray {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  Eigen::Vector3d direction = Eigen::Vector3d::UnitZ();  //!< any non-zero length
};

struct TriangulationLimits {
  double min_parallax_rad = 0.05;  //!< below this the depth is too uncertain
  double max_gap_m = 0.01;         //!< rays farther apart than this do not see one point
};

//! Why a triangulation is (not) a usable point.
enum class TriangulationStatus {
  valid,
  parallel,       //!< no closest points: the rays are (nearly) parallel
  behind_camera,  //!< the closest point lies behind one of the cameras
  low_parallax,   //!< the rays meet at too small an angle
  rays_apart,     //!< the closest points are farther apart than the limit
};

std::string_view to_string(TriangulationStatus s);

struct Triangulation {
  TriangulationStatus status = TriangulationStatus::parallel;
  double parallax_rad = 0.0;                //!< angle between the rays
  std::optional<Eigen::Vector3d> midpoint;  //!< set unless the rays are parallel
  double gap_m = 0.0;                       //!< distance of the two closest points
  double depth_a = 0.0, depth_b = 0.0;  //!< signed distances along each ray to its closest point
  bool valid() const { return status == TriangulationStatus::valid; }
};

Triangulation triangulate_midpoint(const Ray& a, const Ray& b,
                                   const TriangulationLimits& limits = {});

}  // namespace gptpolicy::perception
