// One episode per context condition, set up as `gptpolicy run` sets it up and driven through a
// loopback OpenAI Chat Completions server: the captured requests carry the condition's blocks in
// the right order (references pinned before the first observation, demonstration images in
// their count, an earlier run's turns after the references and before the first live
// observation, an operator message before the F1 of the next decision).
#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>
#include <sstream>

#include "gptpolicy/agent/episode_setup.hpp"
#include "gptpolicy/record/run_recorder.hpp"
#include "support/fake_api_server.hpp"
#include "support/request_parts.hpp"
#include "support/temp_dir.hpp"

namespace gptpolicy::agent {
namespace {

using nlohmann::json;
using testing::FakeApiServer;
namespace fs = std::filesystem;

struct Events : EpisodeObserver {
  std::vector<json> events;
  void event(json e) override { events.push_back(std::move(e)); }
  void frame(int, const std::string&, const std::vector<std::uint8_t>&, FrameSource) override {}
  void progress(const json&) override {}
  void usage(const json&) override {}
};

// Forwards to a real run directory, as the command does.
struct Recording : EpisodeObserver {
  record::RunRecorder& rec;
  explicit Recording(record::RunRecorder& r) : rec(r) {}
  void event(json e) override { rec.event(std::move(e)); }
  void frame(int step, const std::string& camera, const std::vector<std::uint8_t>& jpeg,
             FrameSource) override {
    rec.frame(step, camera, jpeg);
  }
  void progress(const json& s) override { rec.status(s); }
  void usage(const json& u) override { rec.usage(u); }
};

const json kProbe = {
    {"poses",
     json::array({{{"left", nullptr}, {"right", {{"pose_xyzquat", {0.3, 0, 0.15, 0, 1, 0, 0}}}}}})},
    {"note", "probe the path"}};
const json kDone = {{"summary", "done"}, {"hindsight", ""}};

// A request's user-visible content in order: texts as they are, images as "<image>", tool
// results as "TOOL: ...", the model's own turns as "ASSISTANT".
std::vector<std::string> flatten(const json& request) {
  std::vector<std::string> out;
  const auto messages = request.find("messages");
  if (messages == request.end() || !messages->is_array()) return out;
  for (const auto& m : *messages) {
    const std::string role = m.value("role", "");
    if (role == "assistant") {
      out.push_back("ASSISTANT");
    } else if (role == "tool") {
      out.push_back("TOOL: " + m.value("content", ""));
    } else if (role == "user") {
      const auto& content = m["content"];
      if (content.is_string()) out.push_back(content.get<std::string>());
      if (content.is_array())
        for (const auto& part : content)
          out.push_back(part.value("type", "") == "image_url" ? "<image>" : part.value("text", ""));
    }
  }
  return out;
}

using test::count_with;
using test::f1_of;
using test::first_with;

class Conditions : public ::testing::Test {
 protected:
  FakeApiServer server;
  fs::path dir = test::fresh_temp_dir("conditions");
  void SetUp() override { fs::create_directories(dir); }
  void TearDown() override { fs::remove_all(dir); }

  EpisodeConfig config(const std::string& context) const {
    EpisodeConfig c;
    c.policy = "openai-chat";
    c.model = "loopback";
    c.base_url = server.url("/v1");
    c.context = context;
    c.video_fps = 0.0;
    c.max_decisions = 4;
    c.timeout_s = 10;
    c.history = "full";  // every request carries the whole conversation
    c.out = (dir / ("run_" + context)).string();
    return c;
  }
  //! Probe, then done: two decisions.
  void script_two() {
    server.push_json(testing::chat_call("check_path", kProbe, "a"));
    server.push_json(testing::chat_call("done", kDone, "b"));
  }
  std::vector<std::vector<std::string>> requests() const {
    std::vector<std::vector<std::string>> out;
    for (const auto& r : server.requests()) out.push_back(flatten(r.body));
    return out;
  }
};

TEST_F(Conditions, NoneSendsOnlyTheLiveObservation) {
  script_two();
  EpisodeSetup setup(validate(config("none")), -1, std::cerr);
  Events ev;
  const auto r = EpisodeRunner(setup.robot(), setup.provider(), ev, setup.options()).run();
  EXPECT_EQ(to_string(r.model_outcome), "done") << r.message;
  const auto req = requests();
  ASSERT_EQ(req.size(), 2u);
  EXPECT_EQ(count_with(req[0], "<image>"), 3);  // the three live cameras
  EXPECT_EQ(count_with(req[0], ": live, camera"), 3);
  EXPECT_EQ(count_with(req[0], "[image goal"), 0);
  EXPECT_EQ(setup.protocol_json()["references"]["image_count"], 0);
}

TEST_F(Conditions, GoalImageIsPinnedBeforeTheFirstObservation) {
  script_two();
  EpisodeSetup setup(validate(config("goal_image")), -1, std::cerr);
  Events ev;
  EpisodeRunner(setup.robot(), setup.provider(), ev, setup.options()).run();
  const auto req = requests();
  ASSERT_EQ(req.size(), 2u);
  for (const auto& parts : req) {
    const long goal = first_with(parts, "[image goal_top: goal", true);
    ASSERT_GE(goal, 0);
    EXPECT_EQ(parts[goal + 1], "<image>");
    EXPECT_LT(goal, f1_of(parts, 0)) << "the goal image comes before the live observation";
    EXPECT_EQ(count_with(parts, "[image goal_top"), 1);
  }
  const auto refs = setup.protocol_json()["references"];
  EXPECT_EQ(refs["condition"], "goal_image");
  EXPECT_EQ(refs["image_count"], 1);
  EXPECT_EQ(refs["goal_images"][0]["origin"], "task");
}

TEST_F(Conditions, SelfHistoryRetainsTheEpisodesOwnTurnsInConversationOrder) {
  script_two();
  auto c = config("self_history");
  c.history = "full";
  EpisodeSetup setup(validate(c), -1, std::cerr);
  Events ev;
  EpisodeRunner(setup.robot(), setup.provider(), ev, setup.options()).run();
  const auto req = requests();
  ASSERT_EQ(req.size(), 2u);
  // observation 0 -> request -> outcome -> observation 1.
  const auto& p = req[1];
  const long obs0 = f1_of(p, 0), call = first_with(p, "ASSISTANT"),
             result = first_with(p, "TOOL:", true), obs1 = f1_of(p, 1);
  ASSERT_GE(obs0, 0);
  EXPECT_LT(obs0, call);
  EXPECT_LT(call, result);
  EXPECT_LT(result, obs1);
  EXPECT_NE(p[result].find("check_path"), std::string::npos) << p[result];
}

// Makes a real earlier run in dir: check_path then done through the replay policy.
fs::path earlier_run(const fs::path& dir) {
  const fs::path replies = dir / "earlier_replies.txt";
  std::ofstream(replies) << json({{"name", "check_path"}, {"arguments", kProbe}}).dump() << "\n"
                         << json({{"name", "done"}, {"arguments", kDone}}).dump() << "\n";
  EpisodeConfig c;
  c.policy = "replay";
  c.replay = replies.string();
  c.context = "none";
  c.video_fps = 0.0;
  c.instruction = "find the lemon behind the box";
  c.out = (dir / "earlier").string();
  EpisodeSetup setup(validate(c), -1, std::cerr);
  record::RunRecorder rec(setup.run_dir(), setup.config_json(), setup.protocol_json());
  Recording obs(rec);
  const auto r = EpisodeRunner(setup.robot(), setup.provider(), obs, setup.options()).run();
  EXPECT_EQ(to_string(r.model_outcome), "done") << r.message;
  rec.finish(setup.final_status(r, std::nullopt), 0.0);
  return setup.run_dir();
}

TEST_F(Conditions, HistoryFromAnEarlierRunComesAfterTheReferencesAndBeforeTheLiveObservation) {
  const fs::path earlier = earlier_run(dir);
  script_two();
  auto c = config("self_history");
  c.history_from = earlier.string();
  EpisodeSetup setup(validate(c), -1, std::cerr);
  Events ev;
  EpisodeRunner(setup.robot(), setup.provider(), ev, setup.options()).run();
  const auto req = requests();
  ASSERT_EQ(req.size(), 2u);
  for (const auto& p : req) {
    const long head = first_with(p, "HISTORICAL RECORD OF AN EARLIER EPISODE", true);
    const long obs0 = first_with(p, "Earlier episode, step 0, observation", true);
    const long req0 = first_with(p, "Earlier episode, step 0, request", true);
    const long res0 = first_with(p, "Earlier episode, step 0, result", true);
    const long obs1 = first_with(p, "Earlier episode, step 1, observation", true);
    const long foot = first_with(p, "END OF HISTORICAL RECORD", true);
    const long live = f1_of(p, 0);
    ASSERT_GE(head, 0);
    EXPECT_LT(head, obs0);
    EXPECT_LT(obs0, req0);
    EXPECT_LT(req0, res0);
    EXPECT_LT(res0, obs1);
    EXPECT_LT(obs1, foot);
    EXPECT_LT(foot, live);
    EXPECT_NE(p[head].find("find the lemon behind the box"), std::string::npos);
    EXPECT_NE(p[req0].find("check_path"), std::string::npos);
    // Both earlier steps' three camera images, named as history, not live.
    EXPECT_EQ(count_with(p, ": history, camera"), 6);
    EXPECT_EQ(count_with(p, "[image history_0_top: history"), 1);
    EXPECT_EQ(count_with(p, "<image>"), 6 + 3 * (&p == &req[0] ? 1 : 2));
  }
  const auto refs = setup.protocol_json()["references"];
  EXPECT_EQ(refs["history_from"]["steps"], 2);
  EXPECT_EQ(refs["history_from"]["images"], 6);
  EXPECT_EQ(refs["image_count"], 6);
}

TEST_F(Conditions, HistoryFromATamperedRunIsRefusedBeforeAnythingRuns) {
  const fs::path earlier = earlier_run(dir);
  {
    std::ofstream out(earlier / "events.jsonl", std::ios::app);
    out << R"({"type": "decision", "step": 1, "request": "not an object"})"
        << "\n";
  }
  auto c = config("self_history");
  c.history_from = earlier.string();
  try {
    validate(c);
    ADD_FAILURE() << "a tampered history was accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.option(), "--history-from");
    EXPECT_NE(std::string(e.what()).find("\"request\" is not an object"), std::string::npos)
        << e.what();
  }
  c.history_from = (dir / "nowhere").string();
  EXPECT_THROW(validate(c), ConfigError);
  EXPECT_FALSE(fs::exists(c.out));
}

TEST_F(Conditions, MissingFramesOfAnEarlierRunLeaveTextOnlyTurnsWithWarnings) {
  const fs::path earlier = earlier_run(dir);
  fs::remove_all(earlier / "frames");
  auto c = config("hri");
  c.history_from = earlier.string();
  const auto v = validate(c);
  ASSERT_TRUE(v.prior.has_value());
  EXPECT_EQ(v.prior->steps, 2);
  EXPECT_EQ(v.prior->images, 0);
  EXPECT_EQ(v.prior->warnings.size(), 6u);
}

// Delegates to the set-up's real channel; before its second poll (step 1) an operator writes a
// message into the file.
struct WriteBeforeSecondPoll : context::OperatorChannel {
  context::OperatorChannel* real;
  fs::path file;
  int polls = 0;
  std::vector<context::OperatorMessage> poll() override {
    if (++polls == 2) std::ofstream(file, std::ios::app) << "now the blue block\n";
    return real->poll();
  }
};

TEST_F(Conditions, HriOperatorMessagesReachTheNextDecisionAndAreRecorded) {
  script_two();
  const fs::path messages = dir / "messages.txt";
  std::ofstream(messages) << "start with the red block\n";
  auto c = config("hri");
  c.operator_messages = messages.string();
  EpisodeSetup setup(validate(c), -1, std::cerr);
  auto options = setup.options();
  ASSERT_NE(options.operator_channel, nullptr);
  WriteBeforeSecondPoll channel;
  channel.real = options.operator_channel;
  channel.file = messages;
  options.operator_channel = &channel;
  record::RunRecorder rec(setup.run_dir(), setup.config_json(), setup.protocol_json());
  Recording obs(rec);
  const auto r = EpisodeRunner(setup.robot(), setup.provider(), obs, options).run();
  rec.finish(setup.final_status(r, std::nullopt), 0.0);
  const auto req = requests();
  ASSERT_EQ(req.size(), 2u);
  const std::string first = "Operator message (operator): start with the red block";
  const std::string second = "Operator message (operator): now the blue block";
  // Step 0: the message that was there at the start, right before the first F1.
  EXPECT_EQ(first_with(req[0], first), f1_of(req[0], 0) - 1);
  EXPECT_EQ(first_with(req[0], second), -1);
  // Step 1: the new message after the result of step 0 and right before the F1 of step 1.
  const long msg = first_with(req[1], second);
  EXPECT_GT(msg, first_with(req[1], "TOOL:", true));
  EXPECT_EQ(msg, f1_of(req[1], 1) - 1);
  EXPECT_EQ(count_with(req[1], first), 1);  // shown once, at the step it arrived
  // events.jsonl holds each message with the step it reached.
  std::vector<std::pair<long, std::string>> recorded;
  for (const auto& e : record::read_events(setup.run_dir()))
    if (e.value("type", "") == "operator_message")
      recorded.emplace_back(e.value("step", -1L), e.value("text", ""));
  EXPECT_EQ(recorded, (std::vector<std::pair<long, std::string>>{{0, "start with the red block"},
                                                                 {1, "now the blue block"}}));
  EXPECT_EQ(setup.protocol_json()["references"]["operator_messages"], messages.string());
}

}  // namespace
}  // namespace gptpolicy::agent

namespace gptpolicy::agent {
namespace {

TEST_F(Conditions, TheHumanPolicysSayLineReachesTheNextObservationAndIsRecorded) {
  int fds[2] = {-1, -1};
  ASSERT_EQ(::pipe(fds), 0);
  const std::string typed = "say watch the left gripper\n" +
                            json({{"name", "check_path"}, {"arguments", kProbe}}).dump() + "\n" +
                            json({{"name", "done"}, {"arguments", kDone}}).dump() + "\n";
  ASSERT_EQ(::write(fds[1], typed.data(), typed.size()), static_cast<ssize_t>(typed.size()));
  ::close(fds[1]);
  auto c = config("hri");
  c.policy = "human";
  c.model.clear();
  c.base_url.clear();
  std::ostringstream terminal;
  EpisodeSetup setup(validate(c), fds[0], terminal);
  Events ev;
  const auto r = EpisodeRunner(setup.robot(), setup.provider(), ev, setup.options()).run();
  ::close(fds[0]);
  EXPECT_EQ(to_string(r.model_outcome), "done") << r.message;
  EXPECT_EQ(r.decisions, 2);
  std::vector<json> messages;
  for (const auto& e : ev.events)
    if (e["type"] == "operator_message") messages.push_back(e);
  ASSERT_EQ(messages.size(), 1u);
  EXPECT_EQ(messages[0]["step"], 1);
  EXPECT_EQ(messages[0]["source"], "terminal");
  EXPECT_EQ(messages[0]["text"], "watch the left gripper");
  // The operator saw it in the next step's observation, before its envelope.
  const std::string shown = terminal.str();
  const auto at = shown.find("Operator message (terminal): watch the left gripper");
  ASSERT_NE(at, std::string::npos) << shown;
  EXPECT_LT(at, shown.find("\"env_step\":1"));
  EXPECT_GT(at, shown.find("--- step 1"));
}

}  // namespace
}  // namespace gptpolicy::agent
