// The closed loop against the simulator with offline providers.
#include "gptpolicy/agent/episode.hpp"

#include <gtest/gtest.h>

#include "gptpolicy/interrupt.hpp"
#include "gptpolicy/providers/offline.hpp"
#include "gptpolicy/sim/oracle.hpp"
#include "gptpolicy/sim/task.hpp"

namespace gptpolicy::agent {
namespace {

using nlohmann::json;

struct MemoryObserver : EpisodeObserver {
  std::vector<json> events;
  int frames = 0;
  void event(json e) override { events.push_back(std::move(e)); }
  void frame(int, const std::string&, const std::vector<std::uint8_t>& jpeg, FrameSource) override {
    frames += !jpeg.empty();
  }
  void progress(const json&) override {}
  void usage(const json&) override {}
  std::vector<json> of(const std::string& type) const {
    std::vector<json> out;
    for (const auto& e : events)
      if (e["type"] == type) out.push_back(e);
    return out;
  }
};

struct Fixture {
  std::unique_ptr<sim::Task> task = sim::make_task("arrange_t_shape");
  sim::SimRobot robot{robot::load_robot_profile("yam"),
                      task->objects_xml(),
                      {.image_width = 160, .image_height = 120}};
  Fixture(unsigned seed = 0) { task->reset(robot, seed); }
};

class ListProvider : public providers::Provider {
 public:
  explicit ListProvider(std::vector<std::string> replies) : replies_(std::move(replies)) {}
  std::string name() const override { return "list"; }
  Expected<providers::Reply, providers::ProviderError> decide(
      const context::Conversation& c) override {
    conversations.push_back(c);
    if (next_ >= replies_.size())
      return unexpected(
          providers::ProviderError{providers::ProviderErrorCode::replay_exhausted, "end", false});
    providers::Reply r;
    r.text = replies_[next_++];
    return r;
  }
  std::vector<context::Conversation> conversations;

 private:
  std::vector<std::string> replies_;
  size_t next_ = 0;
};

const std::string kDone =
    R"({"name": "done", "arguments": {"summary": "finished", "hindsight": ""}})";

TEST(Episode, NoopEndsAtOnceAndTheCheckerSaysFailure) {
  Fixture f;
  providers::NoopProvider noop;
  MemoryObserver obs;
  const auto r = EpisodeRunner(f.robot, noop, obs, {.instruction = "arrange"}).run();
  EXPECT_EQ(to_string(r.model_outcome), "done");
  EXPECT_EQ(r.decisions, 1);
  EXPECT_FALSE(f.task->check(f.robot).success);
  EXPECT_TRUE(f.task->check(f.robot).has_criterion);
}

TEST(Episode, FirstObservationOmitsPreviousResultAndRejectionsComeBackWithTheirReason) {
  Fixture f;
  ListProvider p({"please move the arm", kDone});
  MemoryObserver obs;
  const auto r = EpisodeRunner(f.robot, p, obs, {.instruction = "arrange"}).run();
  EXPECT_EQ(to_string(r.model_outcome), "done");
  EXPECT_EQ(r.decisions, 2);
  const auto observations = obs.of("observation");
  ASSERT_EQ(observations.size(), 2u);
  EXPECT_FALSE(observations[0]["envelope"].contains("previous_result"));
  const auto& prev = observations[1]["envelope"]["previous_result"];
  EXPECT_EQ(prev["status"], "rejected");
  EXPECT_EQ(prev["reason"], "malformed_json");
  EXPECT_EQ(obs.frames, 6);  // three cameras, two observations
  // The model saw three image blocks after the envelope text.
  const auto& turn = p.conversations[0].turns.back();
  ASSERT_EQ(turn.blocks.size(), 4u);
  EXPECT_EQ(turn.blocks[1].camera, "left_wrist");
  EXPECT_EQ(turn.blocks[3].camera, "top");
  EXPECT_FALSE(p.conversations[0].tools.empty());
}

TEST(Episode, ThreeConsecutiveProtocolErrorsEndTheEpisode) {
  Fixture f;
  ListProvider p({"a", "{\"name\": \"fly\", \"arguments\": {}}", "```json\n{}\n```", kDone});
  MemoryObserver obs;
  const auto r = EpisodeRunner(f.robot, p, obs, {.instruction = "x"}).run();
  EXPECT_EQ(to_string(r.model_outcome), "protocol_error");
  EXPECT_EQ(r.decisions, 3);
}

TEST(Episode, TheDecisionBudgetIsEnforced) {
  Fixture f;
  std::vector<std::string> replies(
      10,
      R"({"name": "check_path", "arguments": {"poses": [{"left": null, "right": {"pose_xyzquat": [0.3, 0, 0.15, 0, 1, 0, 0]}}], "note": "probe"}})");
  ListProvider p(replies);
  MemoryObserver obs;
  const auto r = EpisodeRunner(f.robot, p, obs, {.instruction = "x", .max_decisions = 4}).run();
  EXPECT_EQ(to_string(r.model_outcome), "budget");
  EXPECT_EQ(r.decisions, 4);
  const auto results = obs.of("tool_result");
  ASSERT_EQ(results.size(), 4u);
  EXPECT_EQ(results[0]["result"]["status"], "answered");
  EXPECT_EQ(results[0]["result"]["result"]["executed"], false);
  EXPECT_EQ(results[0]["result"]["result"]["accepted"], true);
}

TEST(Episode, UnreachableMotionIsRejectedAndNothingMoves) {
  Fixture f;
  const auto before = f.robot.measure();
  ListProvider p(
      {R"({"name": "move_to", "arguments": {"target": {"left": {"pose_xyzquat": [1.5, 0, 0.2, 0, 1, 0, 0]}, "right": null}, "note": "far"}})",
       kDone});
  MemoryObserver obs;
  EpisodeRunner(f.robot, p, obs, {.instruction = "x"}).run();
  const auto res = obs.of("tool_result")[0]["result"];
  EXPECT_EQ(res["status"], "rejected");
  EXPECT_EQ(res["reason"], "motion_not_executed");
  EXPECT_EQ(res["result"]["arm"], "left");
  EXPECT_EQ(res["result"]["segment"], 0);
  EXPECT_LT((f.robot.measure()[0].joint_pos - before[0].joint_pos).cwiseAbs().maxCoeff(), 0.01);
}

TEST(Episode, EndOfReplayAndInterruptEndTheEpisode) {
  Fixture f;
  ListProvider p({});
  MemoryObserver obs;
  EXPECT_EQ(to_string(EpisodeRunner(f.robot, p, obs, {.instruction = "x"}).run().model_outcome),
            "replay_exhausted");
  interrupt::request();
  ListProvider q({kDone});
  const auto r = EpisodeRunner(f.robot, q, obs, {.instruction = "x"}).run();
  interrupt::clear();
  EXPECT_EQ(to_string(r.model_outcome), "interrupted");
  EXPECT_EQ(r.decisions, 0);
}

TEST(Episode, ScriptedOracleCompletesTheTShape) {
  Fixture f(5);
  const auto oracle = f.task->make_oracle(f.robot);
  ASSERT_NE(oracle, nullptr);
  providers::ScriptedProvider p([&] { return oracle->next_reply(); });
  MemoryObserver obs;
  const auto r = EpisodeRunner(f.robot, p, obs, {.instruction = f.task->instruction()}).run();
  EXPECT_EQ(to_string(r.model_outcome), "done");
  EXPECT_LT(r.decisions, 60);
  const auto check = f.task->check(f.robot);
  EXPECT_TRUE(check.success) << check.details.dump(1);
  EXPECT_EQ(r.host_overhead_s.size(), static_cast<size_t>(r.decisions));
}

TEST(Episode, StopOnSuccessEndsAtTheFirstDecisionAfterWhichTheCheckPasses) {
  Fixture f(5);
  const auto oracle = f.task->make_oracle(f.robot);
  providers::ScriptedProvider p([&] { return oracle->next_reply(); });
  // The observer checks the scene itself after every executed decision.
  struct CheckingObserver : MemoryObserver {
    Fixture* f = nullptr;
    std::vector<bool> success_after;
    void event(json e) override {
      if (e["type"] == "tool_result") success_after.push_back(f->task->check(f->robot).success);
      MemoryObserver::event(std::move(e));
    }
  } obs;
  obs.f = &f;
  EpisodeOptions o{.instruction = f.task->instruction()};
  int asked = 0;
  o.task_succeeded = [&] {
    ++asked;
    return f.task->check(f.robot).success;
  };
  const auto r = EpisodeRunner(f.robot, p, obs, o).run();
  EXPECT_EQ(to_string(r.model_outcome), "task_success") << r.message;
  ASSERT_FALSE(obs.success_after.empty());
  // Success only after the last decision; the oracle's own done never came.
  EXPECT_TRUE(obs.success_after.back());
  for (size_t i = 0; i + 1 < obs.success_after.size(); ++i) EXPECT_FALSE(obs.success_after[i]) << i;
  EXPECT_EQ(static_cast<size_t>(r.decisions), obs.success_after.size());
  EXPECT_EQ(asked, r.decisions);
  for (const auto& d : obs.of("decision"))
    EXPECT_EQ(d.value("raw", "").find("\"name\":\"done\""), std::string::npos) << d.dump();
}

TEST(Episode, CompletionReviewSendsAnUnconfirmedDoneBackToTheLoop) {
  Fixture f;
  ListProvider model({kDone, kDone});
  ListProvider reviewer({R"({"verdict": "reject", "reason": "the blocks are not in a T"})",
                         R"({"verdict": "accept", "reason": "looks complete"})"});
  MemoryObserver obs;
  EpisodeOptions o;
  o.instruction = "arrange";
  o.reviewer = &reviewer;
  const auto r = EpisodeRunner(f.robot, model, obs, o).run();
  EXPECT_EQ(to_string(r.model_outcome), "done");
  EXPECT_EQ(r.decisions, 2);
  const auto results = obs.of("tool_result");
  ASSERT_EQ(results.size(), 2u);
  EXPECT_EQ(results[0]["result"]["reason"], "completion_rejected");
  EXPECT_NE(results[0]["result"]["message"].get<std::string>().find("not in a T"),
            std::string::npos);
  EXPECT_EQ(obs.of("completion_review").size(), 2u);
  // The reviewer saw fresh images and the model's summary, and no tools.
  ASSERT_FALSE(reviewer.conversations.empty());
  EXPECT_TRUE(reviewer.conversations[0].tools.is_null() || reviewer.conversations[0].tools.empty());
  EXPECT_NE(reviewer.conversations[0].turns[0].blocks[0].text.find("finished"), std::string::npos);
}

TEST(Episode, CompletionReviewsAreBounded) {
  Fixture f;
  ListProvider model({kDone, kDone, kDone});
  ListProvider reviewer(
      {R"({"verdict": "reject", "reason": "no"})", R"({"verdict": "reject", "reason": "no"})"});
  MemoryObserver obs;
  EpisodeOptions o;
  o.instruction = "arrange";
  o.reviewer = &reviewer;
  o.max_reviews = 1;
  const auto r = EpisodeRunner(f.robot, model, obs, o).run();
  EXPECT_EQ(to_string(r.model_outcome), "done");
  EXPECT_EQ(r.decisions, 2);
  EXPECT_EQ(obs.of("completion_review").size(), 1u);
}

TEST(Episode, ReturnHomeBringsBothArmsHome) {
  Fixture f;
  ListProvider p(
      {R"({"name": "move_to", "arguments": {"target": {"left": null, "right": {"pose_xyzquat": [0.3, 0, 0.15, 0, 1, 0, 0]}}, "note": "down"}})",
       kDone});
  MemoryObserver obs;
  EpisodeRunner(f.robot, p, obs, {.instruction = "x", .return_home = true}).run();
  for (const auto& m : f.robot.measure())
    EXPECT_LT((m.joint_pos - f.robot.profile().home_joints).cwiseAbs().maxCoeff(), 0.03);
  EXPECT_EQ(obs.of("return_home").size(), 1u);
}

}  // namespace
}  // namespace gptpolicy::agent
