// What each request carries, read from the wire bytes a loopback model API server received: the
// goal-image order of F4, each tool result exactly once, and requests that stay bounded under
// the default history policy while `full` is capped at 100 images.
#include <gtest/gtest.h>

#include <tuple>

#include "gptpolicy/agent/episode.hpp"
#include "gptpolicy/context/goal_image.hpp"
#include "gptpolicy/context/reference_budget.hpp"
#include "gptpolicy/providers/model_api.hpp"
#include "gptpolicy/sim/task.hpp"
#include "support/fake_api_server.hpp"

namespace gptpolicy::agent {
namespace {

using nlohmann::json;
using testing::FakeApiServer;

struct Recorder : EpisodeObserver {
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

const json kMove = {
    {"target", {{"left", nullptr}, {"right", {{"pose_xyzquat", {0.3, 0, 0.15, 0, 1, 0, 0}}}}}},
    {"note", "lower the right gripper"}};
const json kCheck = {
    {"poses", {{{"left", nullptr}, {"right", {{"pose_xyzquat", {0.3, 0.02, 0.15, 0, 1, 0, 0}}}}}}},
    {"note", "test a shifted approach"}};
const json kDone = {{"summary", "done"}, {"hindsight", ""}};

// One reply of the API calling a tool: natively, or as the JSON object in text (json mode).
json reply(const std::string& api, bool native, const std::string& name, const json& args,
           const std::string& id) {
  if (native) {
    if (api == "openai-responses") return testing::responses_call(name, args, id);
    if (api == "openai-chat") return testing::chat_call(name, args, id);
    return testing::anthropic_call(name, args, id);
  }
  const std::string text = json{{"name", name}, {"arguments", args}}.dump();
  if (api == "openai-responses")
    return {{"id", "resp_" + id},
            {"object", "response"},
            {"output",
             {{{"type", "message"},
               {"id", "msg_" + id},
               {"role", "assistant"},
               {"status", "completed"},
               {"content",
                {{{"type", "output_text"}, {"text", text}, {"annotations", json::array()}}}}}}},
            {"usage", {{"input_tokens", 10}, {"output_tokens", 5}, {"total_tokens", 15}}}};
  if (api == "openai-chat")
    return {{"id", "chatcmpl-" + id},
            {"object", "chat.completion"},
            {"choices",
             {{{"index", 0},
               {"finish_reason", "stop"},
               {"message", {{"role", "assistant"}, {"content", text}}}}}},
            {"usage", {{"prompt_tokens", 10}, {"completion_tokens", 5}, {"total_tokens", 15}}}};
  return {{"id", "msg_" + id},
          {"type", "message"},
          {"role", "assistant"},
          {"stop_reason", "end_turn"},
          {"content", {{{"type", "text"}, {"text", text}}}},
          {"usage", {{"input_tokens", 10}, {"output_tokens", 5}}}};
}

// How a text appears inside a JSON string on the wire (quotes and controls escaped).
std::string as_on_wire(const std::string& text) {
  const std::string quoted = json(text).dump(-1, ' ', false, json::error_handler_t::replace);
  return quoted.substr(1, quoted.size() - 2);
}

int occurrences(const std::string& haystack, const std::string& needle) {
  int n = 0;
  for (size_t at = haystack.find(needle); at != std::string::npos;
       at = haystack.find(needle, at + needle.size()))
    ++n;
  return n;
}

// Image blocks of a request body in any of the three APIs' shapes.
int wire_images(const std::string& raw) {
  return occurrences(raw, "\"type\":\"input_image\"") + occurrences(raw, "\"type\":\"image_url\"") +
         occurrences(raw, "\"type\":\"image\"");
}

class ContextRequest : public ::testing::Test {
 protected:
  std::unique_ptr<sim::Task> task = sim::make_task("arrange_t_shape");
  sim::SimRobot robot{robot::load_robot_profile("yam"),
                      task->objects_xml(),
                      {.image_width = 160, .image_height = 120}};
  void SetUp() override { task->reset(robot, 0); }
  std::unique_ptr<providers::ModelApiProvider> provider_for(const FakeApiServer& server,
                                                            const std::string& api,
                                                            bool native) const {
    providers::ModelApiOptions o;
    o.api = api;
    o.model = "loopback";
    o.base_url = api == "anthropic" ? server.url() : server.url("/v1");
    o.api_key = "sk-test";
    o.timeout_s = 5;
    o.tool_mode = native ? "native" : "json";
    return providers::make_model_provider(o);
  }
};

class ToolResultOnce
    : public ContextRequest,
      public ::testing::WithParamInterface<std::tuple<std::string, bool, std::string>> {};

// The feedback JSON of step k (as the tool_result event records it) appears exactly once in
// request k + 1, whatever the API, the tool mode and the history policy; native calls are
// still each answered by their result.
TEST_P(ToolResultOnce, EachFeedbackReachesTheModelOnce) {
  const auto& [api, native, history] = GetParam();
  FakeApiServer server;
  server.push_json(reply(api, native, "move_to", kMove, "a"));
  server.push_json(reply(api, native, "check_path", kCheck, "b"));
  server.push_json(reply(api, native, "move_to", json{{"note", "x"}}, "c"));  // refused
  server.push_json(reply(api, native, "done", kDone, "d"));
  auto provider = provider_for(server, api, native);
  Recorder rec;
  EpisodeOptions eo;
  eo.instruction = task->instruction();
  eo.history = context::parse_history_policy(history);
  const auto result = EpisodeRunner(robot, *provider, rec, eo).run();
  ASSERT_EQ(to_string(result.model_outcome), "done") << result.message;
  const auto results = rec.of("tool_result");
  const auto requests = server.requests();
  ASSERT_EQ(requests.size(), 4u);
  ASSERT_EQ(results.size(), 4u);
  EXPECT_EQ(results[2]["result"]["status"], "rejected");
  for (size_t k = 0; k + 1 < requests.size(); ++k) {
    const std::string feedback = as_on_wire(results[k]["result"].dump());
    EXPECT_EQ(occurrences(requests[k + 1].raw, feedback), 1)
        << api << " " << history << " step " << k << ": " << feedback;
    // The newest feedback is the observation's previous_result (F1 / F7).
    EXPECT_NE(
        requests[k + 1].raw.find(as_on_wire("\"previous_result\":" + results[k]["result"].dump())),
        std::string::npos);
  }
  if (!native || history == "stateless") return;
  // Every native call of the last request is answered by its result.
  const std::string last = requests[3].raw;
  if (api == "openai-responses")
    EXPECT_EQ(occurrences(last, "\"type\":\"function_call_output\""),
              occurrences(last, "\"type\":\"function_call\""));
  else if (api == "openai-chat")
    EXPECT_EQ(occurrences(last, "\"role\":\"tool\""), occurrences(last, "\"tool_calls\""));
  else
    EXPECT_EQ(occurrences(last, "\"type\":\"tool_result\""),
              occurrences(last, "\"type\":\"tool_use\""));
  EXPECT_GE(occurrences(last, as_on_wire("\"status\":\"rejected\"")), 1);  // the refused call
}

INSTANTIATE_TEST_SUITE_P(
    ApisModesPolicies, ToolResultOnce,
    ::testing::Combine(::testing::Values("openai-responses", "openai-chat", "anthropic"),
                       ::testing::Bool(), ::testing::Values("bounded 8", "full", "stateless")),
    [](const auto& info) {
      std::string name = std::get<0>(info.param) +
                         (std::get<1>(info.param) ? "_native_" : "_json_") +
                         std::get<2>(info.param);
      for (auto& c : name)
        if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
      return name;
    });

class GoalImageOrder : public ContextRequest, public ::testing::WithParamInterface<std::string> {};

// F4: the instruction, then the goal image, then the live F1 and its images.
TEST_P(GoalImageOrder, InstructionThenGoalThenTheLiveObservation) {
  const std::string api = GetParam();
  FakeApiServer server;
  server.push_json(reply(api, true, "done", kDone, "a"));
  auto provider = provider_for(server, api, true);
  Recorder rec;
  EpisodeOptions eo;
  eo.instruction = task->instruction();
  eo.references = context::goal_image_reference(task->render_goal(robot.profile(), 0, 160, 120));
  EpisodeRunner(robot, *provider, rec, eo).run();
  const auto requests = server.requests();
  ASSERT_EQ(requests.size(), 1u);
  const std::string& raw = requests[0].raw;
  const size_t instruction = raw.find(as_on_wire("instruction:\n" + task->instruction()));
  const size_t goal = raw.find("[image goal_top: goal, camera top]");
  const size_t envelope = raw.find(as_on_wire("\"env_step\":0"));
  const size_t live = raw.find("[image live_");
  ASSERT_NE(instruction, std::string::npos);
  ASSERT_NE(goal, std::string::npos);
  ASSERT_NE(envelope, std::string::npos);
  ASSERT_NE(live, std::string::npos);
  EXPECT_LT(instruction, goal);
  EXPECT_LT(goal, envelope);
  EXPECT_LT(envelope, live);
  // The goal's own image block sits between its caption and the envelope.
  const size_t first_image =
      std::min({raw.find("\"type\":\"input_image\""), raw.find("\"type\":\"image_url\""),
                raw.find("\"type\":\"image\"")});
  EXPECT_GT(first_image, goal);
  EXPECT_LT(first_image, envelope);
}

INSTANTIATE_TEST_SUITE_P(Apis, GoalImageOrder,
                         ::testing::Values("openai-responses", "openai-chat", "anthropic"));

// Pinned reference images of a demonstration (the size of a sim camera frame).
std::vector<context::Block> demo_references(int images) {
  perception::Image frame;
  frame.width = 160;
  frame.height = 120;
  frame.rgb.assign(static_cast<size_t>(frame.width * frame.height * 3), 120);
  std::vector<context::Block> refs = {context::Block::make_text("HISTORICAL DEMONSTRATION.", true)};
  for (int i = 1; i <= images; ++i)
    refs.push_back(context::Block::make_image(perception::encode_jpeg(frame, 80),
                                              "image_" + std::to_string(i), "demonstration", "top",
                                              true, frame.width, frame.height));
  refs.push_back(context::Block::make_text("END HISTORICAL DEMONSTRATION.", true));
  return refs;
}

// Twelve decisions with the default policy narrowed to 3 exchanges: from the fourth request on,
// every request carries the same number of images and about the same bytes; each feedback once.
TEST_F(ContextRequest, BoundedRequestsStopGrowingOnceTheWindowIsFull) {
  FakeApiServer server;
  const int decisions = 12;
  for (int i = 0; i < decisions - 1; ++i)
    server.push_json(reply("anthropic", true, i % 2 ? "check_path" : "move_to",
                           i % 2 ? kCheck : kMove, std::to_string(i)));
  server.push_json(reply("anthropic", true, "done", kDone, "end"));
  auto provider = provider_for(server, "anthropic", true);
  Recorder rec;
  EpisodeOptions eo;
  eo.instruction = task->instruction();
  eo.references = demo_references(13);
  eo.history = context::parse_history_policy("bounded 3");
  const auto result = EpisodeRunner(robot, *provider, rec, eo).run();
  ASSERT_EQ(result.decisions, decisions) << result.message;
  const auto requests = server.requests();
  const auto results = rec.of("tool_result");
  ASSERT_EQ(requests.size(), static_cast<size_t>(decisions));
  for (int k = 0; k < decisions; ++k) {
    // 13 pinned + at most 3 observations of 3 cameras.
    EXPECT_EQ(wire_images(requests[k].raw), 13 + 3 * std::min(k + 1, 3)) << "request " << k;
    if (k > 0) {
      EXPECT_EQ(occurrences(requests[k].raw, as_on_wire(results[k - 1]["result"].dump())), 1);
    }
  }
  // Steady state: the last request is no larger than the fifth by more than the summary's lines.
  EXPECT_LT(requests.back().raw.size(), requests[4].raw.size() + 2000);
  EXPECT_TRUE(rec.of("history_warning").empty());
}

// `full` keeps every live image until the hard cap: no request carries more than 100 images,
// and the run records why images were left out.
TEST_F(ContextRequest, FullHistoryIsCappedAtAHundredImagesWithAWarning) {
  FakeApiServer server;
  const int decisions = 5;
  for (int i = 0; i < decisions - 1; ++i)
    server.push_json(reply("anthropic", true, "check_path", kCheck, std::to_string(i)));
  server.push_json(reply("anthropic", true, "done", kDone, "end"));
  auto provider = provider_for(server, "anthropic", true);
  Recorder rec;
  EpisodeOptions eo;
  eo.instruction = task->instruction();
  eo.references = demo_references(90);
  eo.history = context::parse_history_policy("full");
  const auto result = EpisodeRunner(robot, *provider, rec, eo).run();
  ASSERT_EQ(result.decisions, decisions) << result.message;
  const auto requests = server.requests();
  ASSERT_EQ(requests.size(), static_cast<size_t>(decisions));
  EXPECT_EQ(wire_images(requests[2].raw), 99);  // 90 + 3 observations of 3 cameras
  EXPECT_EQ(wire_images(requests[3].raw), 100);
  EXPECT_EQ(wire_images(requests[4].raw), 100);
  const auto warnings = rec.of("history_warning");
  ASSERT_EQ(warnings.size(), 2u);
  EXPECT_EQ(warnings[0]["step"], 3);
  EXPECT_EQ(warnings[0]["images_dropped"], 2);
  EXPECT_EQ(warnings[1]["images_dropped"], 5);
  EXPECT_NE(warnings[0]["message"].get<std::string>().find("at most 100 images"),
            std::string::npos);
}


// Base64 payloads of the "data" fields of an Anthropic request, decoded, in order.
std::vector<std::vector<std::uint8_t>> wire_jpegs(const std::string& raw) {
  static const std::string alphabet =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::vector<std::vector<std::uint8_t>> out;
  const std::string key = "\"data\":\"";
  for (size_t at = raw.find(key); at != std::string::npos; at = raw.find(key, at + 1)) {
    std::vector<std::uint8_t> bytes;
    unsigned buffer = 0;
    int bits = 0;
    for (size_t i = at + key.size(); i < raw.size() && raw[i] != '"'; ++i) {
      const auto v = alphabet.find(raw[i]);
      if (v == std::string::npos) continue;  // padding
      buffer = (buffer << 6) | static_cast<unsigned>(v);
      if ((bits += 6) >= 8) bytes.push_back(static_cast<std::uint8_t>(buffer >> (bits -= 8)));
    }
    out.push_back(std::move(bytes));
  }
  return out;
}

// A demonstration header and 42 pinned 640 x 480 reference images (a three-view demonstration's
// count), more than half the default budget.
std::vector<context::Block> three_view_sized_references() {
  perception::Image frame;
  frame.width = 640;
  frame.height = 480;
  for (int y = 0; y < 480; ++y)
    for (int x = 0; x < 640; ++x)
      for (int c = 0; c < 3; ++c) frame.rgb.push_back(static_cast<std::uint8_t>((x + c * y) % 251));
  const auto jpeg = perception::encode_jpeg(frame, 85);
  std::vector<context::Block> refs = {context::Block::make_text("HISTORICAL DEMONSTRATION.", true)};
  for (int i = 1; i <= 42; ++i)
    refs.push_back(context::Block::make_image(jpeg, "image_" + std::to_string(i), "demonstration",
                                              "top", true, 640, 480));
  return refs;
}

// A three-view demonstration of 42 large images under the default policy: the first request
// carries every reference image, smaller, within half the budget, and the run says so.
TEST_F(ContextRequest, TheDefaultPolicyShowsALargeReferenceSetSmallerWithinItsShare) {
  FakeApiServer server;
  server.push_json(reply("anthropic", true, "check_path", kCheck, "0"));
  server.push_json(reply("anthropic", true, "done", kDone, "end"));
  auto provider = provider_for(server, "anthropic", true);
  EpisodeOptions eo;
  eo.instruction = task->instruction();
  eo.references = three_view_sized_references();
  Recorder rec;
  const auto result = EpisodeRunner(robot, *provider, rec, eo).run();
  ASSERT_EQ(result.decisions, 2) << result.message;
  const auto jpegs = wire_jpegs(server.requests().at(0).raw);
  ASSERT_EQ(jpegs.size(), 42u + 3u);  // references, then the live cameras
  int reference_tokens = 0;
  for (size_t i = 0; i < 42; ++i) {
    const auto size = perception::jpeg_size(jpegs[i]);
    EXPECT_LT(size.width, 640) << i;
    EXPECT_GE(std::max(size.width, size.height), 256) << i;
    reference_tokens += context::estimate_image_tokens(size.width, size.height);
  }
  EXPECT_LE(reference_tokens, static_cast<int>(context::kReferenceBudgetShare *
                                               context::default_history_policy().token_budget));
  EXPECT_EQ(perception::jpeg_size(jpegs[42]).width, 160);  // live images as captured
  ASSERT_EQ(rec.of("references_fitted").size(), 1u);
  EXPECT_EQ(rec.of("references_fitted")[0]["resized"], 42);
  EXPECT_EQ(rec.events.at(0)["type"], "episode_start");
}

// Both OpenAI APIs: the fitted reference images (no side above 512) go at detail "low", which
// shows them whole for 85 tokens; the live images keep the configured "auto".
class ReferenceDetail : public ContextRequest, public ::testing::WithParamInterface<const char*> {};

TEST_P(ReferenceDetail, FittedReferenceImagesGoAtLowDetailLiveOnesAtTheConfiguredDetail) {
  const std::string api = GetParam();
  FakeApiServer server;
  server.push_json(reply(api, true, "check_path", kCheck, "0"));
  server.push_json(reply(api, true, "done", kDone, "end"));
  auto provider = provider_for(server, api, true);
  EpisodeOptions eo;
  eo.instruction = task->instruction();
  eo.references = three_view_sized_references();
  Recorder rec;
  ASSERT_EQ(EpisodeRunner(robot, *provider, rec, eo).run().decisions, 2);
  // Every image part of the first request in order, with its detail and its decoded size.
  const auto body = json::parse(server.requests().at(0).raw);
  std::vector<std::pair<std::string, int>> parts;  // detail, longest side
  const auto visit = [&](const json& part) {
    if (!part.is_object()) return;
    json image;
    if (part.value("type", "") == "input_image") image = part;
    if (part.value("type", "") == "image_url") image = part["image_url"];
    if (image.is_null()) return;
    const std::string url = image.value(api == "openai-chat" ? "url" : "image_url", "");
    const auto comma = url.find(',');
    ASSERT_NE(comma, std::string::npos);
    const auto jpeg = wire_jpegs("\"data\":\"" + url.substr(comma + 1) + "\"");
    ASSERT_EQ(jpeg.size(), 1u);
    const auto size = perception::jpeg_size(jpeg[0]);
    parts.emplace_back(image.value("detail", ""), std::max(size.width, size.height));
  };
  for (const auto& item : body.value(api == "openai-chat" ? "messages" : "input", json::array()))
    if (item.contains("content") && item["content"].is_array())
      for (const auto& part : item["content"]) visit(part);
  ASSERT_EQ(parts.size(), 42u + 3u);
  for (size_t i = 0; i < 42; ++i) {
    EXPECT_LE(parts[i].second, 512) << i;
    EXPECT_EQ(parts[i].first, "low") << i;
  }
  for (size_t i = 42; i < parts.size(); ++i) EXPECT_EQ(parts[i].first, "auto") << i;
}

INSTANTIATE_TEST_SUITE_P(OpenAi, ReferenceDetail,
                         ::testing::Values("openai-responses", "openai-chat"));

}  // namespace
}  // namespace gptpolicy::agent
