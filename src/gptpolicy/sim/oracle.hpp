// The scripted oracle of block-arrangement tasks: reads privileged simulator state and replies
// with the same JSON tool calls a model would send, one decision at a time. Its pick and place
// of one block (BlockPickPlace) serves other tasks with cube-like pieces too.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "gptpolicy/sim/block_task.hpp"
#include "gptpolicy/sim/sim_robot.hpp"
#include "gptpolicy/sim/task.hpp"

namespace gptpolicy::sim {

//! One block picked from where it lies and set down at a target with one arm, through the tool
//! calls a model sends: above it, open, descend, close, carry and lower, release, lift and park;
//! a missed grasp is retried from above (three times).
class BlockPickPlace {
 public:
  //! body: a free box of half height half_height_m resting on the table; target: world x, y
  //! (m) and yaw (rad) of its place on the table.
  BlockPickPlace(SimRobot& robot, std::string body, double half_height_m, int arm,
                 const Eigen::Vector3d& target);
  //! The next call, or nullopt when the block is placed and the arm parked, or given up.
  std::optional<std::string> next();
  //! The grasp missed more often than it is retried.
  bool gave_up() const { return gave_up_; }
  int arm() const { return arm_; }
  const std::string& body() const { return body_; }

 private:
  enum class Phase { approach, open, descend, close, transport, release, retreat, over };
  SimRobot& robot_;
  std::string body_;
  double half_;
  int arm_;
  Eigen::Vector3d target_;
  Phase phase_ = Phase::approach;
  int retries_ = 0;
  double yaw_ = 0.0;
  bool gave_up_ = false;

  Eigen::Vector3d in_base(const Eigen::Vector3d& world) const;
  std::string move(const std::vector<Eigen::Vector4d>& poses, const std::string& note) const;
  std::string gripper(double opening, const std::string& note) const;
};

class PickPlaceOracle : public Oracle {
 public:
  //! task must have block targets; robot is the simulator the episode runs in.
  PickPlaceOracle(const BlockArrangementTask& task, SimRobot& robot);
  std::string next_reply() override;

 private:
  const BlockArrangementTask& task_;
  SimRobot& robot_;
  std::vector<int> attempts_;  //!< per block
  std::optional<BlockPickPlace> current_;

  bool pick_next_block();
  bool in_place(int block) const;
};

}  // namespace gptpolicy::sim
