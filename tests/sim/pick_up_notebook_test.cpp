#include "gptpolicy/sim/tasks/pick_up_notebook.hpp"

#include <gtest/gtest.h>

#include <fstream>

#include "gptpolicy/agent/episode.hpp"
#include "gptpolicy/providers/offline.hpp"
#include "gptpolicy/robot/robot_profile.hpp"
#include "gptpolicy/sim/human_demonstrator.hpp"
#include "gptpolicy/sim/oracle_calls.hpp"
#include "support/null_observer.hpp"

namespace gptpolicy::sim::tasks {
namespace {

using nlohmann::json;

struct NotebookScene {
  std::unique_ptr<Task> task = make_task("pick_up_notebook");
  const PickUpNotebookTask& nb = dynamic_cast<const PickUpNotebookTask&>(*task);
  SimRobot robot;
  //! with_hand: the human demonstrator's hand is in the scene (as render_human_demo builds it).
  explicit NotebookScene(unsigned seed = 0, const std::string& arm = "yam", bool with_hand = false)
      : robot(robot::load_robot_profile(arm),
              task->objects_xml() +
                  (with_hand ? human_hand_xml(task->human_graspable(),
                                              robot_body_names(robot::load_robot_profile(arm)))
                             : std::string()),
              {.image_width = 160, .image_height = 120, .cameras = false}) {
    task->reset(robot, seed);
  }
  geometry::Pose pose() const { return robot.body("notebook").pose; }
  void place(const geometry::Pose& p) { robot.set_body_pose("notebook", p); }
  //! The lowest of the 8 corners above the table, recomputed here from the pose and the file's
  //! size (not from the task's corners()).
  double lowest_corner() const {
    const auto p = pose();
    const auto& s = nb.spec();
    double low = 1e9;
    for (double sx : {-1.0, 1.0})
      for (double sy : {-1.0, 1.0})
        for (double sz : {-1.0, 1.0})
          low = std::min(low, p.transform(Eigen::Vector3d(sx * s.length / 2, sy * s.width / 2,
                                                          sz * s.thickness / 2))
                                  .z());
    return low;
  }
};

using test::NullObserver;

agent::EpisodeResult run_replies(NotebookScene& s, std::function<std::string()> next,
                                 int max_decisions = 60) {
  providers::ScriptedProvider p(std::move(next));
  NullObserver obs;
  return agent::EpisodeRunner(
             s.robot, p, obs,
             {.instruction = s.task->instruction(), .max_decisions = max_decisions})
      .run();
}

TEST(PickUpNotebook, TheTaskFileNamesItsConditionsThresholdsAndReference) {
  NotebookScene s;
  EXPECT_EQ(s.task->title(), "Pick Up Notebook");
  EXPECT_TRUE(s.task->supports("human_video"));
  EXPECT_FALSE(s.task->supports("goal_image"));
  EXPECT_NE(s.task->instruction_for("human_video").find("human demonstration"), std::string::npos);
  EXPECT_EQ(s.task->info().references["human_video"]["seed"], 1000);
  EXPECT_EQ(s.task->info().references["human_video"]["keyframes"], 6);
  EXPECT_EQ(s.task->info().thresholds["corner_clearance_m"], s.nb.spec().corner_clearance_m);
  EXPECT_TRUE(s.task->has_oracle());
  EXPECT_TRUE(s.task->has_human_demo());
  EXPECT_EQ(s.task->human_graspable(), std::vector<std::string>{"notebook"});
  // Wider in both directions than either gripper opens (twice the finger travel).
  for (const char* arm : {"yam", "arx_x5"}) {
    const auto profile = robot::load_robot_profile(arm);
    EXPECT_GT(s.nb.spec().width, 2 * profile.gripper_travel_m) << arm;
    EXPECT_GT(s.nb.spec().width, profile.gripper_opening_m) << arm;
  }
}

TEST(PickUpNotebook, ABrokenSpecNamesTheField) {
  std::ifstream in(std::string(GPTPOLICY_SOURCE_DIR) + "/assets/tasks/pick_up_notebook.json");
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
  bad.erase("notebook");
  EXPECT_NE(message(bad).find("\"notebook\": is missing"), std::string::npos) << message(bad);
  bad = good;
  bad["notebook"]["size_m"] = {0.21, 0.15};
  EXPECT_NE(message(bad).find("notebook.size_m"), std::string::npos) << message(bad);
  bad = good;
  bad["notebook"]["size_m"] = {0.21, -0.15, 0.01};
  EXPECT_NE(message(bad).find("notebook.size_m"), std::string::npos) << message(bad);
  bad = good;
  bad["placement"]["x_m"] = {0.4, 0.3};
  EXPECT_NE(message(bad).find("placement.x_m"), std::string::npos) << message(bad);
  bad = good;
  bad["oracle"] = nullptr;
  EXPECT_NE(message(bad).find("\"oracle\": is not an object"), std::string::npos);
}

TEST(PickUpNotebook, SameSeedSameSceneAndSeedsDiffer) {
  NotebookScene a(5), b(5), c(6);
  const int nq = a.robot.model()->nq;
  EXPECT_EQ(std::vector<double>(a.robot.data()->qpos, a.robot.data()->qpos + nq),
            std::vector<double>(b.robot.data()->qpos, b.robot.data()->qpos + nq));
  EXPECT_NE(a.pose().position.x(), c.pose().position.x());
  // Flat on the table inside the placement region, long side across the table.
  const auto& s = a.nb.spec();
  for (unsigned seed : {0u, 1u, 3u}) {
    NotebookScene n(seed);
    const auto p = n.pose();
    EXPECT_NEAR(p.position.z(), s.thickness / 2, 1e-3) << seed;
    EXPECT_GE(p.position.x(), s.x_range[0] - 0.005);
    EXPECT_LE(p.position.x(), s.x_range[1] + 0.005);
    EXPECT_GE(std::abs(p.position.y()), s.y_abs_range[0] - 0.005);
    EXPECT_LE(std::abs(p.position.y()), s.y_abs_range[1] + 0.005);
    const Eigen::Vector3d up = p.orientation * Eigen::Vector3d::UnitZ();
    EXPECT_GT(up.z(), std::cos(0.02)) << seed;
    const Eigen::Vector3d along = p.orientation * Eigen::Vector3d::UnitX();
    EXPECT_GT(std::abs(along.y()), std::cos(0.31)) << seed;
  }
}

TEST(PickUpNotebook, TheCheckFailsFlatAndTiltedAndPassesWhenLiftedClear) {
  NotebookScene s(2);
  const auto flat = s.task->check(s.robot);
  EXPECT_TRUE(flat.has_criterion);
  EXPECT_FALSE(flat.success);
  EXPECT_EQ(flat.progress, 0.0) << flat.details.dump();
  const double clear = s.task->info().thresholds["corner_clearance_m"].get<double>();
  // Tilted about its short side with one end's bottom corners on the table: 4 corners still low.
  auto p = s.pose();
  const double angle = 0.5;
  p.orientation =
      p.orientation * Eigen::Quaterniond(Eigen::AngleAxisd(-angle, Eigen::Vector3d::UnitY()));
  p.position.z() = 0.0;
  s.place(p);
  p.position.z() += -s.lowest_corner() + 0.001;
  s.place(p);
  const auto tilted = s.task->check(s.robot);
  EXPECT_FALSE(tilted.success) << tilted.details.dump();
  EXPECT_GT(tilted.progress, 0.0);
  EXPECT_LT(tilted.progress, 1.0);
  EXPECT_LT(tilted.details["corners_clear"].get<int>(), 8);
  // Lifted flat just above / just below the clearance.
  p = s.pose();
  p.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()));
  p.position.z() = s.nb.spec().thickness / 2 + clear + 0.002;
  s.place(p);
  ASSERT_NEAR(s.lowest_corner(), clear + 0.002, 1e-9);
  const auto lifted = s.task->check(s.robot);
  EXPECT_TRUE(lifted.success) << lifted.details.dump();
  EXPECT_EQ(lifted.progress, 1.0);
  p.position.z() = s.nb.spec().thickness / 2 + clear - 0.002;
  s.place(p);
  EXPECT_FALSE(s.task->check(s.robot).success);
  // Hanging on edge clear of the table (as the oracle holds it): success.
  p.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX()));
  p.position.z() = s.nb.spec().width / 2 + clear + 0.01;
  s.place(p);
  EXPECT_TRUE(s.task->check(s.robot).success) << s.task->check(s.robot).details.dump();
  // Fallen off the table onto the floor: every corner is below the table top.
  p.position = {0.3, -0.9, -0.74};
  s.place(p);
  EXPECT_FALSE(s.task->check(s.robot).success);
}

TEST(PickUpNotebook, OverhangCountsTowardsProgressOnlyAndTheSameSeedGivesTheSameCheck) {
  NotebookScene s(3);
  auto p = s.pose();
  const double side = p.position.y() >= 0 ? 1.0 : -1.0;
  p.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()));
  p.position.y() = side * (0.65 + 0.04 - s.nb.spec().length / 2);  // 4 cm over the side edge
  s.place(p);
  const auto c = s.task->check(s.robot);
  EXPECT_FALSE(c.success);
  EXPECT_NEAR(c.details["overhang_m"].get<double>(), 0.04, 1e-6);
  EXPECT_NEAR(c.progress, 0.3, 1e-6);
  NotebookScene t(3);
  EXPECT_EQ(s.task->check(t.robot).details.dump(),
            NotebookScene(3).task->check(t.robot).details.dump());
}

TEST(PickUpNotebook, NoopFailsOnTheHeldInitialScene) {
  for (unsigned seed : {0u, 1u}) {
    NotebookScene s(seed);
    s.robot.hold(1.0);
    const auto c = s.task->check(s.robot);
    EXPECT_FALSE(c.success);
    EXPECT_EQ(c.progress, 0.0);
  }
}

// The oracle's first idea: a straight top-down pinch at the notebook's centre, with the same tool
// calls an oracle sends (open above, lower onto the cover, close, lift).
TEST(PickUpNotebook, ANaiveTopDownPinchAtTheCentreDoesNotLiftIt) {
  for (const char* arm : {"yam", "arx_x5"}) {
    NotebookScene s(4, arm);
    const auto start = s.pose();
    const Eigen::Vector3d c = start.position;
    const int a = c.y() >= 0 ? 0 : 1;
    const auto names = s.robot.arm_names();
    const auto& base = s.robot.profile().arms[static_cast<size_t>(a)].base_in_world;
    const Eigen::Vector3d local = base.inverse().transform(c);
    const double reach = pad_reach_below_tcp(s.robot, names[static_cast<size_t>(a)]);
    const Eigen::Vector3d along = start.orientation * Eigen::Vector3d::UnitX();
    // Jaws across the short side (the narrower way): still wider than they open.
    const double yaw = std::atan2(along.y(), along.x());
    const double top = s.nb.spec().thickness / 2 + local.z();
    std::vector<std::string> replies = {
        single_arm_move_call(names, a, {{local.x(), local.y(), top + reach + 0.05, yaw}},
                             "above the notebook's centre"),
        single_arm_gripper_call(names, a, 1.0, "open"),
        single_arm_move_call(names, a, {{local.x(), local.y(), top + reach - 0.002, yaw}},
                             "lower the pads onto the cover"),
        single_arm_gripper_call(names, a, 0.0, "pinch"),
        single_arm_move_call(names, a, {{local.x(), local.y(), top + reach + 0.1, yaw}}, "lift"),
        done_call("lifted", "")};
    size_t i = 0;
    const auto r = run_replies(s, [&] { return replies[std::min(i++, replies.size() - 1)]; });
    EXPECT_EQ(std::string(agent::to_string(r.model_outcome)), "done") << arm << r.message;
    // The moves were executed, not refused: the TCP ended at the lift's height (base frame).
    const auto tcp = s.robot.measure()[static_cast<size_t>(a)].tcp.position;
    EXPECT_NEAR(tcp.z(), top + reach + 0.1, 0.005) << arm;
    EXPECT_NEAR(tcp.x(), local.x(), 0.005) << arm;
    // The jaws hold nothing: no finger touches the notebook.
    for (const auto& other : s.robot.contacts_of("notebook"))
      EXPECT_EQ(other.find(names[static_cast<size_t>(a)]), std::string::npos) << arm << other;
    EXPECT_FALSE(s.task->check(s.robot).success) << arm;
    EXPECT_LT(s.lowest_corner(), 0.005) << arm;
    EXPECT_NEAR(s.pose().position.z(), start.position.z(), 0.003) << arm;
  }
}

// Seeds 13 (right arm) and 14 (left arm): turned without the jaws' spin, the stand-up turn put
// the YAM wrist's pitch joint past its limit there.
TEST(PickUpNotebook, TheScriptedOracleLiftsTheNotebookThroughTheRunner) {
  for (unsigned seed : {13u, 14u}) {
    NotebookScene s(seed);
    const auto oracle = s.task->make_oracle(s.robot);
    ASSERT_NE(oracle, nullptr);
    const auto r = run_replies(s, [&] { return oracle->next_reply(); });
    EXPECT_EQ(std::string(agent::to_string(r.model_outcome)), "done") << seed << r.message;
    const auto c = s.task->check(s.robot);
    EXPECT_TRUE(c.success) << seed << c.details.dump(1);
    EXPECT_GE(s.lowest_corner(), s.nb.spec().corner_clearance_m) << seed;
  }
}

TEST(PickUpNotebook, TheHumanScriptSlidesThenTakesTheOverhangAndLifts) {
  for (unsigned seed : {1000u, 3u}) {
    NotebookScene s(seed);
    const auto h = s.task->human_script(s.robot, seed);
    ASSERT_GE(h.keyframes.size(), 5u);
    double total = h.hold_end_s;
    int grasps = 0;
    const auto start = s.pose().position;
    const double side = start.y() >= 0 ? 1.0 : -1.0;
    for (const auto& k : h.keyframes) {
      total += k.duration_s;
      EXPECT_GT(k.duration_s, 0.0);
      EXPECT_FALSE(k.note.empty());
      // Within the scene: over or beside the table, above the floor, not too high.
      EXPECT_GT(k.position.z(), -0.01);
      EXPECT_LT(k.position.z(), 0.4);
      EXPECT_LT(std::abs(k.position.y()), 0.85);
      if (!k.grasp.empty()) {
        ++grasps;
        EXPECT_EQ(k.grasp, "notebook");
        // The grasp is beyond the table's side edge (the overhang after the slide) within
        // reach of the cover, in line with where it was.
        EXPECT_GT(side * k.position.y(), 0.65);
        EXPECT_LT(k.position.z(), s.nb.spec().thickness + HumanDemoOptions{}.grasp_reach_m);
        EXPECT_NEAR(k.position.x(), start.x(), 0.01);
      }
    }
    EXPECT_EQ(grasps, 1);
    EXPECT_GE(total, 10.0);
    EXPECT_LE(total, 30.0);
    // The slide ends before the grasp and pushes the notebook's outer end past the edge by more
    // than the grasp's distance from the edge.
    const auto& last = h.keyframes.back();
    EXPECT_GT(last.position.z(), 0.1);
  }
}

TEST(PickUpNotebook, TheHumanHandTakesTheOverhangAndEndsWithTheNotebookLiftedClear) {
  NotebookScene s(1000, "yam", true);
  HumanHandPlayer player(s.robot, s.task->human_script(s.robot, 1000),
                         HumanDemoOptions{}.grasp_reach_m);
  // Until the grasp the hand slides the notebook flat over the table (no wedging under it).
  double highest = 0.0;
  for (double t = 0.0; player.events().empty() && t < player.duration_s(); t += 0.25) {
    player.advance_to(t);
    highest = std::max(highest, s.pose().position.z());
  }
  EXPECT_LT(highest, s.nb.spec().thickness / 2 + 0.003);
  player.advance_to(player.duration_s());
  ASSERT_FALSE(player.events().empty());
  EXPECT_TRUE(player.events()[0].taken) << player.events()[0].why;
  EXPECT_EQ(player.held(), std::vector<std::string>{"notebook"});
  EXPECT_GE(s.lowest_corner(), s.nb.spec().corner_clearance_m);
}

}  // namespace
}  // namespace gptpolicy::sim::tasks
