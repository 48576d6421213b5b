#include "gptpolicy/record/run_recorder.hpp"

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>

#include <gtest/gtest.h>

#include "gptpolicy/perception/image.hpp"

#include "support/temp_dir.hpp"

namespace gptpolicy::record {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

fs::path fresh(const std::string& name) { return test::fresh_temp_dir("rec_" + name); }

json read_json(const fs::path& p) {
  std::ifstream in(p);
  return json::parse(in);
}

// The written file as ffprobe sees it (decoding every frame), independent of the recorder.
struct Probe {
  std::string codec, pix_fmt;
  int frames = -1;
  double duration_s = -1;
};

Probe ffprobe(const fs::path& file) {
  const std::string cmd =
      "ffprobe -v error -count_frames -select_streams v:0 -show_entries "
      "stream=codec_name,pix_fmt,nb_read_frames:format=duration -of json '" +
      file.string() + "' 2>/dev/null";
  std::FILE* p = ::popen(cmd.c_str(), "r");
  std::string out;
  char buf[4096];
  for (size_t n; p && (n = std::fread(buf, 1, sizeof buf, p)) > 0;) out.append(buf, n);
  if (p) ::pclose(p);
  const json j = json::parse(out, nullptr, false);
  Probe r;
  if (j.is_discarded() || !j.contains("streams") || j["streams"].empty()) return r;
  const json& s = j["streams"][0];
  r.codec = s.value("codec_name", "");
  r.pix_fmt = s.value("pix_fmt", "");
  r.frames = std::stoi(s.value("nb_read_frames", "-1"));
  r.duration_s = std::stod(j["format"].value("duration", "-1"));
  return r;
}

// The index (moov) before the media (mdat): a browser can start playing before the end arrives.
bool index_first(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  const std::string b((std::istreambuf_iterator<char>(in)), {});
  const auto moov = b.find("moov"), mdat = b.find("mdat");
  return moov != std::string::npos && mdat != std::string::npos && moov < mdat;
}

std::vector<std::uint8_t> frame_jpeg(int i, int width = 64, int height = 48) {
  perception::Image im;
  im.width = width;
  im.height = height;
  im.rgb.resize(static_cast<size_t>(width) * height * 3);
  for (size_t k = 0; k < im.rgb.size(); ++k) im.rgb[k] = static_cast<std::uint8_t>(k * 7 + i * 40);
  return perception::encode_jpeg(im);
}

size_t parts(const fs::path& dir, const std::string& camera) {
  const auto d = dir / "video" / ".parts" / camera;
  if (!fs::exists(d)) return 0;
  return static_cast<size_t>(std::distance(fs::directory_iterator(d), fs::directory_iterator()));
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
  ASSERT_TRUE(fs::exists(dir / "video" / "top.mp4"));
  const Probe p = ffprobe(dir / "video" / "top.mp4");
  EXPECT_EQ(p.codec, "h264");
  EXPECT_EQ(p.frames, 5);
  EXPECT_NEAR(p.duration_s, 0.5, 1e-3);
  EXPECT_FALSE(fs::exists(dir / "video" / ".parts" / "top"));
  EXPECT_TRUE(fs::exists(dir / "viewer.html"));
  fs::remove_all(dir);
}

TEST(RunRecorder, FinishWritesH264ThatBrowsersPlay) {
  const auto dir = fresh("h264");
  {
    RunRecorder rec(dir, {{"video_fps", 5.0}}, {});
    for (int i = 0; i < 10; ++i) rec.video_frame("top", frame_jpeg(i));
    for (int i = 0; i < 4; ++i) rec.video_frame("left_wrist", frame_jpeg(i, 33, 21));  // odd sides
    rec.finish({{"outcome", "failure"}}, 5.0);
  }
  const Probe top = ffprobe(dir / "video" / "top.mp4");
  EXPECT_EQ(top.codec, "h264");
  EXPECT_EQ(top.pix_fmt, "yuv420p");
  EXPECT_EQ(top.frames, 10);
  EXPECT_NEAR(top.duration_s, 10 / 5.0, 1e-3);
  EXPECT_TRUE(index_first(dir / "video" / "top.mp4"));
  const Probe wrist = ffprobe(dir / "video" / "left_wrist.mp4");
  EXPECT_EQ(wrist.codec, "h264");
  EXPECT_EQ(wrist.frames, 4);
  EXPECT_NEAR(wrist.duration_s, 4 / 5.0, 1e-3);
  EXPECT_FALSE(fs::exists(dir / "video" / ".parts"));
  const json status = read_json(dir / "status.json");
  ASSERT_TRUE(status.contains("videos"));
  ASSERT_EQ(status["videos"].size(), 2u);
  for (const auto& v : status["videos"]) EXPECT_EQ(v["ok"], true) << v.dump();
  fs::remove_all(dir);
}

TEST(RunRecorder, RecoverEncodesAtTheRunsOwnFrameRate) {
  const auto dir = fresh("fps");
  {
    RunRecorder rec(dir, {{"video_fps", 4.0}}, {});
    for (int i = 0; i < 8; ++i) rec.video_frame("top", frame_jpeg(i));
  }
  const json status = recover(dir);
  EXPECT_EQ(status["state"], "crashed");
  const Probe p = ffprobe(dir / "video" / "top.mp4");
  EXPECT_EQ(p.codec, "h264");
  EXPECT_EQ(p.frames, 8);
  EXPECT_NEAR(p.duration_s, 8 / 4.0, 1e-3);  // not 8 / 10
  fs::remove_all(dir);
}

TEST(RunRecorder, RecoverSkipsAPartCutShortByTheCrash) {
  const auto dir = fresh("cut");
  {
    RunRecorder rec(dir, {{"video_fps", 10.0}}, {});
    for (int i = 0; i < 6; ++i) rec.video_frame("top", frame_jpeg(i));
    auto cut = frame_jpeg(6);
    cut.resize(cut.size() / 2);
    rec.video_frame("top", cut);
  }
  recover(dir);
  const Probe p = ffprobe(dir / "video" / "top.mp4");
  EXPECT_EQ(p.codec, "h264");
  EXPECT_EQ(p.frames, 6);
  fs::remove_all(dir);
}

TEST(RunRecorder, RecoverKeepsThePartsWhenTheVideoCannotBeWritten) {
  const auto dir = fresh("unwritable");
  {
    RunRecorder rec(dir, {{"video_fps", 10.0}}, {});
    for (int i = 0; i < 5; ++i) rec.video_frame("top", frame_jpeg(i));
  }
  // Something is in the way of video/top.mp4: the encoded file cannot take its place.
  fs::create_directories(dir / "video" / "top.mp4");
  std::ofstream(dir / "video" / "top.mp4" / "keep") << "x";
  json status;
  ASSERT_NO_THROW(status = recover(dir));
  EXPECT_EQ(parts(dir, "top"), 5u);
  ASSERT_TRUE(status.contains("video_errors"));
  ASSERT_EQ(status["video_errors"].size(), 1u);
  EXPECT_EQ(status["video_errors"][0]["camera"], "top");
  EXPECT_FALSE(status["video_errors"][0]["error"].get<std::string>().empty());
  EXPECT_EQ(read_json(dir / "status.json")["video_errors"].size(), 1u);
  fs::remove_all(dir);
}

TEST(RunRecorder, RecoverKeepsThePartsWhenTheWrittenVideoFailsItsCheck) {
  const auto dir = fresh("corrupt");
  {
    RunRecorder rec(dir, {{"video_fps", 10.0}}, {});
    for (int i = 0; i < 5; ++i) rec.video_frame("top", frame_jpeg(i));
  }
  // A real ffmpeg whose output is then cut short, as on a full disk.
  const auto bin = fresh("bin");
  fs::create_directories(bin);
  std::ofstream(bin / "ffmpeg") << R"(#!/bin/sh
/usr/bin/ffmpeg "$@"; rc=$?
for last; do :; done
truncate -s 600 "$last"
exit $rc
)";
  fs::permissions(bin / "ffmpeg", fs::perms::owner_all);
  const std::string path = std::getenv("PATH");
  ::setenv("PATH", (bin.string() + ":" + path).c_str(), 1);
  json status;
  ASSERT_NO_THROW(status = recover(dir));
  ::setenv("PATH", path.c_str(), 1);
  EXPECT_EQ(parts(dir, "top"), 5u);
  EXPECT_FALSE(fs::exists(dir / "video" / "top.mp4"));
  ASSERT_TRUE(status.contains("video_errors"));
  ASSERT_EQ(status["video_errors"].size(), 1u);
  // Once the encoder works again, a second recover finishes the job from the kept parts.
  recover(dir);
  EXPECT_EQ(ffprobe(dir / "video" / "top.mp4").frames, 5);
  EXPECT_EQ(parts(dir, "top"), 0u);
  EXPECT_TRUE(read_json(dir / "status.json")["video_errors"].empty());
  fs::remove_all(dir);
  fs::remove_all(bin);
}

TEST(RunRecorder, RecoverWithoutARecordedFrameRateKeepsTheParts) {
  const auto dir = fresh("nofps");
  {
    RunRecorder rec(dir, {{"video_fps", "fast"}}, {});
    for (int i = 0; i < 3; ++i) rec.video_frame("top", frame_jpeg(i));
  }
  const json status = recover(dir);
  EXPECT_EQ(parts(dir, "top"), 3u);
  ASSERT_TRUE(status.contains("video_errors"));
  EXPECT_EQ(status["video_errors"].size(), 1u);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace gptpolicy::record
