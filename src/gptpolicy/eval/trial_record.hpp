// What a finished trial measured: one ledger row's metrics, read back from its run directory
// (status.json, usage.json, events.jsonl are untrusted files), and what reports aggregate.
#pragma once

#include <filesystem>
#include <map>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "gptpolicy/eval/trial.hpp"

namespace gptpolicy::eval {

struct TrialMetrics {
  std::string outcome;         //!< status.json outcome: success, failure, unlabeled
  std::string outcome_source;  //!< simulator, human, none
  std::string model_outcome;   //!< done, give_up, budget, task_success, fault, ...
  std::optional<double> progress;  //!< task progress in [0, 1]; none without a checker
  int decisions = 0;
  double sim_time_s = 0.0, wall_time_s = 0.0;
  int model_calls = 0;
  long long input_tokens = 0, output_tokens = 0;
  std::optional<double> cost_usd;           //!< when the usage file prices the calls
  std::map<std::string, int> rejections;    //!< refused replies by reason code
  int safety_interventions = 0;
  //! Reads RUN/status.json and RUN/usage.json (and counts rejections in RUN/events.jsonl);
  //! a missing or malformed file gives outcome "fault" with `error` set, never a throw.
  static TrialMetrics from_run_dir(const std::filesystem::path& run);
  std::string error;  //!< why the run directory could not be read
  nlohmann::json to_json() const;
  static TrialMetrics from_json(const nlohmann::json& j);  //!< the ledger's copy; tolerant
};

//! A ledger row: a trial, its state, and when finished its metrics and run directory.
struct TrialRecord {
  Trial trial;
  std::string model;  //!< the policy's model ("" for offline policies)
  enum class State { pending, running, finished } state = State::pending;
  int attempts = 0;
  std::optional<TrialMetrics> metrics;  //!< when finished
  std::string run_dir;                  //!< relative to the campaign directory
};

}  // namespace gptpolicy::eval
