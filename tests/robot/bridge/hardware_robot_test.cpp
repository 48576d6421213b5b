// The hardware backend against stand-ins for the vendors' parts: sidecar processes that speak
// the driver protocol (tests/robot/bridge/fake_arm.py) and FFmpeg's test source as cameras. It
// is served over the bridge and driven like a real rig: pre-flight, a planned motion, the gripper.
#include "gptpolicy/robot/hardware/hardware_robot.hpp"

#include <gtest/gtest.h>

#include "gptpolicy/motion/planner.hpp"
#include "gptpolicy/robot/bridge/preflight.hpp"
#include "gptpolicy/robot/hardware/ffmpeg_camera.hpp"
#include "gptpolicy/robot/hardware/pipe_arm_driver.hpp"
#include "robot/bridge/served_robot.hpp"

namespace gptpolicy::robot::hardware {
namespace {

const std::string kFakeArm = std::string(GPTPOLICY_SOURCE_DIR) + "/tests/robot/bridge/fake_arm.py";
const std::string kProfile = std::string(GPTPOLICY_SOURCE_DIR) + "/configs/hardware/yam_example.json";

std::unique_ptr<ArmDriver> fake_arm(std::vector<std::string> extra = {}) {
  std::vector<std::string> args = {"python3", kFakeArm};
  for (auto& e : extra) args.push_back(e);
  return std::make_unique<PipeArmDriver>(args, 6, 2.0);
}

std::unique_ptr<CameraSource> test_camera(const RobotProfile& p) {
  return std::make_unique<FfmpegCamera>(
      "testsrc=size=" + std::to_string(p.image_width) + "x" + std::to_string(p.image_height) + ":rate=15",
      p.image_width, p.image_height, std::vector<std::string>{"-re", "-f", "lavfi"});
}

std::unique_ptr<HardwareRobot> rig(std::vector<std::string> left_extra = {}) {
  const auto p = load_robot_profile(kProfile);
  std::vector<std::unique_ptr<ArmDriver>> arms;
  arms.push_back(fake_arm(left_extra));
  arms.push_back(fake_arm());
  std::vector<std::unique_ptr<CameraSource>> cams;
  for (size_t i = 0; i < p.cameras.size(); ++i) cams.push_back(test_camera(p));
  return std::make_unique<HardwareRobot>(p, std::move(arms), std::move(cams));
}

TEST(SidecarProtocol, ReadingsAreCheckedField_by_field) {
  const auto r = parse_arm_reading(R"({"q":[1,2,3,4,5,6],"gripper":0.5})", 6);
  EXPECT_EQ(r.q[5], 6.0);
  EXPECT_EQ(r.dq.size(), 6);
  for (const char* bad : {R"({"q":[1,2,3]})", R"({"q":[1,2,3,4,5,null]})", R"({"q":[1,2,3,4,5,6],"gripper":7})",
                          R"({"q":[1,2,3,4,5,6],"dq":"x"})", "[1]", "nonsense", R"({"error":"CAN bus down"})"})
    EXPECT_THROW(parse_arm_reading(bad, 6), std::runtime_error) << bad;
  try {
    parse_arm_reading(R"({"error":"CAN bus down"})", 6);
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("CAN bus down"), std::string::npos);
  }
}

TEST(CalibratedTcp, TheOffsetOnTheFlangeGivesTheUrdfTcpWhenItIsTheSame) {
  const auto shipped = load_robot_profile("yam");
  const auto lab = load_robot_profile(kProfile);
  Eigen::VectorXd q(6);
  q << 0.3, 1.0, 0.9, -0.2, 0.4, 0.1;
  EXPECT_LT((shipped.model.fk(q).position - lab.model.fk(q).position).norm(), 1e-9);
  EXPECT_LT(geometry::rotation_distance(shipped.model.fk(q), lab.model.fk(q)), 1e-9);
  // A longer finger moves the TCP along the flange's z by exactly that much.
  const auto flange = kinematics::ArmModel::from_urdf_file(shipped.urdf, "base", "flange");
  geometry::Pose off;
  off.position = {0.0, 0.0, 0.15};
  const auto longer = flange.with_tool(off, "tcp");
  const auto f = flange.fk(q);
  EXPECT_LT((longer.fk(q).position - f.transform({0.0, 0.0, 0.15})).norm(), 1e-12);
  EXPECT_EQ(longer.dof(), 6);
}

TEST(HardwareRobot, ServedSidecarArmsPassPreflightAndFollowAPlannedMotion) {
  auto robot = rig();
  test::ServingThread serving(*robot, {});
  auto remote = bridge::RemoteRobot::connect(serving.endpoint(), {});
  const auto report = bridge::preflight(*remote);
  EXPECT_TRUE(report.ok()) << report.to_json().dump(2);

  const auto m = remote->measure();
  motion::Planner planner(remote->profile().model, remote->profile().motion);
  motion::PlanScratch scratch;
  const auto target = *geometry::pose_from_xyzquat(std::array<double, 7>{0.3, 0.0, 0.15, 0, 1, 0, 0});
  const auto plan = planner.plan({{std::nullopt, target}}, {m[0].joint_pos, m[1].joint_pos}, {"left", "right"}, scratch);
  ASSERT_TRUE(plan.accepted);
  const auto r = remote->execute(plan);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_TRUE(r->arms[1].settle.settled) << r->arms[1].to_json().dump();
  // Independent of the report: the arm itself, measured afresh, is at the plan's end.
  const auto after = remote->measure();
  EXPECT_LT((after[1].joint_pos - plan.arms[1].joints.back()).cwiseAbs().maxCoeff(), 0.01);
  EXPECT_LT((after[1].tcp.position - target.position).norm(), 0.005);
  EXPECT_LT((after[0].joint_pos - m[0].joint_pos).cwiseAbs().maxCoeff(), 1e-3) << "the left arm held";
  const auto g = remote->set_gripper({std::nullopt, 0.2});
  ASSERT_TRUE(g) << g.error().message;
  EXPECT_NEAR(remote->measure()[1].gripper_normalized, 0.2, 0.02);
  // Wrist cameras follow the arm: the right one moved with it, the top one did not.
  const auto frames = remote->capture();
  EXPECT_LT((frames[0].model.world_from_camera.position - Eigen::Vector3d(0.32, 0, 0.95)).norm(), 1e-9);
}

TEST(HardwareRobot, APlanThatDoesNotStartAtTheArmOrIsTooFastIsRefusedBeforeAnythingMoves) {
  auto robot = rig();
  const auto before = robot->measure()[1].joint_pos;
  motion::Plan plan;
  plan.accepted = true;
  plan.duration_s = 0.1;
  motion::ArmPlan l, r;
  l.arm = "left";
  r.arm = "right";
  r.moves = true;
  r.times = {0.0, 0.1};
  r.joints = {before, before};
  r.joints[1][0] += 1.0;  // 10 rad/s
  plan.arms = {l, r};
  auto e = robot->execute(plan);
  ASSERT_FALSE(e);
  EXPECT_EQ(e.error().code, "invalid_trajectory");
  EXPECT_NE(e.error().message.find("faster"), std::string::npos) << e.error().message;
  plan.arms[1].joints = {before, before};
  plan.arms[1].joints[0][0] += 0.3;
  plan.arms[1].joints[1][0] += 0.3;
  e = robot->execute(plan);
  ASSERT_FALSE(e);
  EXPECT_NE(e.error().message.find("does not start"), std::string::npos);
  EXPECT_LT((robot->measure()[1].joint_pos - before).cwiseAbs().maxCoeff(), 1e-6);
}

TEST(HardwareRobot, ASidecarThatDiesMidMotionIsAFaultAndLaterCallsSaySoWithoutACrash) {
  auto robot = rig({"--die-after", "60"});
  const auto m = robot->measure();
  motion::Planner planner(robot->profile().model, robot->profile().motion);
  motion::PlanScratch scratch;
  const auto target = *geometry::pose_from_xyzquat(std::array<double, 7>{0.3, 0.05, 0.15, 0, 1, 0, 0});
  const auto plan = planner.plan({{target, std::nullopt}}, {m[0].joint_pos, m[1].joint_pos}, {"left", "right"}, scratch);
  ASSERT_TRUE(plan.accepted);
  const auto e = robot->execute(plan);
  ASSERT_FALSE(e);
  EXPECT_EQ(e.error().code, "tracking_fault");
  EXPECT_NE(e.error().message.find("stopped answering"), std::string::npos) << e.error().message;
  // The dead sidecar's pipe is an error for every later call (no SIGPIPE), and stop() holds on.
  EXPECT_THROW(robot->measure(), std::runtime_error);
  EXPECT_NO_THROW(robot->stop());
  EXPECT_THROW(robot->measure(), std::runtime_error);
}

}  // namespace
}  // namespace gptpolicy::robot::hardware
