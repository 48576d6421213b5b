// Morphi Kino in the simulator (issue 14): the MJCF's kinematics equal the URDF's (arms on the
// moving body, cameras), the body moves as planned and no faster than its limits, and the
// backend refuses body references it must not follow.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <random>

#include "gptpolicy/data_paths.hpp"
#include "gptpolicy/geometry/so3.hpp"
#include "gptpolicy/motion/body_plan.hpp"
#include "gptpolicy/robot/robot_profile.hpp"
#include "gptpolicy/sim/sim_robot.hpp"

namespace gptpolicy::sim {
namespace {

SimRobot make_kino() {
  return SimRobot(robot::load_robot_profile("kino"), "", {.cameras = false});
}

Eigen::VectorXd random_in(const kinematics::ArmModel& m, std::mt19937& rng) {
  Eigen::VectorXd q(m.dof());
  for (int i = 0; i < m.dof(); ++i)
    q[i] = std::uniform_real_distribution<double>(m.limits().lower[i], m.limits().upper[i])(rng);
  return q;
}

geometry::Pose site(const SimRobot& r, const std::string& name) {
  const int id = mj_name2id(r.model(), mjOBJ_SITE, name.c_str());
  Eigen::Matrix3d m;
  for (int i = 0; i < 9; ++i) m(i / 3, i % 3) = const_cast<SimRobot&>(r).data()->site_xmat[9 * id + i];
  geometry::Pose p;
  p.position = Eigen::Vector3d(const_cast<SimRobot&>(r).data()->site_xpos + 3 * id);
  p.orientation = Eigen::Quaterniond(m);
  return p;
}

geometry::Pose camera(SimRobot& r, const std::string& name) {
  const int id = mj_name2id(r.model(), mjOBJ_CAMERA, name.c_str());
  Eigen::Matrix3d m;
  for (int i = 0; i < 9; ++i) m(i / 3, i % 3) = r.data()->cam_xmat[9 * id + i];
  geometry::Pose p;
  p.position = Eigen::Vector3d(r.data()->cam_xpos + 3 * id);
  p.orientation = Eigen::Quaterniond(m);
  return p;
}

// Random body and arm joints: every TCP site and camera of the MJCF where the URDF puts it.
TEST(KinoModel, MjcfKinematicsEqualTheUrdf) {
  auto robot = make_kino();
  const auto& p = robot.profile();
  const auto urdf = p.urdf;
  const auto head = kinematics::ArmModel::from_urdf_file(urdf, "world", "head_camera_link");
  const auto chest = kinematics::ArmModel::from_urdf_file(urdf, "world", "chest_camera_link");
  const auto lwrist = kinematics::ArmModel::from_urdf_file(urdf, "Larm00_link", "Lwrist_camera_link");
  std::mt19937 rng(4);
  for (int trial = 0; trial < 50; ++trial) {
    Eigen::VectorXd b(6);
    b << std::uniform_real_distribution<double>(-1, 1)(rng),
        std::uniform_real_distribution<double>(-1, 1)(rng),
        std::uniform_real_distribution<double>(-3, 3)(rng),
        std::uniform_real_distribution<double>(-0.1, 0.6)(rng),
        std::uniform_real_distribution<double>(-1.2, 1.2)(rng),
        std::uniform_real_distribution<double>(-0.35, 1.0)(rng);
    robot.set_body_joints(b);
    std::vector<Eigen::VectorXd> q;
    for (int a = 0; a < 2; ++a) {
      q.push_back(random_in(p.model, rng));
      robot.set_arm_joints(a, q.back());
    }
    mj_forward(robot.model(), robot.data());
    for (int a = 0; a < 2; ++a) {
      const geometry::Pose want = p.body->mount(static_cast<size_t>(a), b) * p.model.fk(q[a]);
      const geometry::Pose got = site(robot, p.arms[a].name + "_tcp");
      ASSERT_LT((want.position - got.position).norm(), 1e-9) << "arm " << a;
      ASSERT_LT(geometry::angle_between(want.orientation, got.orientation), 1e-9);
      // The backend's arm base frame is the URDF mount.
      const auto mounts = robot.arm_mounts();
      ASSERT_LT((mounts[a].position - p.body->mount(static_cast<size_t>(a), b).position).norm(), 1e-9);
    }
    const auto head_urdf = head.fk(b);
    Eigen::VectorXd b4 = b.head(4);
    const auto chest_urdf = chest.fk(b4);
    const auto wrist_urdf = p.body->mount(0, b) * lwrist.fk(q[0]);
    for (const auto& [name, want] : {std::pair{std::string("head"), head_urdf},
                                     {std::string("chest"), chest_urdf},
                                     {std::string("left_wrist"), wrist_urdf}}) {
      const auto got = camera(robot, name);
      ASSERT_LT((want.position - got.position).norm(), 1e-9) << name;
      ASSERT_LT(geometry::angle_between(want.orientation, got.orientation), 1e-9) << name;
    }
  }
}

// A planned base move streamed to the backend: the base (its MuJoCo body, not the measurement
// the backend reports) ends where asked and its speed, by finite differences at 100 Hz, stays
// within the profile's limit.
TEST(KinoModel, BodyMotionArrivesWithinItsSpeedLimit) {
  auto robot = make_kino();
  const auto& body = *robot.profile().body;
  const Eigen::VectorXd start = robot.measure_body()->position;
  Eigen::VectorXd target = start;
  target[0] += 0.4;
  target[1] -= 0.2;
  target[2] += 0.5;
  target[3] = 0.3;
  Eigen::VectorXd speeds(6);
  for (int i = 0; i < 6; ++i) speeds[i] = body.joints[static_cast<size_t>(i)].speed;
  const auto plan = motion::plan_body_motion(start, target, speeds, body.rate_hz);
  const auto peak = motion::body_plan_peak_speeds(plan);
  for (int i = 0; i < 6; ++i) EXPECT_LE(peak[i], speeds[i] * (1 + 1e-9));
  std::vector<Eigen::Vector3d> track;
  robot.set_observer(0.01, [&](SimRobot& r) { track.push_back(r.body("kino_base").pose.position); });
  const auto done = robot.move_body(plan.samples, plan.rate_hz);
  robot.set_observer(0.0, nullptr);
  ASSERT_TRUE(done) << done.error().message;
  EXPECT_TRUE(done->settled);
  const auto base = robot.body("kino_base").pose;
  EXPECT_NEAR(base.position.x(), 0.4, 0.01);
  EXPECT_NEAR(base.position.y(), -0.2, 0.01);
  EXPECT_NEAR(geometry::angle_between(base.orientation, Eigen::Quaterniond(
                                                            Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitZ()))),
              0.0, 0.01);
  double fastest = 0.0;
  for (size_t k = 1; k < track.size(); ++k)
    fastest = std::max(fastest, (track[k] - track[k - 1]).head<2>().norm() / 0.01);
  // The planned planar speed is at most hypot of the two axis limits; the servo lag adds little.
  EXPECT_LT(fastest, std::hypot(speeds[0], speeds[1]) * 1.1);
  EXPECT_GT(fastest, 0.05);
}

TEST(KinoModel, BackendRefusesBodyReferencesItMustNotFollow) {
  auto robot = make_kino();
  const Eigen::VectorXd now = robot.measure_body()->position;
  const auto refuse = [&](std::vector<Eigen::VectorXd> refs, double rate = 50.0) {
    const auto before = robot.body("kino_base").pose.position;
    const auto r = robot.move_body(refs, rate);
    EXPECT_FALSE(r);
    if (!r) {
      EXPECT_EQ(r.error().code, "invalid_trajectory") << r.error().message;
    }
    EXPECT_LT((robot.body("kino_base").pose.position - before).norm(), 1e-6);  // nothing moved
  };
  Eigen::VectorXd jump = now;
  jump[0] += 0.5;  // 0.5 m in one 20 ms tick
  refuse({now, jump});
  Eigen::VectorXd far = now;
  far[3] = 1.5;  // the waist beyond its range
  refuse({now, far});
  refuse({jump});  // does not start where the body is
  Eigen::VectorXd nan = now;
  nan[4] = NAN;
  refuse({now, nan});
  refuse({now}, 0.0);
  // A fixed rig has no body.
  SimRobot yam(robot::load_robot_profile("yam"), "", {.cameras = false});
  const auto r = yam.move_body({now}, 50.0);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, "invalid_command");
  EXPECT_FALSE(yam.measure_body());
}

// The backend's own 30 s playback cap: a plan (accepted, slow and otherwise valid) whose motion
// would play longer is refused before anything moves; the same plan shortened plays.
TEST(KinoModel, PlaybackLongerThanTheCapIsRefused) {
  auto robot = make_kino();
  const auto& p = robot.profile();
  const auto plan_of = [&](double seconds) {
    motion::Plan plan;
    plan.accepted = true;
    plan.final_hold_s = p.motion.final_hold_s;
    plan.duration_s = seconds;
    for (const auto& arm : p.arms) {
      motion::ArmPlan a;
      a.arm = arm.name;
      a.moves = arm.name == "left";
      if (a.moves) {
        const int n = static_cast<int>(seconds * 10);
        for (int k = 0; k <= n; ++k) {
          a.times.push_back(seconds * k / n);
          Eigen::VectorXd q = p.home_joints;
          q[0] += 0.002 * k / n;  // far below every rate limit
          a.joints.push_back(q);
        }
      }
      plan.arms.push_back(a);
    }
    return plan;
  };
  const auto before = robot.measure()[0].joint_pos;
  const auto refused = robot.execute(plan_of(31.0));
  ASSERT_FALSE(refused);
  EXPECT_EQ(refused.error().code, "invalid_trajectory");
  EXPECT_NE(refused.error().message.find("playback cap"), std::string::npos);
  EXPECT_LT((robot.measure()[0].joint_pos - before).cwiseAbs().maxCoeff(), 1e-3);
  // A jump of 0.2 rad between two samples (slow enough for the rate limits) breaks the 0.15 rad
  // step bound, which the backend checks again whoever planned: refused, nothing moves.
  motion::Plan jump = plan_of(2.0);
  for (size_t k = 10; k < jump.arms[0].joints.size(); ++k) jump.arms[0].joints[k][1] += 0.2;
  jump.arms[0].times.assign(jump.arms[0].joints.size(), 0.0);
  for (size_t k = 0; k < jump.arms[0].times.size(); ++k) jump.arms[0].times[k] = 1.2 * k;
  jump.duration_s = jump.arms[0].times.back();
  const auto stepped = robot.execute(jump);
  ASSERT_FALSE(stepped);
  EXPECT_NE(stepped.error().message.find("step bound"), std::string::npos)
      << stepped.error().message;
  const auto played = robot.execute(plan_of(2.0));
  ASSERT_TRUE(played) << played.error().message;
  EXPECT_EQ(played->arms[0].settle.method, motion::SettleMethod::final_hold);
  EXPECT_EQ(played->arms[0].settle.samples, 10);  // the hold's 10 reads at 10 Hz
}

}  // namespace
}  // namespace gptpolicy::sim
