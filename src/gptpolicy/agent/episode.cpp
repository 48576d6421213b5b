#include "gptpolicy/agent/episode.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "gptpolicy/context/goal_image.hpp"
#include "gptpolicy/context/reference_budget.hpp"
#include "gptpolicy/data_paths.hpp"
#include "gptpolicy/interrupt.hpp"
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
int camera_rank(const std::string& c) {
  for (int i = 0; const char* name : {"left_wrist", "right_wrist", "top", "head", "chest"}) {
    if (c == name) return i;
    ++i;
  }
  return 5;
}

const char* const kInterrupted = "the operator interrupted the episode";

// What the tool turn answers a call with: the status, and where the full feedback is.
json result_pointer(const json& feedback) {
  json pointer = {{"status", feedback.contains("status") ? feedback["status"] : json("?")},
                  {"feedback", "previous_result of the next observation"}};
  if (feedback.contains("tool")) pointer["tool"] = feedback["tool"];
  if (feedback.contains("reason")) pointer["reason"] = feedback["reason"];
  return pointer;
}

// The embodiment's own tools (a mobile body's) are offered whatever the caller listed.
EpisodeOptions with_embodiment_tools(EpisodeOptions o, const robot::Robot& robot) {
  for (const auto& t : robot.profile().tools)
    if (std::find(o.optional_tools.begin(), o.optional_tools.end(), t) == o.optional_tools.end())
      o.optional_tools.push_back(t);
  return o;
}

}  // namespace

EpisodeRunner::EpisodeRunner(robot::Robot& robot, providers::Provider& provider,
                             EpisodeObserver& observer, EpisodeOptions options)
    : robot_(robot),
      provider_(provider),
      observer_(observer),
      options_(with_embodiment_tools(std::move(options), robot)),
      executor_(robot, options_.safety),
      catalog_(protocol::ToolCatalog::builtin(options_.embodiment, options_.optional_tools)) {}

std::string episode_system_prompt(const protocol::ToolCatalog& catalog,
                                  const std::vector<std::string>& optional_tools,
                                  bool simulator_depth, const std::string& embodiment_note) {
  std::string prompt = context::load_system_prompt();
  if (!embodiment_note.empty()) prompt += "\n\n" + embodiment_note;
  for (const auto& name : optional_tools)
    if (const auto* tool = catalog.find(name))
      prompt += "\n\nThis run also offers the tool " + name + ": " + tool->description;
  if (simulator_depth)
    prompt +=
        "\n\nThis simulated run also measures depth: a locate_point answer has \"depth\" "
        "(source simulator_depth) with the distance to the surface at the pixel and its position "
        "in each arm's base frame, and sets metric_position_available when it found a surface.";
  return prompt;
}

void EpisodeRunner::think(int step, double latency_s) {
  if (options_.think_time == ThinkTime::none) return;
  const bool fixed = options_.think_time == ThinkTime::fixed;
  const double seconds =
      fixed ? options_.think_time_s : std::clamp(latency_s, 0.0, options_.max_think_time_s);
  const double start = robot_.now();
  robot_.hold(seconds);
  observer_.event({{"type", "think_time"},
                   {"step", step},
                   {"source", fixed ? "fixed" : "measured"},
                   {"seconds", robot_.now() - start}});
}

void EpisodeRunner::pause(double seconds) {
  const int ms = static_cast<int>(std::ceil(std::max(0.0, seconds) * 1000.0));
  // The wake pipe never carries data of its own: this returns on the interrupt or the timeout.
  if (interrupt::wake_fd() >= 0) {
    interrupt::wait_readable(interrupt::wake_fd(), ms);
    return;
  }
  const auto until = Clock::now() + std::chrono::milliseconds(ms);
  while (Clock::now() < until && !interrupt::requested()) interrupt::wait_readable(-1, 20);
}

void EpisodeRunner::observe(int step, const std::optional<json>& previous_result,
                            context::Conversation& conversation, FrameSource source) {
  const auto state = robot_.measure();
  auto frames = robot_.capture();
  std::sort(frames.begin(), frames.end(), [](const auto& a, const auto& b) {
    return camera_rank(a.camera) < camera_rank(b.camera);
  });
  // locate_point's reference_step refers to what the model saw, not the reviewer.
  if (source == FrameSource::observation) executor_.remember_cameras(step, frames);
  protocol::Observation obs;
  obs.instruction = options_.instruction;
  obs.env_step = step;
  obs.previous_result = previous_result;
  for (const auto& s : state) obs.arms.emplace_back(s.arm, to_state(s));
  // A mobile body's joints (issue 14): where the base stands, the waist's lean, the head.
  if (const auto body = robot_.measure_body(); body && robot_.profile().body) {
    json b = json::object();
    const auto& joints = robot_.profile().body->joints;
    for (size_t i = 0; i < joints.size(); ++i)
      b[joints[i].name] = body->position[static_cast<Eigen::Index>(i)];
    obs.body = b;
  }
  context::Turn turn;
  std::vector<context::Block> images;
  for (const auto& f : frames) {
    const std::string id = "live_" + f.camera;
    obs.images.push_back({f.camera, id, f.image.width, f.image.height, f.capture_s});
    auto jpeg = perception::encode_jpeg(f.image, options_.jpeg_quality);
    observer_.frame(step, f.camera, jpeg, source);
    images.push_back(context::Block::make_image(std::move(jpeg), id, "live", f.camera, false,
                                                f.image.width, f.image.height));
  }
  const json envelope = protocol::build_envelope(obs);
  // F5: live messages come before the observation they arrived with, each its own block; a
  // retried step shows them again.
  if (source == FrameSource::observation)
    for (const auto& m : pending_messages_) {
      auto block = context::Block::make_text("Operator message (" + m.source + "): " + m.text);
      block.source = m.source;
      turn.blocks.push_back(std::move(block));
    }
  turn.blocks.push_back(context::Block::make_text(envelope.dump()));
  for (auto& b : images) turn.blocks.push_back(std::move(b));
  conversation.turns.push_back(std::move(turn));
  conversation.step = step;
  // The calibration of every image as captured (wrist cameras move): intrinsics, distortion and
  // the camera's pose in each arm's base frame, for locate_point and for offline geometry.
  std::vector<std::pair<std::string, geometry::Pose>> bases;
  const auto mounts = robot_.arm_mounts();
  for (size_t i = 0; i < mounts.size(); ++i)
    bases.emplace_back(robot_.profile().arms[i].name, mounts[i]);
  json cameras = json::object();
  for (const auto& f : frames) cameras[f.camera] = f.model.to_json(bases);
  observer_.event({{"type", source == FrameSource::review ? "review_observation" : "observation"},
                   {"step", step},
                   {"envelope", envelope},
                   {"cameras", cameras}});
}

std::optional<std::string> EpisodeRunner::review(const protocol::Done& done, int step) {
  context::Conversation c;
  c.system = context::load_system_prompt((asset_dir() / "prompts" / "review.md").string());
  c.step = step;
  observe(step, std::nullopt, c, FrameSource::review);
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
    const auto field = [&](const char* key) {
      const auto it = obj->find(key);
      return it != obj->end() && it->is_string() ? it->get<std::string>() : std::string();
    };
    if (obj && obj->is_object() && field("verdict") == "reject") outcome = "reject";
    reason = obj && obj->is_object() ? field("reason") : "unreadable review reply; done stands";
    verdict = {{"raw", reply->text}};
  }
  verdict.update({{"type", "completion_review"},
                  {"step", step},
                  {"verdict", outcome},
                  {"reason", reason},
                  {"review", reviews_}});
  observer_.event(verdict);
  if (outcome == "reject")
    return reason.empty() ? "the reviewer did not see the task done" : reason;
  return std::nullopt;
}

void EpisodeRunner::end(Loop& loop, ModelOutcome outcome, std::string message) {
  loop.result.model_outcome = outcome;
  loop.result.message = std::move(message);
  loop.ended = true;
}

bool EpisodeRunner::stop_if_interrupted(Loop& loop) {
  if (!interrupt::requested()) return false;
  robot_.stop();
  end(loop, ModelOutcome::interrupted, kInterrupted);
  return true;
}

void EpisodeRunner::begin(Loop& loop) {
  loop.conversation.system =
      episode_system_prompt(catalog_, options_.optional_tools, options_.simulator_depth,
                            robot_.profile().prompt_note);
  loop.conversation.tools = catalog_.to_json();
  context::ReferenceFit fit;
  if (!options_.references.empty()) {
    context::Turn refs;
    // F4: with a goal image the instruction comes first, then the goal, then the live F1.
    refs.blocks = context::reference_blocks(options_.instruction, options_.references);
    // A bounded request keeps every reference image; large sets are shown smaller instead.
    fit = context::fit_references_for(options_.history, refs.blocks);
    loop.conversation.turns.push_back(std::move(refs));
  }
  for (const auto& t : options_.prior_turns) loop.conversation.turns.push_back(t);
  loop.sim_start = robot_.now();
  observer_.event({{"type", "episode_start"},
                   {"step", 0},
                   {"instruction", options_.instruction},
                   {"provider", provider_.name()},
                   {"robot", robot_.profile().name},
                   {"max_decisions", options_.max_decisions}});
  if (fit.resized > 0)
    observer_.event({{"type", "references_fitted"},
                     {"step", 0},
                     {"images", fit.images},
                     {"resized", fit.resized},
                     {"estimated_tokens_before", fit.tokens_before},
                     {"estimated_tokens_after", fit.tokens_after}});
}

context::Conversation EpisodeRunner::request(const context::Conversation& conversation, int step) {
  context::HistoryReport report;
  auto sent = context::apply_history(conversation, options_.history, &report);
  if (report.images_capped > 0 || report.over_budget) {
    std::string message;
    if (report.images_capped > 0)
      message = std::to_string(report.images_capped) + " older images left out: at most " +
                std::to_string(options_.history.max_images) + " images per request";
    if (report.over_budget)
      message += std::string(message.empty() ? "" : "; ") + "the references and the current " +
                 "observation alone exceed the token budget of " +
                 std::to_string(options_.history.token_budget);
    observer_.event({{"type", "history_warning"},
                     {"step", step},
                     {"policy", context::to_string(options_.history)},
                     {"images", report.images},
                     {"images_dropped", report.images_capped},
                     {"estimated_tokens", report.estimated_tokens},
                     {"message", message}});
  }
  return sent;
}

EpisodeRunner::Decision EpisodeRunner::ask(Loop& loop, int step) {
  const auto call_start = Clock::now();
  Decision d{provider_.decide(request(loop.conversation, step))};
  while (!d.reply && d.reply.error().retryable && !interrupt::requested() &&
         d.retries < options_.retry.max_retries) {
    const auto& e = d.reply.error();
    const double delay = providers::retry_delay_s(options_.retry, d.retries, e.retry_after_s, rng_);
    if (seconds_since(call_start) + delay > options_.retry.total_deadline_s) break;
    observer_.event({{"type", "provider_retry"},
                     {"step", step},
                     {"attempt", d.retries + 1},
                     {"code", providers::to_string(e.code)},
                     {"message", e.message},
                     {"delay_s", delay}});
    pause(delay);
    if (interrupt::requested()) break;
    // The same step again, from a fresh observation; nothing has moved.
    loop.conversation.turns.pop_back();
    observe(step, loop.previous_result, loop.conversation, FrameSource::observation);
    ++d.retries;
    d.reply = provider_.decide(request(loop.conversation, step));
  }
  d.latency_s = seconds_since(call_start);
  return d;
}

Expected<protocol::ToolCall, protocol::Rejection> EpisodeRunner::validate(
    const providers::Reply& reply) const {
  const auto& catalog = catalog_;
  if (reply.tool_calls > 1)
    return unexpected(
        protocol::Rejection{protocol::Reason::multiple_objects,
                            std::to_string(reply.tool_calls) +
                                " tool calls in one reply; call exactly one tool per decision",
                            ""});
  if (reply.tool_name)
    return protocol::normalize_call(*reply.tool_name, reply.tool_arguments, catalog,
                                    options_.limits);
  return protocol::normalize_reply(reply.text, catalog, options_.limits);
}

EpisodeRunner::Action EpisodeRunner::act(const protocol::ToolCall& call, int step) {
  Action a;
  Execution ex = executor_.execute(call, step);
  a.motion_s = ex.dispatch_wall_s;
  a.result = std::move(ex.result);
  a.ends = ex.ends_episode;
  a.fault = ex.fault;
  const auto* done = std::get_if<protocol::Done>(&call.request);
  if (a.ends && done && options_.reviewer && reviews_ < options_.max_reviews &&
      !interrupt::requested()) {
    if (auto why = review(*done, step)) {
      // An unconfirmed done goes back to the loop as the result of done.
      a.result = protocol::rejected(
          "done", {protocol::Reason::completion_rejected, "completion review: " + *why, ""});
      a.ends = false;
    }
  }
  if (a.ends) {
    if (done) a.outcome = ModelOutcome::done, a.message = done->summary;
    if (const auto* g = std::get_if<protocol::GiveUp>(&call.request))
      a.outcome = ModelOutcome::give_up, a.message = g->reason;
  }
  return a;
}

void EpisodeRunner::feed_back(Loop& loop, int step, const protocol::ToolResult& result) {
  const json feedback = protocol::build_feedback(result);
  observer_.event({{"type", "tool_result"},
                   {"step", step},
                   {"result", feedback},
                   {"trace", result.trace},
                   {"sim_time_s", robot_.now() - loop.sim_start}});
  loop.previous_result = feedback;
  context::Turn tool_turn;
  tool_turn.role = context::Turn::Role::tool;
  tool_turn.call_id = loop.conversation.turns.back().call_id;
  tool_turn.is_error = result.status == protocol::ResultStatus::rejected;
  // The full feedback reaches the model once, as previous_result of the next observation (F1,
  // F7); the tool turn answers the call with its status only.
  tool_turn.blocks.push_back(context::Block::make_text(result_pointer(feedback).dump()));
  loop.conversation.turns.push_back(std::move(tool_turn));
  observer_.progress({{"state", "running"},
                      {"step", step},
                      {"decisions", loop.result.decisions},
                      {"last_tool", loop.last_tool},
                      {"sim_time_s", robot_.now() - loop.sim_start}});
}

void EpisodeRunner::end_on_provider_error(Loop& loop, int step, const providers::ProviderError& e) {
  observer_.event({{"type", "provider_error"},
                   {"step", step},
                   {"code", providers::to_string(e.code)},
                   {"message", e.message}});
  if (stop_if_interrupted(loop)) return;
  if (e.code == providers::ProviderErrorCode::replay_exhausted)
    end(loop, ModelOutcome::replay_exhausted, e.message);
  else if (e.code == providers::ProviderErrorCode::interrupted)
    end(loop, ModelOutcome::interrupted, e.message);
  else if (e.code == providers::ProviderErrorCode::disconnected)
    end(loop, ModelOutcome::disconnected, e.message);
  else
    end(loop, ModelOutcome::fault, "provider " + provider_.name() + ": " + e.message);
}

void EpisodeRunner::record_usage(Loop& loop, int step, const Decision& d) {
  ++loop.result.decisions;
  json usage = d.reply->usage;
  usage["step"] = step;
  usage["latency_s"] = d.latency_s;
  usage["retries"] = d.retries;
  observer_.usage(usage);
}

Expected<protocol::ToolCall, protocol::Rejection> EpisodeRunner::take_reply(Loop& loop, int step,
                                                                            const Decision& d) {
  const providers::Reply& reply = *d.reply;
  auto call = validate(reply);
  json decision = {
      {"type", "decision"}, {"step", step}, {"raw", reply.text}, {"latency_s", d.latency_s}};
  if (reply.tool_name)
    decision["native_call"] = {{"name", *reply.tool_name}, {"arguments", reply.tool_arguments}};
  if (call)
    decision["request"] = call->to_json();
  else
    decision["rejection"] = protocol::to_json(call.error());
  observer_.event(decision);
  loop.conversation.turns.push_back(providers::assistant_turn(reply));
  loop.consecutive_errors = call ? 0 : loop.consecutive_errors + 1;
  loop.last_tool = call ? call->name : "(rejected)";
  return call;
}

void EpisodeRunner::judge(Loop& loop, const Action& action) {
  // An interrupt during the motion stops it; the stop is the operator's, not a fault.
  if (stop_if_interrupted(loop)) return;
  if (action.fault)
    return end(loop, ModelOutcome::fault, action.fault->code + ": " + action.fault->message);
  if (action.ends && action.outcome) return end(loop, *action.outcome, action.message);
  if (options_.task_succeeded && options_.task_succeeded())
    return end(loop, ModelOutcome::task_success, "the task's check passed after this decision");
  if (loop.consecutive_errors >= options_.max_consecutive_protocol_errors)
    end(loop, ModelOutcome::protocol_error,
        std::to_string(loop.consecutive_errors) + " consecutive replies were refused");
}

void EpisodeRunner::step(Loop& loop, int step) {
  if (stop_if_interrupted(loop)) return;
  if (loop.result.decisions >= options_.max_decisions)
    return end(loop, ModelOutcome::budget,
               "the decision budget of " + std::to_string(options_.max_decisions) + " is spent");
  // Observation: live messages, state, images, envelope (F1).
  const auto host_start = Clock::now();
  pending_messages_.clear();
  if (options_.operator_channel) pending_messages_ = options_.operator_channel->poll();
  for (const auto& m : pending_messages_)
    observer_.event({{"type", "operator_message"},
                     {"step", step},
                     {"source", m.source},
                     {"text", m.text},
                     {"arrived_s", m.t_s}});
  observe(step, loop.previous_result, loop.conversation, FrameSource::observation);
  double host = seconds_since(host_start);

  const Decision d = ask(loop, step);
  if (!d.reply) return end_on_provider_error(loop, step, d.reply.error());
  record_usage(loop, step, d);
  // A reply that arrives after Ctrl+C is recorded but never executed.
  if (stop_if_interrupted(loop)) return;
  // The scene went on while the policy decided; the reply acts on the world as it is now.
  think(step, d.latency_s);
  if (stop_if_interrupted(loop)) return;

  const auto parse_start = Clock::now();
  const auto call = take_reply(loop, step, d);
  host += seconds_since(parse_start);
  Action action;
  if (call) {
    const auto exec_start = Clock::now();
    action = act(*call, step);
    // Planning counts as host time; executing the motion on the robot does not.
    host += seconds_since(exec_start) - action.motion_s;
  } else {
    action.result = protocol::rejected("", call.error());
  }
  const auto record_start = Clock::now();
  feed_back(loop, step, action.result);
  host += seconds_since(record_start);
  loop.result.host_overhead_s.push_back(host);
  observer_.event({{"type", "timing"},
                   {"step", step},
                   {"host_s", host},
                   {"model_s", d.latency_s},
                   {"motion_wall_s", action.motion_s}});
  judge(loop, action);
}

void EpisodeRunner::close(Loop& loop) {
  EpisodeResult& r = loop.result;
  const bool may_move = r.model_outcome != ModelOutcome::fault &&
                        r.model_outcome != ModelOutcome::interrupted && !interrupt::requested();
  try {
    if (options_.return_home && may_move) {
      auto home = executor_.return_home();
      observer_.event({{"type", "return_home"},
                       {"step", r.decisions},
                       {"result", protocol::build_feedback(home.result)}});
      if (home.fault)
        end(loop, ModelOutcome::fault,
            "return home: " + home.fault->code + ": " + home.fault->message);
    }
  } catch (const std::exception& e) {
    end(loop, ModelOutcome::fault, std::string("return home: ") + e.what());
  }
  try {
    r.sim_time_s = robot_.now() - loop.sim_start;
  } catch (const std::exception&) {
  }
  try {
    observer_.event({{"type", "episode_end"},
                     {"step", r.decisions},
                     {"model_outcome", std::string(to_string(r.model_outcome))},
                     {"message", r.message},
                     {"decisions", r.decisions},
                     {"sim_time_s", r.sim_time_s}});
  } catch (const std::exception& e) {
    // The record could not take the last event: that is a fault unless one is already known.
    if (r.model_outcome != ModelOutcome::fault) end(loop, ModelOutcome::fault, e.what());
  }
}

EpisodeResult EpisodeRunner::run() {
  Loop loop;
  // The one guard: whatever throws ends the episode as a fault with a finished record.
  try {
    begin(loop);
    for (int s = 0; !loop.ended; ++s) step(loop, s);
  } catch (const std::exception& e) {
    end(loop, ModelOutcome::fault, e.what());
  } catch (...) {
    end(loop, ModelOutcome::fault, "unknown exception");
  }
  if (loop.result.model_outcome == ModelOutcome::fault) {
    try {
      robot_.stop();  // hold where the arms are
    } catch (...) {
    }
  }
  close(loop);
  return loop.result;
}

}  // namespace gptpolicy::agent
