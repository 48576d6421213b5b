// TrialMetrics from real run directories made by the gptpolicy binary, and from damaged copies.
#include "gptpolicy/eval/trial_record.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>

#include "support/run_binary.hpp"
#include "support/temp_dir.hpp"

namespace gptpolicy::eval {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

json read_json(const fs::path& p) {
  std::ifstream in(p);
  return json::parse(in);
}

void write(const fs::path& p, const std::string& text) {
  std::ofstream(p, std::ios::binary) << text;
}

// Rejections by reason counted here from events.jsonl, independently of the code under test.
std::map<std::string, int> count_rejections(const fs::path& run) {
  std::map<std::string, int> out;
  std::ifstream in(run / "events.jsonl");
  std::string line;
  while (std::getline(in, line)) {
    const json e = json::parse(line);
    if (e["type"] == "tool_result" && e["result"]["status"] == "rejected")
      ++out[e["result"]["reason"].get<std::string>()];
  }
  return out;
}

class RunDirs : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = test::fresh_temp_dir("eval_record");
    fs::create_directories(root_);
    scripted_ = root_ / "scripted";
    const auto r = testing::run_binary(
        "run --task arrange_t_shape --context none --policy scripted --seed 0 --max-decisions 3 "
        "--video-fps 0 --out " +
            scripted_.string(),
        "", true);
    ASSERT_EQ(r.exit_code, 0) << r.out;
    // Replies the protocol refuses (no JSON, an unknown tool), then one it runs.
    replayed_ = root_ / "replayed";
    const auto replies = root_ / "replies.txt";
    write(
        replies,
        "this is not json\n"
        R"({"name": "juggle", "arguments": {}})"
        "\n"
        "still not json\n"
        R"({"name": "check_path", "arguments": {"poses": [{"left": null, "right": {"pose_xyzquat": [0.3, 0, 0.15, 0, 1, 0, 0]}}], "note": "probe"}})"
        "\n");
    const auto q = testing::run_binary(
        "run --task arrange_t_shape --context none --policy replay "
        "--replay " +
            replies.string() +
            " --seed 0 --max-decisions 10 --video-fps 0 "
            "--max-protocol-errors 5 --out " +
            replayed_.string(),
        "", true);
    ASSERT_EQ(q.exit_code, 0) << q.out;
  }
  static void TearDownTestSuite() { fs::remove_all(root_); }

  // A copy of a run directory to damage.
  static fs::path copy_of(const fs::path& run, const std::string& name) {
    const auto c = root_ / ("copy_" + name);
    fs::remove_all(c);
    fs::copy(run, c, fs::copy_options::recursive);
    return c;
  }

  static inline fs::path root_, scripted_, replayed_;
};

void expect_matches_files(const TrialMetrics& m, const fs::path& run) {
  const json status = read_json(run / "status.json");
  const json usage = read_json(run / "usage.json");
  EXPECT_EQ(m.error, "");
  EXPECT_EQ(m.outcome, status["outcome"]);
  EXPECT_EQ(m.outcome_source, status["outcome_source"]);
  EXPECT_EQ(m.model_outcome, status["model_outcome"]);
  EXPECT_EQ(m.decisions, status["decisions"].get<int>());
  EXPECT_DOUBLE_EQ(m.sim_time_s, status["sim_time_s"].get<double>());
  EXPECT_DOUBLE_EQ(m.wall_time_s, status["elapsed_s"].get<double>());
  if (status["task_progress"].is_null())
    EXPECT_FALSE(m.progress);
  else
    EXPECT_DOUBLE_EQ(m.progress.value_or(-1), status["task_progress"].get<double>());
  EXPECT_EQ(m.model_calls, static_cast<int>(usage["calls"].size()));
  long long in = 0, out = 0;
  for (const auto& c : usage["calls"]) {
    in += c.value("input_tokens", 0LL);
    out += c.value("output_tokens", 0LL);
  }
  EXPECT_EQ(m.input_tokens, in);
  EXPECT_EQ(m.output_tokens, out);
  EXPECT_EQ(m.rejections, count_rejections(run));
}

TEST_F(RunDirs, ReadsAScriptedRun) {
  const auto m = TrialMetrics::from_run_dir(scripted_);
  expect_matches_files(m, scripted_);
  EXPECT_EQ(m.decisions, 3);
  EXPECT_NE(m.outcome, "fault");
  EXPECT_EQ(m.outcome_source, "simulator");
  EXPECT_TRUE(m.rejections.empty());
  EXPECT_FALSE(m.cost_usd);  // nothing priced the scripted calls
}

TEST_F(RunDirs, CountsRefusalsByReason) {
  const auto m = TrialMetrics::from_run_dir(replayed_);
  expect_matches_files(m, replayed_);
  EXPECT_EQ(m.model_outcome, "replay_exhausted");
  EXPECT_EQ(m.rejections.at("malformed_json"), 2);
  EXPECT_EQ(m.rejections.at("unknown_tool"), 1);
}

TEST_F(RunDirs, PricedOnlyWhenEveryCallIs) {
  auto run = copy_of(scripted_, "priced");
  json usage = read_json(run / "usage.json");
  ASSERT_FALSE(usage["calls"].empty());
  double sum = 0;
  for (auto& c : usage["calls"]) c["estimated_cost_usd"] = 0.25, sum += 0.25;
  usage["totals"]["estimated_cost_usd"] = sum;
  write(run / "usage.json", usage.dump());
  EXPECT_DOUBLE_EQ(TrialMetrics::from_run_dir(run).cost_usd.value_or(-1), sum);
  usage["calls"][0]["estimated_cost_usd"] = nullptr;
  write(run / "usage.json", usage.dump());
  EXPECT_FALSE(TrialMetrics::from_run_dir(run).cost_usd);
}

struct Damage {
  std::string what;
  std::function<void(const fs::path&)> apply;
  std::string expected;  // part of the error
};

json edited(const fs::path& file, const std::function<void(json&)>& edit) {
  json j = read_json(file);
  edit(j);
  return j;
}

TEST_F(RunDirs, DamagedFilesGiveAFaultNeverAThrow) {
  const auto status = [](const std::function<void(json&)>& e) {
    return [e](const fs::path& run) {
      write(run / "status.json", edited(run / "status.json", e).dump());
    };
  };
  const auto usage = [](const std::function<void(json&)>& e) {
    return [e](const fs::path& run) {
      write(run / "usage.json", edited(run / "usage.json", e).dump());
    };
  };
  const std::vector<Damage> cases = {
      {"no status", [](const fs::path& r) { fs::remove(r / "status.json"); },
       "status.json: missing"},
      {"truncated status",
       [](const fs::path& r) {
         const auto text = read_json(r / "status.json").dump();
         write(r / "status.json", text.substr(0, text.size() / 2));
       },
       "status.json: not valid JSON"},
      {"status an array", [](const fs::path& r) { write(r / "status.json", "[1]"); },
       "status.json: not a JSON object"},
      {"status empty", [](const fs::path& r) { write(r / "status.json", ""); },
       "status.json: not valid JSON"},
      {"decisions as text", status([](json& j) { j["decisions"] = "3"; }),
       "\"decisions\" is not a number"},
      {"decisions negative", status([](json& j) { j["decisions"] = -1; }),
       "\"decisions\" is out of range"},
      {"decisions fractional", status([](json& j) { j["decisions"] = 2.5; }), "not a whole number"},
      {"outcome null", status([](json& j) { j["outcome"] = nullptr; }),
       "\"outcome\" is not a string"},
      {"outcome unknown", status([](json& j) { j["outcome"] = "maybe"; }),
       "unknown value \"maybe\""},
      {"model outcome missing", status([](json& j) { j.erase("model_outcome"); }),
       "\"model_outcome\" missing"},
      {"progress above one", status([](json& j) { j["task_progress"] = 1.5; }), "not in [0, 1]"},
      {"progress as text", status([](json& j) { j["task_progress"] = "half"; }),
       "\"task_progress\" is not a number"},
      {"elapsed missing", status([](json& j) { j.erase("elapsed_s"); }), "\"elapsed_s\" missing"},
      {"safety not an object", status([](json& j) { j["safety"] = 3; }),
       "\"safety\" is not an object"},
      {"a crashed run", status([](json& j) { j["state"] = "crashed"; }),
       "did not finish (state \"crashed\")"},
      {"no usage", [](const fs::path& r) { fs::remove(r / "usage.json"); }, "usage.json: missing"},
      {"usage totals null", usage([](json& j) { j["totals"] = nullptr; }),
       "\"totals\" is not an object"},
      {"input tokens null", usage([](json& j) { j["totals"]["input_tokens"] = nullptr; }),
       "\"input_tokens\" is not a number"},
      {"calls disagree", usage([](json& j) { j["totals"]["calls"] = 99; }), "does not match"},
      {"a call not an object", usage([](json& j) { j["calls"][0] = 1; }), "holds a non-object"},
      {"no events", [](const fs::path& r) { fs::remove(r / "events.jsonl"); },
       "events.jsonl: missing"},
      {"a cut tool result",
       [](const fs::path& r) {
         std::ofstream(r / "events.jsonl", std::ios::app) << "{\"type\": \"tool_result\", \"res";
       },
       "events.jsonl line"},
      {"a refusal without a reason",
       [](const fs::path& r) {
         std::ofstream(r / "events.jsonl", std::ios::app)
             << R"({"type": "tool_result", "result": {"status": "rejected", "reason": null}})"
             << "\n";
       },
       "without a reason code"},
      {"a result that is null",
       [](const fs::path& r) {
         std::ofstream(r / "events.jsonl", std::ios::app)
             << R"({"type": "tool_result", "result": null})"
             << "\n";
       },
       "\"result\" is not an object"},
      {"no directory", [](const fs::path& r) { fs::remove_all(r); }, "status.json: missing"},
  };
  int n = 0;
  for (const auto& c : cases) {
    const auto run = copy_of(replayed_, std::to_string(n++));
    c.apply(run);
    TrialMetrics m;
    ASSERT_NO_THROW(m = TrialMetrics::from_run_dir(run)) << c.what;
    EXPECT_EQ(m.outcome, "fault") << c.what;
    EXPECT_NE(m.error.find(c.expected), std::string::npos)
        << c.what << ": got \"" << m.error << "\"";
  }
}

TEST(TrialMetrics, JsonRoundTrip) {
  TrialMetrics m;
  m.outcome = "success";
  m.outcome_source = "human";
  m.model_outcome = "done";
  m.progress = 0.6;
  m.decisions = 12;
  m.sim_time_s = 30.5;
  m.wall_time_s = 61.25;
  m.model_calls = 12;
  m.input_tokens = 123456789012LL;
  m.output_tokens = 4567;
  m.cost_usd = 1.5;
  m.rejections = {{"malformed_json", 2}, {"out_of_range", 1}};
  m.safety_interventions = 1;
  const json j = m.to_json();
  EXPECT_EQ(j["input_tokens"], 123456789012LL);
  EXPECT_EQ(j["rejections"]["malformed_json"], 2);
  const auto back = TrialMetrics::from_json(json::parse(j.dump()));
  EXPECT_EQ(back.to_json(), j);
  TrialMetrics none;
  none.outcome = "failure";
  const auto n = TrialMetrics::from_json(none.to_json());
  EXPECT_FALSE(n.progress);
  EXPECT_FALSE(n.cost_usd);
  EXPECT_EQ(n.to_json(), none.to_json());
}

TEST(TrialMetrics, FromJsonToleratesAnyShape) {
  for (const std::string text :
       {"null", "[]", "3", "\"x\"", R"({"decisions": "many", "progress": "half", "rejections": [1],
          "input_tokens": 1e300, "outcome": 3, "cost_usd": null})",
        R"({"rejections": {"a": "b", "c": 2.5, "d": 4}, "decisions": -2e20})"}) {
    TrialMetrics m;
    ASSERT_NO_THROW(m = TrialMetrics::from_json(json::parse(text))) << text;
    EXPECT_EQ(m.decisions, 0) << text;
    EXPECT_FALSE(m.progress) << text;
    EXPECT_EQ(m.input_tokens, 0) << text;
  }
  EXPECT_EQ(TrialMetrics::from_json(json::parse("null")).outcome, "fault");
  EXPECT_EQ(
      TrialMetrics::from_json(json::parse(R"({"rejections": {"a": "b", "d": 4}})")).rejections,
      (std::map<std::string, int>{{"d", 4}}));
}

}  // namespace
}  // namespace gptpolicy::eval
