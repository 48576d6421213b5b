// The task input file: every entry parsed, paths resolved against the file, and every bad shape
// refused with the entry it is in.
#include "gptpolicy/context/task_input.hpp"

#include <gtest/gtest.h>

#include <fstream>

#include "../support/temp_dir.hpp"

namespace gptpolicy::context {
namespace {

namespace fs = std::filesystem;

const fs::path kFile = "/data/tasks/t.json";

// The entry a refused text names ("(accepted)" when it parses).
std::string refused_entry(const std::string& text) {
  try {
    parse_task_input(text, kFile);
  } catch (const TaskInputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind(kFile.string() + ": ", 0), 0u) << e.what();
    return e.entry().empty() ? "(file)" : e.entry();
  }
  return "(accepted)";
}

TEST(TaskInput, EveryEntryIsParsedWithPathsRelativeToTheFile) {
  const auto t = parse_task_input(R"({
    "schema_version": 1,
    "instruction": "Arrange the blocks into a T.",
    "text": ["The table is slippery.", "Red goes first."],
    "goal_images": ["goal.png", {"path": "/abs/other.jpg", "caption": "Side view of the goal"}],
    "demonstrations": [
      {"path": "../demos/t_shape", "mode": "video+action"},
      {"path": "human/demo.json"},
      {"video": ["top.mp4", "left_wrist.mp4"], "actions": "log.jsonl", "mode": "video"},
      {"video": "clip.mov"}
    ]})",
                                  kFile);
  EXPECT_EQ(t.instruction, "Arrange the blocks into a T.");
  EXPECT_EQ(t.texts, (std::vector<std::string>{"The table is slippery.", "Red goes first."}));
  ASSERT_EQ(t.goal_images.size(), 2u);
  EXPECT_EQ(t.goal_images[0].path, fs::path("/data/tasks/goal.png"));
  EXPECT_EQ(t.goal_images[0].caption, "");
  EXPECT_EQ(t.goal_images[1].path, fs::path("/abs/other.jpg"));
  EXPECT_EQ(t.goal_images[1].caption, "Side view of the goal");
  ASSERT_EQ(t.demonstrations.size(), 4u);
  EXPECT_EQ(t.demonstrations[0].path, fs::path("/data/demos/t_shape"));
  EXPECT_EQ(t.demonstrations[0].mode, DemoMode::video_action);
  EXPECT_TRUE(t.demonstrations[0].prepared());
  EXPECT_FALSE(t.demonstrations[1].mode.has_value());
  EXPECT_FALSE(t.demonstrations[2].prepared());
  EXPECT_EQ(t.demonstrations[2].videos,
            (std::vector<fs::path>{"/data/tasks/top.mp4", "/data/tasks/left_wrist.mp4"}));
  EXPECT_EQ(t.demonstrations[2].actions, fs::path("/data/tasks/log.jsonl"));
  EXPECT_EQ(t.demonstrations[3].videos, std::vector<fs::path>{"/data/tasks/clip.mov"});
  // One text may stand alone; everything is optional.
  EXPECT_EQ(parse_task_input(R"({"text": "only this"})", kFile).texts.size(), 1u);
  EXPECT_TRUE(parse_task_input("{}", kFile).demonstrations.empty());
}

TEST(TaskInput, EveryBadShapeNamesItsEntry) {
  EXPECT_EQ(refused_entry(""), "(file)");
  EXPECT_EQ(refused_entry("{\"instruction\": "), "(file)");
  EXPECT_EQ(refused_entry("[]"), "(file)");
  EXPECT_EQ(refused_entry("null"), "(file)");
  EXPECT_EQ(refused_entry(R"({"instrucion": "typo"})"), "instrucion");
  EXPECT_EQ(refused_entry(R"({"schema_version": 2})"), "schema_version");
  EXPECT_EQ(refused_entry(R"({"schema_version": "1"})"), "schema_version");
  EXPECT_EQ(refused_entry(R"({"instruction": null})"), "instruction");
  EXPECT_EQ(refused_entry(R"({"instruction": "  "})"), "instruction");
  EXPECT_EQ(refused_entry(R"({"text": [1]})"), "text[0]");
  EXPECT_EQ(refused_entry(R"({"text": {"a": 1}})"), "text");
  EXPECT_EQ(refused_entry(R"({"goal_images": "goal.png"})"), "goal_images");
  EXPECT_EQ(refused_entry(R"({"goal_images": ["a.png", 3]})"), "goal_images[1]");
  EXPECT_EQ(refused_entry(R"({"goal_images": [{"caption": "x"}]})"), "goal_images[0].path");
  EXPECT_EQ(refused_entry(R"({"goal_images": [{"path": "a.png", "size": 3}]})"),
            "goal_images[0].size");
  EXPECT_EQ(refused_entry(R"({"goal_images": [""]})"), "goal_images[0]");
  EXPECT_EQ(refused_entry(R"({"demonstrations": [{"path": "a"}, {"path": null}]})"),
            "demonstrations[1].path");
  EXPECT_EQ(refused_entry(R"({"demonstrations": [{"mode": "video"}]})"), "demonstrations[0]");
  EXPECT_EQ(refused_entry(R"({"demonstrations": [{"path": "a", "video": "b.mp4"}]})"),
            "demonstrations[0]");
  EXPECT_EQ(refused_entry(R"({"demonstrations": [{"path": "a", "mode": "audio"}]})"),
            "demonstrations[0].mode");
  EXPECT_EQ(refused_entry(R"({"demonstrations": [{"path": "a", "actions": "l.csv"}]})"),
            "demonstrations[0].actions");
  EXPECT_EQ(refused_entry(R"({"demonstrations": [{"video": []}]})"), "demonstrations[0].video");
  EXPECT_EQ(refused_entry(R"({"demonstrations": [{"video": ["a.mp4", 7]}]})"),
            "demonstrations[0].video[1]");
  EXPECT_EQ(refused_entry(R"({"demonstrations": [3]})"), "demonstrations[0]");
  EXPECT_EQ(refused_entry("{\"demonstrations\": [{\"path\": \"a\\u0000b\"}]}"),
            "demonstrations[0].path");
  std::string many = R"({"goal_images": [)";
  for (int i = 0; i < 9; ++i) many += std::string(i ? "," : "") + "\"g.png\"";
  EXPECT_EQ(refused_entry(many + "]}"), "goal_images");
  EXPECT_EQ(refused_entry(R"({"text": [")" + std::string(kMaxTaskInputTextBytes + 1, 'x') + "\"]}"),
            "text[0]");
  EXPECT_EQ(refused_entry(R"({"instruction": "ok"})"), "(accepted)");
}

TEST(TaskInput, ReadingChecksTheSizeAndThatEveryNamedFileExists) {
  const auto dir = test::fresh_temp_dir("task_input");
  fs::create_directories(dir / "demo");
  std::ofstream(dir / "goal.png") << "not checked here";
  const auto file = dir / "task.json";
  std::ofstream(file) << R"({"goal_images": ["goal.png"], "demonstrations": [{"path": "demo"}]})";
  const auto t = read_task_input(file);
  EXPECT_EQ(t.goal_images[0].path, (dir / "goal.png").lexically_normal());
  EXPECT_EQ(t.file, file);

  const auto entry_of = [&](const std::string& text) {
    std::ofstream(file, std::ios::trunc) << text;
    try {
      read_task_input(file);
    } catch (const TaskInputError& e) {
      return e.entry().empty() ? "(file)" : e.entry();
    }
    return std::string("(accepted)");
  };
  EXPECT_EQ(entry_of(R"({"demonstrations": [{"path": "demo"}, {"path": "gone"}]})"),
            "demonstrations[1].path");
  EXPECT_EQ(entry_of(R"({"goal_images": ["demo"]})"), "goal_images[0].path");
  EXPECT_EQ(entry_of(R"({"demonstrations": [{"video": ["goal.png", "none.mp4"]}]})"),
            "demonstrations[0].video[1]");
  EXPECT_EQ(entry_of(R"({"demonstrations": [{"video": "goal.png", "actions": "x.jsonl"}]})"),
            "demonstrations[0].actions");
  EXPECT_EQ(entry_of("{\"text\": \"" + std::string(kMaxTaskInputBytes, 'x') + "\"}"), "(file)");
  EXPECT_THROW(read_task_input(dir / "missing.json"), TaskInputError);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace gptpolicy::context
