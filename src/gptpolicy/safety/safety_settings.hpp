// The safety layer's settings (issue 16): the "safety" section of an embodiment profile
// (configs/robots/*.json), every field with a default, so a profile without it is still checked.
// Immutable once loaded; shared by the plan-time checks and the run-time monitor.
#pragma once

#include <Eigen/Core>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "gptpolicy/geometry/pose.hpp"

namespace gptpolicy::safety {

//! A fixed body of the scene, in the world frame (the frame arm mounts are given in).
struct Obstacle {
  enum class Shape { box, sphere, cylinder };
  std::string name;  //!< "table", "top_camera", ...
  Shape shape = Shape::box;
  geometry::Pose pose;                                    //!< centre and orientation, world
  Eigen::Vector3d half_extents = Eigen::Vector3d::Zero();  //!< box
  double radius_m = 0.0, length_m = 0.0;                  //!< sphere; cylinder (along local z)
  //! The fingertip links may touch it (down to fingertip_contact_depth_m): a table, a tray.
  bool contact_zone = false;
  //! Part of a mobile robot's own body (its torso, its head; issue 14): pose is then relative
  //! to arm slot 0's base and moves with it (CollisionModel::set_mounts). Unset: fixed scene.
  std::optional<geometry::Pose> attached;
};

//! Where an arm's TCP may go, a box in that arm's base frame.
struct WorkspaceBox {
  Eigen::Vector3d min_xyz = Eigen::Vector3d::Constant(-1e9);
  Eigen::Vector3d max_xyz = Eigen::Vector3d::Constant(1e9);
};

struct SafetySettings {
  bool enabled = true;              //!< false only through the test-only switch (see executor)
  double min_separation_m = 0.01;   //!< plan time: arm-arm and arm-scene clearance
  double near_miss_m = 0.03;        //!< a plan or a measurement closer than this is a near miss
  double hard_margin_m = 0.003;     //!< run time: measured separation under it stops the arms
  double joint_limit_margin_rad = 0.0;   //!< planned samples stay this far inside the limits
  double max_tcp_travel_m = 1.5;    //!< TCP path length per arm and request
  //! Bound on how fast any two points of the arms approach (m/s): the monitor measures the
  //! separation again only when the arms could have closed the gap to near_miss_m.
  double max_closing_speed_mps = 5.0;
  double fingertip_contact_depth_m = 0.005;  //!< how far a fingertip may press into a zone
  std::vector<std::string> fingertip_links;  //!< links allowed to touch contact zones
  std::vector<std::string> mounted_links;    //!< links that sit on the table (never checked
                                             //!< against contact zones): base, first link
  std::vector<Obstacle> obstacles;           //!< the fixed scene
  std::map<std::string, WorkspaceBox> workspace;  //!< per arm name; missing: unbounded
};

//! Reads a profile's "safety" section (null or missing: defaults). Throws std::runtime_error
//! naming the origin and the field ("configs/robots/yam.json: safety.obstacles[1].radius_m:
//! must be a positive number") for a wrong type, a non-finite or out-of-range number, an
//! unknown key or an unknown shape. Never a raw JSON exception.
SafetySettings parse_safety_settings(const nlohmann::json& section, const std::string& origin);

}  // namespace gptpolicy::safety
