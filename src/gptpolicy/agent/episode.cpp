#include "gptpolicy/agent/episode.hpp"

#include <chrono>
#include <thread>

#include "gptpolicy/data_paths.hpp"
#include "gptpolicy/perception/image.hpp"
#include "gptpolicy/protocol/envelope.hpp"

namespace gptpolicy::agent {
namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

protocol::ArmState to_state(const robot::ArmMeasurement& m) {
  protocol::ArmState s;
  s.joint_pos.assign(m.joint_pos.data(), m.joint_pos.data() + m.joint_pos.size());
  s.joint_vel.assign(m.joint_vel.data(), m.joint_vel.data() + m.joint_vel.size());
  s.joint_torque.assign(m.joint_torque.data(), m.joint_torque.data() + m.joint_torque.size());
  s.tcp = m.tcp;
  s.gripper_m = m.gripper_m;
  s.gripper_normalized = m.gripper_normalized;
  s.gripper_command_normalized = m.gripper_command_normalized;
  s.gripper_vel = m.gripper_velocity;
  s.gripper_torque = m.gripper_torque;
  s.gravity_compensation = true;
  s.stamp_s = m.stamp_s;
  return s;
}

// F1 orders the wrist views before the top view.
int camera_rank(const std::string& c) { return c == "left_wrist" ? 0 : c == "right_wrist" ? 1 : 2; }

}  // namespace

std::atomic<bool> EpisodeRunner::interrupted_{false};

void EpisodeRunner::request_interrupt() { interrupted_ = true; }
void EpisodeRunner::clear_interrupt() { interrupted_ = false; }

EpisodeRunner::EpisodeRunner(robot::Robot& robot, providers::Provider& provider,
                             EpisodeObserver& observer, EpisodeOptions options)
    : robot_(robot), provider_(provider), observer_(observer), options_(std::move(options)),
      executor_(robot) {}

void EpisodeRunner::pause(double seconds) const {
  const auto until = Clock::now() + std::chrono::duration<double>(seconds);
  while (Clock::now() < until && !interrupted_)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
}

void EpisodeRunner::observe(int step, const std::optional<json>& previous_result,
                            context::Conversation& conversation) {
  const auto state = robot_.measure();
  auto frames = robot_.capture();
  std::sort(frames.begin(), frames.end(), [](const auto& a, const auto& b) {
    return camera_rank(a.camera) < camera_rank(b.camera);
  });
  executor_.remember_cameras(step, frames);
  protocol::Observation obs;
  obs.instruction = options_.instruction;
  obs.env_step = step;
  obs.previous_result = previous_result;
  for (const auto& s : state) obs.arms.emplace_back(s.arm, to_state(s));
  context::Turn turn;
  std::vector<context::Block> images;
  for (const auto& f : frames) {
    const std::string id = "live_" + f.camera;
    obs.images.push_back({f.camera, id, f.image.width, f.image.height, f.capture_s});
    auto jpeg = perception::encode_jpeg(f.image, options_.jpeg_quality);
    observer_.frame(step, f.camera, jpeg);
    images.push_back(context::Block::make_image(std::move(jpeg), id, "live", f.camera, false, f.image.width, f.image.height));
  }
  const json envelope = protocol::build_envelope(obs);
  turn.blocks.push_back(context::Block::make_text(envelope.dump()));
  for (auto& b : images) turn.blocks.push_back(std::move(b));
  conversation.turns.push_back(std::move(turn));
  conversation.step = step;
  observer_.event({{"type", "observation"}, {"step", step}, {"envelope", envelope}});
}

std::optional<std::string> EpisodeRunner::review(const protocol::Done& done, int step) {
  context::Conversation c;
  c.system = context::load_system_prompt((asset_dir() / "prompts" / "review.md").string());
  c.step = step;
  observe(step, std::nullopt, c);
  c.turns.back().blocks.insert(c.turns.back().blocks.begin(),
                               context::Block::make_text("Robot's summary: " + done.summary));
  ++reviews_;
  const auto reply = options_.reviewer->decide(c);
  json verdict = json::object();
  std::string outcome = "accept", reason;
  if (!reply) {
    reason = "review unavailable (" + reply.error().message + "); done stands";
  } else {
    const auto obj = protocol::extract_object(reply->text);
    if (obj && obj->value("verdict", "") == "reject") outcome = "reject";
    reason = obj ? obj->value("reason", "") : "unreadable review reply; done stands";
    verdict = {{"raw", reply->text}};
  }
  verdict.update({{"type", "completion_review"}, {"step", step}, {"verdict", outcome},
                  {"reason", reason}, {"review", reviews_}});
  observer_.event(verdict);
  if (outcome == "reject") return reason.empty() ? "the reviewer did not see the task done" : reason;
  return std::nullopt;
}

EpisodeResult EpisodeRunner::run() {
  EpisodeResult result;
  const auto& catalog = protocol::ToolCatalog::builtin(options_.embodiment);
  context::Conversation conversation;
  conversation.system = context::load_system_prompt();
  conversation.tools = catalog.to_json();
  if (!options_.references.empty()) {
    context::Turn refs;
    refs.blocks = options_.references;
    conversation.turns.push_back(std::move(refs));
  }
  const double sim_start = robot_.now();
  observer_.event({{"type", "episode_start"}, {"step", 0}, {"instruction", options_.instruction},
                   {"provider", provider_.name()}, {"robot", robot_.profile().name},
                   {"max_decisions", options_.max_decisions}});
  std::optional<json> previous_result;
  int consecutive_errors = 0;
  std::string last_tool;
  auto finish = [&](std::string outcome, std::string message) {
    result.model_outcome = std::move(outcome);
    result.message = std::move(message);
  };

  for (int step = 0;; ++step) {
    if (interrupted_) {
      robot_.stop();
      finish("interrupted", "the operator interrupted the episode");
      break;
    }
    if (result.decisions >= options_.max_decisions) {
      finish("budget", "the decision budget of " + std::to_string(options_.max_decisions) + " is spent");
      break;
    }
    // Observation: state, images, envelope (F1).
    const auto host_start = Clock::now();
    observe(step, previous_result, conversation);
    double host = seconds_since(host_start);

    // Decision.
    const auto call_start = Clock::now();
    auto reply = provider_.decide(context::apply_history(conversation, options_.history));
    int retries = 0;
    while (!reply && reply.error().retryable && !interrupted_ && retries < options_.retry.max_retries) {
      const double delay = providers::retry_delay_s(options_.retry, retries, reply.error().retry_after_s, rng_);
      if (seconds_since(call_start) + delay > options_.retry.total_deadline_s) break;
      observer_.event({{"type", "provider_retry"}, {"step", step}, {"attempt", retries + 1},
                       {"code", providers::to_string(reply.error().code)}, {"message", reply.error().message}, {"delay_s", delay}});
      pause(delay);
      // The same step again, from a fresh observation; nothing has moved.
      conversation.turns.pop_back();
      observe(step, previous_result, conversation);
      ++retries;
      reply = provider_.decide(context::apply_history(conversation, options_.history));
    }
    const double latency = seconds_since(call_start);
    if (!reply) {
      const auto& e = reply.error();
      observer_.event({{"type", "provider_error"}, {"step", step}, {"code", providers::to_string(e.code)}, {"message", e.message}});
      if (e.code == providers::ProviderErrorCode::replay_exhausted) finish("replay_exhausted", e.message);
      else if (e.code == providers::ProviderErrorCode::interrupted) finish("interrupted", e.message);
      else finish("fault", "provider " + provider_.name() + ": " + e.message);
      break;
    }
    ++result.decisions;
    json usage = reply->usage;
    usage["step"] = step;
    usage["latency_s"] = latency;
    usage["retries"] = retries;
    observer_.usage(usage);

    const auto parse_start = Clock::now();
    Expected<protocol::ToolCall, protocol::Rejection> call =
        reply->tool_calls > 1
            ? Expected<protocol::ToolCall, protocol::Rejection>(unexpected(protocol::Rejection{
                  protocol::Reason::multiple_objects,
                  std::to_string(reply->tool_calls) + " tool calls in one reply; call exactly one tool per decision", ""}))
        : reply->tool_name
            ? protocol::normalize_call(*reply->tool_name, reply->tool_arguments, catalog, options_.limits)
            : protocol::normalize_reply(reply->text, catalog, options_.limits);
    json decision = {{"type", "decision"}, {"step", step}, {"raw", reply->text}, {"latency_s", latency}};
    if (reply->tool_name) decision["native_call"] = {{"name", *reply->tool_name}, {"arguments", reply->tool_arguments}};
    context::Turn answer;
    answer.role = context::Turn::Role::assistant;
    answer.blocks.push_back(context::Block::make_text(reply->text));
    answer.call_id = reply->call_id;
    if (reply->tool_name) {
      answer.tool_name = *reply->tool_name;
      answer.tool_arguments = reply->tool_arguments;
      answer.api_items = reply->api_items;
    }
    conversation.turns.push_back(std::move(answer));

    protocol::ToolResult tool_result;
    bool ends = false;
    std::optional<robot::Fault> fault;
    double motion_s = 0.0;
    if (!call) {
      decision["rejection"] = protocol::to_json(call.error());
      observer_.event(decision);
      tool_result = protocol::rejected("", call.error());
      host += seconds_since(parse_start);
      ++consecutive_errors;
      last_tool = "(rejected)";
    } else {
      consecutive_errors = 0;
      decision["request"] = call->to_json();
      observer_.event(decision);
      last_tool = call->name;
      host += seconds_since(parse_start);
      const auto exec_start = Clock::now();
      Execution ex = executor_.execute(*call, step);
      // Planning counts as host time; executing the motion on the robot does not.
      motion_s = ex.dispatch_wall_s;
      host += seconds_since(exec_start) - motion_s;
      tool_result = std::move(ex.result);
      ends = ex.ends_episode;
      fault = ex.fault;
      const auto* done_request = std::get_if<protocol::Done>(&call->request);
      if (ends && done_request && options_.reviewer && reviews_ < options_.max_reviews) {
        if (auto why = review(*done_request, step)) {
          // An unconfirmed done goes back to the loop as the result of done.
          tool_result = protocol::rejected("done", {protocol::Reason::completion_rejected,
                                                    "completion review: " + *why, ""});
          ends = false;
        }
      }
      if (ends) {
        if (const auto* d = std::get_if<protocol::Done>(&call->request)) finish("done", d->summary);
        if (const auto* g = std::get_if<protocol::GiveUp>(&call->request)) finish("give_up", g->reason);
      }
    }
    const auto record_start = Clock::now();
    const json feedback = protocol::build_feedback(tool_result);
    observer_.event({{"type", "tool_result"}, {"step", step}, {"result", feedback},
                     {"trace", tool_result.trace}, {"sim_time_s", robot_.now() - sim_start}});
    previous_result = feedback;
    context::Turn tool_turn;
    tool_turn.role = context::Turn::Role::tool;
    tool_turn.call_id = conversation.turns.back().call_id;
    tool_turn.is_error = tool_result.status == protocol::ResultStatus::rejected;
    tool_turn.blocks.push_back(context::Block::make_text(feedback.dump()));
    conversation.turns.push_back(std::move(tool_turn));
    observer_.progress({{"state", "running"}, {"step", step}, {"decisions", result.decisions},
                        {"last_tool", last_tool}, {"sim_time_s", robot_.now() - sim_start}});
    host += seconds_since(record_start);
    result.host_overhead_s.push_back(host);
    observer_.event({{"type", "timing"}, {"step", step}, {"host_s", host}, {"model_s", latency},
                     {"motion_wall_s", motion_s}});
    if (fault) {
      finish("fault", fault->code + ": " + fault->message);
      break;
    }
    if (ends) break;
    if (consecutive_errors >= options_.max_consecutive_protocol_errors) {
      finish("protocol_error", std::to_string(consecutive_errors) + " consecutive replies were refused");
      break;
    }
  }
  if (options_.return_home && result.model_outcome != "fault") {
    auto home = executor_.return_home();
    observer_.event({{"type", "return_home"}, {"step", result.decisions},
                     {"result", protocol::build_feedback(home.result)}});
  }
  result.sim_time_s = robot_.now() - sim_start;
  observer_.event({{"type", "episode_end"}, {"step", result.decisions},
                   {"model_outcome", result.model_outcome}, {"message", result.message},
                   {"decisions", result.decisions}, {"sim_time_s", result.sim_time_s}});
  return result;
}

}  // namespace gptpolicy::agent
