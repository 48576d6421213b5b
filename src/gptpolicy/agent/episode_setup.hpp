// Episode set-up for `gptpolicy run`: plain option values are checked in full (every option, the
// task, the robot profile, the policy and its key, the history and review policies, the replay
// file, the context condition's references: demonstrations, goal images, the task input file, an
// earlier run's history, the operator message source) before anything is written, then turned
// into the robot, the providers and the options.
#pragma once

#include <array>
#include <filesystem>
#include <functional>
#include <iosfwd>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "gptpolicy/agent/episode.hpp"
#include "gptpolicy/context/demonstration.hpp"
#include "gptpolicy/context/operator_messages.hpp"
#include "gptpolicy/context/run_history.hpp"
#include "gptpolicy/context/task_input.hpp"
#include "gptpolicy/perception/image.hpp"
#include "gptpolicy/providers/model_api.hpp"
#include "gptpolicy/robot/bridge/remote_robot.hpp"
#include "gptpolicy/sim/sim_robot.hpp"
#include "gptpolicy/sim/task.hpp"

namespace gptpolicy::agent {

//! A task's own prepared demonstration (demo.json) for one condition, and how it was found.
struct TaskDemonstration {
  std::filesystem::path dir;
  std::string preparation;  //!< "new" or "cached"
};

//! Produces a task's own demonstration for a demonstration condition (the CLI's task
//! references); throws ConfigError naming the option.
using TaskDemonstrationSource = std::function<TaskDemonstration(
    const sim::Task& task, const robot::RobotProfile& profile, const std::string& condition)>;

//! The options of `gptpolicy run` as plain values (defaults are the command's).
struct EpisodeConfig {
  std::string instruction;  //!< empty: the task's own
  std::string task = "arrange_t_shape";
  unsigned seed = 0;
  //! Empty: the task's default (hri for an interactive task, goal_image when the task has a
  //! goal image, else none).
  std::string context;
  std::string policy = "scripted";
  std::string model, base_url;
  std::string robot = "yam";
  int max_decisions = 100;
  int max_protocol_errors = 3;
  std::string out;  //!< empty: runs/<time>-<task>-<policy>-seed<N>
  std::string replay;
  std::string label = "auto";
  double video_fps = 10.0;
  bool return_home = false;
  bool stop_on_success = false;  //!< end when the simulator's check passes (eval: on)
  std::string tool_mode = "native";
  std::string history = "bounded 8";
  std::string key_file;
  double timeout_s = 600.0;
  int retries = 2;
  double retry_deadline_s = 300.0;
  int max_output_tokens = 4096;
  std::string max_tokens_field = "max_completion_tokens";  //!< openai-chat output limit field
  std::string review_policy;                               //!< empty: no completion review
  std::string review_model, review_base_url;
  int max_reviews = 2;
  std::string demo;               //!< --demo DIR: a prepared demonstration
  std::string input;              //!< --input TASK.json: instruction and references
  std::string history_from;       //!< --history-from RUN: an earlier run's retained turns
  std::string operator_messages;  //!< --operator-messages PATH: a file or FIFO
  //! --think-time S: simulated time held per decision (< 0: the default, see ThinkTime).
  double think_time_s = -1.0;
  std::string tools;  //!< --tools "+wait[,+NAME...]": optional tools offered besides the seven
  //! --sim-depth: the simulator reads depth with every observation and locate_point reports it.
  bool simulator_depth = false;
  //! --robot-url ws://HOST:PORT: the robot is a bridge server's (issue 18); its welcome gives
  //! the profile, and a simulator server's the task and the seed.
  std::string robot_url;
  std::string robot_token_file;  //!< --robot-token-file: the shared token (mode 0600)
  //! With --robot-url: --robot, --task and --seed were not given, so the server's are used (a
  //! given one must be the server's; a given seed resets the server's scene to it).
  bool robot_from_server = false, task_from_server = false, seed_from_server = false;
  //! Set by `gptpolicy mcp` (policy "mcp"): an agent drives the episode through MCP, and the
  //! caller gives the provider (EpisodeSetup::use_provider).
  bool mcp_server = false;
  //! Without a demonstration given, a demonstration condition shows the task's own from here
  //! (called last in validate, after every other check); unset: --demo or --input is needed.
  TaskDemonstrationSource task_demonstration;
};

//! A configuration that cannot run: names the option (e.g. "--history") and why.
class ConfigError : public std::invalid_argument {
 public:
  ConfigError(std::string option, const std::string& why)
      : std::invalid_argument(option + ": " + why), option_(std::move(option)) {}
  const std::string& option() const { return option_; }

 private:
  std::string option_;
};

//! The policies `run` accepts (header-only: campaign plans check them in the fuzz build too).
inline constexpr std::array<std::string_view, 7> kPolicyNames = {
    "scripted", "noop", "replay", "human", "openai-responses", "openai-chat", "anthropic"};
//! The policies among them that call a model API (they need --model).
inline constexpr std::array<std::string_view, 3> kModelPolicyNames = {"openai-responses",
                                                                      "openai-chat", "anthropic"};

//! Context conditions and policies the command line accepts.
const std::vector<std::string>& context_names();
const std::vector<std::string>& policy_names();
bool is_offline_policy(const std::string& policy);

//! The model API options of a model policy (the key resolved). Throws ConfigError.
providers::ModelApiOptions model_api_options(const EpisodeConfig& c);

//! How the episode is labelled after it ended.
enum class LabelMode { simulator, human };

//! A demonstration as this episode shows it.
struct ShownDemonstration {
  context::Demonstration demo;
  context::DemoMode mode = context::DemoMode::video;
  std::string origin;  //!< "--demo" or the input entry ("demonstrations[0]")
  std::string path;    //!< as given (resolved against the input file for entries)
  //! Raw videos of an input entry prepared at set-up (heuristic selector, no model call): the
  //! videos, how ("new" or "cached"; "" for a prepared demonstration), where the preparation is
  //! (the preparation cache, or a temporary directory removed with the last copy of this), and
  //! the run's copy relative to the run directory ("inputs/demonstrations_0").
  std::vector<std::string> videos;
  std::string preparation;
  std::filesystem::path prepared_dir;
  std::shared_ptr<const std::filesystem::path> temporary;
  std::string run_copy;
  std::vector<std::string> warnings;  //!< partly decoded videos, log oddities
};

//! Where raw input videos are prepared and kept, keyed by their content, the action log, the
//! mode and the instruction: $XDG_CACHE_HOME/gptpolicy/prepared (empty without a cache
//! directory: a temporary directory per run).
std::filesystem::path default_preparation_cache_dir();

//! A goal image given as a file (the task's own rendered goal needs the simulator).
struct GoalImageFile {
  perception::Image image;
  std::string caption;  //!< "" : the default
  std::string origin;   //!< the input entry ("goal_images[0]")
  std::string path;
};

//! Everything checked and loaded; nothing built that touches the simulator or the disk.
struct ValidatedConfig {
  EpisodeConfig plain;
  std::unique_ptr<sim::Task> task;
  robot::RobotProfile profile;
  std::string instruction;
  context::HistoryPolicy history;
  LabelMode label = LabelMode::simulator;
  std::optional<providers::ModelApiOptions> model;   //!< model API policies
  std::optional<providers::ModelApiOptions> review;  //!< with --review-policy
  std::filesystem::path run_dir;
  std::vector<std::string> texts;  //!< extra task text (--input), pinned first
  std::vector<ShownDemonstration> demonstrations;
  std::vector<GoalImageFile> goal_images;    //!< from --input; none: the task's rendered goal
  std::optional<context::RunHistory> prior;  //!< --history-from
  //! How time passes per decision: --think-time when given (fixed); in an interactive task the
  //! task's offline think time for scripted, noop and replay (fixed), the measured latency for
  //! the human and model policies; otherwise none.
  ThinkTime think_time = ThinkTime::none;
  double think_time_s = 0.0;
  std::vector<std::string> optional_tools;  //!< from --tools
  //! --robot-url: the connected robot server (welcome read, nothing moved or reset yet).
  std::shared_ptr<robot::bridge::RemoteRobot> remote;
};

//! What a scene actor says as an operator channel (source "simulated_human"); the actor must
//! outlive it.
std::unique_ptr<context::OperatorChannel> actor_message_channel(sim::SceneActor& actor);

//! The optional tool names of a --tools value ("+wait,+other"), checked against the catalog's
//! optional list; throws ConfigError("--tools", ...).
std::vector<std::string> parse_tools_option(const std::string& value);

//! Checks every value and loads the task and the robot profile; reads the key and the replay
//! file; writes nothing. Throws ConfigError naming the option.
ValidatedConfig validate(const EpisodeConfig& config);

//! The episode's objects, built from a validated configuration (still nothing written).
class EpisodeSetup {
 public:
  //! operator_fd / operator_out: the human policy's terminal (stdin, or a pipe in tests).
  EpisodeSetup(ValidatedConfig config, int operator_fd, std::ostream& operator_out);
  EpisodeSetup(const EpisodeSetup&) = delete;
  EpisodeSetup& operator=(const EpisodeSetup&) = delete;

  const ValidatedConfig& config() const { return config_; }
  const std::filesystem::path& run_dir() const { return config_.run_dir; }
  //! config.json: the resolved configuration (robot profile included); secrets are the
  //! recorder's to redact.
  nlohmann::json config_json() const;
  //! protocol.json: system instructions, tool catalog as sent, instruction, context, and the
  //! references: condition, demonstrations (path, source, mode, images), goal images, texts,
  //! earlier history, operator message source, image count.
  nlohmann::json protocol_json() const;
  //! Copies demonstrations prepared at set-up into the run directory (inputs/demonstrations_N),
  //! each through a temporary name renamed at the end; call once the run directory exists.
  //! Throws std::runtime_error naming the directory.
  void write_inputs() const;

  ~EpisodeSetup();
  //! The episode's robot: the simulator, or a bridge server's (--robot-url).
  robot::Robot& robot();
  //! The in-process simulator; nullptr with --robot-url.
  sim::SimRobot* simulator() { return sim_.get(); }
  //! The task's check on the scene now (in-process or the server's); no criterion without a
  //! simulator.
  sim::TaskCheck check_task() const;
  //! The episode's safety layer; its monitor is set on the robot for the episode's lifetime.
  EpisodeSafety& safety() { return *safety_; }
  const sim::Task& task() const { return *config_.task; }
  providers::Provider& provider() { return external_provider_ ? *external_provider_ : *provider_; }
  //! The provider of policy "mcp": the caller's MCP server (not owned; it outlives the episode,
  //! serving the client after the record is finished).
  void use_provider(providers::Provider& provider) { external_provider_ = &provider; }
  //! The MCP client as it introduced itself, recorded in config.json ("mcp").
  void set_mcp_client(nlohmann::json client) { mcp_client_ = std::move(client); }
  EpisodeOptions options() const;

  //! The final status fields: model outcome, labels (outcome, outcome_source), the simulator's
  //! check (always recorded beside a human label), timing. human_answer is the operator's
  //! reply to "did it succeed" with --label human.
  nlohmann::json final_status(const EpisodeResult& result,
                              const std::optional<std::string>& human_answer);

 private:
  //! The pinned reference blocks in order, and their summary for protocol.json.
  void build_references();

  ValidatedConfig config_;
  std::vector<context::Block> references_;
  std::unique_ptr<sim::SimRobot> sim_;  //!< null with a remote robot (config_.remote)
  std::unique_ptr<EpisodeSafety> safety_;
  std::unique_ptr<sim::SceneActor> actor_;  //!< an interactive task's simulated human
  std::unique_ptr<context::OperatorChannel> actor_messages_;
  std::unique_ptr<sim::Oracle> oracle_;
  std::unique_ptr<providers::Provider> provider_;
  providers::Provider* external_provider_ = nullptr;
  std::unique_ptr<providers::Provider> reviewer_;
  std::unique_ptr<context::FileOperatorChannel> message_file_;
  //! The runner polls it through the options' pointer, hence mutable.
  mutable context::CombinedOperatorChannel messages_;
  nlohmann::json references_json_ = nlohmann::json::object();
  nlohmann::json mcp_client_;
};

//! Median of the values (0 for none).
double median(std::vector<double> values);

}  // namespace gptpolicy::agent
