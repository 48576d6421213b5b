// Simulated episodes driven through each model API against a loopback server that speaks its
// wire format: retries re-capture the observation and never repeat motion; tool results are
// linked to their calls; a non-retryable error ends the episode as a fault.
#include <gtest/gtest.h>

#include "gptpolicy/agent/episode.hpp"
#include "gptpolicy/providers/model_api.hpp"
#include "gptpolicy/sim/task.hpp"
#include "support/fake_api_server.hpp"

namespace gptpolicy::agent {
namespace {

using nlohmann::json;
using testing::FakeApiServer;

struct Recorder : EpisodeObserver {
  std::vector<json> events, usages;
  void event(json e) override { events.push_back(std::move(e)); }
  void frame(int, const std::string&, const std::vector<std::uint8_t>&, FrameSource) override {}
  void progress(const json&) override {}
  void usage(const json& u) override { usages.push_back(u); }
  int count(const std::string& type) const {
    int n = 0;
    for (const auto& e : events) n += e["type"] == type;
    return n;
  }
};

const json kMove = {
    {"target", {{"left", nullptr}, {"right", {{"pose_xyzquat", {0.3, 0, 0.15, 0, 1, 0, 0}}}}}},
    {"note", "lower the right gripper"}};
const json kDone = {{"summary", "done"}, {"hindsight", ""}};

json call_for(const std::string& api, const std::string& name, const json& args,
              const std::string& id) {
  if (api == "openai-responses") return testing::responses_call(name, args, id);
  if (api == "openai-chat") return testing::chat_call(name, args, id);
  return testing::anthropic_call(name, args, id);
}

class ModelEpisode : public ::testing::TestWithParam<std::string> {
 protected:
  std::unique_ptr<sim::Task> task = sim::make_task("arrange_t_shape");
  sim::SimRobot robot{robot::load_robot_profile("yam"), task->objects_xml(), {.image_width = 160, .image_height = 120}};
  //! The provider of this test's API, pointed at server.
  std::unique_ptr<providers::ModelApiProvider> provider_for(const FakeApiServer& server) const {
    providers::ModelApiOptions o;
    o.api = GetParam();
    o.model = "loopback";
    o.base_url = o.api == "anthropic" ? server.url() : server.url("/v1");
    o.api_key = "sk-never-in-a-record";
    o.timeout_s = 5;
    return providers::make_model_provider(o);
  }
};

TEST_P(ModelEpisode, RetriesThenMovesThenDoneWithLinkedResults) {
  const std::string api = GetParam();
  FakeApiServer server;
  server.push({429,
               R"({"error": {"message": "rate limited", "type": "rate_limit_error"}})",
               {{"retry-after-ms", "10"}},
               0,
               false});
  server.push(
      {api == "anthropic" ? 529 : 500,
       R"({"type": "error", "error": {"type": "overloaded_error", "message": "Overloaded"}})",
       {{"retry-after", "0"}},
       0,
       false});
  server.push_json(call_for(api, "move_to", kMove, "a"));
  server.push_json(call_for(api, "done", kDone, "b"));
  task->reset(robot, 0);
  auto provider = provider_for(server);
  Recorder rec;
  EpisodeOptions eo;
  eo.instruction = task->instruction();
  eo.retry.max_retries = 3;
  const auto result = EpisodeRunner(robot, *provider, rec, eo).run();
  EXPECT_EQ(to_string(result.model_outcome), "done") << result.message;
  EXPECT_EQ(result.decisions, 2);
  EXPECT_EQ(rec.count("provider_retry"), 2);
  // Step 0 was observed three times (two retries), and the motion ran once.
  int step0 = 0, executed = 0;
  for (const auto& e : rec.events) {
    step0 += e["type"] == "observation" && e["step"] == 0;
    executed += e["type"] == "tool_result" && e["result"]["status"] == "executed";
  }
  EXPECT_EQ(step0, 3);
  EXPECT_EQ(executed, 1);
  EXPECT_LT(std::abs(robot.measure()[1].tcp.position.z() - 0.15), 0.01);
  const auto req = server.requests();
  ASSERT_EQ(req.size(), 4u);
  const std::string last = req[3].body.dump();
  // The result of move_to goes back linked to its call, with fresh images.
  if (api == "openai-responses") {
    EXPECT_NE(last.find(R"("type":"function_call_output")"), std::string::npos);
    EXPECT_NE(last.find(R"("call_id":"call_a")"), std::string::npos);
    EXPECT_NE(last.find("input_image"), std::string::npos);
  } else if (api == "openai-chat") {
    EXPECT_NE(last.find(R"("tool_call_id":"call_a")"), std::string::npos);
    EXPECT_NE(last.find("image_url"), std::string::npos);
  } else {
    EXPECT_NE(last.find(R"("tool_use_id":"toolu_a")"), std::string::npos);
    EXPECT_NE(last.find(R"("media_type":"image/jpeg")"), std::string::npos);
  }
  ASSERT_EQ(rec.usages.size(), 2u);
  EXPECT_EQ(rec.usages[0]["retries"], 2);
  EXPECT_GT(rec.usages[0]["input_tokens"].get<int>(), 0);
  for (const auto& e : rec.events)
    EXPECT_EQ(e.dump().find("sk-never-in-a-record"), std::string::npos);
}

TEST_P(ModelEpisode, NonRetryableErrorEndsAsAFaultWithTheApiMessage) {
  const std::string api = GetParam();
  FakeApiServer server;
  server.push({401,
               R"({"error": {"type": "authentication_error", "message": "invalid x-api-key"}})",
               {},
               0,
               false});
  auto provider = provider_for(server);
  Recorder rec;
  const auto result = EpisodeRunner(robot, *provider, rec, {.instruction = "x"}).run();
  EXPECT_EQ(to_string(result.model_outcome), "fault");
  EXPECT_NE(result.message.find("invalid x-api-key"), std::string::npos);
  EXPECT_EQ(result.decisions, 0);
  EXPECT_EQ(server.requests().size(), 1u);
}

TEST_P(ModelEpisode, SeveralToolCallsInOneReplyAreARefusedDecision) {
  const std::string api = GetParam();
  FakeApiServer server;
  json two = call_for(api, "done", kDone, "a");
  if (api == "openai-responses")
    two["output"].push_back(two["output"][0]);
  else if (api == "openai-chat")
    two["choices"][0]["message"]["tool_calls"].push_back(
        two["choices"][0]["message"]["tool_calls"][0]);
  else
    two["content"].push_back(two["content"][0]);
  server.push_json(two);
  server.push_json(call_for(api, "done", kDone, "b"));
  auto provider = provider_for(server);
  Recorder rec;
  const auto result = EpisodeRunner(robot, *provider, rec, {.instruction = "x"}).run();
  EXPECT_EQ(result.decisions, 2);
  EXPECT_EQ(to_string(result.model_outcome), "done");
  bool refused = false;
  for (const auto& e : rec.events)
    if (e["type"] == "tool_result" && e["step"] == 0)
      refused = e["result"]["reason"] == "multiple_objects";
  EXPECT_TRUE(refused);
}

TEST_P(ModelEpisode, BodiesOfTheWrongTypesAreRetriedThenEndAsAFault) {
  const std::string api = GetParam();
  FakeApiServer server;
  for (int i = 0; i < 3; ++i) {
    json bad = call_for(api, "done", kDone, "a");
    bad["usage"] = "x";
    server.push_json(bad);
  }
  auto provider = provider_for(server);
  Recorder rec;
  EpisodeOptions eo;
  eo.instruction = "x";
  eo.retry.max_retries = 2;
  eo.retry.initial_delay_s = 0.01;
  const auto result = EpisodeRunner(robot, *provider, rec, eo).run();
  EXPECT_EQ(to_string(result.model_outcome), "fault");
  EXPECT_EQ(result.decisions, 0);
  EXPECT_EQ(rec.count("provider_retry"), 2);
  EXPECT_EQ(server.requests().size(), 3u);
  bool named = false;
  for (const auto& e : rec.events)
    if (e["type"] == "provider_error") named = e["code"] == "bad_response";
  EXPECT_TRUE(named);
}

INSTANTIATE_TEST_SUITE_P(Apis, ModelEpisode,
                         ::testing::Values("openai-responses", "openai-chat", "anthropic"));

TEST(ModelEpisodeResponses, ReasoningBeforeACallGoesBackOnTheNextRequest) {
  auto task = sim::make_task("arrange_t_shape");
  sim::SimRobot robot{robot::load_robot_profile("yam"),
                      task->objects_xml(),
                      {.image_width = 160, .image_height = 120}};
  task->reset(robot, 0);
  FakeApiServer server;
  json first = testing::responses_call("move_to", kMove, "a");
  first["output"].insert(first["output"].begin(), json{{"type", "reasoning"},
                                                       {"id", "rs_a"},
                                                       {"summary", json::array()},
                                                       {"encrypted_content", "enc-a"}});
  server.push_json(first);
  server.push_json(testing::responses_call("done", kDone, "b"));
  providers::ModelApiOptions o;
  o.api = "openai-responses";
  o.model = "o4-mini";
  o.base_url = server.url("/v1");
  o.api_key = "k";
  auto provider = providers::make_model_provider(o);
  Recorder rec;
  const auto result = EpisodeRunner(robot, *provider, rec, {.instruction = "x"}).run();
  EXPECT_EQ(to_string(result.model_outcome), "done") << result.message;
  const auto req = server.requests();
  ASSERT_EQ(req.size(), 2u);
  const json& input = req[1].body["input"];
  bool passed_back = false;
  for (size_t i = 0; i + 1 < input.size(); ++i)
    if (input[i].value("type", "") == "reasoning")
      passed_back =
          input[i]["encrypted_content"] == "enc-a" && input[i + 1]["type"] == "function_call";
  EXPECT_TRUE(passed_back) << input.dump();
}

}  // namespace
}  // namespace gptpolicy::agent
