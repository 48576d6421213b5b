// The scripted oracle of block-arrangement tasks: reads privileged simulator state and replies
// with the same JSON tool calls a model would send, one decision at a time.
#pragma once

#include <string>
#include <vector>

#include "gptpolicy/sim/sim_robot.hpp"
#include "gptpolicy/sim/block_task.hpp"
#include "gptpolicy/sim/task.hpp"

namespace gptpolicy::sim {

class PickPlaceOracle : public Oracle {
 public:
  //! task must have block targets; robot is the simulator the episode runs in.
  PickPlaceOracle(const BlockArrangementTask& task, SimRobot& robot);
  std::string next_reply() override;

 private:
  enum class Phase { approach, open, descend, close, transport, release, retreat };
  const BlockArrangementTask& task_;
  SimRobot& robot_;
  std::vector<int> attempts_;  //!< per block
  int block_ = -1;             //!< current block, -1 before the first
  int arm_ = 0;
  Phase phase_ = Phase::approach;
  int retries_ = 0;
  double yaw_ = 0.0;

  bool pick_next_block();
  bool in_place(int block) const;
  Eigen::Vector3d block_in_base(int block, int arm) const;
  Eigen::Vector3d target_in_base(int block, int arm) const;
  std::string move(const std::vector<Eigen::Vector4d>& poses, const std::string& note) const;
  std::string gripper(double opening, const std::string& note) const;
  std::string done() const;
};

}  // namespace gptpolicy::sim
