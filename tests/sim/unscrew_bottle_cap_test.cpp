#include "gptpolicy/sim/tasks/unscrew_bottle_cap.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <optional>

#include "gptpolicy/agent/episode.hpp"
#include "gptpolicy/providers/offline.hpp"
#include "gptpolicy/robot/robot_profile.hpp"
#include "support/null_observer.hpp"

namespace gptpolicy::sim::tasks {
namespace {

using nlohmann::json;

constexpr double kTwoPi = 2.0 * M_PI;

struct CapScene {
  std::unique_ptr<Task> task = make_task("unscrew_bottle_cap");
  const UnscrewBottleCapTask& cap = dynamic_cast<const UnscrewBottleCapTask&>(*task);
  SimRobot robot;
  explicit CapScene(unsigned seed = 0, const std::string& arm = "yam", bool cameras = false)
      : robot(robot::load_robot_profile(arm), task->objects_xml(),
              {.image_width = 160, .image_height = 120, .cameras = cameras}) {
    task->reset(robot, seed);
  }
  const mjModel* m() const { return robot.model(); }
  int joint(const char* name) const { return mj_name2id(m(), mjOBJ_JOINT, name); }
  double& qpos(const char* name) { return robot.data()->qpos[m()->jnt_qposadr[joint(name)]]; }
  double* cap_wrench() {
    return robot.data()->xfrc_applied + 6 * mj_name2id(m(), mjOBJ_BODY, "cap");
  }
  //! The cap's height above its seated height, from its world pose.
  double cap_rise() {
    return robot.body("cap").pose.position.z() - cap.spec().seated_cap_z() - 1e-4;
  }
  //! The scripted end state: the thread run out, the cap on the table at distance d (m) from the
  //! bottle's axis, on the side towards the robot, its centre at `height` (default: resting).
  void unscrewed_with_cap_at(double d, std::optional<double> height = std::nullopt) {
    const auto& s = cap.spec();
    qpos("cap_thread_turn") = s.thread_end_rad();
    qpos("cap_thread_rise") = s.pitch_m * s.turns;
    UnscrewBottleCapTask::set_cap_on_thread(robot, false);
    const auto b = robot.body("bottle").pose.position;
    geometry::Pose p;
    p.position = {b.x() - d, b.y(), height.value_or(s.cap_half_height - 2e-4)};
    robot.set_body_pose("cap", p);
  }
  void tilt_bottle(double angle) {
    auto p = robot.body("bottle").pose;
    p.orientation =
        Eigen::Quaterniond(Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitY())) * p.orientation;
    robot.set_body_pose("bottle", p);
  }
};

TEST(UnscrewBottleCap, TheTaskFileNamesItsConditionsAndThresholds) {
  CapScene s;
  EXPECT_TRUE(s.task->supports("robot_video"));
  EXPECT_TRUE(s.task->supports("robot_video_action"));
  EXPECT_FALSE(s.task->supports("goal_image"));
  EXPECT_NE(s.task->instruction_for("robot_video").find("demonstration"), std::string::npos);
  EXPECT_EQ(s.task->info().thresholds["separation_min_m"], s.cap.spec().separation_min_m);
  EXPECT_EQ(s.task->info().thresholds["turns_needed"], s.cap.spec().turns);
  EXPECT_GE(s.cap.spec().turns, 2.0);  // more than the wrist can turn in one motion
  EXPECT_TRUE(s.task->has_oracle());
}

TEST(UnscrewBottleCap, ABrokenSpecNamesTheField) {
  std::ifstream in(std::string(GPTPOLICY_SOURCE_DIR) + "/assets/tasks/unscrew_bottle_cap.json");
  const json good = json::parse(in);
  auto message = [](const json& spec) {
    try {
      make_task_from_spec(spec);
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_EQ(message(good), "accepted");
  auto bad = good;
  bad.erase("thread");
  EXPECT_NE(message(bad).find("\"thread\": is missing"), std::string::npos) << message(bad);
  bad = good;
  bad["thread"]["pitch_m"] = "fine";
  EXPECT_NE(message(bad).find("thread.pitch_m\": is not a finite number"), std::string::npos);
  bad = good;
  bad["cap"]["radius_m"] = 0.01;  // narrower than the neck
  EXPECT_NE(message(bad).find("cap.radius_m"), std::string::npos) << message(bad);
  bad = good;
  bad["success"] = nullptr;
  EXPECT_NE(message(bad).find("\"success\": is not an object"), std::string::npos);
}

TEST(UnscrewBottleCap, SameSeedSameSceneAndSeedsDiffer) {
  CapScene a(7), b(7), c(8);
  const int nq = a.m()->nq;
  EXPECT_EQ(std::vector<double>(a.robot.data()->qpos, a.robot.data()->qpos + nq),
            std::vector<double>(b.robot.data()->qpos, b.robot.data()->qpos + nq));
  EXPECT_NE(a.robot.body("bottle").pose.position.x(), c.robot.body("bottle").pose.position.x());
  // Seated: the cap rests on the thread at its start, the bottle upright on the table.
  EXPECT_NEAR(a.cap_rise(), 0.0, 3e-3);  // the soft weld and thread carry the cap's weight
  EXPECT_NEAR(UnscrewBottleCapTask::turns_unscrewed(a.robot), 0.0, 1e-3);
  EXPECT_TRUE(UnscrewBottleCapTask::cap_on_thread(a.robot));
}

TEST(UnscrewBottleCap, TheCheckPassesOnAnUnscrewedCapAndFailsOnTheInitialScene) {
  CapScene s(3);
  auto initial = s.task->check(s.robot);
  EXPECT_TRUE(initial.has_criterion);
  EXPECT_FALSE(initial.success);
  EXPECT_LT(initial.progress, 0.01);
  s.unscrewed_with_cap_at(0.1);
  s.robot.hold(0.3);  // at rest on the table
  const auto done = s.task->check(s.robot);
  EXPECT_TRUE(done.success) << done.details.dump();
  EXPECT_EQ(done.progress, 1.0);
  EXPECT_NEAR(done.details["cap_separation_m"].get<double>(), 0.1, 0.005);
}

TEST(UnscrewBottleCap, NearMissesJustOutsideEachThresholdFail) {
  const auto spec = make_task("unscrew_bottle_cap")->info().thresholds;
  const double sep = spec["separation_min_m"].get<double>();
  const double tilt = spec["bottle_tilt_max_rad"].get<double>();
  const double rest = spec["bottle_rest_height_tolerance_m"].get<double>();
  {  // the cap just inside / outside the separation
    CapScene s(4);
    s.unscrewed_with_cap_at(sep + 0.003);
    EXPECT_TRUE(s.task->check(s.robot).success) << s.task->check(s.robot).details.dump();
    s.unscrewed_with_cap_at(sep - 0.003);
    const auto c = s.task->check(s.robot);
    EXPECT_FALSE(c.success) << c.details.dump();
    EXPECT_GT(c.progress, 0.89);
    EXPECT_LT(c.progress, 1.0);
  }
  {  // the bottle tilted just inside / outside
    CapScene s(5);
    s.unscrewed_with_cap_at(0.1);
    s.tilt_bottle(tilt - 0.02);
    EXPECT_TRUE(s.task->check(s.robot).success) << s.task->check(s.robot).details.dump();
    s.tilt_bottle(0.04);
    EXPECT_FALSE(s.task->check(s.robot).success) << s.task->check(s.robot).details.dump();
  }
  {  // the bottle lifted just inside / outside the rest tolerance
    CapScene s(6);
    s.unscrewed_with_cap_at(0.1);
    auto p = s.robot.body("bottle").pose;
    p.position.z() = rest - 0.001;
    s.robot.set_body_pose("bottle", p);
    EXPECT_TRUE(s.task->check(s.robot).success) << s.task->check(s.robot).details.dump();
    p.position.z() = rest + 0.001;
    s.robot.set_body_pose("bottle", p);
    EXPECT_FALSE(s.task->check(s.robot).success);
  }
  {  // the cap off but not put down on the table: just above the rest height, on the floor
    CapScene s(8);
    const auto& cs = s.cap.spec();
    const double tol = spec["cap_rest_height_tolerance_m"].get<double>();
    const double highest = std::max(cs.cap_half_height, cs.cap_radius) + tol;
    s.unscrewed_with_cap_at(0.1, highest - 0.001);
    EXPECT_TRUE(s.task->check(s.robot).success) << s.task->check(s.robot).details.dump();
    s.unscrewed_with_cap_at(0.1, highest + 0.001);
    EXPECT_FALSE(s.task->check(s.robot).success);
    EXPECT_FALSE(s.task->check(s.robot).details["cap_on_table"]);
    s.unscrewed_with_cap_at(0.1, -0.5);  // off the table's edge, below its top
    EXPECT_FALSE(s.task->check(s.robot).success);
    // At the rest height but beyond the table's near edge (x = -0.15; the plane the cap rests
    // on is unbounded).
    const double bottle_x = s.robot.body("bottle").pose.position.x();
    s.unscrewed_with_cap_at(bottle_x + 0.15 - 0.01);
    EXPECT_TRUE(s.task->check(s.robot).details["cap_on_table"]);
    s.unscrewed_with_cap_at(bottle_x + 0.15 + 0.01);
    EXPECT_FALSE(s.task->check(s.robot).details["cap_on_table"]);
    EXPECT_FALSE(s.task->check(s.robot).success);
  }
  {  // the cap in a finger's grip: touching a pad is not put down
    CapScene s(9);
    s.unscrewed_with_cap_at(0.1);
    const int pad = mj_name2id(s.m(), mjOBJ_GEOM, "left_pad_a");
    ASSERT_GE(pad, 0);
    geometry::Pose p;
    p.position = Eigen::Vector3d(s.robot.data()->geom_xpos + 3 * pad);
    s.robot.set_body_pose("cap", p);
    const auto c = s.task->check(s.robot);
    EXPECT_FALSE(c.success);
    EXPECT_TRUE(c.details["cap_held"]) << c.details.dump();
  }
  {  // far from the bottle but still on the thread (not run out): not separated
    CapScene s(7);
    s.unscrewed_with_cap_at(0.1);
    UnscrewBottleCapTask::set_cap_on_thread(s.robot, true);
    EXPECT_FALSE(s.task->check(s.robot).success);
  }
}

TEST(UnscrewBottleCapPhysics, PullingUpWithoutTurningDoesNotFreeTheCap) {
  CapScene s(1);
  const double seated = s.cap_rise();  // the cap's weight on the soft weld and thread
  s.cap_wrench()[2] = 5.0;             // N up, more than the fingers' grip can pull (about 3 N)
  s.robot.step(1000);                  // 2 s
  // Less than a pitch: the soft weld and thread give, the 6.75 mm of thread still engaged.
  EXPECT_LT(s.cap_rise() - seated, s.cap.spec().pitch_m);
  EXPECT_LT(std::abs(UnscrewBottleCapTask::turns_unscrewed(s.robot)), 0.02);
  EXPECT_TRUE(UnscrewBottleCapTask::cap_on_thread(s.robot));
  EXPECT_FALSE(s.task->check(s.robot).success);
  // A torque below the thread's friction does not turn it either: the cap does not spin off.
  s.cap_wrench()[2] = 0.0;
  s.robot.step(100);
  const double before = UnscrewBottleCapTask::turns_unscrewed(s.robot);
  s.cap_wrench()[5] = 0.5 * s.cap.spec().frictionloss_nm;
  s.robot.step(1000);
  EXPECT_LT(std::abs(UnscrewBottleCapTask::turns_unscrewed(s.robot) - before),
            0.015);  // soft dry friction creeps a few degrees
}

TEST(UnscrewBottleCapPhysics, TwistingRaisesTheCapByThePitchAndFreesItAtTheThreadsEnd) {
  CapScene s(2);
  const auto& spec = s.cap.spec();
  const double seated = s.cap_rise();
  double* w = s.cap_wrench();
  w[5] = 4 * spec.frictionloss_nm;  // counter-clockwise seen from above: unscrews
  // One turn: the cap rises by one pitch, still held by the thread.
  for (int i = 0; i < 5000 && UnscrewBottleCapTask::turns_unscrewed(s.robot) < 1.0; ++i)
    s.robot.step(10);
  ASSERT_GE(UnscrewBottleCapTask::turns_unscrewed(s.robot), 1.0);
  EXPECT_NEAR(s.cap_rise() - seated, spec.pitch_m, 5e-4);
  EXPECT_TRUE(UnscrewBottleCapTask::cap_on_thread(s.robot));
  w[5] = 0.0;
  w[2] = 1.0;  // a light pull does not take it off before the thread ends
  s.robot.step(250);
  EXPECT_LT(s.cap_rise() - seated, 2 * spec.pitch_m);
  w[2] = 0.0;
  w[5] = 4 * spec.frictionloss_nm;
  EXPECT_TRUE(UnscrewBottleCapTask::cap_on_thread(s.robot));
  for (int i = 0; i < 20000 && UnscrewBottleCapTask::cap_on_thread(s.robot); ++i) s.robot.step(10);
  EXPECT_FALSE(UnscrewBottleCapTask::cap_on_thread(s.robot));
  EXPECT_NEAR(UnscrewBottleCapTask::turns_unscrewed(s.robot), spec.turns, 0.01);
  EXPECT_GT(s.robot.task_marks().count("thread_released_at_s"), 0u);
  // Free now: the same light pull lifts it away.
  w[5] = 0.0;
  w[2] = 1.0;
  s.robot.step(250);
  EXPECT_GT(s.cap_rise() - seated, spec.pitch_m * spec.turns + 0.01);
  w[2] = 0.0;
}

TEST(UnscrewBottleCap, NoopFailsOnTheHeldInitialScene) {
  CapScene s(0);
  s.robot.hold(1.0);
  const auto c = s.task->check(s.robot);
  EXPECT_FALSE(c.success);
  EXPECT_LT(c.progress, 0.01);
}

using test::NullObserver;

TEST(UnscrewBottleCap, TheSceneTurnsOnMultiPointContactAndKeepsTheTabletopOptions) {
  CapScene s(0);
  EXPECT_TRUE(s.m()->opt.enableflags & mjENBL_MULTICCD);
  // The task's <option> section adds a flag; the scene's own options stay (assets/scenes).
  EXPECT_EQ(s.m()->opt.timestep, 0.002);
  EXPECT_EQ(s.m()->opt.cone, mjCONE_ELLIPTIC);
  EXPECT_EQ(s.m()->opt.integrator, mjINT_IMPLICIT);
  // Resting on its flat base the bottle has several contacts and does not sink into the table.
  s.robot.hold(0.5);
  int base_contacts = 0;
  const int body = mj_name2id(s.m(), mjOBJ_GEOM, "bottle_body");
  for (int i = 0; i < s.robot.data()->ncon; ++i)
    base_contacts +=
        s.robot.data()->contact[i].geom1 == body || s.robot.data()->contact[i].geom2 == body;
  EXPECT_GE(base_contacts, 3);
  EXPECT_GT(s.robot.body("bottle").pose.position.z(), -0.0005);
}

TEST(UnscrewBottleCap, TheScriptedOracleUnscrewsTheCapThroughTheRunner) {
  // Seed 9 flung the cap off the table at its release before the grasp was raised and the
  // scene got multi-point contact.
  CapScene s(9, "yam", true);
  const auto bottle_at_start = s.robot.body("bottle").pose;
  const auto oracle = s.task->make_oracle(s.robot);
  ASSERT_NE(oracle, nullptr);
  providers::ScriptedProvider p([&] { return oracle->next_reply(); });
  NullObserver obs;
  const auto r =
      agent::EpisodeRunner(s.robot, p, obs, {.instruction = s.task->instruction()}).run();
  EXPECT_EQ(std::string(agent::to_string(r.model_outcome)), "done") << r.message;
  const auto c = s.task->check(s.robot);
  EXPECT_TRUE(c.success) << c.details.dump(1);
  // Several twists with regrasps: the wrist cannot turn the 2.25 turns in one motion.
  EXPECT_GE(s.robot.task_marks().at("max_turns"), s.cap.spec().turns - 0.01);
  // The bottle is held by its weight and base friction: twisting the cap off neither turned it
  // nor slid it.
  const auto bottle = s.robot.body("bottle").pose;
  const Eigen::Vector3d heading0 = bottle_at_start.orientation * Eigen::Vector3d::UnitX();
  const Eigen::Vector3d heading1 = bottle.orientation * Eigen::Vector3d::UnitX();
  EXPECT_LT(std::acos(std::clamp(heading0.dot(heading1), -1.0, 1.0)), 5.0 * M_PI / 180.0);
  EXPECT_LT((bottle.position - bottle_at_start.position).head<2>().norm(), 0.01);
  // Put down, not dropped: upright on the table beside the bottle (from the scene).
  const auto cap = s.robot.body("cap").pose;
  EXPECT_NEAR(cap.position.z(), s.cap.spec().cap_half_height, 0.002);
  EXPECT_GT((cap.orientation * Eigen::Vector3d::UnitZ()).z(), std::cos(0.1));
}

}  // namespace
}  // namespace gptpolicy::sim::tasks

namespace gptpolicy::sim::tasks {
namespace {

// The first twists of seed 3 through the runner; the whole state after them.
std::vector<double> state_after_twists(int decisions) {
  CapScene s(3);
  const auto oracle = s.task->make_oracle(s.robot);
  providers::ScriptedProvider p([&] { return oracle->next_reply(); });
  NullObserver obs;
  agent::EpisodeRunner(s.robot, p, obs,
                       {.instruction = s.task->instruction(), .max_decisions = decisions})
      .run();
  const mjData* d = s.robot.data();
  std::vector<double> state(d->qpos, d->qpos + s.m()->nq);
  state.insert(state.end(), d->qvel, d->qvel + s.m()->nv);
  state.push_back(UnscrewBottleCapTask::turns_unscrewed(s.robot));
  return state;
}

TEST(UnscrewBottleCap, TheSameSeedGivesTheSameScriptedRun) {
  const auto a = state_after_twists(12);
  EXPECT_GT(a.back(), 0.5);  // two twists or so have turned the thread
  EXPECT_EQ(state_after_twists(12), a);
}

}  // namespace
}  // namespace gptpolicy::sim::tasks
