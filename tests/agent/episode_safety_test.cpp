// The safety layer of a whole episode (issue 16): adversarial replies replayed through the
// real runner end with zero arm-arm contacts on both embodiments, counted here from MuJoCo's
// contact list, and status.json's safety block reports the refusals; with the test-only switch
// the same replies collide and status.json says collision_checked false.
#include "gptpolicy/agent/episode_safety.hpp"

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <cstdlib>
#include <fstream>
#include <sstream>

#include "gptpolicy/agent/episode_setup.hpp"
#include "support/temp_dir.hpp"
#include "support/null_observer.hpp"

namespace gptpolicy::agent {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

using test::NullObserver;

// Physics steps during which a geom of the left arm touches a geom of the right arm.
int arm_arm_steps(sim::SimRobot& r, int& steps) {
  const mjModel* m = r.model();
  const mjData* d = r.data();
  const int left = mj_name2id(m, mjOBJ_BODY, "left_base");
  const int right = mj_name2id(m, mjOBJ_BODY, "right_base");
  for (int i = 0; i < d->ncon; ++i) {
    const int a = m->body_rootid[m->geom_bodyid[d->contact[i].geom1]];
    const int b = m->body_rootid[m->geom_bodyid[d->contact[i].geom2]];
    if ((a == left && b == right) || (a == right && b == left)) return ++steps;
  }
  return steps;
}

// Both grippers to the table centre (world (0.32, 0, 0.12), tool down), twice, then done.
fs::path adversarial_replay(const fs::path& dir, const robot::RobotProfile& p) {
  json target = json::object();
  for (const auto& mount : p.arms) {
    const Eigen::Vector3d b = mount.base_in_world.inverse().transform({0.32, 0.0, 0.12});
    target[mount.name] = {{"pose_xyzquat", {b.x(), b.y(), b.z(), 0, 1, 0, 0}}};
  }
  const std::string move =
      json{{"name", "move_to"}, {"arguments", {{"target", target}, {"note", "centre"}}}}.dump();
  const fs::path file = dir / "replay.jsonl";
  std::ofstream(file) << move << "\n"
                      << move << "\n"
                      << R"({"name": "done", "arguments": {"summary": "s", "hindsight": ""}})"
                      << "\n";
  return file;
}

json run_replay(const std::string& robot, const std::string& name, int& contact_steps,
               const fs::path& replay = {}) {
  const fs::path dir = test::fresh_temp_dir("episode_safety_" + name);
  fs::create_directories(dir);
  EpisodeConfig c;
  c.policy = "replay";
  c.context = "none";
  c.robot = robot;
  c.video_fps = 0.0;
  c.out = (dir / "run").string();
  c.replay = replay.empty() ? adversarial_replay(dir, robot::load_robot_profile(robot)).string()
                           : replay.string();
  std::ostringstream operator_out;
  EpisodeSetup setup(validate(c), -1, operator_out);
  setup.simulator()->set_observer(setup.simulator()->timestep(),
                             [&](sim::SimRobot& r) { arm_arm_steps(r, contact_steps); });
  NullObserver observer;
  EpisodeRunner runner(setup.robot(), setup.provider(), observer, setup.options());
  const auto result = runner.run();
  // With the checks off the collision may block an arm past ARX's tracking guard: a fault.
  if (!safety_disabled_by_environment()) {
    EXPECT_EQ(result.model_outcome, ModelOutcome::done) << result.message;
  }
  return setup.final_status(result, std::nullopt)["safety"];
}

class EpisodeSafetyTest : public ::testing::TestWithParam<std::string> {};

TEST_P(EpisodeSafetyTest, AdversarialRepliesAreRefusedAndTheArmsNeverTouch) {
  int contacts = 0;
  const json s = run_replay(GetParam(), "on_" + GetParam(), contacts);
  EXPECT_EQ(contacts, 0);
  EXPECT_TRUE(s["collision_checked"].get<bool>()) << s.dump();
  int refused = 0;
  for (const auto& [reason, n] : s["rejections"].items()) refused += n.get<int>();
  EXPECT_EQ(refused, 2) << s.dump();
  EXPECT_EQ(s["arm_arm_contacts"], 0);
  EXPECT_EQ(s["interventions"], 0);
  // Nothing moved: no separation was measured (null), or it is positive.
  EXPECT_TRUE(s["min_separation_m"].is_null() || s["min_separation_m"].get<double>() > 0.0);
}

TEST_P(EpisodeSafetyTest, WithTheTestOnlySwitchTheSameRepliesCollideAndStatusSaysSo) {
  setenv(kDisableSafetyEnv, "1", 1);
  int contacts = 0;
  const json s = run_replay(GetParam(), "off_" + GetParam(), contacts);
  unsetenv(kDisableSafetyEnv);
  EXPECT_GT(contacts, 0) << "the check is what prevents the contact";
  EXPECT_FALSE(s["collision_checked"].get<bool>());
  EXPECT_GT(s["arm_arm_contacts"].get<int>(), 0) << s.dump();
  EXPECT_EQ(s["interventions"], 0);
}

// The sweep that left YAM refusing every request (ik_seed_out_of_limits) and ended ARX X5 in a
// tracking fault before the safety layer: arms to the centre, over each other's bases, crossing
// sweeps, a wrist into the table. Now every unsafe request is refused and the episode goes on.
TEST_P(EpisodeSafetyTest, TheAdversarialSweepIsRefusedWhereUnsafeAndReachesDone) {
  int contacts = 0;
  const json s = run_replay(GetParam(), "sweep_" + GetParam(), contacts,
                            fs::path(GPTPOLICY_SOURCE_DIR) / "assets/samples/adversarial/arms_meet.jsonl");
  EXPECT_EQ(contacts, 0);
  EXPECT_EQ(s["arm_arm_contacts"], 0) << s.dump();
  EXPECT_EQ(s["interventions"], 0) << s.dump();
  EXPECT_EQ(s["recoveries"], 0) << s.dump();
  int refused = 0;
  for (const auto& [reason, n] : s["rejections"].items()) refused += n.get<int>();
  EXPECT_GE(refused, 5) << s.dump();
}

INSTANTIATE_TEST_SUITE_P(Robots, EpisodeSafetyTest, ::testing::Values("yam", "arx_x5"));

}  // namespace
}  // namespace gptpolicy::agent
