// The mobile body's tools through the executor (issue 14): the base never drives into the
// scene's obstacles (checked before anything moves, and the MuJoCo base is where it was),
// limits are refused as values with reason codes, one arm per call, and the arms' base frames
// follow the body (a TCP target after a base move is reached in the moved frame).
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "gptpolicy/agent/executor.hpp"
#include "gptpolicy/protocol/request.hpp"
#include "gptpolicy/sim/task.hpp"

namespace gptpolicy::agent {
namespace {

using nlohmann::json;

struct Kino {
  std::unique_ptr<sim::Task> task = sim::make_task("movable_exploration");
  sim::SimRobot robot{robot::load_robot_profile("kino"), task->objects_xml(), {.cameras = false}};
  Executor executor{robot};
  const protocol::ToolCatalog& catalog =
      protocol::ToolCatalog::builtin(protocol::Embodiment::bimanual, robot.profile().tools);
  Kino() { task->reset(robot, 0); }
  Execution call(const std::string& name, json args) {
    args["note"] = "test";
    auto c = protocol::normalize_call(name, args, catalog);
    EXPECT_TRUE(c) << (c ? "" : c.error().message);
    return executor.execute(*c, 0);
  }
  Eigen::Vector3d base() { return robot.body("kino_base").pose.position; }
};

TEST(ExecutorBody, TheBaseDoesNotDriveIntoTheTable) {
  Kino k;
  const auto before = k.base();
  // 1.5 m straight ahead: the table's near edge is at x = 1.0 and the base reaches 0.26 ahead.
  const auto ex = k.call("move_base", {{"forward_m", 1.5}, {"left_m", 0.0}, {"turn_rad", 0.0}});
  ASSERT_EQ(ex.result.status, protocol::ResultStatus::rejected);
  EXPECT_EQ(ex.result.rejection->reason, protocol::Reason::motion_not_executed);
  // The first sample closer than the margin: short of touching (clearance), at the table.
  EXPECT_EQ(ex.result.result["safety_reason"], "clearance");
  EXPECT_EQ(ex.result.result["body_a"], "base");
  EXPECT_EQ(ex.result.result["body_b"], "scene/table");
  EXPECT_LT(ex.result.result["distance_m"].get<double>(), 0.01);
  EXPECT_LT((k.base() - before).norm(), 1e-6);  // nothing moved
  // Short of the table it drives, and the MuJoCo base ends where asked.
  const auto ok = k.call("move_base", {{"forward_m", 0.4}, {"left_m", 0.1}, {"turn_rad", 0.3}});
  ASSERT_EQ(ok.result.status, protocol::ResultStatus::executed) << build_feedback(ok.result).dump();
  EXPECT_NEAR(k.base().x(), before.x() + 0.4, 0.01);
  EXPECT_NEAR(k.base().y(), before.y() + 0.1, 0.01);
  // Moves are relative to the base's heading: forward now is along the turned axis.
  const auto p0 = k.base();
  ASSERT_EQ(k.call("move_base", {{"forward_m", 0.2}, {"left_m", 0.0}, {"turn_rad", 0.0}})
                .result.status,
            protocol::ResultStatus::executed);
  const Eigen::Vector3d d = k.base() - p0;
  EXPECT_NEAR(std::atan2(d.y(), d.x()), 0.3, 0.05);
  EXPECT_NEAR(d.head<2>().norm(), 0.2, 0.01);
}

TEST(ExecutorBody, LimitsAreRefusedWithTheirRanges) {
  Kino k;
  const auto far = k.call("move_base", {{"forward_m", -1.2}, {"left_m", 1.2}, {"turn_rad", 0.0}});
  ASSERT_TRUE(far.result.rejection);
  EXPECT_EQ(far.result.rejection->reason, protocol::Reason::out_of_range);
  const auto spin = k.call("move_base", {{"forward_m", 0.0}, {"left_m", 0.0}, {"turn_rad", 3.0}});
  ASSERT_TRUE(spin.result.rejection);
  EXPECT_EQ(spin.result.rejection->reason, protocol::Reason::out_of_range);
  const auto head = k.call("turn_head", {{"pan_rad", 2.0}, {"tilt_rad", 0.0}});
  ASSERT_EQ(head.result.status, protocol::ResultStatus::rejected);
  ASSERT_TRUE(head.result.rejection);
  EXPECT_EQ(head.result.rejection->reason, protocol::Reason::out_of_range);
  EXPECT_EQ(head.result.rejection->field, "arguments.pan_rad");
  EXPECT_NE(head.result.rejection->message.find("[-1.2"), std::string::npos);
  const auto waist = k.call("move_waist", {{"pitch_rad", -0.5}});
  ASSERT_TRUE(waist.result.rejection);
  EXPECT_EQ(waist.result.rejection->reason, protocol::Reason::out_of_range);
  // Within range they move the head and the waist, not the base.
  const auto b0 = k.base();
  EXPECT_EQ(k.call("turn_head", {{"pan_rad", 0.5}, {"tilt_rad", 0.2}}).result.status,
            protocol::ResultStatus::executed);
  EXPECT_EQ(k.call("move_waist", {{"pitch_rad", 0.2}}).result.status,
            protocol::ResultStatus::executed);
  EXPECT_LT((k.base() - b0).norm(), 0.005);
  const auto m = k.robot.measure_body();
  EXPECT_NEAR(m->position[4], 0.5, 0.01);
  EXPECT_NEAR(m->position[3], 0.2, 0.01);
  // An all-zero base move is refused before anything is planned.
  auto none = protocol::normalize_call(
      "move_base", {{"forward_m", 0.0}, {"left_m", 0.0}, {"turn_rad", 0.0}, {"note", "x"}},
      k.catalog);
  ASSERT_FALSE(none);
  EXPECT_EQ(none.error().reason, protocol::Reason::empty_motion);
}

TEST(ExecutorBody, OneArmPerCall) {
  Kino k;
  const auto tcp = k.robot.measure();
  json target = {{"left", {{"pose_xyzquat", geometry::to_xyzquat(tcp[0].tcp)}}},
                 {"right", {{"pose_xyzquat", geometry::to_xyzquat(tcp[1].tcp)}}}};
  const auto both = k.call("move_to", {{"target", target}});
  ASSERT_EQ(both.result.status, protocol::ResultStatus::rejected);
  ASSERT_TRUE(both.result.rejection);
  EXPECT_EQ(both.result.rejection->reason, protocol::Reason::one_arm_per_call);
  const auto grip = k.call("set_gripper", {{"positions", {{"left", 0.5}, {"right", 0.5}}}});
  ASSERT_TRUE(grip.result.rejection);
  EXPECT_EQ(grip.result.rejection->reason, protocol::Reason::one_arm_per_call);
  EXPECT_EQ(k.call("set_gripper", {{"positions", {{"left", 0.5}, {"right", nullptr}}}})
                .result.status,
            protocol::ResultStatus::executed);
}

// After the base turned and drove, a target in the left arm's base frame is reached there: the
// MuJoCo TCP site, in the world, is the moved mount times the target.
TEST(ExecutorBody, ArmTargetsAreInTheMovedBaseFrame) {
  Kino k;
  ASSERT_EQ(k.call("move_base", {{"forward_m", 0.2}, {"left_m", -0.3}, {"turn_rad", 0.4}})
                .result.status,
            protocol::ResultStatus::executed);
  geometry::Pose target = k.robot.measure()[0].tcp;
  target.position += Eigen::Vector3d(0.03, 0.02, 0.03);
  const auto ex = k.call("move_to", {{"target", {{"left", {{"pose_xyzquat", geometry::to_xyzquat(target)}}},
                                                 {"right", nullptr}}}});
  ASSERT_EQ(ex.result.status, protocol::ResultStatus::executed) << build_feedback(ex.result).dump();
  const int site = mj_name2id(k.robot.model(), mjOBJ_SITE, "left_tcp");
  const Eigen::Vector3d world(k.robot.data()->site_xpos + 3 * site);
  const auto base = k.robot.body("left_base").pose;
  EXPECT_LT((base.transform(target.position) - world).norm(), 0.004);
}

// The plan checks use the moved mounts: an arm-frame target in free space before the base drives
// up to the table lies inside the table top after it, and check_path then refuses it.
TEST(ExecutorBody, ArmPlansAreCheckedAtTheMovedMounts) {
  Kino k;
  geometry::Pose target = k.robot.measure()[0].tcp;
  target.position = {0.62, 0.0, -0.38};  // 0.65 m ahead of the shoulder, below the table top
  const json request = {{"poses", json::array({{{"left", {{"pose_xyzquat", geometry::to_xyzquat(target)}}},
                                                {"right", nullptr}}})}};
  const auto before = k.call("check_path", request);
  ASSERT_EQ(before.result.status, protocol::ResultStatus::answered)
      << build_feedback(before.result).dump();
  ASSERT_FALSE(before.result.result["would_be_refused"].get<bool>())
      << before.result.result.dump();
  ASSERT_EQ(k.call("move_base", {{"forward_m", 0.5}, {"left_m", 0.0}, {"turn_rad", 0.0}})
                .result.status,
            protocol::ResultStatus::executed);
  // The same request in the arm's frame: now 1.15 m from the room's origin, in the table.
  const auto after = k.call("check_path", request);
  ASSERT_EQ(after.result.status, protocol::ResultStatus::answered)
      << build_feedback(after.result).dump();
  EXPECT_TRUE(after.result.result["would_be_refused"].get<bool>()) << after.result.result.dump();
  EXPECT_EQ(after.result.result["failure"]["body_b"], "scene/table");
}

}  // namespace
}  // namespace gptpolicy::agent
