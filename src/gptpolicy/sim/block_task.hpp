// Block-arrangement tasks (kind "blocks": Arrange T Shape, the bare tabletop): free boxes at
// seeded poses, each with an optional target slot; success when every block rests in its slot.
#pragma once

#include <Eigen/Core>
#include <optional>

#include "gptpolicy/sim/task.hpp"

namespace gptpolicy::sim {

struct BlockSpec {
  std::string name;
  Eigen::Vector3d half_size;
  Eigen::Vector4d rgba;
  double mass = 0.05;
  std::optional<Eigen::Vector3d> target;  //!< world x, y (m) and yaw (rad) of its slot
  nlohmann::json start;                   //!< optional own start region {"x": [..], "y": [..]}
};

struct SuccessRule {
  double position_tolerance_m = 0.015;
  double yaw_tolerance_rad = 0.261799;
  double rest_height_tolerance_m = 0.005;
  double gripper_open_min = 0.5;
};

class BlockArrangementTask : public Task {
 public:
  //! Reads "blocks", "placement" and "success" of spec; throws std::runtime_error naming the
  //! field.
  BlockArrangementTask(const nlohmann::json& spec, TaskInfo info);
  const std::vector<BlockSpec>& blocks() const { return blocks_; }
  bool has_targets() const { return success_.has_value(); }
  const std::optional<SuccessRule>& success_rule() const { return success_; }

  std::string objects_xml() const override;
  void reset(SimRobot& robot, std::uint32_t seed) const override;
  //! Every block within the rule's tolerances of its slot, resting, untouched, grippers open;
  //! progress: the share of blocks in place.
  TaskCheck check(SimRobot& robot) const override;
  std::unique_ptr<Oracle> make_oracle(SimRobot& robot) const override;
  //! Blocks at their targets (the same for every seed).
  perception::Image render_goal(const robot::RobotProfile& profile, std::uint32_t seed,
                                int width = 640, int height = 480) const override;
  //! The blocks (a task with targets; none without).
  std::vector<std::string> human_graspable() const override;
  //! The human picks each block, in the file's order, from where it lies and places it in its
  //! slot, square to the table: above, down, grasp, up, over the slot, down, release, up.
  HumanScript human_script(SimRobot& robot, std::uint32_t seed) const override;
  bool has_human_demo() const override { return has_targets(); }

 private:
  std::vector<BlockSpec> blocks_;
  nlohmann::json placement_;
  std::optional<SuccessRule> success_;
};

}  // namespace gptpolicy::sim
