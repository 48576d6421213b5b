// Lemon To Pink Plate (kind "hidden_plate", paper Case 7): a pink plate hidden under a towel (a
// composite cloth draped over it) and a lemon elsewhere on the table; the lemon must end resting
// on the plate, released. The scripted oracle lifts the towel off the plate by its middle node,
// then picks the lemon and sets it on the plate.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "gptpolicy/sim/cloth.hpp"
#include "gptpolicy/sim/task.hpp"

namespace gptpolicy::sim::tasks {

//! One primitive of the lemon, in its body frame (origin at the middle of its base).
struct LemonGeom {
  std::string type;          //!< sphere, ellipsoid or box
  std::vector<double> size;  //!< MuJoCo's size for the type
  Eigen::Vector3d pos = Eigen::Vector3d::Zero();
  Eigen::Vector4d rgba = Eigen::Vector4d::Ones();
  double mass = 0.01;
  bool collide = true;  //!< false: looks only
};

struct HiddenPlateSpec {
  double plate_radius_m = 0.085;
  double plate_height_m = 0.015;
  double plate_mass_kg = 0.5;
  double plate_friction = 0.4;  //!< sliding; MuJoCo takes the larger of a pair's frictions
  Eigen::Vector4d plate_rgba{0.96, 0.45, 0.66, 1.0};
  std::vector<LemonGeom> lemon;
  double lemon_grasp_height_m = 0.0215;  //!< height of the lemon's widest section
  ClothSpec towel;
  // Seeded regions (world x, y in m; yaw in rad).
  std::array<double, 2> plate_x{0.28, 0.36}, plate_y{-0.05, 0.05};
  double towel_offset_m = 0.01;  //!< the towel's centre within this of the plate's (x and y)
  std::array<double, 2> towel_yaw{-0.3, 0.3};
  std::array<double, 2> lemon_x{0.2, 0.38}, lemon_abs_y{0.2, 0.27};  //!< side of y seeded
  std::array<double, 2> lemon_yaw{-3.14159, 3.14159};
  // The check's thresholds.
  double rest_height_tolerance_m = 0.006;  //!< lemon base above the plate's top
  double edge_margin_m = 0.02;             //!< lemon centre inside the plate's radius minus this
  double tilt_tolerance_rad = 0.349066;
  double open_min = 0.5;             //!< both grippers at least this open (normalized)
  double uncovered_max_share = 0.1;  //!< the plate counts uncovered below this covered share
  double cover_radius_m = 0.03;      //!< a plate point is covered by a towel node this near (xy)
  double lifted_m = 0.01;            //!< a lemon this far off the table, held, is grasped
};

class HiddenPlateTask : public Task {
 public:
  //! Reads "plate", "lemon", "towel", "layout" and "success"; throws std::runtime_error naming
  //! the field.
  HiddenPlateTask(const nlohmann::json& spec, TaskInfo info);
  const HiddenPlateSpec& spec() const { return spec_; }

  std::string objects_xml() const override;
  //! Plate, towel draped over it and lemon at seeded poses, arms home, settled.
  void reset(SimRobot& robot, std::uint32_t seed) const override;
  //! Success: the lemon rests on the plate's top inside its radius minus the margin, upright,
  //! both grippers open and touching neither lemon nor plate. Progress: 1/3 plate uncovered,
  //! 2/3 lemon grasped (or on the plate not yet released), 1 success.
  TaskCheck check(SimRobot& robot) const override;
  std::unique_ptr<Oracle> make_oracle(SimRobot& robot) const override;

  //! Sample points of the plate's top disc (world), from the simulation now.
  std::vector<Eigen::Vector3d> plate_points(SimRobot& robot) const;
  //! The share of plate_points with a towel node above and within cover_radius_m.
  double covered_share(SimRobot& robot) const;

 private:
  HiddenPlateSpec spec_;
};

//! The registered factory of kind "hidden_plate" (task.cpp).
std::unique_ptr<Task> make_hidden_plate(const nlohmann::json& spec, TaskInfo info);

}  // namespace gptpolicy::sim::tasks
