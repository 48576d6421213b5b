// Arrange Fruit (kind "fruit", paper Case 6): four fruits built from primitives, a goal layout
// drawn from the episode's seed (shown by the goal image, judged by the check), a seeded start
// clear of it, and the scripted pick-and-place oracle that builds the layout.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "gptpolicy/sim/task.hpp"

namespace gptpolicy::sim {
class TaskSpecReader;
}

namespace gptpolicy::sim::tasks {

//! One primitive of a fruit, in the fruit's body frame (origin at its base on the table).
struct FruitGeom {
  std::string type;          //!< sphere, ellipsoid, capsule, box or cylinder
  std::vector<double> size;  //!< MuJoCo's size for the type
  Eigen::Vector3d pos = Eigen::Vector3d::Zero();
  std::vector<double> fromto;  //!< capsules: six numbers instead of pos
  Eigen::Vector4d rgba = Eigen::Vector4d::Ones();
  double mass = 0.01;
  bool collide = true;  //!< false: looks only
};

struct FruitSpec {
  std::string name;  //!< body name and identity
  std::vector<FruitGeom> geoms;
  double grasp_height_m = 0.02;  //!< height of the widest section, where the pads close
  double footprint_m = 0.0;      //!< horizontal reach of the geoms from the origin (computed)
};

//! Reads a task file's array of fruits (name, grasp_height_m, geoms), path naming it in errors
//! ("fruits"); throws std::runtime_error through r (the caller's fail() names the field).
std::vector<FruitSpec> read_fruits(TaskSpecReader& r, const nlohmann::json& fruits,
                                   const std::string& path);
//! The fruits' free bodies (origin at the middle of the base), for a task's objects_xml.
std::string fruit_bodies_xml(const std::vector<FruitSpec>& fruits);

//! Where each fruit lies, in the order of fruits(): world x, y (m) and yaw (rad).
using FruitLayout = std::vector<Eigen::Vector3d>;

struct FruitRule {
  double relative_tolerance_m = 0.03;  //!< per fruit, after aligning the layouts' centroids
  double shift_tolerance_m = 0.08;     //!< the centroids' distance
  double rest_height_tolerance_m = 0.006;
  double tilt_tolerance_rad = 0.349066;
  int min_group = 2;  //!< progress: the fewest fruits that have a relative position
};

//! The layout comparison of check(): positions and "resting and released" per fruit against the
//! goal. Pure, so tests and tools compute it on made-up layouts.
struct LayoutMatch {
  std::vector<double> residual_m;                   //!< per fruit, after the centroid alignment
  Eigen::Vector2d shift = Eigen::Vector2d::Zero();  //!< mean of (current - goal)
  int best_group = 0;  //!< the most fruits that fit under one shift (0 below min_group)
  bool success = false;
  double progress = 0.0;
};
LayoutMatch match_layout(const std::vector<Eigen::Vector2d>& current,
                         const std::vector<Eigen::Vector2d>& goal, const std::vector<bool>& resting,
                         const FruitRule& rule);

class FruitArrangementTask : public Task {
 public:
  //! Reads "fruits", "layout" and "success" of spec; throws std::runtime_error naming the field.
  FruitArrangementTask(const nlohmann::json& spec, TaskInfo info);
  const std::vector<FruitSpec>& fruits() const { return fruits_; }
  const FruitRule& rule() const { return rule_; }

  //! The goal layout of a seed: what render_goal shows and check compares against.
  FruitLayout goal_layout(std::uint32_t seed) const;
  //! The start layout of a seed: clear of every goal place, not matching the goal.
  FruitLayout start_layout(std::uint32_t seed) const;
  //! The seed reset() put the robot's scene in (kept in its task marks); throws
  //! std::logic_error when this task did not reset it.
  static std::uint32_t seed_of(const SimRobot& robot);

  std::string objects_xml() const override;
  void reset(SimRobot& robot, std::uint32_t seed) const override;
  //! match_layout on the fruits' poses against goal_layout(seed_of(robot)).
  TaskCheck check(SimRobot& robot) const override;
  std::unique_ptr<Oracle> make_oracle(SimRobot& robot) const override;
  perception::Image render_goal(const robot::RobotProfile& profile, std::uint32_t seed,
                                int width = 640, int height = 480) const override;
  //! Places every fruit at a layout, resting on the table (set-up of tests and renders).
  void place(SimRobot& robot, const FruitLayout& layout) const;

 private:
  std::vector<FruitSpec> fruits_;
  Eigen::Vector2d goal_x_, goal_y_, start_x_, start_y_, yaw_;
  double clearance_m_ = 0.02;
  std::vector<Eigen::Vector2d> bases_;  //!< world x, y of the arm bases the layouts are made for
  double reach_m_ = 0.44;               //!< from a base, for both places of a fruit
  FruitRule rule_;
};

//! Pick and place of each fruit to its goal place with the arm on the fruit's side, through the
//! same tool calls a model sends (PickPlaceOracle's stages, for fruit).
class FruitPickPlaceOracle : public Oracle {
 public:
  FruitPickPlaceOracle(const FruitArrangementTask& task, SimRobot& robot);
  std::string next_reply() override;

 private:
  enum class Phase { approach, open, descend, close, transport, release, retreat };
  const FruitArrangementTask& task_;
  SimRobot& robot_;
  FruitLayout goal_;
  std::vector<int> attempts_;  //!< per fruit
  int fruit_ = -1;             //!< current fruit, -1 between fruits
  int arm_ = 0;
  Phase phase_ = Phase::approach;
  int retries_ = 0;
  double yaw_ = 0.0;                   //!< the tool's yaw now (grasp, then place)
  double grasp_yaw_ = 0.0;             //!< the tool's yaw at the grasp
  std::vector<double> pad_below_tcp_;  //!< per arm: the pads' reach past the TCP (m)
  bool plain_carry_ = false;           //!< the carry with a turn was refused: carry without one

  bool pick_next_fruit();
  bool in_place(int fruit) const;
  Eigen::Vector3d in_base(const Eigen::Vector3d& world) const;
  //! TCP height above the table for grasping and setting down a fruit with the current arm.
  double grasp_z(int fruit) const;
  std::string move(const std::vector<Eigen::Vector4d>& poses, const std::string& note) const;
  std::string gripper(double opening, const std::string& note) const;
  std::string done() const;
};

//! The registered factory of kind "fruit" (task.cpp).
std::unique_ptr<Task> make_arrange_fruit(const nlohmann::json& spec, TaskInfo info);

}  // namespace gptpolicy::sim::tasks
