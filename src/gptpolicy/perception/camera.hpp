// Pinhole camera: intrinsics and the camera's pose in the world, in the OpenCV convention
// (x right, y down, z forward out of the lens).
#pragma once

#include <optional>
#include <string>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "gptpolicy/geometry/pose.hpp"

namespace gptpolicy::perception {

struct CameraModel {
  std::string name;
  int width = 0;
  int height = 0;
  double fx = 0.0, fy = 0.0, cx = 0.0, cy = 0.0;  //!< pixels; origin at the top-left corner
  geometry::Pose world_from_camera;               //!< extrinsics at capture time

  //! Pixel of a world point, or nullopt when it is behind the camera.
  std::optional<Eigen::Vector2d> project(const Eigen::Vector3d& world_point) const;
  //! Unit direction in the world of the ray through a pixel.
  Eigen::Vector3d ray(const Eigen::Vector2d& pixel) const;
  nlohmann::json to_json() const;
};

//! Square-pixel pinhole intrinsics of a width x height image with vertical field of view
//! fovy_rad, principal point at the centre: fy = height / 2 / tan(fovy / 2), fx = fy.
CameraModel pinhole_from_fovy(int width, int height, double fovy_rad);

}  // namespace gptpolicy::perception
