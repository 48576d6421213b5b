#include "gptpolicy/sim/sim_robot.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <functional>
#include <random>
#include <set>

#include "gptpolicy/geometry/so3.hpp"
#include "gptpolicy/interrupt.hpp"
#include "gptpolicy/sim/human_demonstrator.hpp"
#include "support/arm_plans.hpp"

namespace gptpolicy::sim {
namespace {

const std::vector<std::string> kArms = {"left", "right"};

const char* kBox = R"(<body name="box" pos="0.3 -0.25 0.0201">
  <freejoint name="box"/>
  <geom type="box" size="0.02 0.02 0.02" mass="0.05" rgba="0.2 0.6 0.9 1" friction="1 0.01 0.001" condim="4"/>
</body>)";

using test::down;
using test::plan_right;

using test::half_cosine;
using test::hand_made_plan;

// 0.2 rad on the right arm's first joint at 80 % of the acceleration limit: a motion that does
// not depend on the planner.
motion::Plan smooth_plan(SimRobot& robot) {
  const double duration =
      M_PI * std::sqrt(0.1 / (0.8 * robot.profile().motion.joint_limits.acceleration[0]));
  return hand_made_plan(robot, half_cosine(duration), duration);
}

// Clears the process-wide interrupt flag however a test ends.
struct InterruptGuard {
  ~InterruptGuard() { interrupt::clear(); }
};

// Calls what() once, at the first observer tick at or after simulated time at_s.
void once_at(SimRobot& robot, double at_s, std::function<void(SimRobot&)> what) {
  auto done = std::make_shared<bool>(false);
  robot.set_observer(0.002, [=](SimRobot& r) {
    if (*done || r.now() < at_s) return;
    *done = true;
    what(r);
  });
}

class SimRobotTest : public ::testing::TestWithParam<std::string> {
 protected:
  robot::RobotProfile profile() { return robot::load_robot_profile(GetParam()); }
};

TEST_P(SimRobotTest, MjcfKinematicsMatchTheUrdfModel) {
  SimRobot robot(profile(), "", {.cameras = false});
  const auto& model = robot.profile().model;
  std::mt19937 rng(3);
  for (int trial = 0; trial < 200; ++trial) {
    Eigen::VectorXd q(model.dof());
    for (int i = 0; i < model.dof(); ++i)
      q[i] = std::uniform_real_distribution<double>(model.limits().lower[i],
                                                    model.limits().upper[i])(rng);
    robot.set_arm_joints(trial % 2, q);
    const auto m = robot.measure()[trial % 2];
    const geometry::Pose fk = model.fk(q);
    ASSERT_LT((m.tcp.position - fk.position).norm(), 1e-9) << trial;
    ASSERT_LT(geometry::rotation_distance(m.tcp, fk), 1e-8) << trial;
  }
}

TEST_P(SimRobotTest, HomeHasNoSelfContactAndHoldsStillUnderGravityCompensation) {
  SimRobot robot(profile(), "", {.cameras = false});
  const auto before = robot.measure();
  robot.hold(2.0);
  const auto after = robot.measure();
  for (int a = 0; a < 2; ++a) {
    EXPECT_LT((after[a].joint_pos - before[a].joint_pos).cwiseAbs().maxCoeff(), 0.01) << a;
    EXPECT_LT(after[a].joint_vel.cwiseAbs().maxCoeff(), 0.01);
    EXPECT_NEAR(after[a].gripper_normalized, 1.0, 0.01);
  }
  const mjModel* m = robot.model();
  const mjData* d = robot.data();
  for (int i = 0; i < d->ncon; ++i) {
    const std::string b1 = mj_id2name(m, mjOBJ_BODY, m->geom_bodyid[d->contact[i].geom1]);
    const std::string b2 = mj_id2name(m, mjOBJ_BODY, m->geom_bodyid[d->contact[i].geom2]);
    const bool arm1 = b1.rfind("left_", 0) == 0 || b1.rfind("right_", 0) == 0;
    const bool arm2 = b2.rfind("left_", 0) == 0 || b2.rfind("right_", 0) == 0;
    EXPECT_FALSE(arm1 && arm2) << b1 << " touches " << b2;
  }
}

TEST_P(SimRobotTest, ExecutedPlanEndsWithinTheSettleTolerance) {
  SimRobot robot(profile(), "", {.cameras = false});
  const motion::Plan plan = plan_right(robot, {down(0.3, 0.0, 0.15), down(0.28, 0.05, 0.1)});
  ASSERT_TRUE(plan.accepted) << plan.rejection->message;
  const double t0 = robot.now();
  auto report = robot.execute(plan);
  ASSERT_TRUE(report) << report.error().message;
  const auto& right = report->arms[1];
  EXPECT_TRUE(right.moved);
  EXPECT_TRUE(right.settle.settled) << right.settle.to_json().dump();
  EXPECT_LE((right.measured_joints - right.requested_joints).cwiseAbs().maxCoeff(),
            robot.profile().settling.position_tolerance_rad);
  EXPECT_LT((right.measured_tcp.position - right.requested_tcp.position).norm(), 0.005);
  EXPECT_FALSE(report->arms[0].moved);
  // Simulated time covers start delay, motion and hold.
  EXPECT_GE(robot.now() - t0, plan.start_delay_s + plan.duration_s + plan.final_hold_s - 1e-9);
}

TEST_P(SimRobotTest, GripperClosesOnABoxAndLiftsItWithoutSlip) {
  SimRobot robot(profile(), kBox, {.cameras = false});
  // The box is at (0.3, 0, 0.02) in the right arm's base frame.
  ASSERT_TRUE(robot.execute(plan_right(robot, {down(0.3, 0.0, 0.15)})));
  ASSERT_TRUE(robot.set_gripper({std::nullopt, 1.0}));
  ASSERT_TRUE(robot.execute(plan_right(robot, {down(0.3, 0.0, 0.025)})));
  auto grip = robot.set_gripper({std::nullopt, 0.0});
  ASSERT_TRUE(grip);
  EXPECT_TRUE(grip->arms[1].contact);
  EXPECT_GT(grip->arms[1].measured, 0.3);  // held open by the 4 cm box
  // The blocked finger's reference is brought near the measured opening (a squeeze margin).
  const double margin = robot.profile().gripper_contact_margin_m / robot.profile().gripper_travel_m;
  EXPECT_NEAR(grip->arms[1].submitted, grip->arms[1].measured - margin, 1e-9);
  EXPECT_DOUBLE_EQ(*grip->arms[1].requested, 0.0);
  EXPECT_FALSE(grip->arms[0].requested.has_value());
  const auto tcp_world = [&] {
    return robot.profile().arms[1].base_in_world * robot.measure()[1].tcp;
  };
  const Eigen::Vector3d box_in_tcp_before =
      tcp_world().inverse().transform(robot.body("box").pose.position);
  const double z_before = robot.body("box").pose.position.z();
  auto lift = robot.execute(plan_right(robot, {down(0.3, 0.0, 0.125)}));
  ASSERT_TRUE(lift);
  const Eigen::Vector3d box_in_tcp_after =
      tcp_world().inverse().transform(robot.body("box").pose.position);
  EXPECT_GT(robot.body("box").pose.position.z() - z_before, 0.095);
  EXPECT_LT((box_in_tcp_after - box_in_tcp_before).norm(), 0.002);
  EXPECT_TRUE(robot.measure()[1].gripper_contact);
}

TEST_P(SimRobotTest, CamerasRenderDistinctImagesAndWristViewsMoveWithTheWrists) {
  SimRobot robot(profile(), kBox);
  const auto frames = robot.capture();
  ASSERT_EQ(frames.size(), 3u);
  for (const auto& f : frames) {
    EXPECT_EQ(f.image.width, 640);
    EXPECT_EQ(f.image.height, 480);
    EXPECT_GT(f.image.contrast(), 5.0) << f.camera;
    EXPECT_NEAR(f.model.fy,
                0.5 * 480 / std::tan(0.5 * (f.camera == "top" ? 60.0 : 58.0) * M_PI / 180), 1e-9);
  }
  EXPECT_GT(perception::mean_abs_difference(frames[0].image, frames[1].image), 5.0);
  EXPECT_GT(perception::mean_abs_difference(frames[0].image, frames[2].image), 5.0);
  // The box projects into the top image where it is.
  const auto px = frames[0].model.project(robot.body("box").pose.position);
  ASSERT_TRUE(px.has_value());
  EXPECT_GT(px->x(), 0);
  EXPECT_LT(px->x(), 640);
  ASSERT_TRUE(robot.execute(plan_right(robot, {down(0.3, 0.0, 0.15)})));
  const auto moved = robot.capture();
  EXPECT_GT(perception::mean_abs_difference(frames[2].image, moved[2].image), 5.0)
      << "right wrist view follows the right wrist";
  EXPECT_LT(perception::mean_abs_difference(frames[1].image, moved[1].image), 2.0)
      << "left wrist did not move";
  EXPECT_GT(perception::mean_abs_difference(moved[1].image, moved[2].image), 5.0)
      << "the two wrist views differ once the wrists differ";
  EXPECT_FALSE(moved[2].model.world_from_camera.position.isApprox(
      frames[2].model.world_from_camera.position, 1e-3));
}

TEST_P(SimRobotTest, SameCommandsGiveIdenticalStates) {
  auto run = [&] {
    SimRobot robot(profile(), kBox, {.cameras = false});
    EXPECT_TRUE(robot.execute(plan_right(robot, {down(0.3, 0.0, 0.1)})));
    EXPECT_TRUE(robot.set_gripper({0.5, 0.0}));
    return std::vector<double>(robot.data()->qpos, robot.data()->qpos + robot.model()->nq);
  };
  EXPECT_EQ(run(), run());
}

TEST_P(SimRobotTest, InvalidTrajectoriesAreRefusedAndTheArmsHold) {
  SimRobot robot(profile(), "", {.cameras = false});
  motion::Plan plan = plan_right(robot, {down(0.3, 0.0, 0.15)});
  ASSERT_TRUE(plan.accepted);
  const auto before = robot.measure();
  motion::Plan nan = plan;
  nan.arms[1].joints[5][2] = NAN;
  auto r = robot.execute(nan);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, "invalid_trajectory");
  EXPECT_EQ(r.error().arm, "right");
  motion::Plan beyond = plan;
  beyond.arms[1].joints[7][1] = robot.profile().model.limits().upper[1] + 0.5;
  EXPECT_EQ(robot.execute(beyond).error().code, "invalid_trajectory");
  motion::Plan rushed = plan;
  for (double& t : rushed.arms[1].times) t *= 0.2;  // five times too fast
  EXPECT_EQ(robot.execute(rushed).error().code, "invalid_trajectory");
  motion::Plan refused = plan;
  refused.accepted = false;
  EXPECT_FALSE(robot.execute(refused));
  EXPECT_EQ(robot.set_gripper({2.0, std::nullopt}).error().code, "invalid_command");
  robot.hold(0.5);
  const auto after = robot.measure();
  for (int a = 0; a < 2; ++a)
    EXPECT_LT((after[a].joint_pos - before[a].joint_pos).cwiseAbs().maxCoeff(), 0.01);
}

TEST_P(SimRobotTest, HandMadeStreamsOverTheAccelerationLimitAreRefusedBeforeAnythingMoves) {
  SimRobot robot(profile(), "", {.cameras = false});
  const double limit = robot.profile().motion.joint_limits.acceleration[0];
  const double vmax = robot.profile().motion.joint_limits.velocity[0];
  // Duration for a peak acceleration of factor x the limit: T = pi sqrt(0.1 / (x limit)).
  auto duration_for = [&](double x) { return M_PI * std::sqrt(0.1 / (x * limit)); };
  ASSERT_LT(0.1 * M_PI / duration_for(1.1), vmax) << "the velocity check alone must pass";
  const auto before = robot.measure()[1].joint_pos;
  auto over =
      robot.execute(hand_made_plan(robot, half_cosine(duration_for(1.1)), duration_for(1.1)));
  ASSERT_FALSE(over);
  EXPECT_EQ(over.error().code, "invalid_trajectory");
  EXPECT_EQ(over.error().arm, "right");
  EXPECT_NE(over.error().message.find("acceleration"), std::string::npos) << over.error().message;
  // Constant velocity from the first sample: a step from rest.
  auto jump = robot.execute(hand_made_plan(
      robot, [&](double t) { return 0.5 * vmax * t; }, 0.4));
  ASSERT_FALSE(jump);
  EXPECT_NE(jump.error().message.find("acceleration"), std::string::npos) << jump.error().message;
  EXPECT_TRUE(robot.measure()[1].joint_pos == before) << "a refused plan moves nothing";
  // The same shape slow enough is accepted and executed.
  auto within =
      robot.execute(hand_made_plan(robot, half_cosine(duration_for(0.8)), duration_for(0.8)));
  ASSERT_TRUE(within) << within.error().message;
  EXPECT_NEAR(robot.measure()[1].joint_pos[0] - before[0], 0.2, 0.02);
}

TEST_P(SimRobotTest, PlannedMotionsPassTheSimulatorsStreamCheck) {
  SimRobot robot(profile(), "", {.cameras = false});
  const auto& ms = robot.profile().motion;
  int accepted = 0;
  for (double x : {0.22, 0.3, 0.36})
    for (double y : {-0.08, 0.0, 0.08})
      for (double z : {0.08, 0.2}) {
        const motion::Plan plan = plan_right(robot, {down(x, y, z)});
        if (!plan.accepted) continue;
        ++accepted;
        const double tick = 1.0 / ms.sampling.rate_hz;
        const auto stream =
            reference_stream(plan.arms[1], tick, plan.duration_s + plan.final_hold_s);
        const auto v = check_stream(stream, tick, ms.joint_limits, {}, plan.arms[1].times);
        EXPECT_FALSE(v) << x << " " << y << " " << z << ": " << v->message();
      }
  EXPECT_GE(accepted, 8) << "too few plans to check";  // YAM reaches 9 of the 18 targets
}

TEST_P(SimRobotTest, UnstablePhysicsIsAFaultWithMujocosTextNotASilentReset) {
  SimRobot robot(profile(), "", {.cameras = false});
  const motion::Plan plan = smooth_plan(robot);
  const double t_push = robot.now() + plan.start_delay_s + 0.4 * plan.duration_s;
  Eigen::VectorXd at_push;
  const int site = mj_name2id(robot.model(), mjOBJ_SITE, "right_tcp");
  ASSERT_GE(site, 0);
  const int link = robot.model()->site_bodyid[site];
  once_at(robot, t_push, [&](SimRobot& r) {
    at_push = r.measure()[1].joint_pos;
    r.data()->xfrc_applied[6 * link + 2] = 1e15;  // a force no solver survives
  });
  auto r = robot.execute(plan);
  robot.set_observer(0.0, nullptr);
  ASSERT_FALSE(r) << "MuJoCo reset the state and the motion went on";
  EXPECT_EQ(r.error().code, "simulator_warning");
  EXPECT_NE(r.error().message.find("QACC"), std::string::npos) << r.error().message;
  // Not MuJoCo's reset: time went on, the arms stay where they were, and hold there.
  EXPECT_GE(robot.now(), t_push);
  ASSERT_EQ(at_push.size(), robot.measure()[1].joint_pos.size());
  EXPECT_LT((robot.measure()[1].joint_pos - at_push).cwiseAbs().maxCoeff(), 0.01);
  robot.hold(0.3);
  EXPECT_LT((robot.measure()[1].joint_pos - at_push).cwiseAbs().maxCoeff(), 0.02);
  EXPECT_LT(robot.measure()[1].joint_vel.cwiseAbs().maxCoeff(), 0.05);
  // And the next command runs.
  EXPECT_TRUE(robot.execute(smooth_plan(robot)));
}

TEST_P(SimRobotTest, NanInTheStateIsAFaultNotASilentReset) {
  SimRobot robot(profile(), "", {.cameras = false});
  ASSERT_TRUE(robot.set_gripper({std::nullopt, 1.0}));
  once_at(robot, robot.now() + 0.1, [](SimRobot& r) { r.data()->qvel[r.model()->nv - 1] = NAN; });
  auto g = robot.set_gripper({std::nullopt, 0.0});
  robot.set_observer(0.0, nullptr);
  ASSERT_FALSE(g);
  EXPECT_EQ(g.error().code, "simulator_warning");
  EXPECT_NE(g.error().message.find("QVEL"), std::string::npos) << g.error().message;
  EXPECT_GT(robot.now(), 0.05) << "time was not reset";
}

TEST_P(SimRobotTest, AFatalMujocoErrorDuringMotionIsAFaultAndTheArmsHold) {
  SimRobot robot(profile(), "", {.cameras = false});
  const motion::Plan plan = smooth_plan(robot);
  Eigen::VectorXd at_error;
  once_at(robot, robot.now() + plan.start_delay_s + 0.5 * plan.duration_s, [&](SimRobot& r) {
    at_error = r.measure()[1].joint_pos;
    r.data()->pstack = r.data()->nstack - 2;  // the engine's stack overflows in the next step
  });
  auto r = robot.execute(plan);
  robot.set_observer(0.0, nullptr);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, "simulator_error");
  EXPECT_NE(r.error().message.find("MuJoCo"), std::string::npos) << r.error().message;
  robot.hold(0.3);
  EXPECT_LT((robot.measure()[1].joint_pos - at_error).cwiseAbs().maxCoeff(), 0.02);
  EXPECT_LT(robot.measure()[1].joint_vel.cwiseAbs().maxCoeff(), 0.05);
}

TEST_P(SimRobotTest, AnInterruptStopsTheArmShortOfTheTargetAndHoldsIt) {
  InterruptGuard guard;
  SimRobot robot(profile(), "", {.cameras = false});
  const motion::Plan plan = smooth_plan(robot);
  const Eigen::VectorXd start = robot.measure()[1].joint_pos;
  const Eigen::VectorXd target = plan.arms[1].joints.back();
  const double travel = (target - start).cwiseAbs().maxCoeff();
  Eigen::VectorXd at_interrupt;
  once_at(robot, robot.now() + plan.start_delay_s + 0.5 * plan.duration_s, [&](SimRobot& r) {
    at_interrupt = r.measure()[1].joint_pos;
    interrupt::request();
  });
  auto r = robot.execute(plan);
  robot.set_observer(0.0, nullptr);
  ASSERT_FALSE(r) << "the motion ran to its end";
  EXPECT_EQ(r.error().code, "interrupted");
  EXPECT_TRUE(r.error().interrupted());
  const auto m = robot.measure()[1];
  EXPECT_LT(m.joint_vel.cwiseAbs().maxCoeff(), 0.02) << "at rest";
  EXPECT_GT((m.joint_pos - target).cwiseAbs().maxCoeff(), 0.2 * travel) << "short of the target";
  EXPECT_LT((m.joint_pos - at_interrupt).cwiseAbs().maxCoeff(), 0.25 * travel)
      << "stopped promptly";
  interrupt::clear();
  robot.hold(0.5);
  EXPECT_LT((robot.measure()[1].joint_pos - m.joint_pos).cwiseAbs().maxCoeff(), 0.005) << "holding";
  // Cleared, the next motion runs to its end.
  EXPECT_TRUE(robot.execute(smooth_plan(robot)));
}

TEST_P(SimRobotTest, AnInterruptStopsTheGripper) {
  InterruptGuard guard;
  SimRobot robot(profile(), "", {.cameras = false});
  once_at(robot, robot.now() + 0.05, [](SimRobot&) { interrupt::request(); });
  auto g = robot.set_gripper({0.0, 0.0});
  robot.set_observer(0.0, nullptr);
  ASSERT_FALSE(g);
  EXPECT_EQ(g.error().code, "interrupted");
  EXPECT_GT(robot.measure()[0].gripper_normalized, 0.2) << "stopped before it closed";
}

// MuJoCo's allocations (mju_malloc / mju_free) between install() and the destructor.
struct MujocoAllocations {
  static inline std::set<void*>* live = nullptr;
  std::set<void*> blocks;
  MujocoAllocations() {
    live = &blocks;
    mju_user_malloc = [](size_t n) -> void* {
      void* p = std::aligned_alloc(64, (n + 63) / 64 * 64);
      if (live && p) live->insert(p);
      return p;
    };
    mju_user_free = [](void* p) {
      if (live) live->erase(p);
      std::free(p);
    };
  }
  ~MujocoAllocations() {
    mju_user_malloc = nullptr;
    mju_user_free = nullptr;
    live = nullptr;
  }
};

TEST_P(SimRobotTest, ConstructorsThatThrowFreeEveryMujocoObject) {
  const auto p = profile();
  // MuJoCo's XML loader keeps blocks of the last compiled model: what a robot built and
  // destroyed leaves is the baseline.
  size_t baseline = 0;
  {
    MujocoAllocations a;
    { SimRobot fine(p, "", {.cameras = false}); }
    baseline = a.blocks.size();
  }
  EXPECT_LE(baseline, 2u);
  {
    MujocoAllocations a;
    // The renderer refuses after the model and the data exist.
    EXPECT_THROW(SimRobot(p, "", {.image_width = 100000, .image_height = 480}), std::runtime_error);
    EXPECT_LE(a.blocks.size(), baseline) << "MuJoCo blocks leaked";
  }
  {
    MujocoAllocations a;
    EXPECT_THROW(
        SimRobot(p, "<body><geom type=\"sphere\" size=\"-1\"/></body>", {.cameras = false}),
        std::runtime_error);
    EXPECT_LE(a.blocks.size(), baseline) << "MuJoCo blocks leaked";
  }
}

TEST_P(SimRobotTest, MalformedObjectsGiveMujocosMessage) {
  try {
    SimRobot robot(profile(), "<body name=\"x\"><geom type=\"box\"/>", {.cameras = false});
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("MuJoCo could not compile"), std::string::npos)
        << e.what();
  }
}

TEST_P(SimRobotTest, CameraModelProjectsWorldPointsOntoTheirPixels) {
  SimRobot robot(profile(), kBox);
  const auto frames = robot.capture();
  const auto& top = frames[0];
  ASSERT_EQ(top.camera, "top");
  // The centre of the box's top face is box-coloured (blue dominant) in the image.
  Eigen::Vector3d p = robot.body("box").pose.position;
  p.z() += 0.02;
  const auto px = top.model.project(p);
  ASSERT_TRUE(px);
  const int x = static_cast<int>(std::lround(px->x())), y = static_cast<int>(std::lround(px->y()));
  const uint8_t* rgb = &top.image.rgb[(static_cast<size_t>(y) * 640 + x) * 3];
  EXPECT_GT(rgb[2], rgb[0] + 40) << int(rgb[0]) << " " << int(rgb[1]) << " " << int(rgb[2]);
  // A pixel's ray passes through the point it images.
  const Eigen::Vector3d ray = top.model.ray(*px)->direction;
  const Eigen::Vector3d to_p = (p - top.model.world_from_camera.position).normalized();
  EXPECT_GT(ray.dot(to_p), 1.0 - 1e-12);
}

TEST(SimRobotArx, TrackingGuardRaisesAMotionFaultWhenTheArmIsBlocked) {
  // A fixed post where the right gripper goes down: the arm stalls, the reference runs away.
  const char* post =
      R"(<body name="post" pos="0.3 -0.25 0.05"><geom type="box" size="0.05 0.05 0.05" rgba="0.4 0.4 0.4 1"/></body>)";
  SimRobot robot(robot::load_robot_profile("arx_x5"), post, {.cameras = false});
  ASSERT_TRUE(robot.execute(plan_right(robot, {down(0.3, 0.0, 0.2)})));
  auto r = robot.execute(plan_right(robot, {down(0.3, 0.0, 0.03)}));
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, "tracking_fault");
  EXPECT_EQ(r.error().arm, "right");
  // Stopped: the reference is where the arm is, so it holds there.
  const auto a = robot.measure()[1].joint_pos;
  robot.hold(0.5);
  EXPECT_LT((robot.measure()[1].joint_pos - a).cwiseAbs().maxCoeff(), 0.02);
}

TEST_P(SimRobotTest, APlanFromJointsPushedJustPastALimitExecutesAndOneMovingFartherOutIsRefused) {
  SimRobot robot(profile(), "", {.cameras = false});
  const auto& prof = robot.profile();
  const auto& l = prof.model.limits();
  Eigen::VectorXd inside = prof.home_joints;
  inside[5] = l.upper[5] - 0.05;
  Eigen::VectorXd pushed = inside;
  pushed[5] = l.upper[5] + 0.6 * prof.motion.seed_limit_tolerance_rad;
  robot.set_arm_joints(0, pushed);
  motion::Planner planner(prof.model, prof.motion);
  motion::PlanScratch scratch;
  motion::Waypoint w(2);
  w[0] = prof.model.fk(inside);
  w[0]->position.z() += 0.02;
  const auto plan = planner.plan({w}, {pushed, prof.home_joints}, robot.arm_names(), scratch);
  ASSERT_TRUE(plan.accepted) << plan.rejection->message;
  auto bad = plan;  // the same start, then farther out
  bad.arms[0].joints[1][5] = l.upper[5] + prof.motion.seed_limit_tolerance_rad;
  auto refused = robot.execute(bad);
  ASSERT_FALSE(refused.has_value());
  EXPECT_EQ(refused.error().code, "invalid_trajectory");
  const auto done = robot.execute(plan);
  ASSERT_TRUE(done.has_value()) << done.error().message;
  EXPECT_TRUE(prof.model.within_limits(robot.measure()[0].joint_pos, 1e-3));
}

INSTANTIATE_TEST_SUITE_P(Robots, SimRobotTest, ::testing::Values("yam", "arx_x5"));

TEST(SimRobotReset, RestoresTheCompiledWeldAndContactSwitchesOfTheModel) {
  SimRobot robot(robot::load_robot_profile("yam"),
                 "<body name=\"cube\" pos=\"0.3 0 0.05\"><freejoint/><geom type=\"box\" "
                 "size=\"0.02 0.02 0.02\" mass=\"0.05\"/></body>\n" +
                     human_hand_xml({"cube"}),
                 {.cameras = false});
  mjModel* m = const_cast<mjModel*>(robot.model());
  const int weld = mj_name2id(m, mjOBJ_EQUALITY, human_weld_name("cube").c_str());
  const int palm = mj_name2id(m, mjOBJ_GEOM, "human_palm");
  ASSERT_GE(weld, 0);
  ASSERT_GE(palm, 0);
  const int contype = m->geom_contype[palm], group = m->geom_group[palm];
  m->eq_active[weld] = 1;  // what a grasp or a gesture switch leaves behind
  m->geom_contype[palm] = 0;
  m->geom_group[palm] = 3;
  robot.reset();
  EXPECT_EQ(m->eq_active[weld], 0);
  EXPECT_EQ(m->geom_contype[palm], contype);
  EXPECT_EQ(m->geom_group[palm], group);
}

}  // namespace
}  // namespace gptpolicy::sim
