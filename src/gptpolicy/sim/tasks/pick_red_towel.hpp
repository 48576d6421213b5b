// Pick Red Towel (kind "towel", paper Case 1): a red towel (a MuJoCo composite cloth, cloth.hpp)
// lies flat at a seeded pose in front of the right arm with slight seeded wrinkles; the right
// gripper must hold it lifted clear of the table. The cloth's nodes are spheres with nothing to
// collide with between them, so a pad can come down in the gap between two rows and pinch the
// edge node against the other pad.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "gptpolicy/sim/cloth.hpp"
#include "gptpolicy/sim/task.hpp"

namespace gptpolicy::sim::tasks {

//! The scene's numbers (assets/tasks/pick_red_towel.json "towel", "placement", "success").
struct TowelSpec {
  ClothSpec cloth;
  double x_low = 0.3, x_high = 0.38, y_low = -0.22, y_high = -0.12;  //!< towel centre (world)
  double yaw_abs_max = 0.7854;          //!< heading of the towel's grid, uniform in [-max, max]
  double settle_s = 0.4;                //!< simulated settling after placement
  int noslip_iterations = 0;            //!< MuJoCo's no-slip solver passes for this scene (0: off)
  double lift_min_m = 0.05;             //!< the towel's lowest point above the table top
  double closed_min_normalized = 0.02;  //!< a gripper measured below this closed on nothing
};

//! Row-major indices (i * count + j) of the middle node of each edge of the grid.
std::vector<int> towel_edge_middles(const ClothSpec& cloth);
//! The node one step from edge node `edge` towards the grid's centre.
int towel_inner_neighbour(const ClothSpec& cloth, int edge);
//! Of the edge-middle nodes, the one nearest `point` horizontally.
int towel_nearest_edge_middle(const ClothSpec& cloth, const std::vector<Eigen::Vector3d>& nodes,
                              const Eigen::Vector2d& point);

class PickRedTowelTask : public Task {
 public:
  //! Reads the kind's fields of spec; throws std::runtime_error naming the field.
  PickRedTowelTask(const nlohmann::json& spec, TaskInfo info);
  const TowelSpec& spec() const { return spec_; }

  std::string objects_xml() const override;
  //! Arms home, the towel flat at a seeded centre and heading with seeded wrinkles, settled.
  void reset(SimRobot& robot, std::uint32_t seed) const override;
  //! Success: both right finger pads touch towel nodes, the right gripper is not fully closed
  //! (above closed_min_normalized) and the towel's lowest point is at least lift_min_m above
  //! the table. Progress: 0 until held, then 0.3 + 0.7 x min(lowest / lift_min, 1); 1 only on
  //! success.
  TaskCheck check(SimRobot& robot) const override;
  std::unique_ptr<Oracle> make_oracle(SimRobot& robot) const override;

  //! The four edge-middle nodes and the four corners.
  std::vector<std::string> human_graspable() const override;
  //! The hand reaches over the far edge (+x, the human's side), pinches its middle node, lifts
  //! the towel clear, holds it up, lays it down again and withdraws.
  HumanScript human_script(SimRobot& robot, std::uint32_t seed) const override;
  bool has_human_demo() const override { return true; }

  //! Index of the right arm in robot.arm_names() (the last arm when none is called "right").
  static int right_arm(const SimRobot& robot);
  //! Whether both right finger pads touch towel nodes now.
  bool right_pads_on_towel(const SimRobot& robot) const;

 private:
  TowelSpec spec_;
  nlohmann::json oracle_;  //!< the oracle's parameters
};

//! The kind's factory for task_kinds().
std::unique_ptr<Task> make_pick_red_towel(const nlohmann::json& spec, TaskInfo info);

}  // namespace gptpolicy::sim::tasks
