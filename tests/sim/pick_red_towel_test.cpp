#include "gptpolicy/sim/tasks/pick_red_towel.hpp"

#include <gtest/gtest.h>

#include <fstream>

#include "gptpolicy/agent/episode.hpp"
#include "gptpolicy/providers/offline.hpp"
#include "gptpolicy/robot/robot_profile.hpp"
#include "support/null_observer.hpp"

namespace gptpolicy::sim::tasks {
namespace {

using nlohmann::json;

struct TowelScene {
  std::unique_ptr<Task> task = make_task("pick_red_towel");
  const PickRedTowelTask& towel = dynamic_cast<const PickRedTowelTask&>(*task);
  SimRobot robot;
  explicit TowelScene(unsigned seed = 0, const std::string& arm = "yam")
      : robot(robot::load_robot_profile(arm), task->objects_xml(), {.cameras = false}) {
    task->reset(robot, seed);
  }
  const ClothSpec& cloth() const { return towel.spec().cloth; }
  std::vector<Eigen::Vector3d> nodes() { return cloth_nodes(robot, cloth()); }
  //! The lowest node centre less the node radius, from the node positions.
  double lowest() {
    double low = 1e9;
    for (const auto& p : nodes()) low = std::min(low, p.z());
    return low - cloth().node_radius_m;
  }
  //! The towel flat, free and still, its centre at height z.
  void float_towel_at(double z) {
    std::mt19937 rng(1);
    ClothSpec flat = cloth();
    flat.wrinkle_rad = 0.0;
    geometry::Pose p;
    p.position = {0.34, -0.17, z};
    place_cloth(robot, flat, p, rng);
  }
};

using test::NullObserver;

agent::EpisodeResult run_oracle(TowelScene& s, int max_decisions = 100) {
  const auto oracle = s.task->make_oracle(s.robot);
  providers::ScriptedProvider p([&] { return oracle->next_reply(); });
  NullObserver obs;
  return agent::EpisodeRunner(
             s.robot, p, obs,
             {.instruction = s.task->instruction(), .max_decisions = max_decisions})
      .run();
}

TEST(PickRedTowel, TheTaskFileNamesItsConditionsReferencesAndThresholds) {
  TowelScene s;
  EXPECT_EQ(s.task->title(), "Pick Red Towel");
  EXPECT_TRUE(s.task->supports("none"));
  EXPECT_TRUE(s.task->supports("human_video"));
  EXPECT_FALSE(s.task->supports("goal_image"));
  EXPECT_NE(s.task->instruction_for("human_video"), s.task->instruction());
  EXPECT_NE(s.task->instruction_for("human_video").find("demonstration"), std::string::npos);
  EXPECT_NE(s.task->instruction().find("right hand"), std::string::npos);
  const auto& ref = s.task->info().references["human_video"];
  EXPECT_EQ(ref["seed"], 1000);
  EXPECT_EQ(ref["keyframes"], 8);
  EXPECT_EQ(s.task->info().thresholds["lift_min_m"], s.towel.spec().lift_min_m);
  EXPECT_EQ(s.towel.spec().lift_min_m, 0.05);
  EXPECT_EQ(s.cloth().condim, 4);  // the file's cloth numbers reach the model
  EXPECT_TRUE(s.task->has_oracle());
  EXPECT_TRUE(s.task->has_human_demo());
}

TEST(PickRedTowel, ABrokenSpecNamesTheField) {
  std::ifstream in(std::string(GPTPOLICY_SOURCE_DIR) + "/assets/tasks/pick_red_towel.json");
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
  bad.erase("towel");
  EXPECT_NE(message(bad).find("\"towel\": is missing"), std::string::npos) << message(bad);
  bad = good;
  bad["towel"]["condim"] = 5;
  EXPECT_NE(message(bad).find("towel.condim"), std::string::npos) << message(bad);
  bad = good;
  bad["placement"]["x_low_m"] = 0.5;  // above x_high
  EXPECT_NE(message(bad).find("placement"), std::string::npos) << message(bad);
  bad = good;
  bad["success"]["lift_min_m"] = "high";
  EXPECT_NE(message(bad).find("success.lift_min_m"), std::string::npos) << message(bad);
}

TEST(PickRedTowel, ResetIsSeededFlatAndInsideItsRegion) {
  TowelScene a(4), b(4), c(5);
  const int nq = a.robot.model()->nq;
  EXPECT_EQ(std::vector<double>(a.robot.data()->qpos, a.robot.data()->qpos + nq),
            std::vector<double>(b.robot.data()->qpos, b.robot.data()->qpos + nq));
  EXPECT_NE(a.nodes()[0].x(), c.nodes()[0].x());
  const auto& sp = a.towel.spec();
  for (TowelScene* s : {&a, &c}) {
    EXPECT_NEAR(s->lowest(), 0.0, 0.002);  // lying on the table top
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();
    double highest = -1;
    for (const auto& p : s->nodes()) {
      centre += p / 49.0;
      highest = std::max(highest, p.z());
    }
    EXPECT_LT(highest, 0.03);  // flat: slight wrinkles (a fold or two up to about 2 cm) at most
    EXPECT_GE(centre.x(), sp.x_low - 0.01);
    EXPECT_LE(centre.x(), sp.x_high + 0.01);
    EXPECT_GE(centre.y(), sp.y_low - 0.01);
    EXPECT_LE(centre.y(), sp.y_high + 0.01);
  }
}

TEST(PickRedTowel, TheCheckFailsAtResetAndForATowelUpButNotHeld) {
  TowelScene s(2);
  const auto c = s.task->check(s.robot);
  EXPECT_TRUE(c.has_criterion);
  EXPECT_FALSE(c.success);
  EXPECT_EQ(c.progress, 0.0);
  // Lifted by hand-set state (no gripper): below 5 cm and above it, neither succeeds.
  s.float_towel_at(0.04);
  EXPECT_NEAR(s.lowest(), 0.04, 1e-3);
  EXPECT_FALSE(s.task->check(s.robot).success);
  s.float_towel_at(0.08);
  const auto up = s.task->check(s.robot);
  EXPECT_GT(up.details["towel_lowest_z_m"].get<double>(), 0.05);
  EXPECT_FALSE(up.success) << up.details.dump();
  EXPECT_FALSE(up.details["held_by_right_gripper"]);
}

TEST(PickRedTowel, PinchedButOnTheTableFailsAndLiftedInTheRightGripperSucceeds) {
  TowelScene s(0);
  // Aim, open, descend, close: the towel pinched at the table.
  run_oracle(s, 4);
  const auto pinched = s.task->check(s.robot);
  EXPECT_TRUE(pinched.details["held_by_right_gripper"]) << pinched.details.dump();
  EXPECT_LT(s.lowest(), 0.05);
  EXPECT_FALSE(pinched.success);
  EXPECT_GE(pinched.progress, 0.3);
  EXPECT_LT(pinched.progress, 1.0);
}

TEST(PickRedTowelPhysics, TheTowelHoldsInTheClosedGripperAndFallsWhenItOpens) {
  TowelScene s(1);
  const auto r = run_oracle(s);
  EXPECT_EQ(std::string(agent::to_string(r.model_outcome)), "done") << r.message;
  const auto c = s.task->check(s.robot);
  EXPECT_TRUE(c.success) << c.details.dump(1);
  EXPECT_EQ(c.progress, 1.0);
  EXPECT_GE(s.lowest(), 0.05);
  // Still held after 2 s more of simulated time: the pinch does not creep.
  const double before = s.lowest();
  s.robot.hold(2.0);
  EXPECT_GE(s.lowest(), 0.05);
  EXPECT_NEAR(s.lowest(), before, 0.02);
  // Open the right gripper: the towel drops onto the table.
  std::vector<std::optional<double>> open(s.robot.arm_names().size());
  open[static_cast<size_t>(PickRedTowelTask::right_arm(s.robot))] = 1.0;
  ASSERT_TRUE(s.robot.set_gripper(open).has_value());
  s.robot.hold(1.5);
  EXPECT_LT(s.lowest(), 0.005);
  EXPECT_FALSE(s.task->check(s.robot).success);
}

TEST(PickRedTowel, NoopFailsOnTheHeldInitialScene) {
  TowelScene s(3);
  s.robot.hold(1.0);
  EXPECT_FALSE(s.task->check(s.robot).success);
  EXPECT_EQ(s.task->check(s.robot).progress, 0.0);
}

TEST(PickRedTowel, TheHumanScriptPinchesAGraspableEdgeNodeAndLiftsIt) {
  TowelScene s(1000);
  const auto graspable = s.task->human_graspable();
  ASSERT_FALSE(graspable.empty());
  const auto script = s.task->human_script(s.robot, 1000);
  ASSERT_GE(script.keyframes.size(), 5u);
  double total = script.hold_end_s;
  for (const auto& k : script.keyframes) total += k.duration_s;
  EXPECT_GE(total, 10.0);
  EXPECT_LE(total, 30.0);
  const auto nodes = s.nodes();
  const auto distance_to_towel = [&](const Eigen::Vector3d& p) {
    double d = 1e9;
    for (const auto& n : nodes) d = std::min(d, (n - p).norm());
    return d;
  };
  EXPECT_GT(distance_to_towel(script.keyframes.front().position), 0.1);
  EXPECT_GT(distance_to_towel(script.keyframes.back().position), 0.1);
  int grasps = 0;
  double lifted_to = 0;
  for (const auto& k : script.keyframes) {
    // Over the table (x in [-0.15, 0.75], |y| <= 0.65), above its top and within arm's length.
    EXPECT_GT(k.position.x(), -0.15);
    EXPECT_LT(k.position.x(), 0.75);
    EXPECT_LT(std::abs(k.position.y()), 0.65);
    EXPECT_GE(k.position.z(), 0.0);
    EXPECT_LT(k.position.z(), 0.6);
    if (grasps > 0) lifted_to = std::max(lifted_to, k.position.z());
    if (k.grasp.empty()) continue;
    ++grasps;
    EXPECT_NE(std::find(graspable.begin(), graspable.end(), k.grasp), graspable.end()) << k.grasp;
    const int b = mj_name2id(s.robot.model(), mjOBJ_BODY, k.grasp.c_str());
    ASSERT_GE(b, 0);
    const Eigen::Vector3d body(s.robot.data()->xpos + 3 * b);
    EXPECT_LT((body - k.position).norm(), 0.01);
  }
  EXPECT_EQ(grasps, 1);
  // High enough that the hanging 20 cm towel clears the table by 5 cm.
  EXPECT_GT(lifted_to, s.cloth().width_m() + 0.05);
}

}  // namespace
}  // namespace gptpolicy::sim::tasks

namespace gptpolicy::sim::tasks {
namespace {

TEST(PickRedTowelHuman, TheScriptedHandLiftsTheTowelClearAndLaysItDownAgain) {
  const auto task = make_task("pick_red_towel");
  const auto profile = robot::load_robot_profile("yam");
  SimRobot robot(
      profile,
      task->objects_xml() + human_hand_xml(task->human_graspable(), robot_body_names(profile)),
      {.cameras = false});
  task->reset(robot, 1000);
  const auto& cloth = dynamic_cast<const PickRedTowelTask&>(*task).spec().cloth;
  HumanHandPlayer player(robot, task->human_script(robot, 1000), 0.03);
  double highest_lowest = -1.0;  // the towel's lowest point, at its highest while held
  for (double t = 0.0; t < player.duration_s(); t += 0.1) {
    player.advance_to(t);
    if (!player.held().empty())
      highest_lowest = std::max(highest_lowest, cloth_lowest_z(robot, cloth));
  }
  player.advance_to(player.duration_s());
  int taken = 0;
  for (const auto& e : player.events()) taken += !e.release && e.taken;
  EXPECT_EQ(taken, 1);
  EXPECT_GE(highest_lowest, 0.05);  // lifted clear, like the robot must
  EXPECT_TRUE(player.held().empty());
  EXPECT_LT(cloth_lowest_z(robot, cloth), 0.005);  // laid down on the table again
  // The robot never moved: the check finds no grasp.
  EXPECT_FALSE(task->check(robot).success);
}

}  // namespace
}  // namespace gptpolicy::sim::tasks
