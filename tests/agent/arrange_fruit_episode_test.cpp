// Arrange Fruit's scripted oracle through the real episode loop and executor.
#include <gtest/gtest.h>

#include "gptpolicy/agent/episode.hpp"
#include "gptpolicy/providers/offline.hpp"
#include "gptpolicy/sim/tasks/arrange_fruit.hpp"

namespace gptpolicy::agent {
namespace {

using nlohmann::json;

struct ResultObserver : EpisodeObserver {
  std::vector<json> results;
  void event(json e) override {
    if (e["type"] == "tool_result") results.push_back(e["result"]);
  }
  void frame(int, const std::string&, const std::vector<std::uint8_t>&, FrameSource) override {}
  void progress(const json&) override {}
  void usage(const json&) override {}
};

struct Outcome {
  std::string model_outcome;
  sim::TaskCheck check;
  std::vector<double> qpos;
};

Outcome run_oracle(std::uint32_t seed) {
  const auto task = sim::make_task("arrange_fruit");
  sim::SimRobot robot(robot::load_robot_profile("yam"), task->objects_xml(),
                      {.image_width = 96, .image_height = 72});
  task->reset(robot, seed);
  const auto oracle = task->make_oracle(robot);
  EXPECT_NE(oracle, nullptr);
  providers::ScriptedProvider p([&] { return oracle->next_reply(); });
  ResultObserver obs;
  const auto r = EpisodeRunner(robot, p, obs, {.instruction = task->instruction()}).run();
  EXPECT_LT(r.decisions, 60);
  for (const auto& res : obs.results) EXPECT_NE(res.value("status", ""), "rejected") << res.dump();
  Outcome o{std::string(to_string(r.model_outcome)),
            task->check(robot),
            {robot.data()->qpos, robot.data()->qpos + robot.model()->nq}};
  return o;
}

TEST(ArrangeFruitEpisode, ScriptedOracleBuildsTheGoalLayoutTheSameWayTwice) {
  const auto a = run_oracle(2);
  EXPECT_EQ(a.model_outcome, "done");
  EXPECT_TRUE(a.check.success) << a.check.details.dump(1);
  EXPECT_EQ(a.check.progress, 1.0);
  const auto b = run_oracle(2);
  EXPECT_EQ(b.model_outcome, a.model_outcome);
  EXPECT_EQ(b.qpos, a.qpos);  // same seed, same scripted outcome
}

}  // namespace
}  // namespace gptpolicy::agent
