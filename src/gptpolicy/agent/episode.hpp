// The closed loop of the paper (Eq. 1): observe, ask the provider, normalize and validate the
// reply, execute, feed the result back; until done, give_up, the budget, a fault, repeated
// protocol errors, the end of a replay, or an interrupt.
#pragma once

#include <atomic>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "gptpolicy/agent/executor.hpp"
#include "gptpolicy/context/conversation.hpp"
#include "gptpolicy/context/history.hpp"
#include "gptpolicy/providers/retry.hpp"
#include "gptpolicy/providers/provider.hpp"
#include "gptpolicy/robot/robot.hpp"

namespace gptpolicy::agent {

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
  providers::RetryPolicy retry{};        //!< retries of retryable provider failures
  context::HistoryPolicy history{};      //!< what of the interaction each request carries
  providers::Provider* reviewer = nullptr;  //!< completion review of done (paper), optional
  int max_reviews = 2;                   //!< reviews per episode; later done requests stand
};

//! Where the runner reports what happens (the run recorder implements it).
class EpisodeObserver {
 public:
  virtual ~EpisodeObserver() = default;
  //! One event: {"type", "step", ...}; the observer stamps "t".
  virtual void event(nlohmann::json e) = 0;
  //! A JPEG exactly as sent to the model.
  virtual void frame(int step, const std::string& camera, const std::vector<std::uint8_t>& jpeg) = 0;
  //! Progress after every decision: {"state", "step", "decisions", "last_tool", ...}.
  virtual void progress(const nlohmann::json& status) = 0;
  //! One provider call's usage.
  virtual void usage(const nlohmann::json& call) = 0;
};

struct EpisodeResult {
  std::string model_outcome;  //!< done, give_up, budget, protocol_error, fault, safety_stop, interrupted, replay_exhausted
  int decisions = 0;
  double sim_time_s = 0.0;
  std::string message;                 //!< the model's summary / reason, or the fault
  std::vector<double> host_overhead_s; //!< per decision, without model latency and motion
};

class EpisodeRunner {
 public:
  EpisodeRunner(robot::Robot& robot, providers::Provider& provider, EpisodeObserver& observer,
                EpisodeOptions options);
  EpisodeResult run();
  //! Request a clean stop (Ctrl+C): motion stops, the arms hold, the record is finished.
  static void request_interrupt();
  static void clear_interrupt();

 private:
  robot::Robot& robot_;
  providers::Provider& provider_;
  EpisodeObserver& observer_;
  EpisodeOptions options_;
  Executor executor_;
  static std::atomic<bool> interrupted_;
  std::mt19937 rng_{12345};  //!< retry jitter
  int reviews_ = 0;

  //! Captures state and images for a step and appends the observation turn (F1 + images).
  void observe(int step, const std::optional<nlohmann::json>& previous_result,
               context::Conversation& conversation);
  //! A separate review of a done request from a fresh observation: nullopt accepts, a value
  //! is the rejection reason.
  std::optional<std::string> review(const protocol::Done& done, int step);
  //! Sleeps up to seconds, waking early on an interrupt.
  void pause(double seconds) const;
};

}  // namespace gptpolicy::agent
