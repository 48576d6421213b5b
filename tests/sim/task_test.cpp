#include "gptpolicy/sim/task.hpp"

#include "gptpolicy/sim/block_task.hpp"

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

// A block task built straight from a spec.
std::unique_ptr<Task> SpecTask(const nlohmann::json& spec) { return make_task_from_spec(spec); }

TEST(Task, ABrokenSpecNamesTheFieldThatIsWrong) {
  const nlohmann::json good = {
      {"id", "t"},
      {"instructions", {{"none", "x"}}},
      {"placement", {{"x", {0.2, 0.4}}, {"y", {-0.2, 0.2}}, {"yaw", {-0.5, 0.5}}}},
      {"blocks", {{{"name", "a"}, {"half_size", {0.02, 0.02, 0.02}}, {"rgba", {1, 0, 0, 1}}}}}};
  EXPECT_NO_THROW(SpecTask(good));
  auto message = [](const nlohmann::json& spec) {
    try {
      SpecTask(spec);
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  auto bad = good;
  bad["blocks"][0]["half_size"] = "big";
  EXPECT_NE(message(bad).find("blocks[0].half_size"), std::string::npos) << message(bad);
  bad = good;
  bad["blocks"][0].erase("rgba");
  EXPECT_NE(message(bad).find("blocks[0].rgba\": is missing"), std::string::npos) << message(bad);
  bad = good;
  bad["success"] = {{"yaw_tolerance_rad", "wide"}};
  EXPECT_NE(message(bad).find("success.yaw_tolerance_rad"), std::string::npos) << message(bad);
  bad = good;
  bad["blocks"] = 3;
  EXPECT_NE(message(bad).find("\"blocks\": is not an array"), std::string::npos) << message(bad);
  EXPECT_NE(message(nlohmann::json::array()).find("is not an object"), std::string::npos);
  bad = good;
  bad.erase("instructions");
  EXPECT_NE(message(bad).find("\"instructions\": is missing"), std::string::npos) << message(bad);
  bad = good;
  bad["instructions"] = {{"goal_image", "x"}};  // no None instruction
  EXPECT_NE(message(bad).find("instructions.none"), std::string::npos) << message(bad);
  bad = good;
  bad["instructions"]["juggling"] = "x";
  EXPECT_NE(message(bad).find("instructions.juggling\": is not a context condition"),
            std::string::npos)
      << message(bad);
  bad = good;
  bad["conditions"] = {"goal_image", 3};
  EXPECT_NE(message(bad).find("conditions[1]"), std::string::npos) << message(bad);
  bad = good;
  bad["kind"] = "origami";
  EXPECT_NE(message(bad).find("\"origami\" is not a task kind (blocks"), std::string::npos)
      << message(bad);
  bad = good;
  bad["thresholds"] = 0.01;
  EXPECT_NE(message(bad).find("\"thresholds\": is not an object"), std::string::npos)
      << message(bad);
  bad = good;
  bad["blocks"][0]["half_size"] = {0.02, 0.02};  // two numbers for a 3-vector
  EXPECT_NE(message(bad).find("blocks[0].half_size\": needs 3 numbers"), std::string::npos)
      << message(bad);
  bad = good;
  bad["placement"]["y"] = {0.2, -0.2};
  EXPECT_NE(message(bad).find("placement.y"), std::string::npos) << message(bad);
  bad = good;
  bad["placement"].erase("yaw");
  EXPECT_NE(message(bad).find("placement.yaw"), std::string::npos) << message(bad);
  bad = good;
  bad["success"] = nlohmann::json::object();  // a success rule, but block a has no target
  EXPECT_NE(message(bad).find("blocks[0].target"), std::string::npos) << message(bad);
}

TEST(Task, SameSeedSameSceneAndBlocksRestOnTheTable) {
  const auto any = make_task("tabletop");
  const auto* task = dynamic_cast<const BlockArrangementTask*>(any.get());
  ASSERT_NE(task, nullptr);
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

// Instructions per condition: a condition's own, then "demonstration" for the three
// demonstration conditions, then the None one.
TEST(Task, EachConditionGetsItsInstruction) {
  const auto task = make_task_from_spec(
      {{"id", "t"},
       {"instructions", {{"none", "plain"}, {"goal_image", "look"}, {"demonstration", "watch"},
                         {"robot_video_action", "numbers"}}},
       {"conditions", {"goal_image", "robot_video"}},
       {"placement", {{"x", {0.2, 0.4}}, {"y", {-0.2, 0.2}}, {"yaw", {-0.5, 0.5}}}},
       {"blocks", nlohmann::json::array()}});
  EXPECT_EQ(task->instruction(), "plain");
  EXPECT_EQ(task->instruction_for("none"), "plain");
  EXPECT_EQ(task->instruction_for("goal_image"), "look");
  EXPECT_EQ(task->instruction_for("robot_video"), "watch");
  EXPECT_EQ(task->instruction_for("human_video"), "watch");
  EXPECT_EQ(task->instruction_for("robot_video_action"), "numbers");
  EXPECT_EQ(task->instruction_for("hri"), "plain");
  EXPECT_TRUE(task->supports("none"));  // always
  EXPECT_TRUE(task->supports("goal_image"));
  EXPECT_FALSE(task->supports("hri"));
  EXPECT_FALSE(task->has_oracle());  // blocks without targets
  const auto d = task->describe();
  EXPECT_EQ(d["kind"], "blocks");
  EXPECT_EQ(d["conditions"], nlohmann::json({"none", "goal_image", "robot_video"}));
  EXPECT_EQ(d["instructions"]["goal_image"], "look");
}

// Every task file loads, and its id is its file's name.
TEST(Task, EveryTaskFileLoadsAndDescribesItself) {
  for (const auto& id : task_ids()) {
    const auto task = make_task(id);
    EXPECT_EQ(task->id(), id);
    const auto d = task->describe();
    EXPECT_FALSE(d["instructions"]["none"].get<std::string>().empty()) << id;
  }
  const auto t = make_task("arrange_t_shape");
  EXPECT_TRUE(t->has_oracle());
  EXPECT_TRUE(t->has_goal_image());
  EXPECT_NE(t->instruction_for("goal_image"), t->instruction());
}

// Progress counts the blocks in place: 0 on a scrambled start, 1 with every block in its slot.
TEST(Task, BlockProgressIsTheShareOfBlocksInPlace) {
  const auto any = make_task("arrange_t_shape");
  const auto& task = dynamic_cast<const BlockArrangementTask&>(*any);
  SimRobot robot(robot::load_robot_profile("yam"), task.objects_xml(), {.cameras = false});
  task.reset(robot, 3);
  auto c = task.check(robot);
  EXPECT_FALSE(c.success);
  EXPECT_LT(c.progress, 0.2 + 1e-9);  // at most one block may start near its slot
  int placed = 0;
  for (const auto& b : task.blocks()) {
    geometry::Pose pose;
    pose.position = {b.target->x(), b.target->y(), b.half_size.z() + 1e-4};
    pose.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(b.target->z(), Eigen::Vector3d::UnitZ()));
    robot.set_body_pose(b.name, pose);
    if (++placed == 2) break;
  }
  robot.hold(0.2);
  c = task.check(robot);
  EXPECT_GE(c.progress, 0.4 - 1e-9);
  EXPECT_LT(c.progress, 1.0);
  for (const auto& b : task.blocks()) {
    geometry::Pose pose;
    pose.position = {b.target->x(), b.target->y(), b.half_size.z() + 1e-4};
    pose.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(b.target->z(), Eigen::Vector3d::UnitZ()));
    robot.set_body_pose(b.name, pose);
  }
  robot.hold(0.2);
  c = task.check(robot);
  EXPECT_TRUE(c.success) << c.details.dump();
  EXPECT_EQ(c.progress, 1.0);
}

}  // namespace
}  // namespace gptpolicy::sim
