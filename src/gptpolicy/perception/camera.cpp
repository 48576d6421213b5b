#include "gptpolicy/perception/camera.hpp"

#include <cmath>

namespace gptpolicy::perception {

std::optional<Eigen::Vector2d> CameraModel::project(const Eigen::Vector3d& world_point) const {
  const Eigen::Vector3d c = world_from_camera.inverse().transform(world_point);
  if (c.z() <= 1e-9) return std::nullopt;
  return Eigen::Vector2d(fx * c.x() / c.z() + cx, fy * c.y() / c.z() + cy);
}

Eigen::Vector3d CameraModel::ray(const Eigen::Vector2d& pixel) const {
  const Eigen::Vector3d c((pixel.x() - cx) / fx, (pixel.y() - cy) / fy, 1.0);
  return (world_from_camera.orientation * c).normalized();
}

CameraModel pinhole_from_fovy(int width, int height, double fovy_rad) {
  CameraModel c;
  c.width = width;
  c.height = height;
  c.fy = 0.5 * height / std::tan(0.5 * fovy_rad);
  c.fx = c.fy;
  c.cx = 0.5 * width;
  c.cy = 0.5 * height;
  return c;
}

nlohmann::json CameraModel::to_json() const {
  return {{"name", name},
          {"width", width},
          {"height", height},
          {"intrinsics", {{"fx", fx}, {"fy", fy}, {"cx", cx}, {"cy", cy}}},
          {"world_from_camera_xyzquat", geometry::to_xyzquat(world_from_camera)},
          {"convention", "opencv: x right, y down, z forward"}};
}

}  // namespace gptpolicy::perception
