// Pick Up Notebook (kind "notebook", paper Case 2): a thin, wide notebook (a box) lies flat on
// the table, wider than either gripper opens and too thin to pinch from above. It has to be slid
// out over a table edge (or tilted) first; the scripted oracle pushes it over the side edge,
// pinches the overhang with the jaws closing vertically, stands it up on its inner edge and lifts
// it. The human demonstration slides it to the edge with the hand and lifts it by the overhang.
#pragma once

#include <array>
#include <memory>
#include <string>

#include "gptpolicy/sim/task.hpp"

namespace gptpolicy::sim::tasks {

//! The scene's numbers (assets/tasks/pick_up_notebook.json "notebook", "placement", "success").
struct NotebookSpec {
  double length = 0.21, width = 0.15, thickness = 0.012;  //!< box edges along its x, y, z (m)
  double mass = 0.06, friction = 0.8;
  std::array<double, 4> rgba{0.15, 0.35, 0.7, 1.0};
  std::array<double, 2> x_range{0.26, 0.36};          //!< centre x (world)
  std::array<double, 2> y_abs_range{0.16, 0.3};       //!< |centre y| on the seeded side
  std::array<double, 2> yaw_offset_range{-0.3, 0.3};  //!< heading about pi/2 (long side along y)
  double corner_clearance_m = 0.03;      //!< every corner at least this above the table top
  double overhang_full_credit_m = 0.04;  //!< progress: the overhang counted up to this
};

//! The scene's table outline (assets/scenes/tabletop.xml: geom "table"), world frame.
struct TableTop {
  double x_low = -0.15, x_high = 0.75, y_low = -0.65, y_high = 0.65, z = 0.0;
};

class PickUpNotebookTask : public Task {
 public:
  //! Reads the kind's fields of spec; throws std::runtime_error naming the field.
  PickUpNotebookTask(const nlohmann::json& spec, TaskInfo info);
  const NotebookSpec& spec() const { return spec_; }

  std::string objects_xml() const override;
  //! Arms home, the notebook flat at a seeded pose (side, x, |y|, yaw), settled.
  void reset(SimRobot& robot, std::uint32_t seed) const override;
  //! Success: all 8 corners at least corner_clearance_m above the table top. Progress: 0.3 x
  //! overhang beyond the table outline / overhang_full_credit_m (at most 1) + 0.7 x share of the
  //! corners clear; 1 only on success.
  TaskCheck check(SimRobot& robot) const override;
  std::unique_ptr<Oracle> make_oracle(SimRobot& robot) const override;

  std::vector<std::string> human_graspable() const override { return {"notebook"}; }
  //! The hand slides the notebook out over the side edge, takes it by the overhang, lifts it.
  HumanScript human_script(SimRobot& robot, std::uint32_t seed) const override;
  bool has_human_demo() const override { return true; }

  //! The 8 corners of the notebook's box in the world, from its pose and size.
  std::array<Eigen::Vector3d, 8> corners(const SimRobot& robot) const;
  //! How far the notebook's farthest corner lies outside the table outline in x or y (m; 0 when
  //! inside).
  double overhang(const SimRobot& robot) const;
  //! The table's outline from the scene (falls back to assets/scenes/tabletop.xml's numbers).
  static TableTop table_top(const SimRobot& robot);

 private:
  NotebookSpec spec_;
  nlohmann::json oracle_;  //!< the oracle's parameters (assets/tasks/pick_up_notebook.json)
};

//! The kind's factory for task_kinds().
std::unique_ptr<Task> make_pick_up_notebook(const nlohmann::json& spec, TaskInfo info);

}  // namespace gptpolicy::sim::tasks
