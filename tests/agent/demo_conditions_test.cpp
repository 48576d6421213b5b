// The demonstration conditions (human_video, robot_video, robot_video_action) through a loopback
// OpenAI Chat Completions server, with a demonstration saved in the test: the demonstration's
// blocks come pinned before the first observation, with one image per keyframe and view; and
// every demonstration that does not fit its condition is refused naming the option and field.
#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>
#include <sstream>

#include "gptpolicy/agent/episode_setup.hpp"
#include "gptpolicy/perception/image.hpp"
#include "support/fake_api_server.hpp"
#include "support/request_parts.hpp"
#include "support/temp_dir.hpp"

namespace gptpolicy::agent {
namespace {

using nlohmann::json;
using testing::FakeApiServer;
namespace fs = std::filesystem;

struct NoRecord : EpisodeObserver {
  void event(json) override {}
  void frame(int, const std::string&, const std::vector<std::uint8_t>&, FrameSource) override {}
  void progress(const json&) override {}
  void usage(const json&) override {}
};

std::vector<std::string> flatten(const json& request) {
  std::vector<std::string> out;
  for (const auto& m : request["messages"]) {
    if (m.value("role", "") != "user" || !m["content"].is_array()) continue;
    for (const auto& part : m["content"])
      out.push_back(part.value("type", "") == "image_url" ? "<image>" : part.value("text", ""));
  }
  return out;
}

using test::count_with;
using test::f1_of;
using test::first_with;

// A demonstration of three keyframes written with save_demonstration: source human or robot,
// views top (+ left_wrist for robots), and state and actions when asked.
fs::path make_demo(const fs::path& dir, const std::string& source, bool actions,
                   double spacing_s = 1.5, int samples_per_segment = 1) {
  fs::create_directories(dir / "images");
  context::Demonstration d;
  d.title = "T shape, " + source;
  d.source = source;
  d.demonstrator = source == "human" ? "a person" : "teleoperator";
  d.coverage = "whole task";
  d.summary = "places the red block first";
  d.outcome = "success";
  d.coordinate_frame = "per-arm base frames, TCP at the fingertip centre, quaternion xyzw";
  d.source_robot = source == "human" ? "" : "yam";
  d.cameras = source == "human" ? std::vector<std::string>{"top"}
                                : std::vector<std::string>{"top", "left_wrist"};
  for (int k = 0; k < 3; ++k) {
    context::Keyframe kf;
    kf.t_s = spacing_s * k;
    kf.stage = "stage " + std::to_string(k);
    kf.observation = "keyframe " + std::to_string(k);
    kf.result = "ok";
    for (const auto& cam : d.cameras) {
      perception::Image im;
      im.width = 32, im.height = 24;
      im.rgb.assign(32 * 24 * 3, static_cast<std::uint8_t>(40 * k + (cam == "top" ? 0 : 20)));
      const std::string file = "images/k" + std::to_string(k) + "_" + cam + ".jpg";
      const auto jpeg = perception::encode_jpeg(im);
      std::ofstream(dir / file, std::ios::binary)
          .write(reinterpret_cast<const char*>(jpeg.data()), static_cast<long>(jpeg.size()));
      kf.images[cam] = file;
      kf.image_times_s[cam] = kf.t_s;
    }
    if (actions) {
      context::KeyframeState st;
      st.recording_t_s = 10.0 + kf.t_s;
      context::ArmRecord arm;
      arm.eef_measured_xyz_xyzw = std::array<double, 7>{0.3, 0.1 * k, 0.15, 0, 1, 0, 0};
      arm.gripper_measured = 1.0;
      st.arms["left"] = arm;
      kf.state = st;
      if (k < 2) {
        context::ActionSegment seg;
        seg.next_keyframe = k + 1;
        for (int j = 0; j < samples_per_segment; ++j) {  // one a second, the target moving
          context::ActionSample a;
          a.control_sample_index = j;
          a.t_s = kf.t_s + j;
          a.recording_t_s = 10.0 + a.t_s;
          context::ArmRecord cmd;
          cmd.eef_target_xyz_xyzw = std::array<double, 7>{0.3 + 0.001 * j, 0.1 * k, 0.15, 0, 1, 0, 0};
          cmd.gripper_command = 1.0;
          a.arms["left"] = cmd;
          seg.samples.push_back(a);
        }
        seg.samples_before_sampling = samples_per_segment;
        kf.action = seg;
      }
    }
    d.keyframes.push_back(kf);
  }
  context::save_demonstration(d, dir);
  return dir;
}

const char* const kDoneLine = R"({"name": "done", "arguments": {"summary": "s", "hindsight": ""}})";

class DemoConditions : public ::testing::Test {
 protected:
  FakeApiServer server;
  fs::path dir = test::fresh_temp_dir("demo_conditions");
  void SetUp() override { fs::create_directories(dir); }
  void TearDown() override { fs::remove_all(dir); }

  EpisodeConfig config(const std::string& context, const fs::path& demo) const {
    EpisodeConfig c;
    c.policy = "openai-chat";
    c.model = "loopback";
    c.base_url = server.url("/v1");
    c.context = context;
    c.demo = demo.string();
    c.video_fps = 0.0;
    c.max_decisions = 2;
    c.timeout_s = 10;
    c.history = "full";
    c.out = (dir / ("run_" + context)).string();
    return c;
  }

  //! One decision (done); its request's flattened parts.
  std::vector<std::string> first_request(const EpisodeConfig& c) {
    const std::size_t before = server.requests().size();
    server.push_json(testing::chat_call("done", {{"summary", "s"}, {"hindsight", ""}}, "a"));
    EpisodeSetup setup(validate(c), -1, std::cerr);
    NoRecord none;
    const auto r = EpisodeRunner(setup.robot(), setup.provider(), none, setup.options()).run();
    EXPECT_EQ(to_string(r.model_outcome), "done") << r.message;
    const auto refs = setup.protocol_json()["references"];
    EXPECT_EQ(refs["condition"], c.context);
    EXPECT_EQ(refs["demonstrations"][0]["path"], c.demo);
    EXPECT_EQ(refs["image_count"], refs["demonstrations"][0]["images"]);
    last_references = refs;
    const auto req = server.requests();
    EXPECT_EQ(req.size(), before + 1);
    return req.size() == before + 1 ? flatten(req.back().body) : std::vector<std::string>{};
  }
  json last_references;
};

TEST_F(DemoConditions, HumanVideoShowsEachKeyframeBeforeTheLiveObservation) {
  const auto demo = make_demo(dir / "human", "human", false);
  const auto p = first_request(config("human_video", demo));
  const long live = f1_of(p, 0);
  ASSERT_GE(live, 0);
  EXPECT_EQ(count_with(p, "Historical human demonstration, t="), 3);
  EXPECT_EQ(count_with(p, ": demonstration, camera"), 3);
  const long end = first_with(p, "End historical demonstration.", true);
  EXPECT_GT(end, first_with(p, "Historical human demonstration, t="));
  EXPECT_LT(end, live);
  EXPECT_LT(first_with(p, "Use the live scene for the current task."), live);
  EXPECT_EQ(count_with(p, "<image>"), 3 + 3);
  EXPECT_EQ(last_references["demonstrations"][0]["mode"], "human_video");
  EXPECT_EQ(last_references["demonstrations"][0]["images"], 3);
}

TEST_F(DemoConditions, RobotVideoShowsEveryViewAndNoNumericState) {
  const auto demo = make_demo(dir / "robot", "robot", true);
  const auto p = first_request(config("robot_video", demo));
  const long live = f1_of(p, 0);
  const long head = first_with(p, "HISTORICAL DEMONSTRATION.", true);
  const long end = first_with(p, "END HISTORICAL DEMONSTRATION.", true);
  ASSERT_GE(head, 0);
  EXPECT_LT(head, end);
  EXPECT_LT(end, live);
  EXPECT_EQ(count_with(p, ": demonstration, camera"), 6);  // 3 keyframes x 2 views
  EXPECT_EQ(count_with(p, "<image>"), 6 + 3);
  for (long i = 0; i < live; ++i) {
    EXPECT_EQ(p[i].find("left_eef_x_m"), std::string::npos) << p[i];
    EXPECT_EQ(p[i].find("recorded_bimanual_segment"), std::string::npos) << p[i];
  }
  EXPECT_EQ(last_references["demonstrations"][0]["mode"], "video");
}

TEST_F(DemoConditions, RobotVideoActionAddsStateAndActions) {
  const auto demo = make_demo(dir / "robot", "robot", true);
  const auto p = first_request(config("robot_video_action", demo));
  const long live = f1_of(p, 0);
  const long state = first_with(p, "left_eef_x_m");
  const long action = first_with(p, "recorded_bimanual_segment");
  ASSERT_GE(state, 0);
  ASSERT_GE(action, 0);
  EXPECT_LT(state, live);
  EXPECT_LT(action, live);
  EXPECT_EQ(count_with(p, ": demonstration, camera"), 6);
  EXPECT_EQ(last_references["demonstrations"][0]["mode"], "video+action");
}

// The recorded segments of each keyframe record in the request: {sample_period_s, row times}.
std::vector<std::pair<double, std::vector<double>>> segments_in(const std::vector<std::string>& p) {
  std::vector<std::pair<double, std::vector<double>>> out;
  for (const auto& text : p) {
    if (text.find("recorded_bimanual_segment") == std::string::npos) continue;
    const auto record = json::parse(text, nullptr, false);
    if (!record.is_object() || !record.contains("action")) continue;
    const auto& action = record["action"];
    std::vector<double> times;
    for (const auto& row : action["sample_rows"]) times.push_back(row.at(2).get<double>());
    out.emplace_back(action["sample_period_s"].get<double>(), times);
  }
  return out;
}

// A bounded budget too small for the rows at 1 Hz: each segment is shown at a coarser period
// with its endpoints, and the run records the period; "full" shows every row.
TEST_F(DemoConditions, LongRecordedSegmentsAreSampledMoreCoarselyUnderATokenBudget) {
  const auto demo = make_demo(dir / "robot", "robot", true, 60.0, 60);
  auto full = first_request(config("robot_video_action", demo));
  auto segments = segments_in(full);
  ASSERT_EQ(segments.size(), 2u);
  for (const auto& [period, times] : segments) {
    EXPECT_EQ(period, 1.0);
    EXPECT_EQ(times.size(), 60u);
  }
  EXPECT_TRUE(last_references["demonstrations"][0]["action_sample_period_s"].is_null());

  auto c = config("robot_video_action", demo);
  c.history = "bounded 8 4000";
  c.out = (dir / "run_bounded").string();
  segments = segments_in(first_request(c));
  ASSERT_EQ(segments.size(), 2u);
  const double shown = last_references["demonstrations"][0]["action_sample_period_s"].get<double>();
  EXPECT_GE(shown, 2.0);
  for (std::size_t k = 0; k < segments.size(); ++k) {
    const auto& [period, times] = segments[k];
    EXPECT_EQ(period, shown);
    ASSERT_GE(times.size(), 2u);
    EXPECT_LT(times.size(), 60u);
    EXPECT_DOUBLE_EQ(times.front(), 60.0 * k);         // endpoints kept
    EXPECT_DOUBLE_EQ(times.back(), 60.0 * k + 59.0);
    for (std::size_t i = 1; i < times.size(); ++i) EXPECT_LE(times[i] - times[i - 1], period);
  }
}

// Each offline policy with a demonstration condition (the pairs cover every policy and every
// condition; one episode each keeps the test short).
TEST_F(DemoConditions, TheDemonstrationConditionsRunWithEveryOfflinePolicy) {
  const auto human = make_demo(dir / "human", "human", false);
  const auto robot = make_demo(dir / "robot", "robot", true);
  std::ofstream(dir / "replies.txt") << kDoneLine << "\n";
  const std::vector<std::pair<std::string, std::string>> pairs = {
      {"noop", "human_video"},
      {"replay", "robot_video"},
      {"scripted", "robot_video_action"},
      {"human", "robot_video"},
      {"human", "human_video"}};
  for (const auto& [policy, context] : pairs) {
    int fds[2] = {-1, -1};
    ASSERT_EQ(::pipe(fds), 0);
    const std::string line = std::string(kDoneLine) + "\n";
    ASSERT_EQ(::write(fds[1], line.data(), line.size()), static_cast<ssize_t>(line.size()));
    ::close(fds[1]);
    auto c = config(context, context == "human_video" ? human : robot);
    c.policy = policy;
    c.model.clear();
    c.base_url.clear();
    if (policy == "replay") c.replay = (dir / "replies.txt").string();
    c.max_decisions = 1;
    std::ostringstream terminal;
    EpisodeSetup setup(validate(c), fds[0], terminal);
    int demo_images = 0;
    for (const auto& b : setup.options().references)
      demo_images += b.kind == context::Block::Kind::image && b.source == "demonstration";
    EXPECT_EQ(demo_images, context == "human_video" ? 3 : 6) << policy << " " << context;
    NoRecord none;
    const auto r = EpisodeRunner(setup.robot(), setup.provider(), none, setup.options()).run();
    ::close(fds[0]);
    EXPECT_NE(to_string(r.model_outcome), "fault") << policy << " " << context << r.message;
    EXPECT_EQ(r.decisions, 1) << policy << " " << context;
  }
}

// The option and message of a refused configuration.
std::pair<std::string, std::string> refusal(const EpisodeConfig& c) {
  try {
    validate(c);
  } catch (const ConfigError& e) {
    return {e.option(), e.what()};
  }
  return {"(accepted)", ""};
}

TEST_F(DemoConditions, ADemonstrationThatDoesNotFitItsConditionIsRefusedNamingTheField) {
  const auto human = make_demo(dir / "human", "human", false);
  const auto video_only = make_demo(dir / "video_only", "robot", false);
  auto [opt, why] = refusal(config("robot_video", human));
  EXPECT_EQ(opt, "--demo");
  EXPECT_NE(why.find("source"), std::string::npos) << why;
  std::tie(opt, why) = refusal(config("human_video", video_only));
  EXPECT_EQ(opt, "--demo");
  EXPECT_NE(why.find("source"), std::string::npos) << why;
  std::tie(opt, why) = refusal(config("robot_video_action", video_only));
  EXPECT_EQ(opt, "--demo");
  EXPECT_NE(why.find("keyframes"), std::string::npos) << why;
  EXPECT_EQ(refusal(config("robot_video", video_only)).first, "(accepted)");
  // A damaged demo.json: the loader's field reaches the message.
  {
    std::ifstream in(video_only / "demo.json");
    json j = json::parse(in);
    j["keyframes"][1]["t_s"] = -5;
    std::ofstream(video_only / "demo.json", std::ios::trunc) << j.dump();
  }
  std::tie(opt, why) = refusal(config("robot_video", video_only));
  EXPECT_EQ(opt, "--demo");
  EXPECT_NE(why.find("keyframes[1]"), std::string::npos) << why;
  // An input entry whose mode is not the condition's.
  const auto robot = make_demo(dir / "robot", "robot", true);
  std::ofstream(dir / "task.json")
      << json({{"demonstrations", {{{"path", robot.string()}, {"mode", "video"}}}}}).dump();
  auto c = config("robot_video_action", "");
  c.demo.clear();
  c.input = (dir / "task.json").string();
  std::tie(opt, why) = refusal(c);
  EXPECT_EQ(opt, "--input");
  EXPECT_NE(why.find("demonstrations[0].mode"), std::string::npos) << why;
  EXPECT_FALSE(fs::exists(c.out));
}

}  // namespace
}  // namespace gptpolicy::agent
