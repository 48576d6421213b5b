// Failed writes of a run directory are reported, never lost silently: /dev/full and the file
// size limit (RLIMIT_FSIZE) make real writes fail. A killed run is recovered as crashed.
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <unistd.h>

#include <csignal>
#include <filesystem>
#include <fstream>

#include "gptpolicy/record/run_recorder.hpp"
#include "support/temp_dir.hpp"
#include "support/file_size_limit.hpp"

namespace gptpolicy::record {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

fs::path fresh(const std::string& name) { return test::fresh_temp_dir("recfail_" + name); }

json read_json(const fs::path& p) {
  std::ifstream in(p);
  return json::parse(in, nullptr, false);
}

using test::FileSizeLimit;

TEST(RunRecorderFailure, AnEventThatCannotBeWrittenThrowsAndLaterEventsAreRefused) {
  const auto dir = fresh("events");
  RunRecorder rec(dir, {{"task", "t"}}, {{"tools", json::array()}});
  rec.event({{"type", "episode_start"}});
  const auto before = fs::file_size(dir / "events.jsonl");
  const std::string big(4096, 'x');
  int written = 0;
  {
    FileSizeLimit limit(before + 3 * 4200);
    try {
      for (; written < 100; ++written) rec.event({{"type", "decision"}, {"raw", big}});
      FAIL() << "100 events of 4 KiB were written under a limit of 12 KiB";
    } catch (const WriteError& e) {
      EXPECT_NE(std::string(e.what()).find("events.jsonl"), std::string::npos) << e.what();
    }
    EXPECT_THROW(rec.event({{"type", "timing"}}), WriteError);
  }
  EXPECT_EQ(written, 3);
  EXPECT_NE(rec.write_error().find("events.jsonl"), std::string::npos);
  // Even with room again, nothing is appended behind the cut line.
  EXPECT_THROW(rec.event({{"type", "timing"}}), WriteError);
  const auto events = read_events(dir);
  ASSERT_EQ(events.size(), 4u);
  EXPECT_EQ(events.back()["type"], "decision");
  // finish() writes the last status, which says what was lost.
  rec.finish({{"model_outcome", "fault"}}, 0.0);
  const auto status = read_json(dir / "status.json");
  EXPECT_EQ(status["state"], "finished");
  EXPECT_EQ(status["record_error"], rec.write_error());
  fs::remove_all(dir);
}

TEST(RunRecorderFailure, AStatusWriteToAFullDiskThrowsAndKeepsThePreviousStatus) {
  const auto dir = fresh("status");
  RunRecorder rec(dir, {{"task", "t"}}, {{"tools", json::array()}});
  rec.status({{"step", 4}});
  // The next status goes through status.json.tmp: make that /dev/full.
  fs::create_symlink("/dev/full", dir / "status.json.tmp");
  try {
    rec.status({{"step", 5}});
    FAIL() << "a status write to /dev/full succeeded";
  } catch (const WriteError& e) {
    EXPECT_NE(std::string(e.what()).find("status.json"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("No space left"), std::string::npos) << e.what();
  }
  EXPECT_EQ(read_json(dir / "status.json")["step"], 4);
  EXPECT_FALSE(rec.write_error().empty());
  // usage.json the same way.
  fs::create_symlink("/dev/full", dir / "usage.json.tmp");
  EXPECT_THROW(rec.usage({{"input_tokens", 3}}), WriteError);
  fs::remove_all(dir);
}

TEST(RunRecorderFailure, AVideoPartWriteToAFullDiskThrowsAndIsRemembered) {
  const auto dir = fresh("video_part");
  RunRecorder rec(dir, {{"task", "t"}}, {{"tools", json::array()}});
  const std::vector<std::uint8_t> jpeg(20000, 0xab);
  rec.video_frame("top", jpeg);  // part 0 makes the folder
  fs::create_symlink("/dev/full", dir / "video" / ".parts" / "top" / "0000001.jpg");
  try {
    rec.video_frame("top", jpeg);
    FAIL() << "a video part write to /dev/full succeeded";
  } catch (const WriteError& e) {
    EXPECT_NE(std::string(e.what()).find("0000001.jpg"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(rec.write_error().empty());
  fs::remove_all(dir);
}

TEST(RunRecorderFailure, TamperedEventsAndInvalidUtf8NeverStopTheRecord) {
  const auto dir = fresh("tampered");
  {
    RunRecorder rec(dir, {{"task", "t"}}, {{"tools", json::array()}});
    rec.event({{"type", "decision"}, {"step", 0}, {"raw", "{}"}});
    // A model's message cut inside a multi-byte character: the status is still written.
    rec.finish({{"outcome", "failure"}, {"error", std::string("caf\xc3")}}, 0.0);
  }
  EXPECT_EQ(read_json(dir / "status.json")["state"], "finished");
  // Lines a crashed or edited run may hold: not objects, wrong types, a result missing.
  std::ofstream(dir / "events.jsonl", std::ios::app)
      << "5\n[]\n{\"type\":5}\n{\"type\":\"decision\",\"step\":\"x\"}\n"
      << "{\"type\":\"decision\",\"step\":1e300}\n{\"type\":\"tool_result\",\"step\":0}\n";
  for (const auto& e : read_events(dir)) EXPECT_TRUE(e.is_object());
  EXPECT_NO_THROW(write_viewer(dir));
  EXPECT_TRUE(fs::exists(dir / "viewer.html"));
  fs::remove_all(dir);
}

TEST(RunRecorderFailure, AFrameWriteToAFullDiskThrows) {
  const auto dir = fresh("frame");
  RunRecorder rec(dir, {{"task", "t"}}, {{"tools", json::array()}});
  fs::create_symlink("/dev/full", dir / "frames" / (frame_prefix(2) + "top.jpg"));
  const std::vector<std::uint8_t> jpeg(20000, 0xab);
  try {
    rec.frame(2, "top", jpeg);
    FAIL() << "a frame write to /dev/full succeeded";
  } catch (const WriteError& e) {
    EXPECT_NE(std::string(e.what()).find("step-00002-top.jpg"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

TEST(RunRecorderFailure, ReviewFramesHaveTheirOwnNames) {
  const auto dir = fresh("review");
  RunRecorder rec(dir, {{"task", "t"}}, {{"tools", json::array()}});
  rec.frame(3, "top", {1, 2, 3});
  rec.frame(3, "top", {4, 5}, FrameKind::review);
  EXPECT_EQ(fs::file_size(dir / "frames" / "step-00003-top.jpg"), 3u);
  EXPECT_EQ(fs::file_size(dir / "frames" / "step-00003-review-top.jpg"), 2u);
  fs::remove_all(dir);
}

TEST(RunRecorderRecover, AKilledRunIsCrashedNotInterrupted) {
  const auto dir = fresh("crash");
  {
    RunRecorder rec(dir, {{"task", "t"}}, {{"tools", json::array()}});
    rec.event({{"type", "episode_start"}});
    rec.status({{"step", 2}});
  }  // no finish(): the process died
  const auto status = recover(dir);
  EXPECT_EQ(status["state"], "crashed");
  EXPECT_EQ(status["model_outcome"], "crashed");
  EXPECT_EQ(read_json(dir / "status.json")["model_outcome"], "crashed");
  fs::remove_all(dir);
}

TEST(RunRecorderRecover, AFinishedInterruptedRunStaysInterrupted) {
  const auto dir = fresh("interrupted");
  {
    RunRecorder rec(dir, {{"task", "t"}}, {{"tools", json::array()}});
    rec.finish({{"model_outcome", "interrupted"}}, 0.0);
  }
  const auto status = recover(dir);
  EXPECT_EQ(status["state"], "finished");
  EXPECT_EQ(status["model_outcome"], "interrupted");
  fs::remove_all(dir);
}

TEST(RunRecorderRecover, AStatusThatIsNotAnObjectIsRecoveredWithoutThrowing) {
  const auto dir = fresh("array");
  { RunRecorder rec(dir, {{"task", "t"}}, {{"tools", json::array()}}); }
  std::ofstream(dir / "status.json") << "[1, 2]";
  EXPECT_NO_THROW(recover(dir));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace gptpolicy::record
