// The closed loop of the paper (Eq. 1): observe, ask the provider, normalize and validate the
// reply, execute, feed the result back; until done, give_up, the budget, a fault, repeated
// protocol errors, the end of a replay, or an interrupt.
#pragma once

#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "gptpolicy/agent/executor.hpp"
#include "gptpolicy/agent/outcome.hpp"
#include "gptpolicy/context/conversation.hpp"
#include "gptpolicy/context/history.hpp"
#include "gptpolicy/context/operator_channel.hpp"
#include "gptpolicy/providers/provider.hpp"
#include "gptpolicy/providers/retry.hpp"
#include "gptpolicy/robot/robot.hpp"

namespace gptpolicy::agent {

//! How simulated time passes while the policy decides (issue 13): not at all (the paper's
//! tasks), a fixed time per decision (--think-time, deterministic), or the measured latency.
enum class ThinkTime { none, fixed, measured };

struct EpisodeOptions {
  std::string instruction{};
  protocol::Embodiment embodiment = protocol::Embodiment::bimanual;
  int max_decisions = 100;
  int max_consecutive_protocol_errors = 3;
  bool return_home = false;
  int jpeg_quality = 85;
  protocol::ReplyLimits limits{};
  double video_fps = 0.0;  //!< 0: no video frames are passed to the observer
  //! Reference inputs shown before the live observation (goal image, demonstrations).
  std::vector<context::Block> references{};
  //! Retained turns of an earlier run, shown after the references (--history-from).
  std::vector<context::Turn> prior_turns{};
  //! Live operator messages and human cues, polled before every observation (hri).
  context::OperatorChannel* operator_channel = nullptr;
  providers::RetryPolicy retry{};  //!< retries of retryable provider failures
  //! Asked after every decision: true ends the episode as task_success (the simulator's check
  //! passed; the paper's trials end there). Empty: the model decides when to stop.
  std::function<bool()> task_succeeded{};
  //! What of the interaction each request carries.
  context::HistoryPolicy history = context::default_history_policy();
  providers::Provider* reviewer = nullptr;  //!< completion review of done (paper), optional
  int max_reviews = 2;                      //!< reviews per episode; later done requests stand
  //! The episode's safety layer (issue 16); nullptr: the executor builds its own.
  EpisodeSafety* safety = nullptr;
  //! After each reply and before it is executed, the arms hold while simulated time advances by
  //! the think time, so that the scene (a simulated human) goes on meanwhile.
  ThinkTime think_time = ThinkTime::none;
  double think_time_s = 0.0;        //!< ThinkTime::fixed
  double max_think_time_s = 120.0;  //!< ThinkTime::measured: the latency is capped here
  //! Optional tools of the catalog offered besides the paper's seven (--tools +wait).
  std::vector<std::string> optional_tools{};
  //! locate_point also answers with the depth at the pixel (the robot captures depth images).
  bool simulator_depth = false;
};

//! Whose eyes a frame was captured for: the decision's observation or the completion review.
enum class FrameSource { observation, review };

//! Where the runner reports what happens (the run recorder implements it). Any method may
//! throw (a failed write); the runner then ends the episode as fault.
class EpisodeObserver {
 public:
  virtual ~EpisodeObserver() = default;
  //! One event: {"type", "step", ...}; the observer stamps "t".
  virtual void event(nlohmann::json e) = 0;
  //! A JPEG exactly as sent to the model (or to the reviewer).
  virtual void frame(int step, const std::string& camera, const std::vector<std::uint8_t>& jpeg,
                     FrameSource source) = 0;
  //! Progress after every decision: {"state", "step", "decisions", "last_tool", ...}.
  virtual void progress(const nlohmann::json& status) = 0;
  //! One provider call's usage.
  virtual void usage(const nlohmann::json& call) = 0;
};

struct EpisodeResult {
  ModelOutcome model_outcome = ModelOutcome::fault;
  int decisions = 0;
  double sim_time_s = 0.0;
  std::string message;                  //!< the model's summary / reason, or the fault
  std::vector<double> host_overhead_s;  //!< per decision, without model latency and motion
};

//! The system instructions of an episode: the prompt (assets/prompts/system.md, which names the
//! seven tools), plus a line per optional tool the run offers, with its description, and a line
//! saying that locate_point also reads depth when the run has simulator depth; the profile's
//! embodiment note (its "prompt_note": a mobile robot's cameras and body) after the prompt.
std::string episode_system_prompt(const protocol::ToolCatalog& catalog,
                                  const std::vector<std::string>& optional_tools,
                                  bool simulator_depth = false,
                                  const std::string& embodiment_note = "");

class EpisodeRunner {
 public:
  EpisodeRunner(robot::Robot& robot, providers::Provider& provider, EpisodeObserver& observer,
                EpisodeOptions options);
  //! Runs to an end. An exception from the robot, the simulator, the provider or the observer
  //! ends the episode as fault with its text; interrupt::request() (Ctrl+C) ends it as
  //! interrupted after stopping the arms. Never throws a std::exception.
  EpisodeResult run();

 private:
  //! What one episode carries from step to step.
  struct Loop {
    context::Conversation conversation;
    std::optional<nlohmann::json> previous_result;
    int consecutive_errors = 0;
    std::string last_tool;
    double sim_start = 0.0;
    bool ended = false;
    EpisodeResult result;
  };
  //! The provider's answer for a step, after retries.
  struct Decision {
    Expected<providers::Reply, providers::ProviderError> reply;
    double latency_s = 0.0;
    int retries = 0;
  };
  //! What executing (or refusing) a reply did.
  struct Action {
    protocol::ToolResult result;
    bool ends = false;
    std::optional<robot::Fault> fault;
    double motion_s = 0.0;
    std::optional<ModelOutcome> outcome;  //!< done / give_up when ends
    std::string message;
  };

  robot::Robot& robot_;
  providers::Provider& provider_;
  EpisodeObserver& observer_;
  EpisodeOptions options_;
  Executor executor_;
  std::mt19937 rng_{12345};  //!< retry jitter
  int reviews_ = 0;
  std::vector<context::OperatorMessage> pending_messages_;  //!< arrived for this step
  const protocol::ToolCatalog& catalog_;  //!< the seven tools and the enabled optional ones

  void begin(Loop& loop);
  //! Holds the arms for the decision's think time (interactive tasks) and records it.
  void think(int step, double latency_s);
  //! One decision: observe, ask, validate, execute, feed back, and decide whether it ended.
  void step(Loop& loop, int step);
  //! Stops the arms and ends the episode as interrupted when the operator asked; true then.
  bool stop_if_interrupted(Loop& loop);
  Decision ask(Loop& loop, int step);
  //! The conversation as the history policy sends it; records a history_warning event when
  //! images were left out by the per-request cap or the budget cannot be met.
  context::Conversation request(const context::Conversation& conversation, int step);
  //! Records a provider failure and ends the episode by its code.
  void end_on_provider_error(Loop& loop, int step, const providers::ProviderError& e);
  //! Counts the decision and records its usage.
  void record_usage(Loop& loop, int step, const Decision& d);
  //! Validates the reply, records the decision and appends the assistant turn.
  Expected<protocol::ToolCall, protocol::Rejection> take_reply(Loop& loop, int step,
                                                               const Decision& d);
  //! Ends the episode after a step when it should end (interrupt, fault, done, errors).
  void judge(Loop& loop, const Action& action);
  //! The reply as a validated tool call, or why it was refused.
  Expected<protocol::ToolCall, protocol::Rejection> validate(const providers::Reply& reply) const;
  Action act(const protocol::ToolCall& call, int step);
  //! Records the result, appends it to the conversation and reports progress.
  void feed_back(Loop& loop, int step, const protocol::ToolResult& result);
  void end(Loop& loop, ModelOutcome outcome, std::string message);
  //! Return home (when asked and safe) and the episode_end event.
  void close(Loop& loop);

  //! Captures state and images for a step and appends the observation turn (F1 + images).
  void observe(int step, const std::optional<nlohmann::json>& previous_result,
               context::Conversation& conversation, FrameSource source);
  //! A separate review of a done request from a fresh observation: nullopt accepts, a value
  //! is the rejection reason.
  std::optional<std::string> review(const protocol::Done& done, int step);
  //! Sleeps up to seconds, waking at once on an interrupt.
  static void pause(double seconds);
};

}  // namespace gptpolicy::agent
