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

// The constructor is protected: a test task built straight from a spec.
struct SpecTask : Task {
  explicit SpecTask(const nlohmann::json& spec) : Task(spec) {}
};

TEST(Task, ABrokenSpecNamesTheFieldThatIsWrong) {
  const nlohmann::json good = {
      {"id", "t"},
      {"instruction", "x"},
      {"placement", {{"x", {0.2, 0.4}}, {"y", {-0.2, 0.2}}, {"yaw", {-0.5, 0.5}}}},
      {"blocks", {{{"name", "a"}, {"half_size", {0.02, 0.02, 0.02}}, {"rgba", {1, 0, 0, 1}}}}}};
  EXPECT_NO_THROW(SpecTask{good});
  auto message = [](const nlohmann::json& spec) {
    try {
      SpecTask t(spec);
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
