#include "gptpolicy/sim/task.hpp"

#include <gtest/gtest.h>

namespace gptpolicy::sim {
namespace {

TEST(Task, TabletopIsListedAndUnknownTasksNameTheKnownOnes) {
  const auto ids = task_ids();
  EXPECT_NE(std::find(ids.begin(), ids.end(), "tabletop"), ids.end());
  try {
    make_task("juggle");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("tabletop"), std::string::npos);
  }
}

TEST(Task, SameSeedSameSceneAndBlocksRestOnTheTable) {
  const auto task = make_task("tabletop");
  ASSERT_EQ(task->blocks().size(), 5u);
  SimRobot a(robot::load_robot_profile("yam"), task->objects_xml(), {.cameras = false});
  SimRobot b(robot::load_robot_profile("yam"), task->objects_xml(), {.cameras = false});
  task->reset(a, 7);
  task->reset(b, 7);
  EXPECT_EQ(std::vector<double>(a.data()->qpos, a.data()->qpos + a.model()->nq),
            std::vector<double>(b.data()->qpos, b.data()->qpos + b.model()->nq));
  task->reset(b, 8);
  double moved = 0.0;
  for (const auto& blk : task->blocks()) {
    const auto pa = a.body(blk.name).pose.position;
    moved += (pa - b.body(blk.name).pose.position).norm();
    EXPECT_NEAR(pa.z(), blk.half_size.z(), 2e-3) << blk.name;
    EXPECT_GE(pa.x(), 0.2);
    EXPECT_LE(std::abs(pa.y()), 0.23);
  }
  EXPECT_GT(moved, 0.05);
  EXPECT_FALSE(task->check(a).has_criterion);
}

}  // namespace
}  // namespace gptpolicy::sim
