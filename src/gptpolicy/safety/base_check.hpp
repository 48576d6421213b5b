// Collision checks of a mobile base's motion (issue 14): the base footprint, a box of the
// profile's half extents at each planned (x, y, yaw), against the fixed obstacles of the
// profile's scene that reach below the footprint's height, in the floor plane, with the
// minimum separation as margin. The arms riding on the body are checked separately, with the
// collision model at the moved mounts.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "gptpolicy/safety/safety_settings.hpp"

namespace gptpolicy::safety {

struct BaseFootprint {
  Eigen::Vector2d half_extents = Eigen::Vector2d::Zero();  //!< along the base's x and y
  double height_m = 0.0;  //!< obstacles entirely above this height are driven under
};

//! The first base pose (x, y, yaw) of a path that comes closer than margin_m to an obstacle.
struct BaseContact {
  int sample = -1;
  std::string obstacle;
  double distance_m = 0.0;  //!< planar distance (0 when overlapping)
};

//! Planar distance between the footprint at (x, y, yaw) and one obstacle (0 when they overlap);
//! nullopt when the obstacle lies wholly above the footprint's height or below the floor.
//! Boxes are taken with their yaw only (their tilt is ignored); spheres and cylinders are discs.
std::optional<double> base_obstacle_distance(const BaseFootprint& base, const Eigen::Vector3d& pose,
                                             const Obstacle& obstacle);

//! The first sample closer than margin_m to any obstacle, or nullopt when the path is clear.
std::optional<BaseContact> check_base_path(const BaseFootprint& base,
                                           const std::vector<Eigen::Vector3d>& poses,
                                           const std::vector<Obstacle>& obstacles,
                                           double margin_m);

}  // namespace gptpolicy::safety
