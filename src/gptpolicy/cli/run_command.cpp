// `gptpolicy run`, `gptpolicy tasks`, `gptpolicy view`: one simulated episode end to end.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <ctime>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "gptpolicy/agent/episode.hpp"
#include "gptpolicy/cli/commands.hpp"
#include "gptpolicy/context/conversation.hpp"
#include "gptpolicy/providers/model_api.hpp"
#include "gptpolicy/providers/offline.hpp"
#include "gptpolicy/record/run_recorder.hpp"
#include "gptpolicy/sim/oracle.hpp"
#include "gptpolicy/sim/sim_robot.hpp"
#include "gptpolicy/sim/task.hpp"

namespace gptpolicy::cli {
namespace {

using nlohmann::json;

struct RunOptions {
  std::string instruction;
  std::string task = "arrange_t_shape";
  unsigned seed = 0;
  std::string context = "goal_image";
  std::string policy = "scripted";
  std::string model, base_url;
  std::string robot = "yam";
  int max_decisions = 100;
  int max_protocol_errors = 3;
  std::string out;
  std::string replay;
  std::string label = "auto";
  double video_fps = 10.0;
  bool return_home = false;
  std::string tool_mode = "native";
  std::string history = "full";
  std::string key_file;
  double timeout_s = 600.0;
  int retries = 2;
  double retry_deadline_s = 300.0;
  int max_output_tokens = 4096;
  std::string review_policy;  //!< empty: no completion review
  std::string review_model, review_base_url;
  int max_reviews = 2;
};

const std::vector<std::string> kContexts = {"none", "human_video", "robot_video",
                                            "robot_video_action", "goal_image", "self_history", "hri"};
const std::vector<std::string> kPolicies = {"scripted", "noop", "replay", "human",
                                            "openai-responses", "openai-chat", "anthropic"};

std::string timestamp() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  localtime_r(&now, &tm);
  std::ostringstream ss;
  ss << std::put_time(&tm, "%Y%m%d-%H%M%S");
  return ss.str();
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

// Forwards the runner's reports to the run directory and draws the progress line.
class RecorderObserver : public agent::EpisodeObserver {
 public:
  RecorderObserver(record::RunRecorder& rec, bool tty) : rec_(rec), tty_(tty) {}
  void event(json e) override { rec_.event(std::move(e)); }
  void frame(int step, const std::string& camera, const std::vector<std::uint8_t>& jpeg) override {
    rec_.frame(step, camera, jpeg);
  }
  void usage(const json& call) override { rec_.usage(call); }
  void progress(const json& s) override {
    rec_.status(s);
    std::ostringstream line;
    line << "step " << s.value("step", 0) << "  decisions " << s.value("decisions", 0) << "  last "
         << s.value("last_tool", "") << "  sim " << std::fixed << std::setprecision(1)
         << s.value("sim_time_s", 0.0) << " s  wall " << rec_.elapsed_s() << " s";
    if (tty_) std::cerr << "\r\033[K" << line.str() << std::flush;
    else std::cerr << line.str() << "\n";
  }
  void end_line() {
    if (tty_) std::cerr << "\n";
  }

 private:
  record::RunRecorder& rec_;
  bool tty_;
};

void on_sigint(int) { agent::EpisodeRunner::request_interrupt(); }

providers::ModelApiOptions model_options(const RunOptions& o) {
  providers::ModelApiOptions m;
  m.api = o.policy;
  m.model = o.model;
  if (m.model.empty())
    throw std::invalid_argument("--policy " + o.policy + " needs --model (the vendor's model name)");
  m.base_url = o.base_url;
  m.tool_mode = o.tool_mode;
  m.timeout_s = o.timeout_s;
  m.max_output_tokens = o.max_output_tokens;
  // A local OpenAI-compatible server may need no key.
  const bool local = o.policy == "openai-chat" && !o.base_url.empty() &&
                     o.base_url.find("api.openai.com") == std::string::npos;
  try {
    m.api_key = providers::resolve_api_key(o.policy, o.key_file);
  } catch (const std::exception&) {
    if (!local) throw;
  }
  return m;
}


std::unique_ptr<providers::Provider> make_provider(const RunOptions& o, sim::SimRobot& robot,
                                                   const sim::Task& task,
                                                   std::unique_ptr<sim::PickPlaceOracle>& oracle) {
  if (o.policy == "scripted") {
    if (!task.has_targets())
      throw std::invalid_argument("task " + task.id() + " has no scripted oracle (no block targets)");
    oracle = std::make_unique<sim::PickPlaceOracle>(task, robot);
    auto* raw = oracle.get();
    return std::make_unique<providers::ScriptedProvider>([raw] { return raw->next_reply(); });
  }
  if (o.policy == "noop") return std::make_unique<providers::NoopProvider>();
  if (o.policy == "replay") {
    if (o.replay.empty()) throw std::invalid_argument("--policy replay needs --replay FILE");
    return std::make_unique<providers::ReplayProvider>(o.replay);
  }
  if (o.policy == "human") return std::make_unique<providers::HumanProvider>(std::cin, std::cerr);
  return providers::make_model_provider(model_options(o));
}

int run_episode(const RunOptions& o) {
  const auto task = sim::make_task(o.task);
  auto profile = motion::load_robot_profile(o.robot);
  const std::string instruction = o.instruction.empty() ? task->instruction() : o.instruction;

  std::vector<context::Block> references;
  if (o.context == "goal_image") {
    references.push_back(context::Block::make_text(
        "Target image of the desired final arrangement (a reference, not the live scene):", true));
    references.push_back(context::Block::make_image(
        perception::encode_jpeg(task->render_goal(profile), 85), "goal_top", "goal", "top", true));
  } else if (o.context != "none") {
    throw std::invalid_argument("context " + o.context +
                                " is not available in this build yet; available: none, goal_image");
  }

  sim::SimRobot robot(profile, task->objects_xml());
  task->reset(robot, o.seed);
  std::unique_ptr<sim::PickPlaceOracle> oracle;
  auto provider = make_provider(o, robot, *task, oracle);
  std::unique_ptr<providers::Provider> reviewer;
  if (!o.review_policy.empty()) {
    RunOptions r = o;
    r.policy = o.review_policy;
    r.model = o.review_model.empty() ? o.model : o.review_model;
    r.base_url = o.review_base_url.empty() ? o.base_url : o.review_base_url;
    r.tool_mode = "json";  // the review answers with a verdict object, not a tool call
    reviewer = providers::make_model_provider(model_options(r));
  }

  const std::filesystem::path dir =
      o.out.empty() ? std::filesystem::path("runs") /
                          (timestamp() + "-" + o.task + "-" + o.policy + "-seed" + std::to_string(o.seed))
                    : std::filesystem::path(o.out);
  const auto& catalog = protocol::ToolCatalog::builtin(protocol::Embodiment::bimanual);
  const json config = {{"task", o.task}, {"seed", o.seed}, {"context", o.context},
                       {"policy", o.policy}, {"model", o.model}, {"base_url", o.base_url},
                       {"robot", profile.name}, {"robot_profile", profile.resolved},
                       {"max_decisions", o.max_decisions},
                       {"max_consecutive_protocol_errors", o.max_protocol_errors},
                       {"replay", o.replay}, {"label", o.label}, {"video_fps", o.video_fps},
                       {"return_home", o.return_home}, {"instruction", instruction},
                       {"tool_mode", o.tool_mode}, {"history", o.history}, {"timeout_s", o.timeout_s},
                       {"retries", o.retries}, {"retry_deadline_s", o.retry_deadline_s},
                       {"key_file", o.key_file.empty() ? json(nullptr) : json(o.key_file)},
                       {"review_policy", o.review_policy}, {"review_model", o.review_model},
                       {"max_reviews", o.max_reviews}};
  const json protocol = {{"system", context::load_system_prompt()},
                         {"tools", catalog.to_json()},
                         {"instruction", instruction},
                         {"references", o.context}};
  record::RunRecorder recorder(dir, config, protocol);
  for (const auto& b : references)  // kept for the viewer
    if (b.kind == context::Block::Kind::image)
      recorder.reference_image(b.label, b.source, b.camera, b.jpeg);
    else
      recorder.reference_text(b.text);
  RecorderObserver observer(recorder, ::isatty(STDERR_FILENO));
  if (o.video_fps > 0.0)
    robot.set_observer(1.0 / o.video_fps, [&recorder](sim::SimRobot& r) {
      for (const auto& f : r.capture()) recorder.video_frame(f.camera, perception::encode_jpeg(f.image, 80));
    });

  agent::EpisodeOptions eo;
  eo.instruction = instruction;
  eo.max_decisions = o.max_decisions;
  eo.max_consecutive_protocol_errors = o.max_protocol_errors;
  eo.return_home = o.return_home;
  eo.references = references;
  eo.history = context::parse_history_policy(o.history);
  eo.retry.max_retries = o.retries;
  eo.retry.total_deadline_s = o.retry_deadline_s;
  eo.reviewer = reviewer.get();
  eo.max_reviews = o.max_reviews;
  agent::EpisodeRunner runner(robot, *provider, observer, eo);
  agent::EpisodeRunner::clear_interrupt();
  auto previous = std::signal(SIGINT, on_sigint);
  const auto result = runner.run();
  std::signal(SIGINT, previous);
  observer.end_line();
  robot.set_observer(0.0, nullptr);

  // Labels: the simulator's checker, or the operator; the model's done never is one.
  json final_status = {{"model_outcome", result.model_outcome}, {"decisions", result.decisions},
                       {"sim_time_s", result.sim_time_s}, {"message", result.message},
                       {"host_overhead_median_s", median(result.host_overhead_s)},
                       {"safety", {{"collision_checked", false}}}};
  if (result.model_outcome == "fault") final_status["error"] = result.message;
  const auto check = task->check(robot);
  if (o.label == "human") {
    std::cerr << "Did the episode succeed? [y/n] " << std::flush;
    std::string answer;
    std::getline(std::cin, answer);
    const bool yes = !answer.empty() && (answer[0] == 'y' || answer[0] == 'Y');
    final_status["outcome"] = answer.empty() ? "unlabeled" : (yes ? "success" : "failure");
    final_status["outcome_source"] = answer.empty() ? "none" : "human";
  } else if (check.has_criterion) {
    final_status["outcome"] = check.success ? "success" : "failure";
    final_status["outcome_source"] = "simulator";
    final_status["task_check"] = check.details;
  } else {
    final_status["outcome"] = "unlabeled";
    final_status["outcome_source"] = "none";
  }
  recorder.event({{"type", "outcome"}, {"step", result.decisions},
                  {"outcome", final_status["outcome"]},
                  {"outcome_source", final_status["outcome_source"]}});
  recorder.finish(final_status, o.video_fps);
  std::cout << "run: " << dir.string() << "\n"
            << "outcome: " << final_status["outcome"].get<std::string>() << " ("
            << final_status["outcome_source"].get<std::string>() << "), model outcome "
            << result.model_outcome << "\n"
            << "decisions: " << result.decisions << "\n"
            << std::fixed << std::setprecision(1) << "simulated time: " << result.sim_time_s
            << " s, wall time: " << recorder.elapsed_s() << " s\n"
            << std::setprecision(1) << "host overhead per decision (median): "
            << 1000.0 * median(result.host_overhead_s) << " ms\n"
            << "viewer: " << (dir / "viewer.html").string() << "\n";
  return 0;
}

}  // namespace

void add_run_commands(CLI::App& app) {
  auto o = std::make_shared<RunOptions>();
  auto* run = app.add_subcommand("run", "Run one episode in the simulator");
  run->add_option("instruction", o->instruction, "Task instruction (default: the task's own)");
  run->add_option("--task", o->task, "Task id (gptpolicy tasks)")->capture_default_str();
  run->add_option("--seed", o->seed, "Seed of the initial state")->capture_default_str();
  run->add_option("--context", o->context, "Context condition")
      ->check(CLI::IsMember(kContexts))
      ->capture_default_str();
  run->add_option("--policy", o->policy, "Policy")->check(CLI::IsMember(kPolicies))->capture_default_str();
  run->add_option("--model", o->model, "Model name (model API policies)");
  run->add_option("--base-url", o->base_url, "API base URL (model API policies)");
  run->add_option("--robot", o->robot, "yam, arx_x5, or a profile .json")->capture_default_str();
  run->add_option("--max-decisions", o->max_decisions, "Decision budget")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  run->add_option("--max-protocol-errors", o->max_protocol_errors,
                  "Consecutive refused replies that end the episode")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  run->add_option("--out", o->out, "Run directory (default: runs/<time>-<task>-<policy>-seed<N>)");
  run->add_option("--replay", o->replay, "Replies file for --policy replay (one per line)");
  run->add_option("--label", o->label, "auto (simulator checker) or human (ask after the episode)")
      ->check(CLI::IsMember({"auto", "human"}))
      ->capture_default_str();
  run->add_option("--video-fps", o->video_fps, "Video frames per simulated second (0: none)")
      ->capture_default_str();
  run->add_flag("--return-home", o->return_home, "Move both arms home at the end");
  run->add_option("--tool-mode", o->tool_mode, "native tool calls, or json (one JSON object in text)")
      ->check(CLI::IsMember({"native", "json"}))
      ->capture_default_str();
  run->add_option("--history", o->history, "full, \"live-window K\", \"summarize N\" or stateless")
      ->capture_default_str();
  run->add_option("--key-file", o->key_file, "API key file (mode 0600) instead of the environment");
  run->add_option("--timeout", o->timeout_s, "Request timeout (s)")->capture_default_str();
  run->add_option("--retries", o->retries, "Retries of a retryable API failure per decision")
      ->capture_default_str();
  run->add_option("--retry-deadline", o->retry_deadline_s, "No retry after this long on one decision (s)")
      ->capture_default_str();
  run->add_option("--max-output-tokens", o->max_output_tokens, "Output token limit per call")
      ->capture_default_str();
  run->add_option("--review-policy", o->review_policy,
                  "Model API for a separate completion review of done (default: none)")
      ->check(CLI::IsMember({"openai-responses", "openai-chat", "anthropic"}));
  run->add_option("--review-model", o->review_model, "Review model (default: --model)");
  run->add_option("--review-base-url", o->review_base_url, "Review API base URL (default: --base-url)");
  run->add_option("--max-reviews", o->max_reviews, "Completion reviews per episode")->capture_default_str();

  // `check`: the configuration loads; with --ping, one minimal request to the provider.
  auto c = std::make_shared<RunOptions>();
  auto ping = std::make_shared<bool>(false);
  auto* check = app.add_subcommand("check", "Validate the configuration (and --ping the provider)");
  check->add_option("--policy", c->policy, "Policy")->check(CLI::IsMember(kPolicies))->capture_default_str();
  check->add_option("--model", c->model, "Model name");
  check->add_option("--base-url", c->base_url, "API base URL");
  check->add_option("--robot", c->robot, "Robot profile")->capture_default_str();
  check->add_option("--task", c->task, "Task")->capture_default_str();
  check->add_option("--key-file", c->key_file, "API key file (mode 0600)");
  check->add_option("--timeout", c->timeout_s, "Request timeout (s)")->capture_default_str();
  check->add_flag("--ping", *ping, "Make one minimal request to the provider");
  check->callback([c, ping] {
    const auto profile = motion::load_robot_profile(c->robot);
    std::cout << "robot profile: " << profile.name << " (" << profile.model.dof() << " joints per arm)\n";
    std::cout << "tool catalog: " << protocol::ToolCatalog::builtin(protocol::Embodiment::bimanual).tools().size()
              << " tools\n";
    std::cout << "task: " << sim::make_task(c->task)->id() << "\n";
    context::load_system_prompt();
    if (c->policy == "scripted" || c->policy == "noop" || c->policy == "replay" || c->policy == "human") {
      std::cout << "policy: " << c->policy << " (offline)\n";
      return;
    }
    auto opts = model_options(*c);
    opts.max_output_tokens = 16;
    opts.tool_mode = "json";
    auto provider = providers::make_model_provider(opts);
    std::cout << "policy: " << c->policy << ", model " << opts.model << ", " << opts.to_json()["base_url"].get<std::string>()
              << ", key " << (opts.api_key.empty() ? "none" : "set") << "\n";
    if (!*ping) return;
    context::Conversation conv;
    conv.system = "Reply with the word ok.";
    context::Turn t;
    t.blocks.push_back(context::Block::make_text("ping"));
    conv.turns.push_back(t);
    const auto r = provider->decide(conv);
    if (!r) {
      std::cout << "ping: failed: " << r.error().code << ": " << r.error().message << "\n";
      throw CLI::RuntimeError(1);
    }
    std::cout << "ping: ok (" << std::fixed << std::setprecision(2) << r->usage.value("latency_s", 0.0) << " s)\n";
  });
  run->callback([o] { run_episode(*o); });

  auto json_out = std::make_shared<bool>(false);
  auto* tasks = app.add_subcommand("tasks", "List the tasks");
  tasks->add_flag("--json", *json_out, "As JSON");
  tasks->callback([json_out] {
    json all = json::array();
    for (const auto& id : sim::task_ids()) {
      const auto t = sim::make_task(id);
      all.push_back({{"id", id}, {"title", t->title()}, {"instruction", t->instruction()},
                     {"success_criterion", t->has_targets()}});
      if (!*json_out) std::cout << id << "\t" << t->title() << "\n";
    }
    if (*json_out) std::cout << all.dump(2) << "\n";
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
