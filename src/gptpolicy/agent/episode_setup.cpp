#include "gptpolicy/agent/episode_setup.hpp"

#include <algorithm>
#include <cmath>
#include <ctime>
#include <fstream>
#include <iomanip>
#include <sstream>

#include "gptpolicy/context/goal_image.hpp"
#include "gptpolicy/data_paths.hpp"
#include "gptpolicy/providers/offline.hpp"

namespace gptpolicy::agent {
namespace {

using nlohmann::json;

std::string timestamp() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  localtime_r(&now, &tm);
  std::ostringstream ss;
  ss << std::put_time(&tm, "%Y%m%d-%H%M%S");
  return ss.str();
}

std::string joined(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

void require_member(const std::string& option, const std::string& value,
                    const std::vector<std::string>& allowed) {
  if (std::find(allowed.begin(), allowed.end(), value) == allowed.end())
    throw ConfigError(option, "\"" + value + "\" is not one of " + joined(allowed));
}

void require_positive(const std::string& option, double value) {
  if (!std::isfinite(value) || value <= 0.0)
    throw ConfigError(option, "must be a positive number, not " + std::to_string(value));
}

void require_non_negative(const std::string& option, double value) {
  if (!std::isfinite(value) || value < 0.0)
    throw ConfigError(option, "must be zero or a positive number, not " + std::to_string(value));
}

const std::vector<std::string> kModelPolicies = {"openai-responses", "openai-chat", "anthropic"};

// The review answers with a verdict object in text; its API, model and server default to the
// policy's.
EpisodeConfig review_config(const EpisodeConfig& c) {
  EpisodeConfig r = c;
  r.policy = c.review_policy;
  r.model = c.review_model.empty() ? c.model : c.review_model;
  r.base_url = c.review_base_url.empty() ? c.base_url : c.review_base_url;
  r.tool_mode = "json";
  return r;
}

}  // namespace

const std::vector<std::string>& context_names() {
  static const std::vector<std::string> names = {
      "none",       "human_video",  "robot_video", "robot_video_action",
      "goal_image", "self_history", "hri"};
  return names;
}

const std::vector<std::string>& policy_names() {
  static const std::vector<std::string> names = {
      "scripted", "noop", "replay", "human", "openai-responses", "openai-chat", "anthropic"};
  return names;
}

bool is_offline_policy(const std::string& policy) {
  return policy == "scripted" || policy == "noop" || policy == "replay" || policy == "human";
}

providers::ModelApiOptions model_api_options(const EpisodeConfig& c) {
  const std::string option = "--policy " + c.policy;
  providers::ModelApiOptions m;
  m.api = c.policy;
  m.model = c.model;
  if (m.model.empty())
    throw ConfigError("--model", option + " needs --model (the vendor's model name)");
  require_member("--tool-mode", c.tool_mode, {"native", "json"});
  require_positive("--timeout", c.timeout_s);
  if (c.max_output_tokens < 1)
    throw ConfigError("--max-output-tokens",
                      "must be at least 1, not " + std::to_string(c.max_output_tokens));
  m.base_url = c.base_url;
  m.tool_mode = c.tool_mode;
  m.timeout_s = c.timeout_s;
  m.max_output_tokens = c.max_output_tokens;
  require_member("--max-tokens-field", c.max_tokens_field, {"max_completion_tokens", "max_tokens"});
  m.max_tokens_field = c.max_tokens_field;
  // A local OpenAI-compatible server may need no key; a named key file must still be good.
  const bool local = c.policy == "openai-chat" && !c.base_url.empty() &&
                     c.base_url.find("api.openai.com") == std::string::npos;
  try {
    m.api_key = providers::resolve_api_key(c.policy, c.key_file);
  } catch (const std::exception& e) {
    if (!local || !c.key_file.empty())
      throw ConfigError(c.key_file.empty() ? option : "--key-file", e.what());
  }
  return m;
}

ValidatedConfig validate(const EpisodeConfig& c) {
  ValidatedConfig v;
  v.plain = c;
  require_member("--policy", c.policy, policy_names());
  require_member("--context", c.context, context_names());
  require_member("--label", c.label, {"auto", "human"});
  require_member("--tool-mode", c.tool_mode, {"native", "json"});
  if (c.max_decisions < 1)
    throw ConfigError("--max-decisions",
                      "must be at least 1, not " + std::to_string(c.max_decisions));
  if (c.max_protocol_errors < 1)
    throw ConfigError("--max-protocol-errors",
                      "must be at least 1, not " + std::to_string(c.max_protocol_errors));
  if (c.retries < 0)
    throw ConfigError("--retries", "must be zero or more, not " + std::to_string(c.retries));
  if (c.max_reviews < 0)
    throw ConfigError("--max-reviews",
                      "must be zero or more, not " + std::to_string(c.max_reviews));
  require_non_negative("--video-fps", c.video_fps);
  require_non_negative("--retry-deadline", c.retry_deadline_s);
  require_positive("--timeout", c.timeout_s);
  if (c.max_output_tokens < 1)
    throw ConfigError("--max-output-tokens",
                      "must be at least 1, not " + std::to_string(c.max_output_tokens));
  try {
    v.history = context::parse_history_policy(c.history);
  } catch (const std::exception& e) {
    throw ConfigError("--history", e.what());
  }
  v.label = c.label == "human" ? LabelMode::human : LabelMode::simulator;

  // A task is a name, never a path: assets/tasks/<name>.json.
  if (c.task.empty() ||
      c.task.find_first_not_of("abcdefghijklmnopqrstuvwxyz0123456789_-") != std::string::npos)
    throw ConfigError("--task",
                      "\"" + c.task + "\" is not a task name (gptpolicy tasks lists them)");
  try {
    v.task = sim::make_task(c.task);
  } catch (const std::invalid_argument& e) {
    throw ConfigError("--task", e.what());
  } catch (const std::exception& e) {
    throw ConfigError(
        "--task",
        "task file " + (asset_dir() / "tasks" / (c.task + ".json")).string() + ": " + e.what());
  }
  try {
    v.profile = robot::load_robot_profile(c.robot);
  } catch (const std::exception& e) {
    throw ConfigError("--robot", e.what());
  }
  if (c.context != "none" && c.context != "goal_image")
    throw ConfigError(
        "--context",
        c.context + " is not available in this build yet; available: none, goal_image");
  v.instruction = c.instruction.empty() ? v.task->instruction() : c.instruction;
  if (v.instruction.find_first_not_of(" \t\r\n") == std::string::npos)
    throw ConfigError("instruction", "the instruction is empty");

  if (c.policy == "scripted" && !v.task->has_targets())
    throw ConfigError("--policy",
                      "task " + v.task->id() + " has no scripted oracle (no block targets)");
  if (c.policy == "replay") {
    if (c.replay.empty()) throw ConfigError("--replay", "--policy replay needs --replay FILE");
    std::ifstream in(c.replay);
    if (!in || std::filesystem::is_directory(c.replay))
      throw ConfigError("--replay", "cannot read the replay file " + c.replay);
  } else if (!c.replay.empty()) {
    throw ConfigError("--replay", "a replay file is only read with --policy replay");
  }
  if (!is_offline_policy(c.policy)) v.model = model_api_options(c);
  if (!c.review_policy.empty()) {
    require_member("--review-policy", c.review_policy, kModelPolicies);
    if (c.review_model.empty() && c.model.empty())
      throw ConfigError("--review-model", "--review-policy " + c.review_policy +
                                              " needs --review-model (or --model)");
    v.review = model_api_options(review_config(c));
  }
  // Checked before anything runs so that no work is lost to a refused directory at the end.
  v.run_dir = c.out.empty()
                  ? std::filesystem::path("runs") / (timestamp() + "-" + c.task + "-" + c.policy +
                                                     "-seed" + std::to_string(c.seed))
                  : std::filesystem::path(c.out);
  std::error_code ec;
  if (std::filesystem::exists(v.run_dir, ec) &&
      (!std::filesystem::is_directory(v.run_dir, ec) || !std::filesystem::is_empty(v.run_dir, ec)))
    throw ConfigError("--out", "run directory " + v.run_dir.string() + " exists and is not empty");
  context::load_system_prompt();  // throws naming the file when the prompt is missing
  return v;
}

EpisodeSetup::EpisodeSetup(ValidatedConfig config, int operator_fd,
                           std::ostream& operator_out)
    : config_(std::move(config)) {
  const auto& c = config_.plain;
  if (c.context == "goal_image")
    references_ = context::goal_image_reference(config_.task->render_goal(config_.profile), 85);
  robot_ = std::make_unique<sim::SimRobot>(config_.profile, config_.task->objects_xml());
  config_.task->reset(*robot_, c.seed);
  if (c.policy == "scripted") {
    oracle_ = std::make_unique<sim::PickPlaceOracle>(*config_.task, *robot_);
    auto* raw = oracle_.get();
    provider_ = std::make_unique<providers::ScriptedProvider>([raw] { return raw->next_reply(); });
  } else if (c.policy == "noop") {
    provider_ = std::make_unique<providers::NoopProvider>();
  } else if (c.policy == "replay") {
    provider_ = std::make_unique<providers::ReplayProvider>(c.replay);
  } else if (c.policy == "human") {
    provider_ = std::make_unique<providers::HumanProvider>(operator_fd, operator_out);
  } else {
    provider_ = providers::make_model_provider(*config_.model);
  }
  if (config_.review) reviewer_ = providers::make_model_provider(*config_.review);
}

json EpisodeSetup::config_json() const {
  const auto& o = config_.plain;
  return {{"task", o.task},
          {"seed", o.seed},
          {"context", o.context},
          {"policy", o.policy},
          {"model", o.model},
          {"base_url", o.base_url},
          {"robot", config_.profile.name},
          {"robot_profile", config_.profile.resolved},
          {"max_decisions", o.max_decisions},
          {"max_consecutive_protocol_errors", o.max_protocol_errors},
          {"replay", o.replay},
          {"label", o.label},
          {"video_fps", o.video_fps},
          {"return_home", o.return_home},
          {"instruction", config_.instruction},
          {"tool_mode", o.tool_mode},
          {"history", o.history},
          {"timeout_s", o.timeout_s},
          {"max_output_tokens", o.max_output_tokens},
          {"max_tokens_field", o.max_tokens_field},
          {"retries", o.retries},
          {"retry_deadline_s", o.retry_deadline_s},
          {"key_file", o.key_file.empty() ? json(nullptr) : json(o.key_file)},
          {"review_policy", o.review_policy},
          {"review_model", o.review_model},
          {"max_reviews", o.max_reviews}};
}

json EpisodeSetup::protocol_json() const {
  const auto& catalog = protocol::ToolCatalog::builtin(protocol::Embodiment::bimanual);
  return {{"system", context::load_system_prompt()},
          {"tools", catalog.to_json()},
          {"instruction", config_.instruction},
          {"references", config_.plain.context}};
}

EpisodeOptions EpisodeSetup::options() const {
  const auto& o = config_.plain;
  EpisodeOptions eo;
  eo.instruction = config_.instruction;
  eo.max_decisions = o.max_decisions;
  eo.max_consecutive_protocol_errors = o.max_protocol_errors;
  eo.return_home = o.return_home;
  eo.references = references_;
  eo.history = config_.history;
  eo.retry.max_retries = o.retries;
  eo.retry.total_deadline_s = o.retry_deadline_s;
  eo.reviewer = reviewer_.get();
  eo.max_reviews = o.max_reviews;
  return eo;
}

json EpisodeSetup::final_status(const EpisodeResult& result,
                                const std::optional<std::string>& human_answer) {
  json s = {{"model_outcome", std::string(to_string(result.model_outcome))},
            {"decisions", result.decisions},
            {"sim_time_s", result.sim_time_s},
            {"message", result.message},
            {"host_overhead_median_s", median(result.host_overhead_s)},
            {"safety", {{"collision_checked", false}}}};
  if (result.model_outcome == ModelOutcome::fault) s["error"] = result.message;
  // The simulator's checker, or the operator; the model's done never is a label.
  std::optional<sim::TaskCheck> check;
  try {
    check = config_.task->check(*robot_);
  } catch (const std::exception& e) {
    s["simulator_check"] = {{"available", false}, {"error", e.what()}};
  }
  if (check && check->has_criterion)
    s["simulator_check"] = {
        {"available", true}, {"success", check->success}, {"details", check->details}};
  if (config_.label == LabelMode::human) {
    const std::string answer = human_answer.value_or("");
    const bool yes = !answer.empty() && (answer[0] == 'y' || answer[0] == 'Y');
    s["outcome"] = answer.empty() ? "unlabeled" : (yes ? "success" : "failure");
    s["outcome_source"] = answer.empty() ? "none" : "human";
  } else if (check && check->has_criterion) {
    s["outcome"] = check->success ? "success" : "failure";
    s["outcome_source"] = "simulator";
    s["task_check"] = check->details;
  } else {
    s["outcome"] = "unlabeled";
    s["outcome_source"] = "none";
  }
  return s;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

}  // namespace gptpolicy::agent
