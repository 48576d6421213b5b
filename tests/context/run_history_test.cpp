// An earlier run's retained turns from hand-written run directories: the record's order and
// framing, and every tampered shape as an error naming the line or a warning with text only.
// (tests/agent/history_from_test.cpp reads a real run made by the runner.)
#include "gptpolicy/context/run_history.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "../support/temp_dir.hpp"
#include "gptpolicy/perception/image.hpp"

namespace gptpolicy::context {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

std::vector<std::uint8_t> small_jpeg(std::uint8_t shade) {
  perception::Image im;
  im.width = 8, im.height = 6;
  im.rgb.assign(8 * 6 * 3, shade);
  return perception::encode_jpeg(im);
}

json observation(int step, std::vector<std::string> cameras) {
  json images = json::array();
  for (const auto& c : cameras) images.push_back({{"camera", c}, {"id", "live_" + c}});
  return {{"type", "observation"},
          {"step", step},
          {"envelope",
           {{"instruction", "stack it"}, {"images", images}, {"previous_result", {{"x", 1}}}}}};
}

struct RunDir {
  fs::path dir;
  explicit RunDir(const std::string& name) : dir(test::fresh_temp_dir("history_" + name)) {
    fs::create_directories(dir / "frames");
  }
  ~RunDir() { fs::remove_all(dir); }
  void events(const std::vector<json>& es, const std::string& tail = "") const {
    std::ofstream out(dir / "events.jsonl", std::ios::binary);
    for (const auto& e : es) out << e.dump() << "\n";
    out << tail;
  }
  void frame(int step, const std::string& camera, const std::vector<std::uint8_t>& bytes) const {
    char name[64];
    std::snprintf(name, sizeof name, "step-%05d-%s.jpg", step, camera.c_str());
    std::ofstream(dir / "frames" / name, std::ios::binary)
        .write(reinterpret_cast<const char*>(bytes.data()), static_cast<long>(bytes.size()));
  }
};

std::vector<json> two_steps() {
  return {{{"type", "episode_start"}, {"step", 0}, {"instruction", "stack it"}},
          {{"type", "operator_message"}, {"step", 0}, {"source", "operator"}, {"text", "go left"}},
          observation(0, {"top"}),
          {{"type", "decision"}, {"step", 0}, {"request", {{"name", "move_to"}}}},
          {{"type", "tool_result"}, {"step", 0}, {"result", {{"status", "executed"}}}},
          {{"type", "timing"}, {"step", 0}},
          observation(1, {"top", "left_wrist"}),
          {{"type", "decision"}, {"step", 1}, {"rejection", {{"reason", "bad_arguments"}}}},
          {{"type", "tool_result"}, {"step", 1}, {"result", {{"status", "rejected"}}}}};
}

std::string all_text(const Turn& t) {
  std::string s;
  for (const auto& b : t.blocks)
    if (b.kind == Block::Kind::text) s += b.text + "\n";
  return s;
}

TEST(RunHistory, TurnsAreAPinnedHistoricalRecordInConversationOrder) {
  RunDir run("order");
  run.events(two_steps());
  run.frame(0, "top", small_jpeg(10));
  run.frame(1, "top", small_jpeg(20));
  run.frame(1, "left_wrist", small_jpeg(30));
  const auto h = load_run_history(run.dir);
  EXPECT_TRUE(h.warnings.empty()) << h.warnings.front();
  EXPECT_EQ(h.instruction, "stack it");
  EXPECT_EQ(h.steps, 2);
  EXPECT_EQ(h.images, 3);
  ASSERT_EQ(h.turns.size(), 4u);  // header, two steps, footer
  EXPECT_EQ(all_text(h.turns[0]).rfind("HISTORICAL RECORD OF AN EARLIER EPISODE", 0), 0u);
  EXPECT_NE(all_text(h.turns[0]).find("not pending commands"), std::string::npos);
  EXPECT_EQ(all_text(h.turns[3]).rfind("END OF HISTORICAL RECORD", 0), 0u);
  for (const auto& t : h.turns) {
    EXPECT_EQ(t.role, Turn::Role::user);
    for (const auto& b : t.blocks) EXPECT_TRUE(b.pinned);
  }
  // Step 0: the operator's message, the observation, its image, the request, the result.
  const auto& s0 = h.turns[1].blocks;
  ASSERT_EQ(s0.size(), 5u);
  EXPECT_EQ(s0[0].text, "Earlier episode, step 0, operator message (operator): go left");
  EXPECT_EQ(s0[1].text.rfind("Earlier episode, step 0, observation: ", 0), 0u);
  EXPECT_EQ(s0[1].text.find("previous_result"), std::string::npos);  // the result is shown once
  EXPECT_EQ(s0[1].text.find("live_top"), std::string::npos);         // never named as live
  EXPECT_NE(s0[1].text.find("history_0_top"), std::string::npos);
  EXPECT_EQ(s0[2].kind, Block::Kind::image);
  EXPECT_EQ(s0[2].label, "history_0_top");
  EXPECT_EQ(s0[2].source, "history");
  EXPECT_EQ(s0[2].jpeg, small_jpeg(10));
  EXPECT_EQ(s0[3].text, R"(Earlier episode, step 0, request: {"name":"move_to"})");
  EXPECT_EQ(s0[4].text, R"(Earlier episode, step 0, result: {"status":"executed"})");
  const auto s1 = all_text(h.turns[2]);
  EXPECT_NE(s1.find(R"(step 1, request: refused: {"reason":"bad_arguments"})"), std::string::npos);
  EXPECT_EQ(h.turns[2].blocks[1].label, "history_1_top");
  EXPECT_EQ(h.turns[2].blocks[2].label, "history_1_left_wrist");
}

TEST(RunHistory, ImagesAreKeptForTheLastStepsOnlyAndStepsAreBounded) {
  RunDir run("bounds");
  std::vector<json> es;
  for (int s = 0; s < 6; ++s) {
    es.push_back(observation(s, {"top"}));
    run.frame(s, "top", small_jpeg(static_cast<std::uint8_t>(s * 20)));
  }
  run.events(es);
  RunHistoryLimits limits;
  limits.max_image_steps = 2;
  limits.max_steps = 4;
  const auto h = load_run_history(run.dir, limits);
  EXPECT_EQ(h.steps, 4);
  EXPECT_EQ(h.images, 2);
  ASSERT_EQ(h.turns.size(), 6u);
  EXPECT_NE(all_text(h.turns[1]).find("step 2, observation"), std::string::npos);
  EXPECT_EQ(h.turns[3].blocks.back().label, "history_4_top");
  EXPECT_EQ(h.turns[4].blocks.back().jpeg, small_jpeg(100));
  ASSERT_EQ(h.warnings.size(), 1u);
  EXPECT_NE(h.warnings[0].find("first 2 of 6"), std::string::npos);
}

TEST(RunHistory, MissingOrCorruptFramesAreWarningsAndTheStepKeepsItsText) {
  RunDir run("frames");
  auto es = two_steps();
  es[6] = observation(1, {"top", "../../etc"});
  run.events(es);
  run.frame(1, "top", {0xFF, 0xD8, 0x00, 0x01});  // not a JPEG
  const auto h = load_run_history(run.dir);
  EXPECT_EQ(h.images, 0);
  EXPECT_EQ(h.steps, 2);
  ASSERT_EQ(h.warnings.size(), 3u);
  EXPECT_NE(h.warnings[0].find("step-00000-top.jpg: missing"), std::string::npos) << h.warnings[0];
  EXPECT_NE(h.warnings[1].find("not a readable JPEG"), std::string::npos) << h.warnings[1];
  EXPECT_NE(h.warnings[2].find("unusable camera name"), std::string::npos) << h.warnings[2];
  EXPECT_NE(all_text(h.turns[1]).find("step 0, request"), std::string::npos);
}

// The message a refused directory gives.
std::string refusal(const RunDir& run) {
  try {
    load_run_history(run.dir);
  } catch (const RunHistoryError& e) {
    return e.what();
  }
  return "(accepted)";
}

TEST(RunHistory, TamperedEventsAreRefusedNamingTheLine) {
  RunDir run("tampered");
  EXPECT_NE(refusal(run).find("events.jsonl: not found"), std::string::npos);
  const auto with = [&](std::size_t index, json e) {
    auto es = two_steps();
    es[index] = std::move(e);
    run.events(es);
    return refusal(run);
  };
  EXPECT_NE(with(2, {{"type", "observation"}, {"step", 0}, {"envelope", "x"}})
                .find("line 3: \"envelope\" is not an object"),
            std::string::npos);
  EXPECT_NE(with(3, {{"type", "decision"}, {"step", "0"}, {"request", json::object()}})
                .find("line 4: \"step\" is not a step number"),
            std::string::npos);
  EXPECT_NE(
      with(3, {{"type", "decision"}, {"step", -1}, {"request", json::object()}}).find("line 4"),
      std::string::npos);
  EXPECT_NE(with(3, {{"type", "decision"}, {"step", 0}}).find("without \"request\""),
            std::string::npos);
  EXPECT_NE(with(4, {{"type", "tool_result"}, {"step", 0}, {"result", nullptr}}).find("line 5"),
            std::string::npos);
  EXPECT_NE(with(1, {{"type", "operator_message"}, {"step", 0}, {"text", 5}}).find("line 2"),
            std::string::npos);
  EXPECT_NE(with(5, {{"type", 7}}).find("line 6: \"type\" is not a string"), std::string::npos);
  EXPECT_NE(with(8, {{"type", "tool_result"}, {"step", 0}, {"result", json::object()}})
                .find("line 9: step 0 comes after step 1"),
            std::string::npos);
  // A line that is not JSON in the middle is not the recorder's.
  {
    auto es = two_steps();
    std::ofstream out(run.dir / "events.jsonl");
    out << es[0].dump() << "\n{broken\n" << es[2].dump() << "\n";
  }
  EXPECT_NE(refusal(run).find("line 2: not a JSON object"), std::string::npos);
  run.events({{{"type", "episode_start"}, {"step", 0}}});
  EXPECT_NE(refusal(run).find("no observation recorded"), std::string::npos);
}

TEST(RunHistory, ACutLastLineAsACrashLeavesIsSkippedWithAWarning) {
  RunDir run("cut");
  run.events(two_steps(), R"({"type": "observation", "step": 2, "env)");
  run.frame(0, "top", small_jpeg(1));
  run.frame(1, "top", small_jpeg(2));
  run.frame(1, "left_wrist", small_jpeg(3));
  const auto h = load_run_history(run.dir);
  EXPECT_EQ(h.steps, 2);
  ASSERT_EQ(h.warnings.size(), 1u);
  EXPECT_NE(h.warnings[0].find("line 10: a cut last line"), std::string::npos) << h.warnings[0];
}

TEST(RunHistory, AnOversizedEventsFileIsRefused) {
  RunDir run("large");
  run.events(two_steps());
  RunHistoryLimits limits;
  limits.max_events_bytes = 100;
  EXPECT_THROW(load_run_history(run.dir, limits), RunHistoryError);
}

}  // namespace
}  // namespace gptpolicy::context
