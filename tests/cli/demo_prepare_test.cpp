// `gptpolicy demo prepare` end to end: test videos made with ffmpeg, the heuristic selector
// offline and the model selector against a loopback OpenAI-compatible server.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "gptpolicy/context/demonstration.hpp"
#include "gptpolicy/perception/image.hpp"
#include "support/fake_api_server.hpp"
#include "support/run_binary.hpp"
#include "support/test_video.hpp"

namespace {

using nlohmann::json;
namespace fs = std::filesystem;

// A test video (tests/support/test_video.hpp): frame k shows a bar of length k; with cut_at,
// every frame from that one on is white, a scene change.
fs::path make_video(const fs::path& file, int frames, int width = 160, int height = 120,
                    int cut_at = -1) {
  gptpolicy::test::TestVideo spec;
  spec.frames = frames;
  spec.fps = 10.0;
  spec.width = width;
  spec.height = height;
  if (cut_at >= 0)
    spec.filters.push_back("drawbox=x=0:y=0:w=iw:h=ih:color=white:t=fill:enable='gte(n," +
                           std::to_string(cut_at) + ")'");
  gptpolicy::test::make_test_video(file, spec);
  return file;
}

class DemoPrepare : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("gptpolicy_demo_prepare_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // 4 s at 10 fps, white from t = 2 s: one scene change.
  fs::path cut_video(const std::string& name = "top.mp4") {
    return make_video(dir_ / name, 40, 160, 120, 20);
  }
  gptpolicy::testing::CommandResult prepare(const std::string& args) {
    return gptpolicy::testing::run_binary("demo prepare " + args, "", true);
  }
  // No temporary directory of a preparation is left beside the output.
  void expect_no_leftovers() {
    for (const auto& e : fs::directory_iterator(dir_))
      EXPECT_EQ(e.path().filename().string().find(".prepare-"), std::string::npos) << e.path();
  }
  fs::path dir_;
};

std::vector<double> keyframe_times(const gptpolicy::context::Demonstration& d) {
  std::vector<double> t;
  for (const auto& k : d.keyframes) t.push_back(k.t_s);
  return t;
}

TEST_F(DemoPrepare, HeuristicWritesADemonstrationThatLoads) {
  const auto video = cut_video();
  const auto out = dir_ / "demo";
  const auto r = prepare(video.string() + " --no-cache --instruction 'show the card' --out " +
                         out.string() + "/");  // a trailing separator names the same directory
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("keyframes: "), std::string::npos);
  const auto demo = gptpolicy::context::load_demonstration(out);
  EXPECT_EQ(demo.source, "robot");
  EXPECT_EQ(demo.cameras, std::vector<std::string>{"top"});
  const auto t = keyframe_times(demo);
  ASSERT_GE(t.size(), 4u);
  EXPECT_DOUBLE_EQ(t.front(), 0.0);
  EXPECT_NEAR(t.back(), 3.9, 0.051);  // the last frame of 40 at 10 fps
  // Both sides of the cut at 2 s are kept.
  EXPECT_TRUE(std::any_of(t.begin(), t.end(), [](double x) { return x >= 1.4 && x < 2.0; }));
  EXPECT_TRUE(std::any_of(t.begin(), t.end(), [](double x) { return x >= 2.0 && x <= 2.6; }));
  for (const auto& k : demo.keyframes) {
    ASSERT_EQ(k.images.count("top"), 1u);
    const auto img = gptpolicy::perception::read_image(out / k.images.at("top"));
    EXPECT_EQ(img.width, 160) << "never upscaled";
    EXPECT_EQ(img.height, 120);
  }
  expect_no_leftovers();
}

// A pid that no process has now: a child that has exited and been reaped.
pid_t dead_pid() {
  const pid_t child = ::fork();
  if (child == 0) ::_exit(0);
  int status = 0;
  ::waitpid(child, &status, 0);
  return child;
}

// A preparation killed before it could clean up (Ctrl+C, SIGKILL) leaves its temporary
// directories; the next preparation into the same place removes those of dead processes only.
TEST_F(DemoPrepare, WhatAKilledPreparationLeftIsRemovedByTheNext) {
  const auto out = dir_ / "demo";
  const auto abandoned = dir_ / (".demo.prepare-" + std::to_string(dead_pid()));
  const auto old_images = out / ("images.old-" + std::to_string(dead_pid()));
  const auto running = dir_ / (".demo.prepare-" + std::to_string(::getpid()));  // still alive
  const auto other = dir_ / (".other.prepare-" + std::to_string(dead_pid()));  // not ours
  for (const auto& d : {abandoned, old_images, running, other}) fs::create_directories(d / "images");
  const auto r = prepare(cut_video().string() + " --no-cache --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_FALSE(fs::exists(abandoned));
  EXPECT_FALSE(fs::exists(old_images));
  EXPECT_TRUE(fs::exists(running));
  EXPECT_TRUE(fs::exists(other));
  EXPECT_NO_THROW(gptpolicy::context::load_demonstration(out));
}

TEST_F(DemoPrepare, AHumanDemonstrationHasOneViewAndNoRobotConventions) {
  const auto video = cut_video("pour.mp4");
  const auto out = dir_ / "human";
  const auto r = prepare(video.string() + " --source human --no-cache --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const auto demo = gptpolicy::context::load_demonstration(out);
  EXPECT_EQ(demo.source, "human");
  EXPECT_EQ(demo.title, "pour");
  EXPECT_EQ(demo.cameras, std::vector<std::string>{"pour"});
  EXPECT_TRUE(demo.coordinate_frame.empty());
  EXPECT_FALSE(demo.has_actions());
}

TEST_F(DemoPrepare, KeyframesFitTwelveHundredEightyPixels) {
  const auto video = make_video(dir_ / "wide.mp4", 5, 1600, 900);
  const auto out = dir_ / "demo";
  const auto r = prepare(video.string() + " --no-cache --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const auto demo = gptpolicy::context::load_demonstration(out);
  for (const auto& k : demo.keyframes) {
    const auto img = gptpolicy::perception::read_image(out / k.images.at("wide"));
    EXPECT_EQ(img.width, 1280);
    EXPECT_EQ(img.height, 720);
  }
}

TEST_F(DemoPrepare, ExtraViewsAreNamedAndPaired) {
  const auto top = cut_video();
  const auto wrist = make_video(dir_ / "cam2.mp4", 40);
  const auto out = dir_ / "demo";
  const auto r = prepare(top.string() + " --camera left_wrist=" + wrist.string() +
                         " --no-cache --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const auto demo = gptpolicy::context::load_demonstration(out);
  EXPECT_EQ(demo.cameras, (std::vector<std::string>{"top", "left_wrist"}));
  for (const auto& k : demo.keyframes) {
    ASSERT_EQ(k.images.size(), 2u);
    EXPECT_NEAR(k.image_times_s.at("left_wrist"), k.t_s, 0.1);
  }
}

json chat_text(const std::string& text) {
  return {{"id", "chatcmpl-k"},
          {"object", "chat.completion"},
          {"choices",
           {{{"index", 0},
             {"finish_reason", "stop"},
             {"message", {{"role", "assistant"}, {"content", text}}}}}},
          {"usage", {{"prompt_tokens", 100}, {"completion_tokens", 20}, {"total_tokens", 120}}}};
}

std::string selection(std::vector<int> idx) {
  json kfs = json::array();
  for (int i : idx)
    kfs.push_back({{"index", i},
                   {"stage", "stage " + std::to_string(i)},
                   {"subtask", "show"},
                   {"observation", "the card"},
                   {"roles", {{"left", "idle"}, {"right", "holds the card"}}},
                   {"result", i == 7 ? "card shown" : ""},
                   {"reason", "visible change"}});
  return json{{"summary", "the card is shown"}, {"keyframes", kfs}}.dump();
}

TEST_F(DemoPrepare, ModelSelectorRetriesABadReplyAndCachesItsSelection) {
  const auto video = cut_video();  // 3.9 s: 8 candidates (0..7) in one window
  gptpolicy::testing::FakeApiServer server;
  server.push_json(chat_text(selection({0, 99})));       // P0a: an index never supplied
  server.push_json(chat_text(selection({0, 3, 4, 7})));  // P0a again: valid
  server.push_json(chat_text("```json\n" + selection({0, 4, 7}) + "\n```"));  // P0b
  const auto cache = dir_ / "cache";
  const std::string model = " --selector model --policy openai-chat --model local-vlm --base-url " +
                            server.url("/v1") + " --cache " + cache.string();
  const std::string task = " --instruction 'show the card'";
  auto r = prepare(video.string() + model + task + " --out " + (dir_ / "a").string());
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("unknown_index"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("window 1/1"), std::string::npos) << r.out;
  ASSERT_EQ(server.requests().size(), 3u);
  EXPECT_EQ(server.requests()[0].path, "/v1/chat/completions");
  const auto demo = gptpolicy::context::load_demonstration(dir_ / "a");
  ASSERT_EQ(demo.keyframes.size(), 3u);
  EXPECT_EQ(demo.keyframes[1].stage, "stage 4");
  EXPECT_EQ(demo.keyframes[1].roles.at("right"), "holds the card");
  EXPECT_EQ(demo.summary, "the card is shown");
  EXPECT_EQ(demo.outcome, "card shown");
  // The request showed images and the P0a rules.
  const auto first_request = server.requests()[0];
  const auto& body = first_request.body;
  EXPECT_NE(body.dump().find("image_url"), std::string::npos);
  EXPECT_NE(body.dump().find("chronological"), std::string::npos);

  // The same inputs again: from the cache, no request.
  r = prepare(video.string() + model + task + " --out " + (dir_ / "b").string());
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("cached"), std::string::npos) << r.out;
  EXPECT_EQ(server.requests().size(), 3u);
  EXPECT_EQ(keyframe_times(gptpolicy::context::load_demonstration(dir_ / "b")),
            keyframe_times(demo));

  // Another instruction is another selection.
  server.push_json(chat_text(selection({0, 7})));
  server.push_json(chat_text(selection({0, 7})));
  r = prepare(video.string() + model + " --instruction 'other task' --out " +
              (dir_ / "c").string());
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_EQ(server.requests().size(), 5u);

  // A corrupt entry is ignored with a warning and selected again.
  for (const auto& e : fs::directory_iterator(cache)) std::ofstream(e.path()) << "{broken";
  server.push_json(chat_text(selection({0, 7})));
  server.push_json(chat_text(selection({0, 7})));
  r = prepare(video.string() + model + task + " --out " + (dir_ / "d").string());
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("ignored"), std::string::npos) << r.out;
  EXPECT_EQ(server.requests().size(), 7u);
  expect_no_leftovers();
}

TEST_F(DemoPrepare, ReplacedInvalidRepliesLeaveNoDemoJson) {
  const auto video = cut_video();
  gptpolicy::testing::FakeApiServer server;
  for (int i = 0; i < 3; ++i) server.push_json(chat_text("{\"keyframes\": \"none\"}"));
  const auto out = dir_ / "demo";
  const auto r =
      prepare(video.string() + " --selector model --policy openai-chat --model m " + "--base-url " +
              server.url("/v1") + " --no-cache --retries 2 --out " + out.string());
  EXPECT_EQ(r.exit_code, 1) << r.out;
  EXPECT_NE(r.out.find("selection_failed"), std::string::npos) << r.out;
  EXPECT_EQ(server.requests().size(), 3u);
  EXPECT_FALSE(fs::exists(out / "demo.json"));
  EXPECT_FALSE(fs::exists(out / "images"));
  expect_no_leftovers();
}

TEST_F(DemoPrepare, FlagsAreCheckedBeforeAnythingIsWritten) {
  const auto video = cut_video();
  const auto second = cut_video("second.mp4");
  const auto out = dir_ / "demo";
  const std::vector<std::string> bad = {
      video.string() + " --mode video+action",
      video.string() + " --selector model",
      video.string() + " --policy openai-chat --model m",
      video.string() + " " + second.string() + " --source human",
      video.string() + " --source human --actions " + video.string(),
      video.string() + " --camera top",
      video.string() + " --camera 'bad name=" + second.string() + "'",
      video.string() + " --actions " + (dir_ / "missing.jsonl").string(),
      video.string() + " --stages " + (dir_ / "missing.json").string(),
      (dir_ / "notes.txt").string(),
      video.string() + " --cache " + (dir_ / "c").string() + " --no-cache",
  };
  std::ofstream(dir_ / "notes.txt") << "text";
  for (const auto& args : bad) {
    const auto r = prepare(args + " --out " + out.string());
    EXPECT_NE(r.exit_code, 0) << args;
    EXPECT_NE(r.out.find("demo prepare"), std::string::npos) << args << "\n" << r.out;
    EXPECT_FALSE(fs::exists(out)) << args;
  }
  // An existing demo.json is kept unless --force.
  ASSERT_EQ(prepare(video.string() + " --no-cache --out " + out.string()).exit_code, 0);
  const auto r = prepare(second.string() + " --no-cache --out " + out.string());
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("--force"), std::string::npos);
  EXPECT_EQ(gptpolicy::context::load_demonstration(out).title, "top");
  ASSERT_EQ(prepare(second.string() + " --no-cache --force --out " + out.string()).exit_code, 0);
  EXPECT_EQ(gptpolicy::context::load_demonstration(out).title, "second");
}

TEST_F(DemoPrepare, AnUnreadableVideoIsNamedAndNothingIsWritten) {
  std::ofstream(dir_ / "broken.mp4", std::ios::binary) << std::string(4096, '\x17');
  const auto out = dir_ / "demo";
  const auto r = prepare((dir_ / "broken.mp4").string() + " --no-cache --out " + out.string());
  EXPECT_EQ(r.exit_code, 1) << r.out;
  EXPECT_NE(r.out.find("bad_video"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("broken.mp4"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(out / "demo.json"));
  expect_no_leftovers();
}

TEST_F(DemoPrepare, AnActionLogAddsEventFramesAndAlignsStateInVideoPlusAction) {
  const auto video = make_video(dir_ / "top.mp4", 40);
  {
    // The left gripper closes at t = 2.0 s; measured state every 0.1 s.
    std::ofstream log(dir_ / "actions.jsonl");
    for (int i = 0; i < 40; ++i) {
      const double t = 0.1 * i, g = i < 20 ? 1.0 : 0.0;
      log << json{{"t_s", t},
                  {"left",
                   {{"eef_measured_xyz_xyzw", {0.3, 0.1, 0.2 - 0.01 * i, 0, 0, 0, 1}},
                    {"eef_target_xyz_xyzw", {0.3, 0.1, 0.2 - 0.01 * i, 0, 0, 0, 1}},
                    {"gripper_command", g},
                    {"gripper_measured", g}}}}
                 .dump()
          << "\n";
    }
  }
  const auto out = dir_ / "demo";
  const auto r = prepare(video.string() + " --actions " + (dir_ / "actions.jsonl").string() +
                         " --no-cache --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const auto demo = gptpolicy::context::load_demonstration(out);
  EXPECT_TRUE(demo.has_actions());
  const auto t = keyframe_times(demo);
  EXPECT_TRUE(std::any_of(t.begin(), t.end(), [](double x) { return std::abs(x - 1.7) < 0.06; }))
      << "0.3 s before the gripper closes";
  EXPECT_TRUE(std::any_of(t.begin(), t.end(), [](double x) { return std::abs(x - 2.3) < 0.06; }))
      << "0.3 s after";
  for (const auto& k : demo.keyframes) {
    ASSERT_TRUE(k.state) << k.t_s;
    ASSERT_TRUE(k.state->arms.count("left"));
    const auto g = k.state->arms.at("left").gripper_measured;
    ASSERT_TRUE(g);
    EXPECT_DOUBLE_EQ(*g, k.t_s < 2.0 - 0.05 ? 1.0 : 0.0) << k.t_s;
  }
  // --mode video keeps the event frames but no numeric state.
  const auto plain = prepare(video.string() + " --actions " + (dir_ / "actions.jsonl").string() +
                             " --mode video --no-cache --out " + (dir_ / "video").string());
  ASSERT_EQ(plain.exit_code, 0) << plain.out;
  const auto video_demo = gptpolicy::context::load_demonstration(dir_ / "video");
  EXPECT_FALSE(video_demo.has_actions());
  EXPECT_EQ(keyframe_times(video_demo), t);
}

TEST_F(DemoPrepare, APartlyCorruptVideoUsesTheFramesThatDecodedWithAWarning) {
  const auto whole = make_video(dir_ / "whole.mkv", 60);
  std::string bytes;
  {
    std::ifstream in(whole, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  std::ofstream(dir_ / "cut.mkv", std::ios::binary) << bytes.substr(0, bytes.size() * 6 / 10);
  const auto out = dir_ / "demo";
  const auto r = prepare((dir_ / "cut.mkv").string() + " --no-cache --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("warning: "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("partly decoded"), std::string::npos) << r.out;
  const auto demo = gptpolicy::context::load_demonstration(out);
  EXPECT_LT(demo.keyframes.back().t_s, 5.0);  // the lost end is not there
}

TEST_F(DemoPrepare, AStagesFileAnnotatesHeuristicKeyframes) {
  const auto video = cut_video();
  std::ofstream(dir_ / "stages.json") << R"([{"t_s": 0.0, "tool": "move_to", "note": "approach"},
             {"t_s": 2.0, "tool": "set_gripper", "note": "lift the card"}])";
  const auto out = dir_ / "demo";
  const auto r = prepare(video.string() + " --no-cache --stages " +
                         (dir_ / "stages.json").string() + " --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const auto demo = gptpolicy::context::load_demonstration(out);
  EXPECT_EQ(demo.keyframes.front().stage, "approach");
  EXPECT_EQ(demo.keyframes.back().stage, "lift the card");
  // A stages file of the wrong shape is refused with its entry named.
  std::ofstream(dir_ / "bad.json") << R"([{"t_s": "soon"}])";
  const auto bad = prepare(video.string() + " --no-cache --force --stages " +
                           (dir_ / "bad.json").string() + " --out " + out.string());
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.out.find("[0].t_s"), std::string::npos) << bad.out;
}

}  // namespace
