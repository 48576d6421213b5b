#include "gptpolicy/record/run_recorder.hpp"

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "gptpolicy/perception/image.hpp"

namespace gptpolicy::record {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

fs::path fresh(const std::string& name) {
  const auto d = fs::temp_directory_path() / ("gptpolicy_rec_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  return d;
}

json read_json(const fs::path& p) {
  std::ifstream in(p);
  return json::parse(in);
}

TEST(RunRecorder, WritesTheLayoutAndFlushesEventsAsTheyHappen) {
  const auto dir = fresh("layout");
  RunRecorder rec(dir, {{"task", "t"}}, {{"tools", json::array()}});
  for (const char* f : {"config.json", "protocol.json", "events.jsonl", "status.json", "usage.json"})
    EXPECT_TRUE(fs::exists(dir / f)) << f;
  EXPECT_TRUE(fs::is_directory(dir / "frames"));
  EXPECT_TRUE(fs::is_directory(dir / "video"));
  EXPECT_EQ(read_json(dir / "status.json")["state"], "running");
  rec.event({{"type", "decision"}, {"step", 3}, {"raw", "x"}});
  // Readable while the recorder is still open (a kill -9 now would keep it).
  const auto events = read_events(dir);
  ASSERT_EQ(events.size(), 1u);
  EXPECT_EQ(events[0]["type"], "decision");
  EXPECT_EQ(events[0]["step"], 3);
  EXPECT_TRUE(events[0].contains("t"));
  rec.usage({{"step", 0}, {"input_tokens", 10}, {"latency_s", 0.5}});
  rec.usage({{"step", 1}, {"input_tokens", 5}, {"latency_s", 0.25}});
  const auto usage = read_json(dir / "usage.json");
  EXPECT_EQ(usage["calls"].size(), 2u);
  EXPECT_DOUBLE_EQ(usage["totals"]["input_tokens"].get<double>(), 15.0);
  rec.status({{"step", 1}, {"decisions", 2}});
  EXPECT_EQ(read_json(dir / "status.json")["decisions"], 2);
  EXPECT_THROW(RunRecorder(dir, {}, {}), std::runtime_error);  // never overwrites a run
  fs::remove_all(dir);
}

TEST(RunRecorder, SecretsAreRedacted) {
  const json c = {{"api_key", "sk-123"}, {"provider", {{"Authorization", "Bearer x"}, {"model", "m"}}},
                  {"key_file", "/home/k"}, {"token_budget", 5}, {"list", {{{"password", "p"}}}}};
  const std::string out = RunRecorder::redact(c).dump();
  EXPECT_EQ(out.find("sk-123"), std::string::npos);
  EXPECT_EQ(out.find("Bearer"), std::string::npos);
  EXPECT_EQ(out.find("\"p\""), std::string::npos);
  EXPECT_NE(out.find("\"m\""), std::string::npos);
}

TEST(RunRecorder, TruncatedLastEventLineIsSkipped) {
  const auto dir = fresh("trunc");
  {
    RunRecorder rec(dir, {}, {});
    rec.event({{"type", "a"}});
  }
  std::ofstream(dir / "events.jsonl", std::ios::app) << "{\"type\": \"b\", \"st";
  EXPECT_EQ(read_events(dir).size(), 1u);
  fs::remove_all(dir);
}

TEST(RunRecorder, RecoverEncodesLeftoverVideoAndMarksTheRunCrashed) {
  const auto dir = fresh("recover");
  {
    RunRecorder rec(dir, {}, {});
    perception::Image grey;
    grey.width = 64;
    grey.height = 48;
    grey.rgb.assign(64 * 48 * 3, 128);
    const auto jpeg = perception::encode_jpeg(grey);
    for (int i = 0; i < 5; ++i) rec.video_frame("top", jpeg);
    rec.event({{"type", "decision"}, {"step", 0}, {"raw", "x"}});
  }  // destroyed without finish(): as after a crash
  EXPECT_TRUE(fs::exists(dir / "video" / ".parts" / "top"));
  const json status = recover(dir, 10.0);
  EXPECT_EQ(status["state"], "crashed");
  EXPECT_TRUE(fs::exists(dir / "video" / "top.mp4"));
  EXPECT_GT(fs::file_size(dir / "video" / "top.mp4"), 0u);
  EXPECT_FALSE(fs::exists(dir / "video" / ".parts" / "top"));
  EXPECT_TRUE(fs::exists(dir / "viewer.html"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace gptpolicy::record
