// Movable Exploration (kind "movable_exploration", paper Table 1 Case 8) for a mobile embodiment
// in the room scene: a green bottle stands on the table behind a wall of two movable boxes, out of
// sight of every camera at the start pose, with a yellow basket holding a strawberry behind it.
// Success: the bottle in the basket, released, nothing knocked off the table. The scripted oracle
// drives round to the table's end on the bottle's side, faces the table, takes the bottle with a
// level side grasp and sets it into the basket.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "gptpolicy/sim/task.hpp"

namespace gptpolicy::sim::tasks {

struct MovableExplorationSpec {
  // Layout ranges (world, m and rad); |y| ranges get the seeded side's sign.
  std::array<double, 2> box_x{}, box_a_abs_y{}, box_b_abs_y{}, bottle_x{}, bottle_abs_y{},
      bottle_yaw{}, basket_x{}, basket_abs_y{}, basket_yaw{};
  Eigen::Vector3d box_half = Eigen::Vector3d(0.03, 0.08, 0.10);
  double box_mass_kg = 0.25;
  double bottle_radius_m = 0.03, bottle_half_length_m = 0.06, bottle_mass_kg = 0.12;
  double bottle_grasp_height_m = 0.1;  //!< above its base: where the fingers close
  Eigen::Vector2d basket_inner_half = Eigen::Vector2d(0.094, 0.144);
  double basket_wall_height_m = 0.07, basket_wall_m = 0.006, basket_mass_kg = 0.3;
  double strawberry_radius_m = 0.022;
  // Success thresholds.
  double rim_margin_m = 0.03, off_table_drop_m = 0.05, lifted_m = 0.03;
  // The table top of the room scene (assets/scenes/room.xml).
  double table_top_z = 0.75;
  Eigen::Vector2d table_min = Eigen::Vector2d(1.0, -0.5), table_max = Eigen::Vector2d(1.6, 0.5);
  nlohmann::json oracle = nlohmann::json::object();
};

class MovableExplorationTask : public Task {
 public:
  MovableExplorationTask(const nlohmann::json& spec, TaskInfo info);
  std::string objects_xml() const override;
  void reset(SimRobot& robot, std::uint32_t seed) const override;
  TaskCheck check(SimRobot& robot) const override;
  std::unique_ptr<Oracle> make_oracle(SimRobot& robot) const override;
  const MovableExplorationSpec& spec() const { return spec_; }
  //! The geoms of the bottle (for the pixel check that no camera sees it).
  static std::vector<std::string> bottle_geoms() { return {"bottle_body", "bottle_cap"}; }

 private:
  MovableExplorationSpec spec_;
};

std::unique_ptr<Task> make_movable_exploration(const nlohmann::json& spec, TaskInfo info);

}  // namespace gptpolicy::sim::tasks
