#include "gptpolicy/eval/plan.hpp"

#include <gtest/gtest.h>
#include <openssl/evp.h>

#include <cstdio>
#include <fstream>
#include <functional>
#include <string>

#include "support/temp_dir.hpp"

namespace gptpolicy::eval {
namespace {

using nlohmann::json;

json good_plan() {
  return json::parse(R"({
    "name": "F",
    "tasks": [{"id": "arrange_t_shape", "conditions": ["none", "goal_image"]},
              {"id": "unscrew_bottle_cap", "conditions": ["robot_video", "none"]}],
    "policies": [{"id": "oracle", "policy": "scripted"},
                 {"id": "gpt-5.1", "policy": "openai-responses", "model": "gpt-5.1",
                  "base_url": "http://127.0.0.1:9/v1", "options": {"timeout": 30, "tool-mode": "json"}}],
    "repetitions": 3, "seed": 7, "max_decisions": 40, "robot": "arx_x5", "stop_on_success": false
  })");
}

// SHA-256 in hex, computed here with OpenSSL rather than by the code under test.
std::string sha256_hex(const std::string& bytes) {
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int n = 0;
  EVP_Digest(bytes.data(), bytes.size(), digest, &n, EVP_sha256(), nullptr);
  std::string out;
  char buf[3];
  for (unsigned int i = 0; i < n; ++i) {
    std::snprintf(buf, sizeof buf, "%02x", digest[i]);
    out += buf;
  }
  return out;
}

std::string error_of(const json& plan) {
  try {
    parse_plan(plan.dump(), "p.json");
  } catch (const PlanError& e) {
    return e.what();
  }
  return "";
}

TEST(Plan, ParsesEveryField) {
  const Plan p = parse_plan(good_plan().dump(2), "p.json");
  EXPECT_EQ(p.name, "F");
  ASSERT_EQ(p.tasks.size(), 2u);
  EXPECT_EQ(p.tasks[1].id, "unscrew_bottle_cap");
  EXPECT_EQ(p.tasks[1].conditions, (std::vector<std::string>{"robot_video", "none"}));
  ASSERT_EQ(p.policies.size(), 2u);
  EXPECT_EQ(p.policies[0].policy, "scripted");
  EXPECT_FALSE(p.policies[0].model);
  EXPECT_EQ(p.policies[1].model, "gpt-5.1");
  EXPECT_EQ(p.policies[1].base_url, "http://127.0.0.1:9/v1");
  EXPECT_EQ(p.policies[1].options.at("timeout"), 30);
  EXPECT_EQ(p.repetitions, 3);
  EXPECT_EQ(p.seed, 7u);
  EXPECT_EQ(p.max_decisions, 40);
  EXPECT_EQ(p.robot, "arx_x5");
  EXPECT_FALSE(p.stop_on_success);
  EXPECT_EQ(p.source, good_plan());
}

TEST(Plan, DefaultsForOptionalFields) {
  json j = good_plan();
  j.erase("robot");
  j.erase("stop_on_success");
  const Plan p = parse_plan(j.dump(), "p.json");
  EXPECT_EQ(p.robot, "yam");
  EXPECT_TRUE(p.stop_on_success);
}

TEST(Plan, HashIsOfTheCanonicalDumpAndIgnoresLayout) {
  const std::string pretty = good_plan().dump(4);
  const Plan p = parse_plan(pretty, "p.json");
  // nlohmann dumps objects with sorted keys: the canonical form of the source.
  EXPECT_EQ(p.sha256, sha256_hex(good_plan().dump()));
  const std::string reordered =
      R"({"seed": 7, "max_decisions": 40, "name": "F", "repetitions": 3, "robot": "arx_x5",
          "stop_on_success": false, "policies": )" +
      good_plan()["policies"].dump() + R"(, "tasks": )" + good_plan()["tasks"].dump() + "}";
  EXPECT_EQ(parse_plan(reordered, "q.json").sha256, p.sha256);
  json changed = good_plan();
  changed["repetitions"] = 4;
  EXPECT_NE(parse_plan(changed.dump(), "p.json").sha256, p.sha256);
}

struct Bad {
  std::string what;
  std::function<void(json&)> edit;
  std::string expected;  // a part of the message
};

TEST(Plan, ErrorsNameTheEntry) {
  const std::vector<Bad> cases = {
      {"unknown condition", [](json& j) { j["tasks"][1]["conditions"][0] = "juggle"; },
       "plan \"p.json\": \"tasks[1].conditions[0]\": \"juggle\" is not a condition of task "
       "unscrew_bottle_cap"},
      {"goal image unsupported", [](json& j) { j["tasks"][1]["conditions"][0] = "goal_image"; },
       "\"tasks[1].conditions[0]\": \"goal_image\" is not a condition"},
      {"repeated condition", [](json& j) { j["tasks"][0]["conditions"][1] = "none"; },
       "\"tasks[0].conditions[1]\": \"none\" is listed twice"},
      {"no conditions", [](json& j) { j["tasks"][0]["conditions"] = json::array(); },
       "\"tasks[0].conditions\": must not be empty"},
      {"unknown task", [](json& j) { j["tasks"][0]["id"] = "juggling"; },
       "\"tasks[0].id\": \"juggling\" is not a task"},
      {"repeated task", [](json& j) { j["tasks"][1] = j["tasks"][0]; },
       "\"tasks[1].id\": \"arrange_t_shape\" is listed twice"},
      {"typo in a task", [](json& j) { j["tasks"][0]["condition"] = j["tasks"][0]["conditions"]; },
       "\"tasks[0].condition\": unknown key"},
      {"typo at the top", [](json& j) { j["repetition"] = 2; }, "\"repetition\": unknown key"},
      {"typo in a policy", [](json& j) { j["policies"][1]["modle"] = "x"; },
       "\"policies[1].modle\": unknown key"},
      {"unknown policy", [](json& j) { j["policies"][0]["policy"] = "oracle"; },
       "\"policies[0].policy\": \"oracle\" is not a policy"},
      {"model policy without model", [](json& j) { j["policies"][1].erase("model"); },
       "\"policies[1].model\": missing: policy openai-responses needs a model"},
      {"offline policy with model", [](json& j) { j["policies"][0]["model"] = "m"; },
       "\"policies[0].model\": policy scripted calls no model"},
      {"empty model", [](json& j) { j["policies"][1]["model"] = ""; },
       "\"policies[1].model\": must not be empty"},
      {"bad policy id", [](json& j) { j["policies"][0]["id"] = "a/b"; },
       "\"policies[0].id\": \"a/b\" must be"},
      {"repeated policy id", [](json& j) { j["policies"][1]["id"] = "oracle"; },
       "\"policies[1].id\": \"oracle\" is used twice"},
      {"bad base url", [](json& j) { j["policies"][1]["base_url"] = "ftp://x"; },
       "\"policies[1].base_url\": \"ftp://x\" is not an http(s) URL"},
      {"unknown option", [](json& j) { j["policies"][1]["options"]["temperature"] = 0.2; },
       "\"policies[1].options.temperature\": not a run option"},
      {"option spelled with underscores",
       [](json& j) { j["policies"][1]["options"]["max_output_tokens"] = 10; },
       "did you mean \"max-output-tokens\"?"},
      {"option the plan sets", [](json& j) { j["policies"][1]["options"]["seed"] = 1; },
       "\"policies[1].options.seed\": not a run option"},
      {"option of a wrong type",
       [](json& j) { j["policies"][1]["options"]["timeout"] = json::array(); },
       "\"policies[1].options.timeout\": must be a string or a number"},
      {"options not an object", [](json& j) { j["policies"][1]["options"] = "x"; },
       "\"policies[1].options\": must be an object"},
      {"zero repetitions", [](json& j) { j["repetitions"] = 0; },
       "\"repetitions\": must be between 1"},
      {"fractional repetitions", [](json& j) { j["repetitions"] = 2.5; },
       "\"repetitions\": must be an integer"},
      {"repetitions as text", [](json& j) { j["repetitions"] = "3"; },
       "\"repetitions\": must be an integer, not string"},
      {"null seed", [](json& j) { j["seed"] = nullptr; }, "\"seed\": must be an integer, not null"},
      {"negative seed", [](json& j) { j["seed"] = -1; }, "\"seed\": must be between 0"},
      {"seed overflows with repetitions", [](json& j) { j["seed"] = 4294967295u; },
       "\"seed\": must be at most 4294967293"},
      {"huge number", [](json& j) { j["max_decisions"] = 18446744073709551615ull; },
       "\"max_decisions\": must be at most"},
      {"missing max_decisions", [](json& j) { j.erase("max_decisions"); },
       "\"max_decisions\": missing"},
      {"missing name", [](json& j) { j.erase("name"); }, "\"name\": missing"},
      {"tasks not an array", [](json& j) { j["tasks"] = json::object(); },
       "\"tasks\": must be an array"},
      {"task not an object", [](json& j) { j["tasks"][0] = 3; }, "\"tasks[0]\": must be an object"},
      {"no policies", [](json& j) { j["policies"] = json::array(); },
       "\"policies\": must not be empty"},
      {"stop_on_success as text", [](json& j) { j["stop_on_success"] = "off"; },
       "\"stop_on_success\": must be a boolean"},
      {"empty robot", [](json& j) { j["robot"] = ""; }, "\"robot\": must not be empty"},
      {"too many trials",
       [](json& j) {
         j["repetitions"] = 100000;
         j["policies"].push_back({{"id", "idle"}, {"policy", "noop"}});
       },
       "more than 1000000 trials"},
  };
  for (const auto& c : cases) {
    json j = good_plan();
    c.edit(j);
    const std::string e = error_of(j);
    EXPECT_NE(e.find(c.expected), std::string::npos) << c.what << ": got \"" << e << "\"";
    EXPECT_EQ(e.rfind("plan \"p.json\": ", 0), 0u) << c.what << ": " << e;
  }
}

TEST(Plan, RefusesWhatIsNotAPlanObject) {
  for (const std::string text : {"", "{", "[]", "null", "3", "\"plan\"", "{\"name\": \"F\"} x"}) {
    try {
      parse_plan(text, "p.json");
      ADD_FAILURE() << "accepted " << text;
    } catch (const PlanError& e) {
      EXPECT_EQ(std::string(e.what()).rfind("plan \"p.json\": ", 0), 0u) << e.what();
    }
  }
}

TEST(Plan, ReadsAFileAndNamesItInErrors) {
  const auto dir = test::fresh_temp_dir("eval_plan");
  std::filesystem::create_directories(dir);
  const auto file = (dir / "plan.json").string();
  std::ofstream(file) << good_plan().dump();
  EXPECT_EQ(read_plan(file).name, "F");
  EXPECT_THROW(read_plan((dir / "missing.json").string()), PlanError);
  std::ofstream(file) << std::string(5u << 20, ' ') << good_plan().dump();
  try {
    read_plan(file);
    ADD_FAILURE() << "a 5 MiB plan was read";
  } catch (const PlanError& e) {
    EXPECT_NE(std::string(e.what()).find("larger than"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(file), std::string::npos) << e.what();
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace gptpolicy::eval
