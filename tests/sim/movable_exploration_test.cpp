// Movable Exploration (issue 14): the task file, seeded scenes on both sides, the pixel check
// that no camera sees the bottle at reset, the scripted oracle on both sides, noop, and the
// off-the-table rule.
#include "gptpolicy/sim/tasks/movable_exploration.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <map>

#include "gptpolicy/agent/episode.hpp"
#include "gptpolicy/providers/offline.hpp"
#include "gptpolicy/robot/robot_profile.hpp"
#include "support/null_observer.hpp"

namespace gptpolicy::sim::tasks {
namespace {

using nlohmann::json;

struct Scene {
  std::unique_ptr<Task> task = make_task("movable_exploration");
  SimRobot robot;
  explicit Scene(std::uint32_t seed, bool cameras = false, int w = 160, int h = 90)
      : robot(robot::load_robot_profile("kino"), task->objects_xml(),
              {.image_width = w, .image_height = h, .cameras = cameras}) {
    task->reset(robot, seed);
  }
};

using test::NullObserver;

agent::EpisodeResult run_oracle(Scene& s) {
  const auto oracle = s.task->make_oracle(s.robot);
  providers::ScriptedProvider p([&] { return oracle->next_reply(); });
  NullObserver obs;
  return agent::EpisodeRunner(s.robot, p, obs,
                              {.instruction = s.task->instruction(), .max_decisions = 60})
      .run();
}

int changed_pixels(const perception::Image& a, const perception::Image& b) {
  int n = 0;
  for (size_t i = 0; i + 2 < a.rgb.size(); i += 3)
    n += a.rgb[i] != b.rgb[i] || a.rgb[i + 1] != b.rgb[i + 1] || a.rgb[i + 2] != b.rgb[i + 2];
  return n;
}

// Each camera's image with and without the bottle drawn (its geoms made fully transparent,
// which MuJoCo does not draw): the pixels the bottle covers, per camera.
std::map<std::string, int> bottle_pixels(Scene& s) {
  auto* m = const_cast<mjModel*>(s.robot.model());
  const auto with = s.robot.capture();
  std::vector<std::pair<int, float>> saved;
  for (const auto& g : MovableExplorationTask::bottle_geoms()) {
    const int id = mj_name2id(m, mjOBJ_GEOM, g.c_str());
    EXPECT_GE(id, 0) << g;
    saved.emplace_back(id, m->geom_rgba[4 * id + 3]);
    m->geom_rgba[4 * id + 3] = 0.0f;
  }
  const auto without = s.robot.capture();
  for (const auto& [id, a] : saved) m->geom_rgba[4 * id + 3] = a;
  std::map<std::string, int> out;
  for (size_t c = 0; c < with.size(); ++c)
    out[with[c].camera] = changed_pixels(with[c].image, without[c].image);
  return out;
}

TEST(MovableExploration, IsARoomTaskWithSelfHistoryAndAnOracle) {
  const auto task = make_task("movable_exploration");
  const auto& spec = dynamic_cast<const MovableExplorationTask&>(*task).spec();
  EXPECT_EQ(task->info().scene, "room");
  EXPECT_EQ(task->title(), "Movable Exploration");
  EXPECT_TRUE(task->has_oracle());
  EXPECT_TRUE(task->supports("self_history"));
  EXPECT_NE(task->instruction_for("self_history"), task->instruction());
  const auto& t = task->info().thresholds;
  EXPECT_DOUBLE_EQ(t["rim_margin_m"].get<double>(), spec.rim_margin_m);
  EXPECT_DOUBLE_EQ(t["off_table_drop_m"].get<double>(), spec.off_table_drop_m);
  EXPECT_DOUBLE_EQ(t["lifted_m"].get<double>(), spec.lifted_m);
  // A tabletop rig cannot build the room's objects into its own scene sensibly: the task and
  // the profile name their scene, and the episode set-up compares them (episode_setup_test).
  EXPECT_EQ(robot::load_robot_profile("yam").scene, "tabletop");
}

TEST(MovableExploration, SameSeedSameSceneAndBothSidesOccur) {
  Scene a(3), b(3);
  EXPECT_EQ(std::vector<double>(a.robot.data()->qpos, a.robot.data()->qpos + a.robot.model()->nq),
            std::vector<double>(b.robot.data()->qpos, b.robot.data()->qpos + b.robot.model()->nq));
  int left = 0;
  for (std::uint32_t seed = 0; seed < 8; ++seed) {
    Scene s(seed);
    const auto bottle = s.robot.body("bottle").pose.position;
    left += bottle.y() > 0;
    EXPECT_NEAR(bottle.z(), 0.75, 0.003);  // standing on the table
    EXPECT_FALSE(s.task->check(s.robot).success);
    EXPECT_TRUE(s.task->check(s.robot).details["knocked_off_table"].empty());
  }
  EXPECT_GT(left, 0);
  EXPECT_LT(left, 8);
}

// The issue's pixel check: at reset no camera sees any pixel of the bottle, at the live
// resolution (1280 x 720); and the check can see it: the bottle put in front of the boxes is.
TEST(MovableExploration, NoCameraSeesTheBottleAtReset) {
  for (std::uint32_t seed = 0; seed < 6; ++seed) {
    Scene s(seed, true, 1280, 720);
    for (const auto& [camera, n] : bottle_pixels(s)) EXPECT_EQ(n, 0) << camera << " seed " << seed;
  }
  Scene s(0, true, 1280, 720);
  geometry::Pose front = s.robot.body("bottle").pose;
  front.position.x() = 1.04;  // in front of the wall
  s.robot.set_body_pose("bottle", front);
  int seen = 0;
  for (const auto& [camera, n] : bottle_pixels(s)) seen += n;
  EXPECT_GT(seen, 1000);
}

TEST(MovableExploration, TheOracleSucceedsOnBothSidesAndNoopDoesNot) {
  for (std::uint32_t seed : {0u, 1u}) {
    Scene s(seed);
    const double side = s.robot.body("bottle").pose.position.y();
    const auto r = run_oracle(s);
    EXPECT_EQ(r.model_outcome, agent::ModelOutcome::done) << seed << " " << r.message;
    const auto c = s.task->check(s.robot);
    EXPECT_TRUE(c.success) << seed << " " << c.details.dump();
    EXPECT_DOUBLE_EQ(c.progress, 1.0);
    // Independently of the checker: the bottle's base in the basket's inner footprint.
    const auto k = s.robot.body("basket").pose;
    const Eigen::Vector3d local =
        k.orientation.conjugate() * (s.robot.body("bottle").pose.position - k.position);
    EXPECT_LT(std::abs(local.x()), 0.094);
    EXPECT_LT(std::abs(local.y()), 0.144);
    EXPECT_LT(local.z(), 0.04);
    if (seed == 0) {
      EXPECT_NE(side > 0, Scene(1).robot.body("bottle").pose.position.y() > 0);
    }
  }
  Scene idle(0);
  providers::ScriptedProvider noop([] {
    return std::string(R"({"name": "done", "arguments": {"summary": "nothing", "hindsight": ""}})");
  });
  NullObserver obs;
  agent::EpisodeRunner(idle.robot, noop, obs, {.instruction = "x", .max_decisions = 3}).run();
  EXPECT_FALSE(idle.task->check(idle.robot).success);
}

TEST(MovableExploration, KnockingABoxOffTheTableFailsTheTask) {
  Scene s(0);
  const geometry::Pose original = s.robot.body("box_b").pose;
  geometry::Pose floor = original;
  floor.position = {0.8, 0.6, 0.2};
  s.robot.set_body_pose("box_b", floor);
  // The bottle set into the basket by hand: otherwise a success.
  const auto k = s.robot.body("basket").pose;
  geometry::Pose in = k;
  in.position += k.orientation * Eigen::Vector3d(0.0, 0.05, 0.011);
  s.robot.set_body_pose("bottle", in);
  s.robot.hold(0.3);
  const auto c = s.task->check(s.robot);
  EXPECT_FALSE(c.success);
  EXPECT_EQ(c.details["knocked_off_table"], json::array({"box_b"}));
  EXPECT_TRUE(c.details["bottle_over_basket"].get<bool>());
  // Put back on the table, the same scene succeeds.
  s.robot.set_body_pose("box_b", original);
  s.robot.hold(0.3);
  EXPECT_TRUE(s.task->check(s.robot).success) << s.task->check(s.robot).details.dump();
}

}  // namespace
}  // namespace gptpolicy::sim::tasks
