// `gptpolicy run --policy <model API>` and `gptpolicy check --ping` against loopback servers.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "support/fake_api_server.hpp"

namespace {

using nlohmann::json;
namespace fs = std::filesystem;

int sh(const std::string& cmd) { return WEXITSTATUS(std::system(cmd.c_str())); }

json read_json(const fs::path& p) {
  std::ifstream in(p);
  return json::parse(in);
}

const std::string kSecret = "sk-cli-loopback-secret-77";

TEST(ModelRun, AnEpisodeThroughTheResponsesApiIsRecordedWithUsageAndNoKey) {
  gptpolicy::testing::FakeApiServer server;
  server.push_json(gptpolicy::testing::responses_call(
      "move_to",
      {{"target", {{"left", nullptr}, {"right", {{"pose_xyzquat", {0.3, 0, 0.15, 0, 1, 0, 0}}}}}},
       {"note", "down"}},
      "a"));
  server.push_json(
      gptpolicy::testing::responses_call("done", {{"summary", "s"}, {"hindsight", ""}}, "b"));
  const auto out =
      fs::temp_directory_path() / ("gptpolicy_model_run_" + std::to_string(::getpid()));
  fs::remove_all(out);
  ASSERT_EQ(sh("OPENAI_API_KEY=" + kSecret + " " + std::string(GPTPOLICY_BINARY) +
               " run --task arrange_t_shape --policy openai-responses --model gpt-4o --base-url " +
               server.url("/v1") + " --video-fps 0 --out " + out.string() + " > /dev/null 2>&1"),
            0);
  const auto status = read_json(out / "status.json");
  EXPECT_EQ(status["model_outcome"], "done");
  EXPECT_EQ(status["decisions"], 2);
  EXPECT_EQ(status["outcome"], "failure");  // one move is no T shape
  EXPECT_DOUBLE_EQ(status["usage"]["input_tokens"].get<double>(), 2400);
  const auto usage = read_json(out / "usage.json");
  ASSERT_EQ(usage["calls"].size(), 2u);
  EXPECT_GT(usage["calls"][0]["estimated_image_tokens"].get<int>(), 0);
  EXPECT_TRUE(
      usage["calls"][0]["estimated_cost_usd"].is_number());  // gpt-4o is in configs/prices.json
  EXPECT_EQ(server.requests().size(), 2u);
  for (const auto& f : fs::recursive_directory_iterator(out)) {
    if (!f.is_regular_file()) continue;
    std::ifstream in(f.path(), std::ios::binary);
    const std::string body((std::istreambuf_iterator<char>(in)), {});
    EXPECT_EQ(body.find(kSecret), std::string::npos) << f.path();
  }
  fs::remove_all(out);
}

TEST(ModelRun, ARefusedKeyEndsAsAFaultWithTheApiMessageInStatus) {
  gptpolicy::testing::FakeApiServer server;
  server.push(
      {401,
       R"({"type": "error", "error": {"type": "authentication_error", "message": "invalid x-api-key"}})",
       {},
       0,
       false});
  const auto out =
      fs::temp_directory_path() / ("gptpolicy_model_fault_" + std::to_string(::getpid()));
  fs::remove_all(out);
  ASSERT_EQ(sh("ANTHROPIC_API_KEY=bad " + std::string(GPTPOLICY_BINARY) +
               " run --task arrange_t_shape --policy anthropic --model claude --base-url " +
               server.url() + " --video-fps 0 --out " + out.string() + " > /dev/null 2>&1"),
            0);
  const auto status = read_json(out / "status.json");
  EXPECT_EQ(status["state"], "finished");
  EXPECT_EQ(status["model_outcome"], "fault");
  EXPECT_NE(status["error"].get<std::string>().find("invalid x-api-key"), std::string::npos);
  EXPECT_TRUE(fs::exists(out / "viewer.html"));
  fs::remove_all(out);
}

TEST(Check, PingMakesOneMinimalRequestAndMissingKeysAreNamed) {
  gptpolicy::testing::FakeApiServer server;
  server.push_json({{"choices", {{{"message", {{"role", "assistant"}, {"content", "ok"}}}}}}});
  const std::string bin = GPTPOLICY_BINARY;
  EXPECT_EQ(sh("OPENAI_API_KEY=x " + bin + " check --policy openai-chat --model m --base-url " +
               server.url("/v1") + " --ping > /dev/null"),
            0);
  ASSERT_EQ(server.requests().size(), 1u);
  EXPECT_EQ(server.requests()[0].body["max_completion_tokens"], 16);
  EXPECT_EQ(server.requests()[0].header("User-Agent").rfind("gptpolicy/", 0), 0u);
  EXPECT_EQ(sh("env -u OPENAI_API_KEY " + bin +
               " check --policy openai-responses --model m > /dev/null 2>&1"),
            2);
  server.push({500, "{}", {}, 0, false});
  EXPECT_EQ(sh("OPENAI_API_KEY=x " + bin + " check --policy openai-chat --model m --base-url " +
               server.url("/v1") + " --ping > /dev/null"),
            1);
  EXPECT_EQ(sh(bin + " check > /dev/null"), 0);
}

TEST(Check, AKeyFileReadableByOthersIsRefusedWithItsModeAndTheFix) {
  const auto key = fs::temp_directory_path() / ("gptpolicy_key_" + std::to_string(::getpid()));
  const auto err = fs::temp_directory_path() / ("gptpolicy_key_err_" + std::to_string(::getpid()));
  std::ofstream(key) << "sk-open-to-all\n";
  fs::permissions(key, fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read |
                           fs::perms::others_read);
  const std::string bin = GPTPOLICY_BINARY;
  // A local server needs no key, but a named key file that cannot be used is still an error.
  EXPECT_EQ(sh("env -u OPENAI_API_KEY " + bin +
               " check --policy openai-chat --model m --base-url http://127.0.0.1:1/v1"
               " --key-file " +
               key.string() + " > /dev/null 2> " + err.string()),
            2);
  std::ifstream in(err);
  const std::string message((std::istreambuf_iterator<char>(in)), {});
  EXPECT_NE(message.find(key.string()), std::string::npos) << message;
  EXPECT_NE(message.find("0644"), std::string::npos) << message;
  EXPECT_NE(message.find("chmod 600"), std::string::npos) << message;
  EXPECT_EQ(message.find("sk-open-to-all"), std::string::npos);
  fs::permissions(key, fs::perms::owner_read | fs::perms::owner_write);
  EXPECT_EQ(sh("env -u OPENAI_API_KEY " + bin +
               " check --policy openai-chat --model m --base-url http://127.0.0.1:1/v1"
               " --key-file " +
               key.string() + " > /dev/null 2>&1"),
            0);
  fs::remove(key);
  fs::remove(err);
}

TEST(ModelRun, ALocalServersNullUsageDetailsFinishTheRun) {
  gptpolicy::testing::FakeApiServer server;
  json body = gptpolicy::testing::chat_call("done", {{"summary", "s"}, {"hindsight", ""}}, "a");
  body["usage"] = {{"prompt_tokens", 900},
                   {"completion_tokens", 30},
                   {"total_tokens", 930},
                   {"prompt_tokens_details", nullptr}};
  server.push_json(body);
  const auto out =
      fs::temp_directory_path() / ("gptpolicy_model_vllm_" + std::to_string(::getpid()));
  fs::remove_all(out);
  ASSERT_EQ(sh("env -u OPENAI_API_KEY " + std::string(GPTPOLICY_BINARY) +
               " run --task arrange_t_shape --policy openai-chat --model qwen --base-url " +
               server.url("/v1") + " --max-tokens-field max_tokens --video-fps 0 --out " +
               out.string() + " > /dev/null 2>&1"),
            0);
  const auto status = read_json(out / "status.json");
  EXPECT_EQ(status["state"], "finished");
  EXPECT_EQ(status["model_outcome"], "done");
  ASSERT_EQ(server.requests().size(), 1u);
  EXPECT_EQ(server.requests()[0].body["max_tokens"], 4096);
  fs::remove_all(out);
}

}  // namespace
