#include "gptpolicy/agent/episode_setup.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <ctime>
#include <fstream>
#include <iomanip>
#include <sstream>

#include "gptpolicy/context/demo_blocks.hpp"
#include "gptpolicy/context/demo_preparation.hpp"
#include "gptpolicy/context/goal_image.hpp"
#include "gptpolicy/context/keyframe_cache.hpp"
#include "gptpolicy/context/reference_budget.hpp"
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

const std::vector<std::string> kModelPolicies(kModelPolicyNames.begin(), kModelPolicyNames.end());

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

const std::vector<std::string> kDemoContexts = {"human_video", "robot_video", "robot_video_action"};

bool is_demo_context(const std::string& c) {
  return std::find(kDemoContexts.begin(), kDemoContexts.end(), c) != kDemoContexts.end();
}

// Conditions that may add references of every kind to the history or interaction they study.
bool takes_any_reference(const std::string& c) { return c == "self_history" || c == "hri"; }

// Goal images are sent at most this large (the live images are 640 x 480).
constexpr int kGoalImageSide = 1280;

// The demonstration file an error names.
std::string demo_file(const context::Demonstration& d) { return (d.dir / "demo.json").string(); }

// How the condition shows a demonstration (entry_mode: what the input entry asks for); throws
// ConfigError naming the option, the entry and the demonstration's field.
context::DemoMode demo_mode_for(const std::string& condition, const context::Demonstration& d,
                                std::optional<context::DemoMode> entry_mode,
                                const std::string& option, const std::string& entry) {
  const std::string where = entry.empty() ? "" : entry + ": ";
  const bool human = d.source == "human";
  if (condition == "human_video" && !human)
    throw ConfigError(option, where + demo_file(d) + ": source: \"" + d.source +
                                  "\": --context human_video needs a human demonstration");
  if ((condition == "robot_video" || condition == "robot_video_action") && human)
    throw ConfigError(option, where + demo_file(d) + ": source: \"human\": --context " + condition +
                                  " needs a robot demonstration (a human one is human_video)");
  context::DemoMode mode = condition == "robot_video_action" ? context::DemoMode::video_action
                                                             : context::DemoMode::video;
  if (entry_mode) {
    const bool fixed = is_demo_context(condition);
    if ((fixed && *entry_mode != mode) || (human && *entry_mode != context::DemoMode::video))
      throw ConfigError(option, entry + ".mode: \"" + context::to_string(*entry_mode) +
                                    "\" does not fit --context " + condition +
                                    (human ? " with a human demonstration" : ""));
    mode = *entry_mode;
  }
  if (mode == context::DemoMode::video_action && !d.has_actions())
    throw ConfigError(option, where + demo_file(d) +
                                  ": keyframes: no keyframe holds a state or an action segment; "
                                  "video+action needs a Video + Action demonstration "
                                  "(robot_video shows it as video)");
  return mode;
}

ShownDemonstration load_shown(const std::string& condition, const std::filesystem::path& path,
                              std::optional<context::DemoMode> entry_mode,
                              const std::string& option, const std::string& entry) {
  ShownDemonstration s;
  try {
    s.demo = context::load_demonstration(path);
  } catch (const context::DemoError& e) {
    throw ConfigError(option, (entry.empty() ? "" : entry + ".path: ") + e.what());
  } catch (const std::exception& e) {
    throw ConfigError(option,
                      (entry.empty() ? "" : entry + ".path: ") + path.string() + ": " + e.what());
  }
  s.mode = demo_mode_for(condition, s.demo, entry_mode, option, entry);
  s.origin = entry.empty() ? option : entry;
  s.path = path.string();
  return s;
}

// A raw-video entry of the input, prepared after every other check.
struct PendingPreparation {
  std::size_t index;  //!< in ValidatedConfig::demonstrations
  context::DemonstrationInput input;
  std::string entry;  //!< "demonstrations[0]"
};

// The mode a raw entry is prepared in: the entry's, else the condition's.
context::DemoMode raw_mode(const std::string& condition, const context::DemonstrationInput& d) {
  if (d.mode) return *d.mode;
  return condition == "robot_video_action" ? context::DemoMode::video_action
                                           : context::DemoMode::video;
}

// What can be refused about a raw entry without reading its videos.
void check_raw_entry(const std::string& condition, const context::DemonstrationInput& d,
                     const std::string& entry) {
  if (condition == "human_video") {
    if (d.videos.size() > 1)
      throw ConfigError("--input", entry + ".video: a human demonstration has one view, not " +
                                       std::to_string(d.videos.size()));
    if (d.actions)
      throw ConfigError("--input", entry + ".actions: a human demonstration has no action log");
  }
  const auto mode = raw_mode(condition, d);
  if (mode == context::DemoMode::video_action && !d.actions)
    throw ConfigError("--input", entry + (d.mode ? ".mode" : "") +
                                     ": video+action needs \"actions\" (an action log) beside "
                                     "the video");
}

// The file a preparation error is about, when its message does not name it already.
std::string naming(const std::string& message, const std::vector<std::filesystem::path>& files) {
  for (const auto& f : files)
    if (message.find(f.string()) != std::string::npos) return message;
  std::string names;
  for (const auto& f : files) names += (names.empty() ? "" : ", ") + f.string();
  return names + ": " + message;
}

// Prepares a raw entry (heuristic selector, no model call) into the preparation cache, or reads
// it from there without decoding; without a cache directory into a temporary directory.
void prepare_raw(const EpisodeConfig& c, ValidatedConfig& v, const PendingPreparation& p) {
  namespace fs = std::filesystem;
  const auto& d = p.input;
  const std::string& entry = p.entry;
  const std::string video_entry = entry + ".video";
  const auto mode = raw_mode(c.context, d);
  context::DemoPreparationOptions o;
  for (const auto& f : d.videos) o.views.push_back({f.stem().string(), f});
  if (!o.views.empty()) o.views.front().camera = "top";
  o.actions = d.actions;
  o.mode = mode;
  o.source = c.context == "human_video" ? "human" : "robot";
  o.instruction = v.instruction;
  o.source_robot = o.source == "robot" ? v.profile.name : "";
  o.selector = context::SelectorKind::heuristic;
  o.cache_dir = context::default_keyframe_cache_dir();

  // What decides the preparation; the files by their content.
  nlohmann::json identity = {{"kind", "task_input_demonstration"},
                             {"version", 1},
                             {"mode", context::to_string(mode)},
                             {"source", o.source},
                             {"source_robot", o.source_robot},
                             {"instruction", o.instruction},
                             {"selector", "heuristic"}};
  try {
    nlohmann::json views = nlohmann::json::array();
    for (const auto& view : o.views)
      views.push_back({{"camera", view.camera},
                       {"sha256", context::file_content_hash(view.file)},
                       {"stem", view.file.stem().string()}});
    identity["views"] = views;
  } catch (const std::exception& e) {
    throw ConfigError("--input", video_entry + ": " + e.what());
  }
  try {
    identity["actions"] = d.actions ? nlohmann::json(context::file_content_hash(*d.actions))
                                    : nlohmann::json(nullptr);
  } catch (const std::exception& e) {
    throw ConfigError("--input", entry + ".actions: " + e.what());
  }

  ShownDemonstration s;
  s.origin = entry;
  for (const auto& f : d.videos) s.videos.push_back(f.string());
  const fs::path cache = default_preparation_cache_dir();
  if (!cache.empty()) {
    s.prepared_dir = cache / context::KeyframeCache::key(identity);
    std::error_code ec;
    if (fs::is_regular_file(s.prepared_dir / "demo.json", ec)) {
      try {
        s.demo = context::load_demonstration(s.prepared_dir);
        s.preparation = "cached";
      } catch (const std::exception& e) {
        s.warnings.push_back("the cached preparation was not used and is made again: " +
                             std::string(e.what()));
      }
    }
  } else {
    auto tmp = fs::temp_directory_path() /
               ("gptpolicy-input-" + std::to_string(::getpid()) + "-" + std::to_string(p.index));
    s.temporary = std::shared_ptr<const fs::path>(new fs::path(tmp), [](const fs::path* q) {
      std::error_code ec;
      fs::remove_all(*q, ec);
      delete q;
    });
    s.prepared_dir = tmp / "demo";
  }
  if (s.preparation.empty()) {
    o.out = s.prepared_dir;
    o.overwrite = true;  // a cache entry that did not load is replaced
    try {
      context::validate(o);
      auto r = context::prepare_demonstration(o);
      s.demo = std::move(r.demo);
      for (auto& w : r.warnings) s.warnings.push_back(std::move(w));
      // The loaded form, as a cached run would read it, so both runs show the same blocks.
      s.demo = context::load_demonstration(s.prepared_dir);
      s.preparation = "new";
    } catch (const context::DemoPreparationError& e) {
      using Code = context::DemoPreparationErrorCode;
      const std::string why = std::string(context::to_string(e.code())) + ": ";
      switch (e.code()) {
        case Code::bad_video:
          throw ConfigError("--input", video_entry + ": " + why + naming(e.what(), d.videos));
        case Code::bad_actions:
          throw ConfigError("--input", entry + ".actions: " + why +
                                           naming(e.what(), {d.actions.value_or(fs::path())}));
        default:
          throw ConfigError("--input", entry + ": " + why + e.what());
      }
    } catch (const std::exception& e) {
      throw ConfigError("--input", entry + ": " + naming(e.what(), d.videos));
    }
  }
  s.mode = demo_mode_for(c.context, s.demo, d.mode, "--input", entry);
  s.run_copy = "inputs/demonstrations_" + std::to_string(p.index);
  s.path = (v.run_dir / s.run_copy).string();
  v.demonstrations[p.index] = std::move(s);
}

// The condition's references, read and checked (--demo, --input, --history-from,
// --operator-messages); nothing written. Raw videos are left in pending.
void validate_references(const EpisodeConfig& c, ValidatedConfig& v,
                         std::vector<PendingPreparation>& pending) {
  const bool demo_context = is_demo_context(c.context);
  if (!c.demo.empty() && !demo_context && !takes_any_reference(c.context))
    throw ConfigError("--demo", "--context " + c.context +
                                    " shows no demonstration; use human_video, robot_video or "
                                    "robot_video_action");
  std::optional<context::TaskInput> input;
  if (!c.input.empty()) {
    try {
      input = context::read_task_input(c.input);
    } catch (const std::exception& e) {
      throw ConfigError("--input", e.what());
    }
    if (!input->goal_images.empty() && c.context != "goal_image" && !takes_any_reference(c.context))
      throw ConfigError("--input", "goal_images: --context " + c.context +
                                       " shows no goal image (use goal_image)");
    if (!input->demonstrations.empty() && !demo_context && !takes_any_reference(c.context))
      throw ConfigError("--input",
                        "demonstrations: --context " + c.context + " shows no demonstration");
  }
  if (!c.demo.empty())
    v.demonstrations.push_back(load_shown(c.context, c.demo, std::nullopt, "--demo", ""));
  if (input) {
    v.texts = input->texts;
    for (std::size_t i = 0; i < input->demonstrations.size(); ++i) {
      const auto& d = input->demonstrations[i];
      const std::string entry = "demonstrations[" + std::to_string(i) + "]";
      if (!d.prepared()) {
        check_raw_entry(c.context, d, entry);
        pending.push_back({v.demonstrations.size(), d, entry});
        ShownDemonstration placeholder;  // prepared last, once every cheap check has passed
        placeholder.origin = entry;
        v.demonstrations.push_back(std::move(placeholder));
        continue;
      }
      v.demonstrations.push_back(load_shown(c.context, d.path, d.mode, "--input", entry));
    }
    for (std::size_t i = 0; i < input->goal_images.size(); ++i) {
      const auto& g = input->goal_images[i];
      const std::string entry = "goal_images[" + std::to_string(i) + "]";
      GoalImageFile f;
      try {
        f.image = perception::resize_to_fit(perception::read_image(g.path), kGoalImageSide);
      } catch (const std::exception& e) {
        throw ConfigError("--input", entry + ".path: " + e.what());
      }
      f.caption = g.caption;
      f.origin = entry;
      f.path = g.path.string();
      v.goal_images.push_back(std::move(f));
    }
  }
  // Without one given, the task's own reference for the condition, made last in validate.
  if (demo_context && v.demonstrations.empty()) {
    const bool own = c.task_demonstration && v.task->supports(c.context) &&
                     v.task->info().references.contains(c.context);
    if (!own)
      throw ConfigError("--demo", "--context " + c.context +
                                      " needs --demo DIR (a prepared demonstration) or "
                                      "demonstrations in --input (task " +
                                      v.task->id() + " has no " + c.context +
                                      " reference of its own)");
  }
  if (!c.history_from.empty()) {
    if (!takes_any_reference(c.context))
      throw ConfigError("--history-from",
                        "an earlier run's history is context of self_history "
                        "or hri, not of --context " +
                            c.context);
    try {
      v.prior = context::load_run_history(c.history_from);
    } catch (const std::exception& e) {
      throw ConfigError("--history-from", e.what());
    }
  }
  if (!c.operator_messages.empty()) {
    if (c.context != "hri")
      throw ConfigError("--operator-messages",
                        "operator messages are the hri condition's; --context " + c.context +
                            " does not take them");
    try {
      context::FileOperatorChannel::check_path(c.operator_messages);
    } catch (const std::exception& e) {
      throw ConfigError("--operator-messages", e.what());
    }
  }
  if (input && !input->instruction.empty() && c.instruction.empty())
    v.instruction = input->instruction;
  if (c.context == "goal_image" && v.goal_images.empty() && !v.task->has_goal_image())
    throw ConfigError("--context", "task " + v.task->id() +
                                       " has no goal image of its own; give one with --input");
}

}  // namespace

namespace {

class ActorMessages : public context::OperatorChannel {
 public:
  explicit ActorMessages(sim::SceneActor& actor) : actor_(actor) {}
  std::vector<context::OperatorMessage> poll() override {
    std::vector<context::OperatorMessage> out;
    for (auto& m : actor_.take_messages())
      out.push_back({"simulated_human", std::move(m.text), m.t_s});
    return out;
  }

 private:
  sim::SceneActor& actor_;
};

//! The simulated human's lines from a simulator server (the same source as in-process).
class RemoteActorMessages : public context::OperatorChannel {
 public:
  explicit RemoteActorMessages(robot::bridge::RemoteRobot& robot) : robot_(robot) {}
  std::vector<context::OperatorMessage> poll() override {
    std::vector<context::OperatorMessage> out;
    for (auto& m : robot_.take_messages())
      out.push_back({"simulated_human", std::move(m.text), m.t_s});
    return out;
  }

 private:
  robot::bridge::RemoteRobot& robot_;
};

std::unique_ptr<context::OperatorChannel> remote_message_channel(
    robot::bridge::RemoteRobot& robot) {
  return std::make_unique<RemoteActorMessages>(robot);
}

}  // namespace

std::unique_ptr<context::OperatorChannel> actor_message_channel(sim::SceneActor& actor) {
  return std::make_unique<ActorMessages>(actor);
}

std::vector<std::string> parse_tools_option(const std::string& value) {
  std::vector<std::string> names;
  if (value.empty()) return names;
  std::vector<std::string> optional;
  try {
    optional = protocol::ToolCatalog::builtin_optional();
  } catch (const std::exception& e) {
    throw ConfigError("--tools", e.what());
  }
  std::string list;
  for (const auto& o : optional) list += (list.empty() ? "+" : ", +") + o;
  std::size_t start = 0;
  while (start <= value.size()) {
    const std::size_t comma = std::min(value.find(',', start), value.size());
    const std::string item = value.substr(start, comma - start);
    start = comma + 1;
    if (item.size() < 2 || item[0] != '+')
      throw ConfigError("--tools", "\"" + item + "\" is not +NAME; the paper's seven tools are " +
                                       "always offered, optional ones are added: " + list);
    const std::string name = item.substr(1);
    if (std::find(optional.begin(), optional.end(), name) == optional.end())
      throw ConfigError("--tools", "\"" + name + "\" is not an optional tool (" + list + ")");
    if (std::find(names.begin(), names.end(), name) == names.end()) names.push_back(name);
  }
  return names;
}

const std::vector<std::string>& context_names() {
  static const std::vector<std::string> names = {
      "none",       "human_video",  "robot_video", "robot_video_action",
      "goal_image", "self_history", "hri"};
  return names;
}

const std::vector<std::string>& policy_names() {
  static const std::vector<std::string> names(kPolicyNames.begin(), kPolicyNames.end());
  return names;
}

bool is_offline_policy(const std::string& policy) {
  return policy == "scripted" || policy == "noop" || policy == "replay" || policy == "human" ||
         policy == "mcp";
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

namespace {

//! --robot-url: connects and reads the server's welcome (no motion, no reset); the task, the
//! seed and the profile become the server's unless given. Throws ConfigError.
std::shared_ptr<robot::bridge::RemoteRobot> connect_robot(EpisodeConfig& c) {
  if (c.robot_url.empty()) {
    if (!c.robot_token_file.empty())
      throw ConfigError("--robot-token-file", "a token is only read with --robot-url");
    return nullptr;
  }
  if (c.simulator_depth)
    throw ConfigError("--sim-depth", "needs the in-process simulator: a robot server sends no depth");
  robot::bridge::Endpoint endpoint;
  try {
    endpoint = robot::bridge::parse_robot_url(c.robot_url);
  } catch (const std::exception& e) {
    throw ConfigError("--robot-url", e.what());
  }
  robot::bridge::RemoteOptions o;
  o.client = "gptpolicy run (" + c.policy + ")";
  if (!c.robot_token_file.empty()) {
    try {
      o.token = robot::bridge::read_token_file(c.robot_token_file);
    } catch (const std::exception& e) {
      throw ConfigError("--robot-token-file", e.what());
    }
  }
  std::shared_ptr<robot::bridge::RemoteRobot> remote;
  try {
    remote = robot::bridge::RemoteRobot::connect(endpoint, o);
  } catch (const std::exception& e) {
    throw ConfigError("--robot-url", e.what());
  }
  const auto& w = remote->welcome();
  if (!c.robot_from_server && c.robot != remote->profile().name)
    throw ConfigError("--robot", "the robot server serves " + remote->profile().name + ", not " +
                                     c.robot + " (leave --robot out with --robot-url)");
  c.robot = remote->profile().name;
  if (w.scene) {
    if (!c.task_from_server && c.task != w.scene->task)
      throw ConfigError("--task", "the robot server serves task " + w.scene->task + ", not " +
                                      c.task + " (leave --task out with --robot-url)");
    c.task = w.scene->task;
    if (c.seed_from_server) c.seed = w.scene->seed;
    if (c.policy == "scripted" && !w.scene->oracle)
      throw ConfigError("--policy", "the server's task " + w.scene->task + " has no scripted oracle");
  } else {
    if (c.task_from_server)
      throw ConfigError("--task", "the robot server " + w.server +
                                      " has no simulated scene: name the task whose instruction it runs");
    if (c.policy == "scripted")
      throw ConfigError("--policy", "scripted needs a simulator server (gptpolicy sim serve): its "
                                    "oracle reads the simulator's state");
    if (c.stop_on_success)
      throw ConfigError("--stop-on-success", "needs a simulator server: nothing checks success here");
  }
  return remote;
}

}  // namespace

ValidatedConfig validate(const EpisodeConfig& given) {
  EpisodeConfig c = given;
  auto remote = connect_robot(c);
  if (c.context.empty()) {  // the task's default; a task that does not load is refused below
    c.context = "none";
    try {
      const auto task = sim::make_task(c.task);
      if (task->has_goal_image()) c.context = "goal_image";
      if (task->info().interactive) c.context = "hri";  // the partner's cues are its context
    } catch (const std::exception&) {
    }
  }
  ValidatedConfig v;
  v.plain = c;
  v.remote = remote;
  if (c.mcp_server) {
    // The agent is the policy; stdin and stdout are its protocol channel.
    if (c.policy != "mcp") throw ConfigError("--policy", "gptpolicy mcp has no --policy");
    if (c.label == "human")
      throw ConfigError("--label", "human labels are asked on stdin, the MCP channel: use auto");
  } else {
    require_member("--policy", c.policy, policy_names());
  }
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
    v.profile = remote ? remote->profile() : robot::load_robot_profile(c.robot);
  } catch (const std::exception& e) {
    throw ConfigError("--robot", e.what());
  }
  // A task is built in one scene (the tabletop, the room); the robot must be made for it.
  if (v.task->info().scene != v.profile.scene)
    throw ConfigError("--robot", "task " + v.task->id() + " is set in the " +
                                     v.task->info().scene + " scene and robot " + v.profile.name +
                                     " in the " + v.profile.scene + " scene (" +
                                     (v.task->info().scene == "room"
                                          ? std::string("use --robot kino")
                                          : std::string("use --robot yam or arx_x5")) +
                                     ")");
  v.instruction = c.instruction.empty() ? v.task->instruction_for(c.context) : c.instruction;
  if (c.think_time_s >= 0.0 || !std::isfinite(c.think_time_s)) {
    if (!std::isfinite(c.think_time_s) || c.think_time_s > 60.0)
      throw ConfigError("--think-time", "must be a number of seconds in [0, 60]");
    v.think_time = ThinkTime::fixed;
    v.think_time_s = c.think_time_s;
  } else if (v.task->info().interactive) {
    // An offline policy answers at once; a person or a model takes the time it takes.
    const bool instant = c.policy == "scripted" || c.policy == "noop" || c.policy == "replay";
    v.think_time = instant ? ThinkTime::fixed : ThinkTime::measured;
    v.think_time_s = instant ? v.task->info().offline_think_time_s : 0.0;
  }
  v.optional_tools = parse_tools_option(c.tools);
  // The embodiment's own tools (the mobile body's) come after the optional ones.
  for (const auto& t : v.profile.tools)
    if (std::find(v.optional_tools.begin(), v.optional_tools.end(), t) == v.optional_tools.end())
      v.optional_tools.push_back(t);
  try {
    protocol::ToolCatalog::builtin(protocol::Embodiment::bimanual, v.optional_tools);
  } catch (const std::exception& e) {
    throw ConfigError("--robot", std::string("tools: ") + e.what());
  }
  std::vector<PendingPreparation> pending;
  validate_references(c, v, pending);
  if (v.instruction.find_first_not_of(" \t\r\n") == std::string::npos)
    throw ConfigError("instruction", "the instruction is empty");

  if (c.policy == "scripted" && !remote && !v.task->has_oracle())
    throw ConfigError("--policy", "task " + v.task->id() + " has no scripted oracle");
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
  // Last: decoding is the slow part, and it only writes to the cache or a temporary directory.
  for (const auto& p : pending) prepare_raw(c, v, p);
  if (is_demo_context(c.context) && v.demonstrations.empty()) {
    const TaskDemonstration own = c.task_demonstration(*v.task, v.profile, c.context);
    ShownDemonstration s = load_shown(c.context, own.dir, std::nullopt, "--context", "");
    s.origin = "task";
    s.preparation = own.preparation;
    s.prepared_dir = own.dir;
    s.run_copy = "inputs/task_reference";  // the run keeps what it was shown
    s.path = (v.run_dir / s.run_copy).string();
    v.demonstrations.push_back(std::move(s));
  }
  return v;
}

std::filesystem::path default_preparation_cache_dir() {
  const auto keyframes = context::default_keyframe_cache_dir();
  return keyframes.empty() ? keyframes : keyframes.parent_path() / "prepared";
}

void EpisodeSetup::write_inputs() const {
  namespace fs = std::filesystem;
  for (const auto& d : config_.demonstrations) {
    if (d.run_copy.empty()) continue;
    const fs::path target = config_.run_dir / d.run_copy;
    const fs::path part = target.string() + ".part";
    std::error_code ec;
    fs::remove_all(part, ec);
    fs::create_directories(part.parent_path(), ec);
    fs::copy(d.prepared_dir, part, fs::copy_options::recursive, ec);
    if (!ec) fs::rename(part, target, ec);
    if (ec) {
      fs::remove_all(part);
      throw std::runtime_error("cannot copy the prepared demonstration " + d.prepared_dir.string() +
                               " to " + target.string() + ": " + ec.message());
    }
  }
}

EpisodeSetup::EpisodeSetup(ValidatedConfig config, int operator_fd, std::ostream& operator_out)
    : config_(std::move(config)) {
  const auto& c = config_.plain;
  build_references();
  if (config_.remote) {
    // The robot is another process's (issue 18): the server runs the scene and the monitor.
    auto& remote = *config_.remote;
    safety_ = std::make_unique<EpisodeSafety>(config_.profile);
    if (remote.welcome().scene) remote.reset_scene(c.seed);
    safety_->reset();
    if (c.context == "hri" && remote.welcome().scene && remote.welcome().scene->interactive) {
      actor_messages_ = remote_message_channel(remote);
      messages_.add(actor_messages_.get());
    }
  } else {
    sim_ = std::make_unique<sim::SimRobot>(config_.profile, config_.task->objects_xml());
    safety_ = std::make_unique<EpisodeSafety>(sim_->profile());
    sim_->set_safety_monitor(&safety_->monitor());
    sim_->set_safety_interventions(safety_->interventions());
    // The simulator backend always renders, so it always has depth; a backend without would
    // have to refuse --sim-depth in validate(), before anything is written.
    if (c.simulator_depth && !sim_->set_simulator_depth(true))
      throw std::logic_error("--sim-depth: the simulator could not capture depth");
    config_.task->reset(*sim_, c.seed);
    safety_->reset();  // the task's reset placed the scene; the episode's counts start here
    // The simulated human acts from the first physics step on; the oracle may read it.
    actor_ = config_.task->make_actor(*sim_, c.seed);
    if (actor_) {
      sim_->set_scene_actor(actor_.get());
      // What the human says is a live cue of the hri condition; in the others only images show
      // it.
      if (c.context == "hri") {
        actor_messages_ = actor_message_channel(*actor_);
        messages_.add(actor_messages_.get());
      }
    }
  }
  if (c.policy == "scripted" && config_.remote) {
    auto* remote = config_.remote.get();
    provider_ =
        std::make_unique<providers::ScriptedProvider>([remote] { return remote->oracle_reply(); });
  } else if (c.policy == "scripted") {
    oracle_ = config_.task->make_oracle(*sim_);
    auto* raw = oracle_.get();
    provider_ = std::make_unique<providers::ScriptedProvider>([raw] { return raw->next_reply(); });
  } else if (c.policy == "noop") {
    provider_ = std::make_unique<providers::NoopProvider>();
  } else if (c.policy == "replay") {
    provider_ = std::make_unique<providers::ReplayProvider>(c.replay);
  } else if (c.policy == "human") {
    auto human = std::make_unique<providers::HumanProvider>(operator_fd, operator_out);
    // "say TEXT" at the terminal reaches the conversation in every condition, never lost.
    messages_.add(&human->operator_messages());
    provider_ = std::move(human);
  } else if (c.policy == "mcp") {
    // The MCP server is built by `gptpolicy mcp` around this set-up (use_provider).
  } else {
    provider_ = providers::make_model_provider(*config_.model);
  }
  if (config_.review) reviewer_ = providers::make_model_provider(*config_.review);
  if (!c.operator_messages.empty()) {
    message_file_ = std::make_unique<context::FileOperatorChannel>(c.operator_messages);
    messages_.add(message_file_.get());
  }
}

void EpisodeSetup::build_references() {
  const auto& c = config_.plain;
  json refs = {{"condition", c.context}};
  // Order: extra task text, demonstrations, goal images (F4: the goal image comes right before
  // the live observation).
  for (const auto& t : config_.texts)
    references_.push_back(context::Block::make_text("Additional task information: " + t, true));
  refs["texts"] = config_.texts.size();
  json demos = json::array();
  for (const auto& d : config_.demonstrations) {
    const bool human = d.demo.source == "human";
    // A bounded request keeps every action segment; long ones are sampled more coarsely.
    context::Demonstration shown = d.demo;
    double period = 0;
    if (!human && d.mode == context::DemoMode::video_action)
      period = context::fit_action_samples_for(config_.history, shown);
    auto blocks =
        human ? context::human_video_blocks(shown) : context::robot_demo_blocks(shown, d.mode);
    int images = 0;
    for (auto& b : blocks) {
      images += b.kind == context::Block::Kind::image;
      b.pinned = true;
      references_.push_back(std::move(b));
    }
    json videos = json::array();
    for (const auto& f : d.videos) videos.push_back(f);
    demos.push_back({{"origin", d.origin},
                     {"path", d.path},
                     {"videos", videos},
                     {"preparation", d.preparation.empty() ? json(nullptr) : json(d.preparation)},
                     {"warnings", d.warnings},
                     {"source", d.demo.source},
                     {"title", d.demo.title},
                     {"mode", human ? "human_video" : context::to_string(d.mode)},
                     {"keyframes", d.demo.keyframes.size()},
                     {"images", images},
                     {"action_sample_period_s", period > 0 ? json(period) : json(nullptr)}});
  }
  refs["demonstrations"] = demos;
  json goals = json::array();
  const auto add_goal = [&](const perception::Image& image, const std::string& caption,
                            const std::string& label, json info) {
    auto blocks = context::goal_image_reference(image, 85);
    for (auto& b : blocks) {
      if (b.kind == context::Block::Kind::image) b.label = label;
      if (b.kind == context::Block::Kind::text && !caption.empty()) b.text = caption;
      references_.push_back(std::move(b));
    }
    info["label"] = label;
    goals.push_back(std::move(info));
  };
  if (!config_.goal_images.empty()) {
    for (std::size_t i = 0; i < config_.goal_images.size(); ++i) {
      const auto& g = config_.goal_images[i];
      add_goal(g.image, g.caption,
               config_.goal_images.size() == 1 ? "goal_top" : "goal_" + std::to_string(i + 1),
               {{"origin", g.origin}, {"path", g.path}});
    }
  } else if (c.context == "goal_image") {
    add_goal(config_.task->render_goal(config_.profile, c.seed), "", "goal_top",
             {{"origin", "task"}, {"path", nullptr}});
  }
  refs["goal_images"] = goals;
  int images = 0;
  for (const auto& b : references_) images += b.kind == context::Block::Kind::image;
  if (config_.prior) {
    refs["history_from"] = {{"run", c.history_from},
                            {"steps", config_.prior->steps},
                            {"images", config_.prior->images},
                            {"warnings", config_.prior->warnings}};
    images += config_.prior->images;
  } else {
    refs["history_from"] = nullptr;
  }
  refs["operator_messages"] =
      c.operator_messages.empty() ? json(nullptr) : json(c.operator_messages);
  refs["input"] = c.input.empty() ? json(nullptr) : json(c.input);
  refs["image_count"] = images;
  references_json_ = std::move(refs);
}

json EpisodeSetup::config_json() const {
  const auto& o = config_.plain;
  return {
      {"task", o.task},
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
      {"stop_on_success", o.stop_on_success},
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
      {"max_reviews", o.max_reviews},
      {"demo", o.demo.empty() ? json(nullptr) : json(o.demo)},
      {"input", o.input.empty() ? json(nullptr) : json(o.input)},
      {"history_from", o.history_from.empty() ? json(nullptr) : json(o.history_from)},
      {"operator_messages",
       o.operator_messages.empty() ? json(nullptr) : json(o.operator_messages)},
      {"think_time",
       config_.think_time == ThinkTime::none
           ? json(nullptr)
           : json{{"source", config_.think_time == ThinkTime::fixed ? "fixed" : "measured"},
                  {"seconds", config_.think_time == ThinkTime::fixed ? json(config_.think_time_s)
                                                                     : json(nullptr)}}},
      {"optional_tools", config_.optional_tools},
      {"simulator_depth", o.simulator_depth},
      {"robot_url", o.robot_url.empty() ? json(nullptr) : json(o.robot_url)},
      {"robot_token_file", o.robot_token_file.empty() ? json(nullptr) : json(o.robot_token_file)},
      {"robot_server", config_.remote ? json{{"server", config_.remote->welcome().server},
                                             {"session", config_.remote->welcome().session}}
                                      : json(nullptr)},
      {"mcp", mcp_client_}};
}

json EpisodeSetup::protocol_json() const {
  const auto& catalog =
      protocol::ToolCatalog::builtin(protocol::Embodiment::bimanual, config_.optional_tools);
  return {{"system",
           episode_system_prompt(catalog, config_.optional_tools, config_.plain.simulator_depth,
                                 config_.profile.prompt_note)},
          {"tools", catalog.to_json()},
          {"instruction", config_.instruction},
          {"context", config_.plain.context},
          {"references", references_json_}};
}

EpisodeSetup::~EpisodeSetup() {
  if (sim_) sim_->set_safety_monitor(nullptr);
  if (sim_) sim_->set_scene_actor(nullptr);
}

robot::Robot& EpisodeSetup::robot() {
  if (config_.remote) return *config_.remote;
  return *sim_;
}

sim::TaskCheck EpisodeSetup::check_task() const {
  if (!config_.remote) return config_.task->check(*sim_);
  sim::TaskCheck out;
  if (!config_.remote->welcome().scene) return out;  // no simulator: nothing checks
  const auto c = config_.remote->task_check();
  out.has_criterion = c.has_criterion;
  out.success = c.success;
  out.progress = c.progress;
  out.details = c.details;
  return out;
}

EpisodeOptions EpisodeSetup::options() const {
  const auto& o = config_.plain;
  EpisodeOptions eo;
  eo.safety = safety_.get();
  eo.instruction = config_.instruction;
  eo.max_decisions = o.max_decisions;
  eo.max_consecutive_protocol_errors = o.max_protocol_errors;
  eo.return_home = o.return_home;
  if (o.stop_on_success)
    eo.task_succeeded = [this] {
      const auto c = check_task();
      return c.has_criterion && c.success;
    };
  eo.references = references_;
  if (config_.prior) eo.prior_turns = config_.prior->turns;
  eo.operator_channel = messages_.empty() ? nullptr : &messages_;
  eo.history = config_.history;
  eo.retry.max_retries = o.retries;
  eo.retry.total_deadline_s = o.retry_deadline_s;
  eo.reviewer = reviewer_.get();
  eo.max_reviews = o.max_reviews;
  eo.think_time = config_.think_time;
  eo.think_time_s = config_.think_time_s;
  eo.optional_tools = config_.optional_tools;
  eo.simulator_depth = o.simulator_depth;
  return eo;
}

json EpisodeSetup::final_status(const EpisodeResult& result,
                                const std::optional<std::string>& human_answer) {
  json s = {{"model_outcome", std::string(to_string(result.model_outcome))},
            {"decisions", result.decisions},
            {"sim_time_s", result.sim_time_s},
            {"message", result.message},
            {"host_overhead_median_s", median(result.host_overhead_s)},
            {"safety", safety_->status_json(config_.remote ? config_.remote->monitor_counters()
                                                          : std::nullopt)}};
  if (actor_) s["partner"] = actor_->record();
  if (config_.remote) {
    const auto& scene = config_.remote->welcome().scene;
    try {
      if (scene && scene->interactive) s["partner"] = config_.remote->partner_record();
    } catch (const std::exception& e) {
      s["partner"] = {{"error", e.what()}};  // the record is finished whatever the server does
    }
    s["robot_bridge"] = config_.remote->stats().to_json();
  }
  if (result.model_outcome == ModelOutcome::fault) s["error"] = result.message;
  // The simulator's checker, or the operator; the model's done never is a label.
  std::optional<sim::TaskCheck> check;
  try {
    check = check_task();
  } catch (const std::exception& e) {
    s["simulator_check"] = {{"available", false}, {"error", e.what()}};
  }
  if (check && check->has_criterion)
    s["simulator_check"] = {{"available", true},
                            {"success", check->success},
                            {"progress", check->progress},
                            {"details", check->details}};
  // Task progress in [0, 1] beside the binary outcome (paper Table 2); null without a checker.
  s["task_progress"] = check && check->has_criterion ? json(check->progress) : json(nullptr);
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
