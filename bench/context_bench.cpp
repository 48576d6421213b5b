// Request sizes of issue 10: for a 90-decision episode through the real EpisodeRunner and
// simulator, with each context (none, goal image, human video 8 images, robot video 13 top
// images, three-view robot video 42 images), the images, bytes and estimated input tokens of
// requests 1, 30 and 90 under `full` (capped at 100 images) and the default history policy;
// then the host time of applying the default policy to a long episode (Google Benchmark).
//
// Estimated input tokens: (request body bytes - base64 image payload bytes) / 4 for the text
// (JSON keys and escaping included, so it errs high) plus each API's published image estimate
// (providers::estimate_image_tokens). Demonstration blocks are synthetic but shaped and sized
// like F2: simulator frames (640 x 480; human video frames 1280 x 720) with their records.
#include <benchmark/benchmark.h>

#include <climits>
#include <cstdlib>
#include <cstdio>
#include <functional>
#include <map>

#include "gptpolicy/agent/episode.hpp"
#include "gptpolicy/context/action_log.hpp"
#include "gptpolicy/context/demo_blocks.hpp"
#include "gptpolicy/context/goal_image.hpp"
#include "gptpolicy/context/history.hpp"
#include "gptpolicy/context/reference_budget.hpp"
#include "gptpolicy/providers/model_api.hpp"
#include "gptpolicy/providers/usage.hpp"
#include "gptpolicy/sim/task.hpp"

namespace {

using namespace gptpolicy;
using nlohmann::json;

constexpr int kDecisions = 90;
const std::vector<int> kMeasured = {1, 30, 90};
const std::vector<std::string> kApis = {"anthropic", "openai-responses"};
constexpr int kTarget = 25000;

struct QuietObserver : agent::EpisodeObserver {
  void event(json) override {}
  void frame(int, const std::string&, const std::vector<std::uint8_t>&,
             agent::FrameSource) override {}
  void progress(const json&) override {}
  void usage(const json&) override {}
};

// The right arm's measured pose in the newest observation envelope, if it can be read.
std::optional<std::vector<double>> right_pose(const context::Conversation& c) {
  for (auto t = c.turns.rbegin(); t != c.turns.rend(); ++t)
    for (const auto& b : t->blocks) {
      if (b.kind != context::Block::Kind::text || b.text.empty() || b.text[0] != '{') continue;
      const auto j = json::parse(b.text, nullptr, false);
      const json* p = &j;
      for (const char* key : {"state", "right", "tcp_pose_xyzquat"}) {
        if (!p->is_object() || !p->contains(key)) return std::nullopt;
        p = &(*p)[key];
      }
      if (!p->is_array() || p->size() != 7) return std::nullopt;
      std::vector<double> v;
      for (const auto& x : *p) v.push_back(x.is_number() ? x.get<double>() : 0.0);
      return v;
    }
  return std::nullopt;
}

// 90 valid decisions that move the right TCP by a centimetre at most or only query: a
// move_to up or down, a check_path beside it, an open set_gripper, a locate_point.
class SmallDecisions : public providers::Provider {
 public:
  explicit SmallDecisions(std::function<void(int, const context::Conversation&)> measure)
      : measure_(std::move(measure)) {}
  std::string name() const override { return "bench-small-decisions"; }
  Expected<providers::Reply, providers::ProviderError> decide(
      const context::Conversation& c) override {
    const int n = ++requests_;
    measure_(n, c);
    std::vector<double> pose = right_pose(c).value_or(std::vector<double>{0.3, 0, 0.2, 1, 0, 0, 0});
    providers::Reply r;
    r.call_id = "call_" + std::to_string(n);
    r.tool_calls = 1;
    switch (n % 4) {
      case 1:
        pose[2] += (n / 4) % 2 ? -0.01 : 0.01;
        r.tool_name = "move_to";
        r.tool_arguments = {{"target", {{"left", nullptr}, {"right", {{"pose_xyzquat", pose}}}}},
                            {"note",
                             "Right gripper clear of the blocks; adjust height by 1 cm "
                             "before the approach, holding the acknowledged quaternion."}};
        break;
      case 2:
        pose[1] += 0.02;
        r.tool_name = "check_path";
        r.tool_arguments = {
            {"poses", json::array({{{"left", nullptr}, {"right", {{"pose_xyzquat", pose}}}}})},
            {"note", "Test a shifted approach beside the red block before moving."}};
        break;
      case 3:
        r.tool_name = "set_gripper";
        r.tool_arguments = {{"positions", {{"left", nullptr}, {"right", 1.0}}},
                            {"note", "Keep the right gripper fully open for the approach."}};
        break;
      default:
        r.tool_name = "locate_point";
        r.tool_arguments = {{"camera", "top"},
                            {"pixel_xy", {320, 240}},
                            {"note", "Ray through the red block's centre in the top view."}};
    }
    r.text = json{{"name", *r.tool_name}, {"arguments", r.tool_arguments}}.dump();
    return r;
  }

 private:
  std::function<void(int, const context::Conversation&)> measure_;
  int requests_ = 0;
};

perception::Image upscale2(const perception::Image& in, int crop_h) {
  perception::Image out;
  out.width = in.width * 2;
  out.height = crop_h * 2;
  out.rgb.resize(static_cast<size_t>(out.width) * out.height * 3);
  for (int y = 0; y < out.height; ++y)
    for (int x = 0; x < out.width; ++x)
      for (int ch = 0; ch < 3; ++ch)
        out.rgb[(static_cast<size_t>(y) * out.width + x) * 3 + ch] =
            in.rgb[(static_cast<size_t>(y / 2) * in.width + x / 2) * 3 + ch];
  return out;
}

context::Block demo_image(const perception::Image& im, const std::string& label,
                          const std::string& camera) {
  return context::Block::make_image(perception::encode_jpeg(im, 85), label, "demonstration", camera,
                                    true, im.width, im.height);
}

std::string record(int k, const json& image_ids) {
  return json{{"t_s", 1.5 * k + 0.25},
              {"stage", "stage " + std::to_string(k)},
              {"observation",
               "The right gripper is above the red block with both jaws open; the "
               "left arm holds clear of the workspace."},
              {"result", "The gripper is aligned with the block's long axis before descending."},
              {"image_ids", image_ids}}
      .dump(2);
}

const char* const kRobotHeader =
    "HISTORICAL DEMONSTRATION.\nA previous episode of a YAM bimanual robot arranging blocks, "
    "recorded from the top camera. Poses are in each arm's base frame (+x forward, +y left, +z "
    "up), the TCP is the calibrated grasp reference, quaternions are xyzw. Images and records "
    "describe that episode, not the current scene or pending commands.";

// Pinned reference blocks of the given context, built from the simulator's current frames.
std::vector<context::Block> references(const std::string& context, sim::SimRobot& robot,
                                       const sim::Task& task,
                                       const context::HistoryPolicy& policy = {}) {
  std::map<std::string, perception::Image> frames;
  for (auto& f : robot.capture()) frames[f.camera] = f.image;
  std::vector<context::Block> refs;
  const auto text = [&](std::string t) {
    refs.push_back(context::Block::make_text(std::move(t), true));
  };
  if (context == "goal_image")
    return context::goal_image_reference(task.render_goal(robot.profile(), 0));
  if (context.rfind("demo:", 0) == 0) {
    // As the episode set-up shows it to this policy (action rows thinned to its budget).
    auto demo = context::load_demonstration(std::getenv("GPTPOLICY_BENCH_DEMO"));
    const auto mode = context::demo_mode_from_string(context.substr(5));
    if (mode == context::DemoMode::video_action) {
      const int before = context::estimate_action_row_tokens(demo);
      const double period = context::fit_action_samples_for(policy, demo);
      if (period > 0)
        std::fprintf(stderr, "%s, %s: action rows sampled every %g s: %d -> %d est. tokens\n",
                     context.c_str(), context::to_string(policy).c_str(), period, before,
                     context::estimate_action_row_tokens(demo));
    }
    return context::robot_demo_blocks(demo, mode);
  }
  if (context == "human_video_8") {
    const auto big = upscale2(frames.at("top"), 360);
    for (int k = 0; k < 8; ++k) {
      char t[64];
      std::snprintf(t, sizeof t, "Historical human demonstration, t=%.1fs", 1.2 * k);
      text(t);
      refs.push_back(demo_image(big, "image_" + std::to_string(k + 1), "top"));
    }
    text("End historical demonstration.\nUse the live scene for the current task.");
  } else if (context == "robot_video_13") {
    text(kRobotHeader);
    for (int k = 0; k < 13; ++k) {
      const std::string id = "image_" + std::to_string(k + 1);
      text(record(k, {{"top", id}}));
      refs.push_back(demo_image(frames.at("top"), id, "top"));
    }
    text("END HISTORICAL DEMONSTRATION.");
  } else if (context == "three_view_42") {
    text(kRobotHeader);
    int n = 0;
    for (int k = 0; k < 14; ++k) {
      json ids = json::object();
      for (const char* cam : {"top", "left_wrist", "right_wrist"})
        ids[cam] = "image_" + std::to_string(++n);
      text(record(k, ids));
      for (const char* cam : {"top", "left_wrist", "right_wrist"})
        refs.push_back(demo_image(frames.at(cam), ids[cam].get<std::string>(), cam));
    }
    text("END HISTORICAL DEMONSTRATION.");
  }
  return refs;
}

struct Figures {
  int images = 0;
  std::size_t bytes = 0;
  int tokens = 0;
};

Figures measure(const providers::ModelApiProvider& api, const context::Conversation& c) {
  Figures f;
  const std::string body = api.build_body(c).dump(-1, ' ', false, json::error_handler_t::replace);
  f.bytes = body.size();
  std::size_t payload = 0;
  int image_tokens = 0;
  for (const auto& t : c.turns)
    for (const auto& b : t.blocks)
      if (b.kind == context::Block::Kind::image) {
        ++f.images;
        payload += providers::jpeg_base64(b).size();
        const auto detail = providers::image_detail_for(api.options().image_detail, b);
        image_tokens +=
            providers::estimate_image_tokens(api.options().api, b.width, b.height, detail);
      }
  f.tokens = static_cast<int>((f.bytes - payload) / 4) + image_tokens;
  return f;
}

// The references are the first turn when there are any (all its blocks pinned).
bool no_reference_turn(const context::Conversation& c) {
  if (c.turns.empty() || c.turns[0].blocks.empty()) return true;
  for (const auto& b : c.turns[0].blocks)
    if (!b.pinned) return true;
  return false;
}

// The 90-step conversation of the last episode run (for the timing below).
context::Conversation g_long;

void print_table() {
  std::map<std::string, std::unique_ptr<providers::ModelApiProvider>> apis;
  for (const auto& a : kApis) {
    providers::ModelApiOptions o;
    o.api = a;
    o.model = "bench";
    o.api_key = "unused";
    apis[a] = providers::make_model_provider(o);
  }
  context::HistoryPolicy everything;
  everything.max_images = INT_MAX;  // the provider sees the whole episode and applies each policy
  const std::vector<std::pair<std::string, context::HistoryPolicy>> policies = {
      {"full", context::parse_history_policy("full")},
      {context::to_string(context::default_history_policy()), context::default_history_policy()}};
  std::printf(
      "| context | policy | request | images | bytes (anthropic) | est. tokens anthropic | "
      "est. tokens openai-responses |\n|---|---|---|---|---|---|---|\n");
  std::map<std::string, int> steady_worst;
  std::vector<std::string> contexts = {"none", "goal_image", "human_video_8", "robot_video_13",
                                       "three_view_42"};
  // A real prepared demonstration (e.g. from `gptpolicy demo record`), through the real blocks.
  if (std::getenv("GPTPOLICY_BENCH_DEMO")) {
    contexts.push_back("demo:video");
    contexts.push_back("demo:video+action");
  }
  for (const std::string& context : contexts) {
    auto task = sim::make_task("arrange_t_shape");
    sim::SimRobot robot(robot::load_robot_profile("yam"), task->objects_xml(), {});
    task->reset(robot, 0);
    std::map<std::pair<std::string, int>, std::map<std::string, Figures>> rows;
    std::map<std::string, std::vector<context::Block>> demo_refs;  // per policy
    if (context.rfind("demo:", 0) == 0)
      for (const auto& [name, policy] : policies)
        demo_refs[name] = references(context, robot, *task, policy);
    SmallDecisions provider([&](int n, const context::Conversation& c) {
      if (n == kDecisions) g_long = c;
      if (std::find(kMeasured.begin(), kMeasured.end(), n) == kMeasured.end()) return;
      for (const auto& [name, policy] : policies) {
        // The runner fits the references to the policy once, before the first request.
        auto fitted = c;
        if (demo_refs.count(name)) fitted.turns[0].blocks = demo_refs[name];
        if (!no_reference_turn(fitted))
          context::fit_references_for(policy, fitted.turns[0].blocks);
        const auto sent = context::apply_history(fitted, policy);
        for (const auto& a : kApis) rows[{name, n}][a] = measure(*apis[a], sent);
      }
    });
    QuietObserver quiet;
    agent::EpisodeOptions eo;
    eo.instruction = task->instruction();
    eo.max_decisions = kDecisions;
    eo.history = everything;
    eo.references = references(context, robot, *task);
    const auto result = agent::EpisodeRunner(robot, provider, quiet, eo).run();
    if (result.decisions != kDecisions)
      std::fprintf(stderr, "%s: %d decisions (%s)\n", context.c_str(), result.decisions,
                   result.message.c_str());
    for (const auto& [name, policy] : policies)
      for (const int n : kMeasured) {
        const auto& f = rows[{name, n}];
        std::printf("| %s | %s | %d | %d | %zu | %d | %d |\n", context.c_str(), name.c_str(), n,
                    f.at("anthropic").images, f.at("anthropic").bytes, f.at("anthropic").tokens,
                    f.at("openai-responses").tokens);
        if (n >= 30 && policy.kind != context::HistoryPolicy::Kind::full)
          for (const auto& a : kApis)
            steady_worst[context] = std::max(steady_worst[context], f.at(a).tokens);
      }
  }
  std::printf("\nSteady state (requests 30 and 90) with the default policy, target %d:\n", kTarget);
  for (const auto& [context, worst] : steady_worst)
    std::printf("  %s: at most %d estimated input tokens: %s\n", context.c_str(), worst,
                worst <= kTarget ? "meets the target" : "EXCEEDS the target");
  std::fflush(stdout);
}

// Host time of the default policy on the 90-step three-view conversation, per decision.
void BM_DefaultPolicyOnALongEpisode(benchmark::State& state) {
  const auto policy = context::default_history_policy();
  for (auto _ : state) benchmark::DoNotOptimize(context::apply_history(g_long, policy));
}
BENCHMARK(BM_DefaultPolicyOnALongEpisode)->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  print_table();
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
