// `gptpolicy demo prepare`: raw demonstration videos (and an action log) to a prepared
// demonstration directory (docs/keyframes.md); `demo record` lives in demo_record_command.cpp.
#include <chrono>
#include <iostream>
#include <random>
#include <thread>

#include "gptpolicy/agent/episode_setup.hpp"
#include "gptpolicy/cli/commands.hpp"
#include "gptpolicy/context/demo_preparation.hpp"
#include "gptpolicy/context/keyframe_cache.hpp"
#include "gptpolicy/providers/model_api.hpp"
#include "gptpolicy/providers/retry.hpp"

namespace gptpolicy::cli {
namespace {

struct PrepareFlags {
  std::vector<std::string> videos;
  std::vector<std::string> cameras;  //!< NAME=FILE
  std::string actions, mode, selector = "heuristic", instruction, source = "robot", stages, out;
  std::string title, robot, cache, policy, model, base_url, key_file;
  std::string max_tokens_field = "max_completion_tokens";
  double timeout_s = 600.0, log_offset_s = 0.0;
  int max_output_tokens = 8192, retries = 2, max_keyframes = 0;
  bool no_cache = false, force = false;
};

[[noreturn]] void refuse(const std::string& message) {
  std::cerr << "gptpolicy demo prepare: " << message << "\n";
  throw CLI::RuntimeError(2);
}

// A provider as the selector's model callback; retryable API failures are retried with backoff.
context::ModelCall model_call(std::shared_ptr<providers::Provider> provider, int retries) {
  return [provider, retries](const context::Conversation& c) -> Expected<std::string, std::string> {
    std::mt19937 rng(std::random_device{}());
    for (int attempt = 0;; ++attempt) {
      auto r = provider->decide(c);
      if (r) {
        if (!r->text.empty() || r->tool_arguments.is_null()) return r->text;
        return r->tool_arguments.is_string() ? r->tool_arguments.get<std::string>()
                                             : r->tool_arguments.dump();
      }
      const auto& e = r.error();
      if (!e.retryable || attempt >= retries)
        return unexpected(providers::to_string(e.code) + ": " + e.message);
      std::this_thread::sleep_for(std::chrono::duration<double>(
          providers::retry_delay_s({}, attempt, e.retry_after_s, rng)));
    }
  };
}

context::DemoPreparationOptions resolve(const PrepareFlags& f) {
  context::DemoPreparationOptions o;
  for (const auto& v : f.videos) o.views.push_back({std::filesystem::path(v).stem().string(), v});
  for (const auto& spec : f.cameras) {
    const auto eq = spec.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == spec.size())
      refuse("--camera " + spec + ": expected NAME=FILE");
    const std::string name = spec.substr(0, eq), file = spec.substr(eq + 1);
    bool renamed = false;
    for (auto& v : o.views)
      if (v.file == file) v.camera = name, renamed = true;
    if (!renamed) o.views.push_back({name, file});
  }
  if (o.views.empty()) refuse("no video given (VIDEO... or --camera NAME=FILE)");
  if (!f.actions.empty()) o.actions = f.actions;
  try {
    o.mode = f.mode.empty()
                 ? (o.actions ? context::DemoMode::video_action : context::DemoMode::video)
                 : context::demo_mode_from_string(f.mode);
    o.selector = context::selector_kind_from_string(f.selector);
  } catch (const std::exception& e) {
    refuse(e.what());
  }
  o.source = f.source;
  o.instruction = f.instruction;
  o.title = f.title;
  o.source_robot = f.robot;
  o.out = f.out;
  o.overwrite = f.force;
  o.alignment.log_time_at_video_start = f.log_offset_s;
  o.selection.retries = f.retries;
  o.selection.max_keyframes = f.max_keyframes;
  if (f.max_keyframes < 0) refuse("--max-keyframes must be 0 (the limit) or more");
  if (!f.stages.empty()) {
    try {
      o.stages = context::load_stage_notes(f.stages);
    } catch (const std::exception& e) {
      refuse(e.what());
    }
  }
  if (!f.no_cache) {
    o.cache_dir =
        f.cache.empty() ? context::default_keyframe_cache_dir() : std::filesystem::path(f.cache);
  } else if (!f.cache.empty()) {
    refuse("--cache and --no-cache together");
  }
  if (o.selector == context::SelectorKind::model) {
    if (f.policy.empty())
      refuse("--selector model needs --policy (openai-responses, openai-chat, anthropic)");
    agent::EpisodeConfig c;
    c.policy = f.policy;
    c.model = f.model;
    c.base_url = f.base_url;
    c.key_file = f.key_file;
    c.timeout_s = f.timeout_s;
    c.max_output_tokens = f.max_output_tokens;
    c.max_tokens_field = f.max_tokens_field;
    try {
      auto options = agent::model_api_options(c);
      options.tool_mode = "json";  // the selector offers no tools: the reply is the JSON text
      o.model_key = options.api + "/" + options.model + "@" +
                    options.to_json().value("base_url", std::string());
      o.model = model_call(providers::make_model_provider(options), f.retries);
    } catch (const std::exception& e) {
      refuse(e.what());
    }
  } else if (!f.policy.empty() || !f.model.empty() || !f.base_url.empty()) {
    refuse("--policy, --model and --base-url are for --selector model");
  }
  o.progress = &std::cerr;
  try {
    context::validate(o);
  } catch (const context::DemoPreparationError& e) {
    refuse(e.what());
  }
  return o;
}

}  // namespace

void add_demo_commands(CLI::App& app) {
  auto* demo = app.add_subcommand("demo", "Prepare and record demonstrations");
  demo->require_subcommand(1);
  add_demo_record_command(*demo);
  add_demo_human_command(*demo);

  auto f = std::make_shared<PrepareFlags>();
  auto* prepare = demo->add_subcommand(
      "prepare",
      "Select keyframes of demonstration videos and write DIR/demo.json with its images");
  prepare->add_option("videos", f->videos, "Videos, the top view first (camera names: file stems)");
  prepare->add_option("--camera", f->cameras, "A view named: NAME=FILE (repeatable)");
  prepare->add_option("--actions", f->actions, "Action log (.jsonl or .csv)");
  prepare
      ->add_option("--mode", f->mode,
                   "video or video+action (default: video+action with --actions)")
      ->check(CLI::IsMember({"video", "video+action"}));
  prepare->add_option("--selector", f->selector, "heuristic (offline) or model")
      ->check(CLI::IsMember({"heuristic", "model"}))
      ->capture_default_str();
  prepare->add_option("--policy", f->policy, "Model API for --selector model")
      ->check(CLI::IsMember({"openai-responses", "openai-chat", "anthropic"}));
  prepare->add_option("--model", f->model, "Model name (--selector model)");
  prepare->add_option("--base-url", f->base_url, "API base URL (--selector model)");
  prepare->add_option("--key-file", f->key_file,
                      "API key file (mode 0600) instead of the environment");
  prepare->add_option("--timeout", f->timeout_s, "Request timeout (s)")->capture_default_str();
  prepare->add_option("--retries", f->retries, "New requests after a failed or invalid reply")
      ->check(CLI::Range(0, 10))
      ->capture_default_str();
  prepare->add_option("--max-output-tokens", f->max_output_tokens, "Output token limit per call")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  prepare
      ->add_option("--max-tokens-field", f->max_tokens_field,
                   "openai-chat output limit field (max_tokens for older local servers)")
      ->check(CLI::IsMember({"max_completion_tokens", "max_tokens"}))
      ->capture_default_str();
  prepare
      ->add_option("--max-keyframes", f->max_keyframes,
                   "At most this many keyframes (0: min(24, 48 / views))")
      ->capture_default_str();
  prepare->add_option("--instruction", f->instruction, "The task the demonstration shows");
  prepare->add_option("--source", f->source, "human or robot")
      ->check(CLI::IsMember({"human", "robot"}))
      ->capture_default_str();
  prepare->add_option("--robot", f->robot, "Embodiment of a robot demonstration (yam, arx_x5)");
  prepare->add_option("--title", f->title, "Title (default: the top video's file name)");
  prepare->add_option("--stages", f->stages, "Stage notes [{t_s, tool, note}] (demo record)");
  prepare
      ->add_option("--log-time-at-video-start", f->log_offset_s,
                   "Action log time of the video's first frame (s)")
      ->capture_default_str();
  prepare->add_option("--cache", f->cache,
                      "Selection cache directory (default $XDG_CACHE_HOME/gptpolicy/keyframes)");
  prepare->add_flag("--no-cache", f->no_cache, "Neither read nor write the selection cache");
  prepare->add_flag("--force", f->force, "Replace an existing DIR/demo.json");
  prepare->add_option("--out", f->out, "Output directory")->required();
  prepare->callback([f] {
    const auto options = resolve(*f);
    try {
      const auto r = context::prepare_demonstration(options);
      std::cout << "demo: " << (options.out / "demo.json").string() << "\n"
                << "keyframes: " << r.demo.keyframes.size() << "\n"
                << "selection: " << (r.cache_hit ? "cached" : "new") << ", model calls "
                << r.model_calls << "\n";
    } catch (const context::DemoPreparationError& e) {
      std::cerr << "gptpolicy demo prepare: " << to_string(e.code()) << ": " << e.what() << "\n";
      throw CLI::RuntimeError(1);
    }
  });
}

}  // namespace gptpolicy::cli
