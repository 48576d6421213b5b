// Request shapes and failure handling of the three APIs against loopback servers.
#include "gptpolicy/providers/model_api.hpp"

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <filesystem>
#include <fstream>
#include <future>
#include <thread>

#include "gptpolicy/interrupt.hpp"
#include "gptpolicy/protocol/catalog.hpp"
#include "support/fake_api_server.hpp"

namespace gptpolicy::providers {
namespace {

using nlohmann::json;
using testing::FakeApiServer;

const std::string kKey = "sk-loopback-secret-0001";

context::Conversation sample_conversation(bool with_exchange) {
  context::Conversation c;
  c.system = "system text";
  c.tools = protocol::ToolCatalog::builtin(protocol::Embodiment::bimanual).to_json();
  context::Turn refs;
  refs.blocks.push_back(context::Block::make_text("goal:", true));
  refs.blocks.push_back(
      context::Block::make_image({0xff, 0xd8, 0xff}, "goal_top", "goal", "top", true));
  c.turns.push_back(refs);
  context::Turn obs;
  obs.blocks.push_back(context::Block::make_text(R"({"instruction": "x"})"));
  for (const char* cam : {"left_wrist", "right_wrist", "top"})
    obs.blocks.push_back(
        context::Block::make_image({0xff, 0xd8, 0x01}, std::string("live_") + cam, "live", cam));
  c.turns.push_back(obs);
  if (with_exchange) {
    context::Turn a;
    a.role = context::Turn::Role::assistant;
    a.tool_name = "set_gripper";
    a.tool_arguments = R"({"positions": {"left": 1, "right": null}, "note": "open"})";
    a.call_id = "call_7";
    a.blocks.push_back(context::Block::make_text("{}"));
    c.turns.push_back(a);
    context::Turn t;
    t.role = context::Turn::Role::tool;
    t.call_id = "call_7";
    t.blocks.push_back(context::Block::make_text(R"({"status": "executed"})"));
    c.turns.push_back(t);
    c.turns.push_back(obs);
  }
  return c;
}

ModelApiOptions options(const std::string& api, const std::string& base) {
  ModelApiOptions o;
  o.api = api;
  o.model = "test-model";
  o.base_url = base;
  o.api_key = kKey;
  o.timeout_s = 1.0;
  return o;
}

TEST(ModelApi, BaseUrlsFollowTheSdkConventions) {
  EXPECT_EQ(default_base_url("openai-responses"), "https://api.openai.com/v1");
  EXPECT_EQ(default_base_url("openai-chat"), "https://api.openai.com/v1");
  EXPECT_EQ(default_base_url("anthropic"), "https://api.anthropic.com");
  FakeApiServer server;
  server.push_json(testing::responses_call("done", {{"summary", "s"}, {"hindsight", ""}}, "1"));
  server.push_json(testing::chat_call("done", {{"summary", "s"}, {"hindsight", ""}}, "1"));
  server.push_json(testing::anthropic_call("done", {{"summary", "s"}, {"hindsight", ""}}, "1"));
  ASSERT_TRUE(make_model_provider(options("openai-responses", server.url("/v1/")))
                  ->decide(sample_conversation(false)));
  ASSERT_TRUE(make_model_provider(options("openai-chat", server.url("/v1")))
                  ->decide(sample_conversation(false)));
  ASSERT_TRUE(
      make_model_provider(options("anthropic", server.url()))->decide(sample_conversation(false)));
  const auto req = server.requests();
  ASSERT_EQ(req.size(), 3u);
  EXPECT_EQ(req[0].path, "/v1/responses");
  EXPECT_EQ(req[1].path, "/v1/chat/completions");
  EXPECT_EQ(req[2].path, "/v1/messages");
  EXPECT_EQ(req[0].headers.find("Authorization")->second, "Bearer " + kKey);
  EXPECT_EQ(req[2].headers.find("x-api-key")->second, kKey);
  EXPECT_EQ(req[2].headers.find("anthropic-version")->second, "2023-06-01");
}

TEST(ModelApi, ResponsesShapeToolsImagesAndResultLinkage) {
  auto p = make_model_provider(options("openai-responses", "http://127.0.0.1:1"));
  const json b = p->build_body(sample_conversation(true));
  EXPECT_EQ(b["model"], "test-model");
  EXPECT_EQ(b["instructions"], "system text");
  ASSERT_EQ(b["tools"].size(), 7u);
  EXPECT_EQ(b["tools"][0]["type"], "function");
  EXPECT_TRUE(b["tools"][0].contains("parameters"));
  EXPECT_FALSE(b["tools"][0].contains("function"));  // flat, not nested
  EXPECT_EQ(b["tools"][0]["strict"], true);          // move_to lists every field as required
  EXPECT_EQ(b["tools"][0]["parameters"].dump().find("minItems"), std::string::npos);
  EXPECT_NE(b["tools"][0]["parameters"].dump().find("pose_xyzquat"), std::string::npos);
  bool locate_strict = true;
  for (const auto& t : b["tools"])
    if (t["name"] == "locate_point") locate_strict = t["strict"];
  EXPECT_FALSE(locate_strict);  // optional reference fields
  const auto& input = b["input"];
  int images = 0;
  for (const auto& item : input)
    if (item.contains("content") && item["content"].is_array())
      for (const auto& part : item["content"])
        if (part["type"] == "input_image") {
          ++images;
          EXPECT_EQ(part["image_url"].get<std::string>().rfind("data:image/jpeg;base64,", 0), 0u);
        }
  EXPECT_EQ(images, 7);  // goal + two observations of three cameras
  bool call = false, output = false;
  for (const auto& item : input) {
    if (item.value("type", "") == "function_call")
      call = item["call_id"] == "call_7" && item["arguments"].is_string();
    if (item.value("type", "") == "function_call_output") output = item["call_id"] == "call_7";
  }
  EXPECT_TRUE(call && output);
}

TEST(ModelApi, ChatShapeToolMessageThenImagesInAUserMessage) {
  auto p = make_model_provider(options("openai-chat", "http://127.0.0.1:1"));
  const json b = p->build_body(sample_conversation(true));
  const auto& m = b["messages"];
  EXPECT_EQ(m[0]["role"], "system");
  EXPECT_EQ(b["tools"][0]["function"]["name"], "move_to");
  EXPECT_FALSE(b["tools"][0]["function"].contains("strict"));  // a local server: plain schemas
  auto openai = options("openai-chat", "https://api.openai.com/v1");
  const json ob = make_model_provider(openai)->build_body(sample_conversation(false));
  EXPECT_EQ(ob["tools"][0]["function"]["strict"], true);
  size_t tool_at = 0;
  for (size_t i = 0; i < m.size(); ++i)
    if (m[i]["role"] == "tool") tool_at = i;
  ASSERT_GT(tool_at, 0u);
  EXPECT_EQ(m[tool_at]["tool_call_id"], "call_7");
  EXPECT_TRUE(m[tool_at]["content"].is_string());
  EXPECT_EQ(m[tool_at - 1]["tool_calls"][0]["id"], "call_7");
  EXPECT_EQ(m[tool_at + 1]["role"], "user");
  EXPECT_EQ(m[tool_at + 1]["content"][2]["type"], "image_url");
}

TEST(ModelApi, AnthropicShapeAlternatesWithToolResultFirst) {
  auto p = make_model_provider(options("anthropic", "http://127.0.0.1:1"));
  const json b = p->build_body(sample_conversation(true));
  EXPECT_EQ(b["system"], "system text");
  EXPECT_TRUE(b.contains("max_tokens"));
  EXPECT_TRUE(b["tools"][0].contains("input_schema"));
  const auto& m = b["messages"];
  for (size_t i = 1; i < m.size(); ++i) EXPECT_NE(m[i]["role"], m[i - 1]["role"]);
  EXPECT_EQ(m[0]["role"], "user");
  EXPECT_EQ(m[1]["content"][0]["type"], "tool_use");
  EXPECT_EQ(m[1]["content"][0]["input"]["note"], "open");
  EXPECT_EQ(m[2]["content"][0]["type"], "tool_result");
  EXPECT_EQ(m[2]["content"][0]["tool_use_id"], "call_7");
  bool image = false;
  for (const auto& blk : m[2]["content"])
    if (blk["type"] == "image") image = blk["source"]["media_type"] == "image/jpeg";
  EXPECT_TRUE(image);
}

TEST(ModelApi, JsonToolModeSendsNoToolsAndSpellsTheCatalogOut) {
  auto o = options("openai-chat", "http://127.0.0.1:1");
  o.tool_mode = "json";
  const json b = make_model_provider(o)->build_body(sample_conversation(false));
  EXPECT_FALSE(b.contains("tools"));
  EXPECT_NE(b["messages"][0]["content"].get<std::string>().find("move_eef_chunk"),
            std::string::npos);
}

TEST(ModelApi, RepliesParseToOneCallWithUsage) {
  FakeApiServer server;
  server.push_json(testing::responses_call(
      "set_gripper", {{"positions", {{"left", 1}, {"right", nullptr}}}, {"note", "n"}}, "9"));
  auto r = make_model_provider(options("openai-responses", server.url()))
               ->decide(sample_conversation(false));
  ASSERT_TRUE(r);
  EXPECT_EQ(*r->tool_name, "set_gripper");
  EXPECT_EQ(r->call_id, "call_9");
  EXPECT_EQ(r->tool_calls, 1);
  EXPECT_EQ(r->usage["input_tokens"], 1200);
  EXPECT_EQ(r->usage["cached_tokens"], 1000);
  EXPECT_EQ(r->usage["reasoning_tokens"], 12);
  // A local server: arguments as an object, no call id, no usage.
  server.push_json(testing::chat_call("done", {{"summary", "s"}, {"hindsight", ""}}, "", true));
  auto c =
      make_model_provider(options("openai-chat", server.url()))->decide(sample_conversation(false));
  ASSERT_TRUE(c);
  EXPECT_TRUE(c->tool_arguments.is_object());
  EXPECT_FALSE(c->call_id.empty());
  EXPECT_EQ(c->usage["usage_reported"], false);
  // Two tool calls are counted (the runner refuses them).
  json two = testing::anthropic_call("done", {{"summary", "s"}, {"hindsight", ""}}, "1");
  two["content"].push_back(two["content"][0]);
  server.push_json(two);
  auto a =
      make_model_provider(options("anthropic", server.url()))->decide(sample_conversation(false));
  ASSERT_TRUE(a);
  EXPECT_EQ(a->tool_calls, 2);
}

TEST(ModelApi, FailuresAreClassifiedAndNeverShowTheKey) {
  FakeApiServer server;
  server.push({429,
               R"({"error": {"message": "slow down", "type": "rate_limit"}})",
               {{"retry-after", "0"}},
               0,
               false});
  server.push(
      {529,
       R"({"type": "error", "error": {"type": "overloaded_error", "message": "Overloaded"}})",
       {},
       0,
       false});
  server.push({500, R"({"error": {"message": "boom"}})", {}, 0, false});
  server.push({200, "{}", {}, 2.0, false});  // hangs past the 1 s timeout
  server.push({200, testing::chat_call("done", {}, "1").dump(), {}, 0, true});
  server.push({200, "<html>gateway</html>", {}, 0, false});
  server.push({401, R"({"error": {"message": "Incorrect API key provided"}})", {}, 0, false});
  server.push(
      {429,
       R"({"error": {"message": "You exceeded your current quota", "code": "insufficient_quota"}})",
       {},
       0,
       false});
  server.push({400, R"({"error": {"message": "Invalid schema"}})", {}, 0, false});
  auto p = make_model_provider(options("openai-chat", server.url()));
  const auto conv = sample_conversation(false);
  struct Expect {
    bool retryable;
    std::string code;
  };
  const std::vector<Expect> expected = {
      {true, "rate_limited"},  {true, "server_error"},        {true, "server_error"},
      {true, "unavailable"},   {true, "unavailable"},         {true, "bad_response"},
      {false, "unauthorized"}, {false, "insufficient_quota"}, {false, "bad_request"}};
  for (size_t i = 0; i < expected.size(); ++i) {
    auto r = p->decide(conv);
    ASSERT_FALSE(r) << i;
    EXPECT_EQ(r.error().retryable, expected[i].retryable) << i << " " << r.error().message;
    EXPECT_EQ(to_string(r.error().code), expected[i].code) << i << " " << r.error().message;
    EXPECT_EQ(r.error().message.find(kKey), std::string::npos);
    if (i == 0) {
      EXPECT_DOUBLE_EQ(*r.error().retry_after_s, 0.0);
    }
    if (i == 6) {
      EXPECT_NE(r.error().message.find("Incorrect API key"), std::string::npos);
    }
  }
}

TEST(ModelApi, KeysComeFromTheEnvironmentOrAPrivateKeyFile) {
  ::setenv("ANTHROPIC_API_KEY", "ant-env", 1);
  EXPECT_EQ(resolve_api_key("anthropic"), "ant-env");
  ::unsetenv("OPENAI_API_KEY");
  EXPECT_THROW(resolve_api_key("openai-chat"), std::runtime_error);
  const auto file = std::filesystem::temp_directory_path() / ("key_" + std::to_string(::getpid()));
  std::ofstream(file) << "sk-file\n";
  ::chmod(file.c_str(), 0644);
  try {
    resolve_api_key("openai-chat", file.string());
    FAIL();
  } catch (const KeyFileError& e) {
    // The file, its mode and the fix; never the key.
    EXPECT_NE(std::string(e.what()).find(file.string()), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("0644"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("chmod 600"), std::string::npos);
    EXPECT_EQ(std::string(e.what()).find("sk-file"), std::string::npos);
  }
  ::chmod(file.c_str(), 0600);
  EXPECT_EQ(resolve_api_key("openai-chat", file.string()), "sk-file");
  std::filesystem::remove(file);
  EXPECT_EQ(options("anthropic", "x").to_json().dump().find(kKey), std::string::npos);
}

context::Turn result_of(const std::string& call_id) {
  context::Turn t;
  t.role = context::Turn::Role::tool;
  t.call_id = call_id;
  t.blocks.push_back(context::Block::make_text(R"({"status": "executed"})"));
  return t;
}

TEST(ModelApiWire, ResponsesAssistantTextGoesBackAsAnEasyInputMessage) {
  FakeApiServer server;
  server.push_json(json::parse(R"({"id": "resp_1", "object": "response", "status": "completed",
    "output": [{"type": "message", "id": "msg_1", "status": "completed", "role": "assistant",
      "content": [{"type": "output_text", "text": "{\"name\": \"done\"}", "annotations": []}]}],
    "usage": {"input_tokens": 10, "output_tokens": 5}})"));
  server.push_json(testing::responses_call("done", {{"summary", "s"}, {"hindsight", ""}}, "2"));
  auto o = options("openai-responses", server.url());
  o.tool_mode = "json";
  auto p = make_model_provider(o);
  auto c = sample_conversation(false);
  const auto first = p->decide(c);
  ASSERT_TRUE(first) << first.error().message;
  c.turns.push_back(assistant_turn(*first));
  c.turns.push_back(result_of(""));
  ASSERT_TRUE(p->decide(c));
  const json sent = server.requests()[1].body;
  bool assistant = false;
  for (const auto& item : sent["input"]) {
    if (item.value("role", "") != "assistant") continue;
    assistant = true;
    EXPECT_TRUE(item["content"].is_string());  // input messages may not carry output_text parts
    EXPECT_EQ(item["content"], "{\"name\": \"done\"}");
  }
  EXPECT_TRUE(assistant);
  EXPECT_EQ(server.requests()[1].raw.find("output_text"), std::string::npos);
}

TEST(ModelApiWire, ResponsesReasoningBeforeACallIsPassedBackWithEncryptedContent) {
  FakeApiServer server;
  json first = testing::responses_call(
      "set_gripper", {{"positions", {{"left", 1}, {"right", nullptr}}}, {"note", "n"}}, "1");
  first["output"].insert(first["output"].begin(),
                         json{{"type", "reasoning"},
                              {"id", "rs_1"},
                              {"summary", json::array()},
                              {"encrypted_content", "gAAAA-secret-state"}});
  server.push_json(first);
  server.push_json(testing::responses_call("done", {{"summary", "s"}, {"hindsight", ""}}, "2"));
  auto o = options("openai-responses", server.url());
  o.model = "o4-mini";
  auto p = make_model_provider(o);
  auto c = sample_conversation(false);
  const auto r = p->decide(c);
  ASSERT_TRUE(r) << r.error().message;
  c.turns.push_back(assistant_turn(*r));
  c.turns.push_back(result_of(r->call_id));
  ASSERT_TRUE(p->decide(c));
  const auto req = server.requests();
  for (const auto& q : req) {
    EXPECT_EQ(q.body["store"], false);
    EXPECT_EQ(q.body["include"], json::array({"reasoning.encrypted_content"}));
  }
  const json& input = req[1].body["input"];
  size_t reasoning_at = input.size(), call_at = input.size();
  for (size_t i = 0; i < input.size(); ++i) {
    if (input[i].value("type", "") == "reasoning") reasoning_at = i;
    if (input[i].value("type", "") == "function_call") call_at = i;
  }
  ASSERT_LT(call_at, input.size());
  ASSERT_EQ(reasoning_at + 1, call_at);  // right before its call
  EXPECT_EQ(input[reasoning_at]["encrypted_content"], "gAAAA-secret-state");
  EXPECT_EQ(input[reasoning_at]["id"], "rs_1");
  // A model without reasoning is neither asked for it nor sent any (it refuses the include).
  o.model = "gpt-4o";
  const json plain = make_model_provider(o)->build_body(c);
  EXPECT_FALSE(plain.contains("include"));
  EXPECT_EQ(plain.dump().find("gAAAA-secret-state"), std::string::npos);
}

TEST(ModelApiWire, ChatAsksForOneCallWithMaxCompletionTokensOrTheConfiguredField) {
  FakeApiServer server;
  server.push_json(testing::chat_call("done", {{"summary", "s"}, {"hindsight", ""}}, "1"));
  server.push_json(testing::chat_call("done", {{"summary", "s"}, {"hindsight", ""}}, "2"));
  auto o = options("openai-chat", server.url());
  ASSERT_TRUE(make_model_provider(o)->decide(sample_conversation(false)));
  o.max_tokens_field = "max_tokens";
  ASSERT_TRUE(make_model_provider(o)->decide(sample_conversation(false)));
  const auto req = server.requests();
  EXPECT_EQ(req[0].body["max_completion_tokens"], 4096);
  EXPECT_FALSE(req[0].body.contains("max_tokens"));
  EXPECT_EQ(req[0].body["parallel_tool_calls"], false);
  EXPECT_EQ(req[1].body["max_tokens"], 4096);
  EXPECT_FALSE(req[1].body.contains("max_completion_tokens"));
}

TEST(ModelApiWire, ChatNullUsageDetailsAsVllmSendsThemAreUsage) {
  FakeApiServer server;
  json body = testing::chat_call("done", {{"summary", "s"}, {"hindsight", ""}}, "1");
  body["usage"] = {{"prompt_tokens", 1500},
                   {"completion_tokens", 30},
                   {"total_tokens", 1530},
                   {"prompt_tokens_details", nullptr}};
  body["choices"][0]["message"]["reasoning_content"] = nullptr;
  server.push_json(body);
  const auto r =
      make_model_provider(options("openai-chat", server.url()))->decide(sample_conversation(false));
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->usage["input_tokens"], 1500);
  EXPECT_EQ(r->usage["cached_tokens"], 0);
}

TEST(ModelApiWire, AnthropicAsksForOneToolUseAndPassesThinkingBack) {
  FakeApiServer server;
  json first = testing::anthropic_call("done", {{"summary", "s"}, {"hindsight", ""}}, "1");
  first["content"].insert(
      first["content"].begin(),
      json{{"type", "thinking"}, {"thinking", "Left."}, {"signature", "EqQB-sig"}});
  first["usage"] = {{"input_tokens", 12},
                    {"cache_creation_input_tokens", nullptr},
                    {"cache_read_input_tokens", 4800},
                    {"output_tokens", 415}};
  server.push_json(first);
  server.push_json(testing::anthropic_call("done", {{"summary", "s"}, {"hindsight", ""}}, "2"));
  auto o = options("anthropic", server.url());
  o.model = "claude-3-5-sonnet-latest";
  auto p = make_model_provider(o);
  auto c = sample_conversation(false);
  const auto r = p->decide(c);
  ASSERT_TRUE(r) << r.error().message;
  // Cost recomputed from the published rates: input 3, cache read 0.30, output 15 per million.
  EXPECT_NEAR(r->usage["estimated_cost_usd"].get<double>(),
              (12 * 3.0 + 4800 * 0.30 + 415 * 15.0) / 1e6, 1e-9);
  c.turns.push_back(assistant_turn(*r));
  c.turns.push_back(result_of(r->call_id));
  ASSERT_TRUE(p->decide(c));
  const auto req = server.requests();
  EXPECT_EQ(req[0].body["tool_choice"],
            json({{"type", "any"}, {"disable_parallel_tool_use", true}}));
  const json& assistant = req[1].body["messages"][1];
  ASSERT_EQ(assistant["role"], "assistant");
  EXPECT_EQ(assistant["content"][0]["type"], "thinking");
  EXPECT_EQ(assistant["content"][0]["signature"], "EqQB-sig");
  EXPECT_EQ(assistant["content"][1]["type"], "tool_use");
}

TEST(ModelApiWire, ReviewAndPingSystemTextHasNoToolListWhenThereAreNoTools) {
  for (const std::string api : {"openai-responses", "openai-chat", "anthropic"}) {
    FakeApiServer server;
    server.push({500, "{}", {}, 0, false});
    auto o = options(api, server.url());
    o.tool_mode = "json";  // as the review and ping requests are made
    context::Conversation ping;
    ping.system = "Reply with the word ok.";
    context::Turn t;
    t.blocks.push_back(context::Block::make_text("ping"));
    ping.turns.push_back(t);
    (void)make_model_provider(o)->decide(ping);
    ASSERT_EQ(server.requests().size(), 1u) << api;
    const json b = server.requests()[0].body;
    const std::string system = api == "openai-responses" ? b["instructions"].get<std::string>()
                               : api == "openai-chat"
                                   ? b["messages"][0]["content"].get<std::string>()
                                   : b["system"].get<std::string>();
    EXPECT_EQ(system, "Reply with the word ok.") << api;
  }
}

TEST(ModelApiWire, EveryRequestNamesGptpolicyAndItsVersion) {
  FakeApiServer server;
  server.push_json(testing::responses_call("done", {}, "1"));
  server.push_json(testing::chat_call("done", {}, "1"));
  server.push_json(testing::anthropic_call("done", {}, "1"));
  for (const std::string api : {"openai-responses", "openai-chat", "anthropic"})
    ASSERT_TRUE(
        make_model_provider(options(api, server.url()))->decide(sample_conversation(false)));
  for (const auto& r : server.requests())
    EXPECT_EQ(r.header("User-Agent"), std::string("gptpolicy/") + GPTPOLICY_VERSION);
}

TEST(ModelApiWire, WrongTypesInA200BodyAreRetryableBadResponses) {
  FakeApiServer server;
  json usage = testing::responses_call("done", {}, "1");
  usage["usage"] = "x";
  json args = testing::chat_call("done", {}, "1");
  args["choices"][0]["message"]["tool_calls"][0]["function"]["arguments"] = 5;
  json content = testing::anthropic_call("done", {}, "1");
  content["content"] = 5;
  server.push_json(usage);
  server.push_json(args);
  server.push_json(content);
  server.push_json(json{{"output", json::object()}});
  int i = 0;
  for (const std::string api :
       {"openai-responses", "openai-chat", "anthropic", "openai-responses"}) {
    const auto r =
        make_model_provider(options(api, server.url()))->decide(sample_conversation(false));
    ASSERT_FALSE(r) << i;
    EXPECT_EQ(r.error().code, ProviderErrorCode::bad_response) << i;
    EXPECT_TRUE(r.error().retryable);
    EXPECT_EQ(r.error().http_status, 200);
    ++i;
  }
}

TEST(ModelApiWire, AnOversizedBodyIsTooLargeAndAnInterruptedCallIsInterrupted) {
  FakeApiServer server;
  testing::ScriptedResponse endless;
  endless.endless = true;
  server.push(endless);
  auto o = options("openai-chat", server.url());
  o.max_response_bytes = 1 << 20;
  o.timeout_s = 30;
  const auto big = make_model_provider(o)->decide(sample_conversation(false));
  ASSERT_FALSE(big);
  EXPECT_EQ(big.error().code, ProviderErrorCode::too_large);
  EXPECT_FALSE(big.error().retryable);

  interrupt::prepare();
  interrupt::clear();
  server.push({200, "{}", {}, 30.0, false});
  auto p = make_model_provider(o);
  const auto conv = sample_conversation(false);
  auto call = std::async(std::launch::async, [&] { return p->decide(conv); });
  while (server.requests().size() < 2) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  interrupt::request();
  ASSERT_EQ(call.wait_for(std::chrono::seconds(20)),
            std::future_status::ready);  // only a hang guard
  const auto r = call.get();
  interrupt::clear();
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ProviderErrorCode::interrupted);
  EXPECT_FALSE(r.error().retryable);
}

}  // namespace
}  // namespace gptpolicy::providers
