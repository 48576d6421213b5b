// Interactive episodes (issue 13): a hand in the shared workspace refuses motion before it
// starts and stops a motion under way; think time and the optional wait tool let simulated time
// pass with the arms held. The hand here is a timed stand-in for the sensor (the tasks' own
// simulated partners are tested in tests/sim/); every check reads the robot's measured state.
#include <gtest/gtest.h>

#include <algorithm>

#include "gptpolicy/agent/episode.hpp"
#include "gptpolicy/agent/episode_setup.hpp"
#include "gptpolicy/agent/executor.hpp"
#include "gptpolicy/sim/task.hpp"

namespace gptpolicy::agent {
namespace {

using nlohmann::json;

// In the workspace from enter_s to leave_s of simulated time; says "your turn" once it left.
class TimedHand : public sim::SceneActor {
 public:
  TimedHand(double enter_s, double leave_s) : enter_s_(enter_s), leave_s_(leave_s) {}
  void step(sim::SimRobot& robot) override {
    now_s_ = robot.now();
    if (!said_ && now_s_ >= leave_s_) said_ = true, pending_ = true;
  }
  bool in_workspace() const override { return now_s_ >= enter_s_ && now_s_ < leave_s_; }
  std::vector<sim::ActorMessage> take_messages() override {
    if (!pending_) return {};
    pending_ = false;
    return {{leave_s_, "your turn"}};
  }

 private:
  double enter_s_, leave_s_, now_s_ = 0.0;
  bool said_ = false, pending_ = false;
};

struct Fixture {
  std::unique_ptr<sim::Task> task = sim::make_task("arrange_t_shape");
  sim::SimRobot robot{robot::load_robot_profile("yam"),
                      task->objects_xml(),
                      {.image_width = 96, .image_height = 72}};
  EpisodeSafety safety{robot.profile()};
  std::unique_ptr<TimedHand> hand;
  Fixture() {
    task->reset(robot, 0);
    robot.set_safety_monitor(&safety.monitor());
  }
  ~Fixture() {
    robot.set_safety_monitor(nullptr);
    robot.set_scene_actor(nullptr);
  }
  void hand_between(double enter_s, double leave_s) {
    hand = std::make_unique<TimedHand>(enter_s, leave_s);
    robot.set_scene_actor(hand.get());
    robot.step(1);
  }
  // The oracle's first reply: a real approach move of one arm.
  protocol::ToolCall first_move() {
    const auto call =
        protocol::normalize_reply(task->make_oracle(robot)->next_reply(),
                                  protocol::ToolCatalog::builtin(protocol::Embodiment::bimanual));
    EXPECT_TRUE(call.has_value());
    EXPECT_TRUE(call->name == "move_to" || call->name == "move_eef_chunk") << call->name;
    return *call;
  }
  std::vector<Eigen::VectorXd> joints() {
    std::vector<Eigen::VectorXd> q;
    for (const auto& m : robot.measure()) q.push_back(m.joint_pos);
    return q;
  }
};

double max_change(const std::vector<Eigen::VectorXd>& a, const std::vector<Eigen::VectorXd>& b) {
  double d = 0.0;
  for (size_t i = 0; i < a.size(); ++i) d = std::max(d, (a[i] - b[i]).cwiseAbs().maxCoeff());
  return d;
}

protocol::ToolCall parse(const std::string& text, const std::vector<std::string>& optional = {}) {
  auto call = protocol::normalize_reply(
      text, protocol::ToolCatalog::builtin(protocol::Embodiment::bimanual, optional));
  EXPECT_TRUE(call.has_value()) << text;
  return *call;
}

TEST(HumanInWorkspace, MotionRequestsAreRefusedBeforeAnythingMovesAndQueriesStillAnswer) {
  Fixture f;
  f.hand_between(0.0, 1e9);
  Executor executor(f.robot, &f.safety);
  const auto before = f.joints();
  const auto move = executor.execute(f.first_move(), 0);
  ASSERT_EQ(move.result.status, protocol::ResultStatus::rejected);
  EXPECT_EQ(protocol::build_feedback(move.result)["reason"], "human_in_workspace");
  const auto grip = executor.execute(
      parse(R"({"name": "set_gripper", "arguments": {"positions": {"left": 0.2, "right": null},
               "note": "close"}})"),
      0);
  EXPECT_EQ(protocol::build_feedback(grip.result)["reason"], "human_in_workspace");
  f.robot.hold(0.5);
  EXPECT_LT(max_change(before, f.joints()), 1e-3) << "an arm moved on a refused request";
  executor.remember_cameras(1, f.robot.capture());
  const auto look = executor.execute(
      parse(R"({"name": "locate_point", "arguments": {"camera": "top", "pixel_xy": [48, 36],
               "note": "watch the hand"}})"),
      1);
  EXPECT_EQ(look.result.status, protocol::ResultStatus::answered);
  EXPECT_EQ(f.safety.human_refusals(), 2);
  EXPECT_EQ(f.safety.status_json()["human_in_workspace_refusals"], 2);
  // Without a hand the same request moves the arm.
  f.hand_between(1e9, 1e9);
  const auto again = executor.execute(f.first_move(), 2);
  EXPECT_NE(again.result.status, protocol::ResultStatus::rejected);
  EXPECT_GT(max_change(before, f.joints()), 0.05);
}

TEST(HumanInWorkspace, AHandEnteringDuringAMotionStopsItAndTheArmsHoldWithoutRetreating) {
  Fixture f;
  f.hand_between(f.robot.now() + 0.4, 1e9);
  Executor executor(f.robot, &f.safety);
  const auto call = f.first_move();
  const auto start = f.joints();
  // How far the arms are from the start, at 100 Hz through the motion and the stop.
  std::vector<double> away;
  f.robot.set_observer(0.01,
                       [&](sim::SimRobot&) { away.push_back(max_change(start, f.joints())); });
  const auto ex = executor.execute(call, 0);
  f.robot.set_observer(0.0, nullptr);
  ASSERT_FALSE(ex.fault.has_value());
  const json fb = protocol::build_feedback(ex.result);
  ASSERT_TRUE(fb.contains("execution_feedback") && fb["execution_feedback"].contains("safety_stop"))
      << fb.dump();
  EXPECT_EQ(fb["execution_feedback"]["safety_stop"]["reason"], "human_in_workspace");
  EXPECT_EQ(f.safety.monitor().counters().human_stops, 1);
  // Stopped early: far from where the plan ended, though it had started to move.
  const auto stopped = f.joints();
  EXPECT_GT(max_change(start, stopped), 0.01) << "the arm had not moved before the hand came";
  ASSERT_FALSE(away.empty());
  EXPECT_GT(*std::max_element(away.begin(), away.end()) - away.back(), -1e-9);
  EXPECT_LT(*std::max_element(away.begin(), away.end()) - away.back(), 3e-3)
      << "the arms went back towards the start after the stop";
  // The same request without a hand ends far beyond where the stop held the arms.
  Fixture free_run;
  Executor free_executor(free_run.robot, &free_run.safety);
  free_executor.execute(free_run.first_move(), 0);
  EXPECT_GT(max_change(stopped, free_run.joints()), 0.05) << "the motion was not cut short";
  // Holds: a second later nothing has moved (measured), and no retreat back towards the start.
  f.robot.hold(1.0);
  EXPECT_LT(max_change(stopped, f.joints()), 2e-3);
  // Moving again is refused while the hand stays.
  EXPECT_EQ(protocol::build_feedback(executor.execute(call, 1).result)["reason"],
            "human_in_workspace");
}

struct MemoryObserver : EpisodeObserver {
  std::vector<json> events;
  void event(json e) override { events.push_back(std::move(e)); }
  void frame(int, const std::string&, const std::vector<std::uint8_t>&, FrameSource) override {}
  void progress(const json&) override {}
  void usage(const json&) override {}
  std::vector<json> of(const std::string& type) const {
    std::vector<json> out;
    for (const auto& e : events)
      if (e["type"] == type) out.push_back(e);
    return out;
  }
};

class ListProvider : public providers::Provider {
 public:
  explicit ListProvider(std::vector<std::string> replies) : replies_(std::move(replies)) {}
  std::string name() const override { return "list"; }
  Expected<providers::Reply, providers::ProviderError> decide(
      const context::Conversation& c) override {
    tools = c.tools;
    system = c.system;
    conversations.push_back(c);
    if (next_ >= replies_.size())
      return unexpected(
          providers::ProviderError{providers::ProviderErrorCode::replay_exhausted, "end", false});
    providers::Reply r;
    r.text = replies_[next_++];
    return r;
  }
  json tools;
  std::string system;
  std::vector<context::Conversation> conversations;

 private:
  std::vector<std::string> replies_;
  size_t next_ = 0;
};

const std::string kLook =
    R"({"name": "locate_point", "arguments": {"camera": "top", "pixel_xy": [48, 36], "note": "look"}})";
const std::string kDone = R"({"name": "done", "arguments": {"summary": "s", "hindsight": ""}})";

// The measured arm stamps of each observation, in order (read from the envelopes recorded).
std::vector<double> observation_stamps(const MemoryObserver& obs) {
  std::vector<double> t;
  for (const auto& e : obs.of("observation"))
    t.push_back(e["envelope"]["state"]["left"]["stamp_s"].get<double>());
  return t;
}

TEST(ThinkTime, AFixedThinkTimeHoldsTheArmsWhileSimulatedTimeRunsOn) {
  Fixture f;
  f.hand_between(1e9, 1e9);
  ListProvider p({kLook, kLook, kDone});
  MemoryObserver obs;
  EpisodeOptions o{.instruction = "wait"};
  o.safety = &f.safety;
  o.think_time = ThinkTime::fixed;
  o.think_time_s = 1.5;
  const auto q0 = f.joints();
  EpisodeRunner(f.robot, p, obs, o).run();
  const auto t = observation_stamps(obs);
  ASSERT_EQ(t.size(), 3u) << obs.events.size();
  for (size_t i = 1; i < t.size(); ++i) EXPECT_NEAR(t[i] - t[i - 1], 1.5, 0.02);
  EXPECT_EQ(obs.of("think_time").size(), 3u);
  EXPECT_LT(max_change(q0, f.joints()), 2e-3) << "the arms moved while the policy thought";
}

TEST(ThinkTime, WithoutThinkTimeSimulatedTimeStandsStillBetweenQueries) {
  Fixture f;
  ListProvider p({kLook, kLook, kDone});
  MemoryObserver obs;
  EpisodeOptions o{.instruction = "wait"};
  o.safety = &f.safety;
  EpisodeRunner(f.robot, p, obs, o).run();
  const auto t = observation_stamps(obs);
  ASSERT_EQ(t.size(), 3u);
  EXPECT_LT(t[2] - t[0], 0.05);
  EXPECT_TRUE(obs.of("think_time").empty());
}

TEST(ThinkTime, WhatTheSimulatedHumanSaysReachesTheNextObservationAsAnOperatorMessage) {
  Fixture f;
  f.hand_between(0.0, f.robot.now() + 2.0);  // leaves, and says so, during the second think time
  const auto channel = actor_message_channel(*f.hand);
  ListProvider p({kLook, kLook, kLook, kDone});
  MemoryObserver obs;
  EpisodeOptions o{.instruction = "wait"};
  o.safety = &f.safety;
  o.think_time = ThinkTime::fixed;
  o.think_time_s = 1.5;
  o.operator_channel = channel.get();
  EpisodeRunner(f.robot, p, obs, o).run();
  const auto messages = obs.of("operator_message");
  ASSERT_EQ(messages.size(), 1u);
  EXPECT_EQ(messages[0]["step"], 2);
  EXPECT_EQ(messages[0]["source"], "simulated_human");
  EXPECT_EQ(messages[0]["text"], "your turn");
  ASSERT_GE(p.conversations.size(), 3u);
  bool shown = false;
  for (const auto& b : p.conversations[2].turns.back().blocks)
    shown = shown || b.text == "Operator message (simulated_human): your turn";
  EXPECT_TRUE(shown) << "the message is not in the observation of step 2";
}

TEST(WaitTool, OffByDefaultAndWhenEnabledHoldsForItsSecondsThenObservesAgain) {
  const std::string wait2 =
      R"({"name": "wait", "arguments": {"seconds": 2, "note": "their turn"}})";
  {
    Fixture f;
    ListProvider p({wait2, kDone});
    MemoryObserver obs;
    EpisodeRunner(f.robot, p, obs, {.instruction = "w", .safety = &f.safety}).run();
    const auto d = obs.of("decision");
    ASSERT_FALSE(d.empty());
    EXPECT_EQ(d[0]["rejection"]["reason"], "unknown_tool");
    for (const auto& t : p.tools) EXPECT_NE(t["name"], "wait");
  }
  Fixture f;
  ListProvider p(
      {wait2, R"({"name": "wait", "arguments": {"seconds": 0.2, "note": "short"}})", kDone});
  MemoryObserver obs;
  EpisodeOptions o{.instruction = "w"};
  o.safety = &f.safety;
  o.optional_tools = {"wait"};
  const auto q0 = f.joints();
  EpisodeRunner(f.robot, p, obs, o).run();
  bool offered = false;
  for (const auto& t : p.tools) offered = offered || t["name"] == "wait";
  EXPECT_TRUE(offered);
  EXPECT_NE(p.system.find("also offers the tool wait"), std::string::npos);
  const auto t = observation_stamps(obs);
  ASSERT_EQ(t.size(), 3u);
  EXPECT_NEAR(t[1] - t[0], 2.0, 0.02);
  EXPECT_LT(t[2] - t[1], 0.05) << "a refused wait must not hold";
  EXPECT_EQ(obs.of("decision")[1]["rejection"]["reason"], "out_of_range");
  EXPECT_LT(max_change(q0, f.joints()), 2e-3);
}

TEST(InteractionConfig, ToolsAndThinkTimeAreCheckedBeforeAnything) {
  EXPECT_EQ(parse_tools_option("+wait"), std::vector<std::string>{"wait"});
  EXPECT_EQ(parse_tools_option("+wait,+wait"), std::vector<std::string>{"wait"});
  EXPECT_TRUE(parse_tools_option("").empty());
  for (const char* bad : {"wait", "+fly", "+wait,", "+"}) {
    try {
      parse_tools_option(bad);
      ADD_FAILURE() << bad << " was accepted";
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.option(), "--tools");
      EXPECT_NE(std::string(e.what()).find("+wait"), std::string::npos) << e.what();
    }
  }
  EpisodeConfig c;
  c.task = "arrange_t_shape";
  EXPECT_EQ(validate(c).think_time, ThinkTime::none);  // the paper's tasks: time stands still
  c.think_time_s = 2.5;
  const auto v = validate(c);
  EXPECT_EQ(v.think_time, ThinkTime::fixed);
  EXPECT_EQ(v.think_time_s, 2.5);
  c.think_time_s = 61;
  EXPECT_THROW(validate(c), ConfigError);
  c.think_time_s = std::nan("");
  EXPECT_THROW(validate(c), ConfigError);
}

}  // namespace
}  // namespace gptpolicy::agent
