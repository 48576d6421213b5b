// Whole episodes over the bridge: the same episode through `sim serve`'s server gives the same
// record and outcome as in-process, and a backend that stalls ends it as a fault, recorded.
#include <gtest/gtest.h>

#include "gptpolicy/agent/episode_setup.hpp"
#include "gptpolicy/sim/served_scene.hpp"
#include "robot/bridge/served_robot.hpp"

namespace gptpolicy::robot::bridge {
namespace {

using nlohmann::json;

// Without the wall-clock figures (model latency, elapsed time), which differ from run to run
// in-process too.
json without_wall_clock(json j) {
  if (j.is_object()) {
    for (const char* k : {"latency_s", "elapsed_s", "wall_s"}) j.erase(k);
    for (auto& [k, v] : j.items()) v = without_wall_clock(v);
  } else if (j.is_array()) {
    for (auto& v : j) v = without_wall_clock(v);
  }
  return j;
}

// Keeps every event (without its wall-clock parts) and the JPEGs' count.
struct KeptRecord : agent::EpisodeObserver {
  std::vector<json> events;
  int frames = 0;
  void event(json e) override {
    // Wall-clock figures differ from run to run, in-process too.
    if (e.value("type", "") == "timing") return;
    events.push_back(without_wall_clock(std::move(e)));
  }
  void frame(int, const std::string&, const std::vector<std::uint8_t>&, agent::FrameSource) override {
    ++frames;
  }
  void progress(const json&) override {}
  void usage(const json&) override {}
};

struct Ran {
  KeptRecord record;
  json status;
  agent::EpisodeResult result;
};

void run(agent::EpisodeConfig c, Ran& out) {
  c.video_fps = 0;
  c.out = "/nonexistent-run-dir-never-written";
  agent::EpisodeSetup setup(agent::validate(c), -1, std::cerr);
  agent::EpisodeRunner runner(setup.robot(), setup.provider(), out.record, setup.options());
  out.result = runner.run();
  out.status = without_wall_clock(setup.final_status(out.result, std::nullopt));
  for (const char* wall : {"host_overhead_median_s", "robot_bridge"}) out.status.erase(wall);
}

TEST(BridgeEpisode, TheSameEpisodeThroughTheBridgeHasTheSameRecordAndOutcome) {
  agent::EpisodeConfig c;
  c.task = "arrange_t_shape";
  c.seed = 3;
  c.policy = "scripted";
  Ran in_process;
  run(c, in_process);
  ASSERT_EQ(in_process.status["outcome"], "success") << in_process.status.dump();

  // The server starts on another seed: the client's --seed resets it.
  const auto task = sim::make_task(c.task);
  sim::SimRobot served(load_robot_profile("yam"), task->objects_xml());
  // Declared before the server: it outlives the serving thread.
  sim::ServedScene scene(*task, served, 11);
  test::ServingThread serving(served, {}, &scene);
  agent::EpisodeConfig rc = c;
  rc.robot_url = serving.endpoint().to_string();
  rc.task_from_server = true;
  rc.robot_from_server = true;
  Ran bridged;
  run(rc, bridged);

  EXPECT_EQ(bridged.status, in_process.status);
  ASSERT_EQ(bridged.record.events.size(), in_process.record.events.size());
  for (size_t i = 0; i < in_process.record.events.size(); ++i)
    ASSERT_EQ(bridged.record.events[i], in_process.record.events[i]) << "event " << i;
  EXPECT_EQ(bridged.record.frames, in_process.record.frames);
  EXPECT_EQ(bridged.result.decisions, in_process.result.decisions);
  EXPECT_EQ(bridged.result.sim_time_s, in_process.result.sim_time_s);
}

TEST(BridgeEpisode, AnInteractiveEpisodeHasTheSamePartnerMessagesAndRecordThroughTheBridge) {
  // The simulated human acts on the server's clock; its lines reach the model as in-process.
  agent::EpisodeConfig c;
  c.task = "pointed_fruit_pickup";
  c.seed = 2;
  c.policy = "scripted";
  Ran in_process;
  run(c, in_process);
  const auto task = sim::make_task(c.task);
  sim::SimRobot served(load_robot_profile("yam"), task->objects_xml());
  sim::ServedScene scene(*task, served, 0);
  test::ServingThread serving(served, {}, &scene);
  agent::EpisodeConfig rc = c;
  rc.robot_url = serving.endpoint().to_string();
  rc.task_from_server = rc.robot_from_server = true;
  Ran bridged;
  run(rc, bridged);
  EXPECT_EQ(bridged.status, in_process.status);
  ASSERT_EQ(bridged.record.events.size(), in_process.record.events.size());
  int operator_lines = 0;
  for (size_t i = 0; i < in_process.record.events.size(); ++i) {
    ASSERT_EQ(bridged.record.events[i], in_process.record.events[i]) << "event " << i;
    operator_lines += in_process.record.events[i].dump().find("simulated_human") != std::string::npos;
  }
  EXPECT_GT(operator_lines, 0) << "the partner spoke in this episode";
}

// A simulator whose control loop hangs once, at the motion the test picks.
class HangingRobot : public sim::SimRobot {
 public:
  using SimRobot::SimRobot;
  Expected<ExecutionReport, Fault> execute(const motion::Plan& plan) override {
    if (++executions == hang_at) {
      // No tick, no feedback for 3 s; then it gives up without moving.
      std::this_thread::sleep_for(std::chrono::milliseconds(3000));
      return unexpected(Fault{"tracking_fault", "the control loop hung", ""});
    }
    return SimRobot::execute(plan);
  }
  int executions = 0, hang_at = 3;
};

TEST(BridgeEpisode, AStalledServerEndsTheEpisodeAsAFaultWithTheReasonRecorded) {
  const auto task = sim::make_task("arrange_t_shape");
  HangingRobot served(load_robot_profile("yam"), task->objects_xml());
  sim::ServedScene scene(*task, served, 0);
  test::ServingThread serving(served, {}, &scene);
  agent::EpisodeConfig c;
  c.policy = "scripted";
  c.robot_url = serving.endpoint().to_string();
  c.task_from_server = c.seed_from_server = c.robot_from_server = true;
  Ran r;
  run(c, r);
  EXPECT_EQ(r.result.model_outcome, agent::ModelOutcome::fault);
  EXPECT_NE(r.result.message.find("bridge_stall"), std::string::npos) << r.result.message;
  ASSERT_FALSE(r.record.events.empty());
  EXPECT_EQ(r.record.events.back()["type"], "episode_end") << "the record is complete";
  EXPECT_EQ(r.status["model_outcome"], "fault");
  // The outcome is still the simulator's check of the scene as it was left.
  EXPECT_EQ(r.status["outcome_source"], "simulator");
  EXPECT_EQ(r.status["outcome"], "failure");
}

TEST(BridgeEpisode, AConfigurationThatCannotReachItsRobotIsRefusedByOption) {
  agent::EpisodeConfig c;
  c.robot_url = "ws://127.0.0.1:1";
  c.task_from_server = c.seed_from_server = c.robot_from_server = true;
  try {
    agent::validate(c);
    FAIL() << "validated";
  } catch (const agent::ConfigError& e) {
    EXPECT_EQ(e.option(), "--robot-url");
    EXPECT_NE(std::string(e.what()).find("cannot connect"), std::string::npos) << e.what();
  }
  c.robot_url = "http://x";
  try {
    agent::validate(c);
    FAIL();
  } catch (const agent::ConfigError& e) {
    EXPECT_EQ(e.option(), "--robot-url");
  }
  c.robot_url = "";
  c.robot_token_file = "/tmp/x";
  try {
    agent::validate(c);
    FAIL();
  } catch (const agent::ConfigError& e) {
    EXPECT_EQ(e.option(), "--robot-token-file");
  }
  // A served task other than the one asked for.
  const auto task = sim::make_task("arrange_t_shape");
  sim::SimRobot served(load_robot_profile("yam"), task->objects_xml(), {.cameras = false});
  sim::ServedScene scene(*task, served, 0);
  test::ServingThread serving(served, {}, &scene);
  agent::EpisodeConfig t;
  t.robot_url = serving.endpoint().to_string();
  t.task = "tic_tac_toe";
  t.robot_from_server = t.seed_from_server = true;
  try {
    agent::validate(t);
    FAIL();
  } catch (const agent::ConfigError& e) {
    EXPECT_EQ(e.option(), "--task");
    EXPECT_NE(std::string(e.what()).find("serves task arrange_t_shape"), std::string::npos) << e.what();
  }
  t.task_from_server = true;
  t.robot = "arx_x5";
  t.robot_from_server = false;
  try {
    agent::validate(t);
    FAIL();
  } catch (const agent::ConfigError& e) {
    EXPECT_EQ(e.option(), "--robot");
  }
  t.robot_from_server = true;
  t.simulator_depth = true;
  try {
    agent::validate(t);
    FAIL();
  } catch (const agent::ConfigError& e) {
    EXPECT_EQ(e.option(), "--sim-depth");
  }
}

}  // namespace
}  // namespace gptpolicy::robot::bridge
