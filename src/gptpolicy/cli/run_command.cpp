// `gptpolicy run`, `gptpolicy check`, `gptpolicy view`: one simulated episode end to end.
#include <unistd.h>

#include <csignal>
#include <iomanip>
#include <iostream>
#include <map>
#include <optional>
#include <sstream>

#include "gptpolicy/agent/episode_setup.hpp"
#include "gptpolicy/bounded_read.hpp"
#include "gptpolicy/cli/commands.hpp"
#include "gptpolicy/cli/episode_command.hpp"
#include "gptpolicy/cli/task_references.hpp"
#include "gptpolicy/interrupt.hpp"
#include "gptpolicy/record/run_recorder.hpp"
#include "gptpolicy/robot/bridge/preflight.hpp"

namespace gptpolicy::cli {
namespace {

using nlohmann::json;

using agent::EpisodeConfig;

// Forwards the runner's reports to the run directory and draws the progress line.
class RecorderObserver : public agent::EpisodeObserver {
 public:
  RecorderObserver(record::RunRecorder& rec, bool tty) : rec_(rec), tty_(tty) {}
  void event(json e) override {
    if (e.value("type", "") == "tool_result" && e.contains("result")) last_feedback_ = e["result"];
    rec_.event(std::move(e));
  }
  //! The F7 feedback of the last tool call (null before the first).
  const json& last_feedback() const { return last_feedback_; }
  void frame(int step, const std::string& camera, const std::vector<std::uint8_t>& jpeg,
             agent::FrameSource source) override {
    rec_.frame(step, camera, jpeg,
               source == agent::FrameSource::review ? record::FrameKind::review
                                                    : record::FrameKind::observation);
  }
  void usage(const json& call) override { rec_.usage(call); }
  void progress(const json& s) override {
    rec_.status(s);
    std::ostringstream line;
    line << "step " << s.value("step", 0) << "  decisions " << s.value("decisions", 0) << "  last "
         << s.value("last_tool", "") << "  sim " << std::fixed << std::setprecision(1)
         << s.value("sim_time_s", 0.0) << " s  wall " << rec_.elapsed_s() << " s";
    if (tty_)
      std::cerr << "\r\033[K" << line.str() << std::flush;
    else
      std::cerr << line.str() << "\n";
  }
  void end_line() {
    if (tty_) std::cerr << "\n";
  }

 private:
  record::RunRecorder& rec_;
  bool tty_;
  json last_feedback_;
};

// Video frames at fps of simulated time, from the simulator's own observer hook.
void record_video(agent::EpisodeSetup& setup, record::RunRecorder& recorder, double fps) {
  if (fps <= 0.0 || !setup.simulator()) return;
  setup.simulator()->set_observer(1.0 / fps, [&recorder](sim::SimRobot& r) {
    for (const auto& f : r.capture())
      recorder.video_frame(f.camera, perception::encode_jpeg(f.image, 80));
  });
}

// `check --robot-url`: exit 1 unless every pre-flight check passes.
void preflight_robot(const std::string& url, const std::string& token_file, bool as_json) {
  namespace bridge = robot::bridge;
  bridge::RemoteOptions o;
  o.client = "gptpolicy check";
  bridge::Endpoint endpoint;
  try {
    endpoint = bridge::parse_robot_url(url);
    if (!token_file.empty()) o.token = bridge::read_token_file(token_file);
  } catch (const std::exception& e) {
    throw CLI::ValidationError("--robot-url", e.what());
  }
  std::unique_ptr<bridge::RemoteRobot> remote;
  try {
    remote = bridge::RemoteRobot::connect(endpoint, o);
  } catch (const std::exception& e) {
    std::cerr << "gptpolicy check: " << e.what() << "\n";
    throw CLI::RuntimeError(1);
  }
  const auto report = bridge::preflight(*remote);
  if (as_json) {
    std::cout << report.to_json().dump(2) << "\n";
  } else {
    for (const auto& ch : report.checks)
      std::cout << (ch.ok ? "ok    " : "FAIL  ") << ch.name << ": " << ch.detail << "\n";
    std::cout << (report.ok() ? "pre-flight: ok" : "pre-flight: FAILED (nothing was moved)") << "\n";
  }
  if (!report.ok()) throw CLI::RuntimeError(1);
}

}  // namespace

int run_episode(const EpisodeConfig& config, const EpisodeHooks& hooks) {
  // Everything is checked and built before the run directory exists.
  agent::EpisodeSetup setup(agent::validate(config), STDIN_FILENO, std::cerr);
  if (hooks.prepare && !hooks.prepare(setup)) return 0;
  if (const auto& prior = setup.config().prior)
    for (const auto& w : prior->warnings) std::cerr << "gptpolicy: --history-from: " << w << "\n";
  for (const auto& d : setup.config().demonstrations)
    for (const auto& w : d.warnings) std::cerr << "gptpolicy: " << d.origin << ": " << w << "\n";
  record::RunRecorder recorder(setup.run_dir(), setup.config_json(), setup.protocol_json());
  setup.write_inputs();
  RecorderObserver observer(recorder, ::isatty(STDERR_FILENO));
  // The video is the simulator's own sampling; over the bridge the record keeps the frames the
  // model was sent.
  const double video_fps = setup.simulator() ? config.video_fps : 0.0;
  if (!setup.simulator() && config.video_fps > 0.0)
    std::cerr << "gptpolicy: --robot-url: no video is recorded over the bridge (frames/ has "
                 "every observation)\n";
  record_video(setup, recorder, video_fps);

  agent::EpisodeRunner runner(setup.robot(), setup.provider(), observer, setup.options());
  std::optional<interrupt::SigintScope> sigint;
  sigint.emplace();
  agent::EpisodeResult result;
  try {
    for (const auto& b : setup.options().references)  // kept for the viewer
      if (b.kind == context::Block::Kind::image)
        recorder.reference_image(b.label, b.source, b.camera, b.jpeg);
      else
        recorder.reference_text(b.text);
    result = runner.run();
  } catch (const record::WriteError& e) {
    // The references could not be kept: the episode does not start, and the record says why.
    result.model_outcome = agent::ModelOutcome::fault;
    result.message = e.what();
  }
  observer.end_line();
  if (setup.simulator()) setup.simulator()->set_observer(0.0, nullptr);

  // The handler stays through the label prompt: Ctrl+C there leaves the run unlabeled, finished.
  std::optional<std::string> answer;
  if (setup.config().label == agent::LabelMode::human && !interrupt::requested()) {
    std::cerr << "Did the episode succeed? [y/n] " << std::flush;
    answer = read_line_unbuffered(STDIN_FILENO);
  }
  sigint.reset();
  json final_status = setup.final_status(result, answer);
  if (!recorder.write_error().empty()) final_status["record_error"] = recorder.write_error();
  try {
    recorder.event({{"type", "outcome"},
                    {"step", result.decisions},
                    {"outcome", final_status["outcome"]},
                    {"outcome_source", final_status["outcome_source"]}});
  } catch (const record::WriteError&) {
    // Already known: the run ended as a fault and status.json says why.
  }
  recorder.finish(final_status, video_fps);
  // Only now, with the record complete: a client told the episode ended may kill the server.
  if (hooks.ended) hooks.ended(result, observer.last_feedback());
  std::ostream& out = hooks.summary ? *hooks.summary : std::cout;
  out << "run: " << setup.run_dir().string() << "\n"
      << "outcome: " << final_status["outcome"].get<std::string>() << " ("
      << final_status["outcome_source"].get<std::string>() << "), model outcome "
      << agent::to_string(result.model_outcome) << "\n"
      << "decisions: " << result.decisions << "\n"
      << std::fixed << std::setprecision(1) << "simulated time: " << result.sim_time_s
      << " s, wall time: " << recorder.elapsed_s() << " s\n"
      << std::setprecision(1)
      << "host overhead per decision (median): " << 1000.0 * agent::median(result.host_overhead_s)
      << " ms\n"
      << "viewer: " << (setup.run_dir() / "viewer.html").string() << "\n";
  if (result.model_outcome == agent::ModelOutcome::fault)
    std::cerr << "gptpolicy: the episode ended in a fault: " << result.message << "\n";
  return 0;
}

// The options of an episode that every policy shares (run and mcp): task, scene, budget,
// record, context inputs and the interaction switches.
void add_episode_options(CLI::App* cmd, const std::shared_ptr<EpisodeConfig>& o) {
  cmd->add_option("instruction", o->instruction, "Task instruction (default: the task's own)");
  cmd->add_option("--task", o->task, "Task id (gptpolicy tasks)")->capture_default_str();
  cmd->add_option("--seed", o->seed, "Seed of the initial state")->capture_default_str();
  cmd->add_option(
         "--context", o->context,
         "Context condition (default: hri for an interactive task, goal_image for a task with a "
         "goal image, else none)")
      ->check(CLI::IsMember(agent::context_names()));
  cmd->add_option("--robot", o->robot, "yam, arx_x5, or a profile .json")->capture_default_str();
  cmd->add_option("--max-decisions", o->max_decisions, "Decision budget")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--max-protocol-errors", o->max_protocol_errors,
                  "Consecutive refused replies that end the episode")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--out", o->out, "Run directory (default: runs/<time>-<task>-<policy>-seed<N>)");
  cmd->add_option("--video-fps", o->video_fps, "Video frames per simulated second (0: none)")
      ->capture_default_str();
  cmd->add_flag("--return-home", o->return_home, "Move both arms home at the end");
  cmd->add_option("--stop-on-success", o->stop_on_success,
                  "on: end the episode as soon as the simulator's check passes (as the paper's "
                  "trials end); off: the model decides")
      ->transform(
          CLI::CheckedTransformer(std::map<std::string, bool>{{"on", true}, {"off", false}}))
      ->default_str("off");
  cmd->add_option("--demo", o->demo,
                  "Prepared demonstration DIR (demo.json) for human_video, robot_video, "
                  "robot_video_action");
  cmd->add_option("--input", o->input,
                  "Task input TASK.json: instruction, goal images, demonstrations, extra text "
                  "(docs/run.md)");
  cmd->add_option("--history-from", o->history_from,
                  "Earlier run directory whose retained turns start the episode (self_history, "
                  "hri)");
  cmd->add_option("--operator-messages", o->operator_messages,
                  "File or FIFO of operator messages, one per line (hri)");
  cmd->add_option("--think-time", o->think_time_s,
                  "Simulated seconds the arms hold per decision while the scene goes on "
                  "(default: interactive tasks only, the task's offline think time for scripted, "
                  "noop and replay, the measured latency otherwise)")
      ->check(CLI::Range(0.0, 60.0));
  cmd->add_option("--tools", o->tools,
                  "Optional tools offered besides the paper's seven, e.g. +wait (off by default)");
  cmd->add_option("--robot-url", o->robot_url,
                  "Drive a robot server instead of the in-process simulator: ws://HOST:PORT "
                  "(gptpolicy sim serve, or a hardware server; docs/bridge.md). Its task, seed "
                  "and robot are used unless given");
  cmd->add_option("--robot-token-file", o->robot_token_file,
                  "File (mode 0600) with the server's shared token; a server off loopback "
                  "requires one");
  cmd->add_flag("--sim-depth", o->simulator_depth,
                "Simulator only: locate_point also reads the depth at the pixel (source "
                "simulator_depth); off by default, as the paper's RGB robots have none");
}

void take_server_defaults(const CLI::App& cmd, EpisodeConfig& o) {
  if (o.robot_url.empty()) return;
  o.task_from_server = cmd.count("--task") == 0;
  o.seed_from_server = cmd.count("--seed") == 0;
  o.robot_from_server = cmd.count("--robot") == 0;
}

void add_run_commands(CLI::App& app) {
  auto o = std::make_shared<EpisodeConfig>();
  auto* run = app.add_subcommand("run", "Run one episode in the simulator");
  add_episode_options(run, o);
  run->add_option("--policy", o->policy, "Policy")
      ->check(CLI::IsMember(agent::policy_names()))
      ->capture_default_str();
  run->add_option("--model", o->model, "Model name (model API policies)");
  run->add_option("--base-url", o->base_url, "API base URL (model API policies)");
  run->add_option("--replay", o->replay, "Replies file for --policy replay (one per line)");
  run->add_option("--label", o->label, "auto (simulator checker) or human (ask after the episode)")
      ->check(CLI::IsMember({"auto", "human"}))
      ->capture_default_str();
  run->add_option("--tool-mode", o->tool_mode,
                  "native tool calls, or json (one JSON object in text)")
      ->check(CLI::IsMember({"native", "json"}))
      ->capture_default_str();
  run->add_option("--history", o->history,
                  "bounded K [TOKENS] (default: pinned references, K recent exchanges, older ones "
                  "summarized, within a token budget), full, \"live-window K\", \"summarize N\" or "
                  "stateless")
      ->capture_default_str();
  run->add_option("--key-file", o->key_file, "API key file (mode 0600) instead of the environment");
  run->add_option("--timeout", o->timeout_s, "Request timeout (s)")->capture_default_str();
  run->add_option("--retries", o->retries, "Retries of a retryable API failure per decision")
      ->capture_default_str();
  run->add_option("--retry-deadline", o->retry_deadline_s,
                  "No retry after this long on one decision (s)")
      ->capture_default_str();
  run->add_option("--max-output-tokens", o->max_output_tokens, "Output token limit per call")
      ->capture_default_str();
  run->add_option(
         "--max-tokens-field", o->max_tokens_field,
         "openai-chat output limit field (max_tokens for servers that lack max_completion_tokens)")
      ->check(CLI::IsMember({"max_completion_tokens", "max_tokens"}))
      ->capture_default_str();
  run->add_option("--review-policy", o->review_policy,
                  "Model API for a separate completion review of done (default: none)")
      ->check(CLI::IsMember({"openai-responses", "openai-chat", "anthropic"}));
  run->add_option("--review-model", o->review_model, "Review model (default: --model)");
  run->add_option("--review-base-url", o->review_base_url,
                  "Review API base URL (default: --base-url)");
  run->add_option("--max-reviews", o->max_reviews, "Completion reviews per episode")
      ->capture_default_str();

  // `check`: the configuration loads; with --ping, one minimal request to the provider.
  auto c = std::make_shared<EpisodeConfig>();
  auto ping = std::make_shared<bool>(false);
  auto* check = app.add_subcommand("check", "Validate the configuration (and --ping the provider)");
  check->add_option("--policy", c->policy, "Policy")
      ->check(CLI::IsMember(agent::policy_names()))
      ->capture_default_str();
  check->add_option("--model", c->model, "Model name");
  check->add_option("--base-url", c->base_url, "API base URL");
  check->add_option("--robot", c->robot, "Robot profile")->capture_default_str();
  check->add_option("--task", c->task, "Task")->capture_default_str();
  check->add_option("--key-file", c->key_file, "API key file (mode 0600)");
  check->add_option("--timeout", c->timeout_s, "Request timeout (s)")->capture_default_str();
  check->add_flag("--ping", *ping, "Make one minimal request to the provider");
  auto robot_url = std::make_shared<std::string>();
  auto token_file = std::make_shared<std::string>();
  auto as_json = std::make_shared<bool>(false);
  check->add_option("--robot-url", *robot_url,
                    "Pre-flight a robot server (ws://HOST:PORT): protocol, profile, joint limits, "
                    "TCP and base calibration, camera streams; nothing moves");
  check->add_option("--robot-token-file", *token_file, "The server's shared token (mode 0600)");
  check->add_flag("--json", *as_json, "With --robot-url: the report as JSON");
  check->callback([c, ping, robot_url, token_file, as_json] {
    if (!robot_url->empty()) {
      preflight_robot(*robot_url, *token_file, *as_json);
      return;
    }
    const auto profile = robot::load_robot_profile(c->robot);
    std::cout << "robot profile: " << profile.name << " (" << profile.model.dof()
              << " joints per arm)\n";
    std::cout << "tool catalog: "
              << protocol::ToolCatalog::builtin(protocol::Embodiment::bimanual).tools().size()
              << " tools\n";
    std::cout << "task: " << sim::make_task(c->task)->id() << "\n";
    context::load_system_prompt();
    if (agent::is_offline_policy(c->policy)) {
      std::cout << "policy: " << c->policy << " (offline)\n";
      return;
    }
    auto opts = agent::model_api_options(*c);
    opts.max_output_tokens = 16;
    opts.tool_mode = "json";
    auto provider = providers::make_model_provider(opts);
    std::cout << "policy: " << c->policy << ", model " << opts.model << ", "
              << opts.to_json()["base_url"].get<std::string>() << ", key "
              << (opts.api_key.empty() ? "none" : "set") << "\n";
    if (!*ping) return;
    context::Conversation conv;
    conv.system = "Reply with the word ok.";
    context::Turn t;
    t.blocks.push_back(context::Block::make_text("ping"));
    conv.turns.push_back(t);
    const auto r = provider->decide(conv);
    if (!r) {
      std::cout << "ping: failed: " << providers::to_string(r.error().code) << ": "
                << r.error().message << "\n";
      throw CLI::RuntimeError(1);
    }
    std::cout << "ping: ok (" << std::fixed << std::setprecision(2)
              << r->usage.value("latency_s", 0.0) << " s)\n";
  });
  run->callback([o, run] {
    take_server_defaults(*run, *o);
    // A demonstration condition without --demo / --input shows the task's own reference.
    o->task_demonstration = task_demonstration_source(o->robot, std::cerr);
    run_episode(*o);
  });

  auto view_dir = std::make_shared<std::string>();
  auto recover = std::make_shared<bool>(false);
  auto* view = app.add_subcommand("view", "Write a run's viewer.html (and recover a crashed run)");
  view->add_option("run", *view_dir, "Run directory")->required()->check(CLI::ExistingDirectory);
  view->add_flag("--recover", *recover, "Encode leftover videos and mark a crashed run");
  view->callback([view_dir, recover] {
    if (*recover) {
      const auto status = record::recover(*view_dir);
      std::cout << "state: " << status.value("state", "?") << "\n";
      if (status.contains("video_errors") && status["video_errors"].is_array())
        for (const auto& v : status["video_errors"])  // the parts of these videos were kept
          std::cout << "video not recovered: " << v.dump() << "\n";
    } else {
      record::write_viewer(*view_dir);
    }
    std::cout << (std::filesystem::path(*view_dir) / "viewer.html").string() << "\n";
  });
}

}  // namespace gptpolicy::cli
