// A campaign plan (issue 15): which tasks, in which context conditions, with which policies, how
// many repetitions. Untrusted input (a user's JSON file): every error names the entry.
#pragma once

#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace gptpolicy::eval {

//! A plan that cannot be run; what() names the entry, e.g. `plan: "tasks[1].conditions[0]":
//! "juggle" is not a condition of task unscrew_bottle_cap (none, robot_video, ...)`.
class PlanError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct PlanTask {
  std::string id;                       //!< a task id (sim::task_ids())
  std::vector<std::string> conditions;  //!< each one the task supports; non-empty, no repeats
};

struct PlanPolicy {
  std::string id;      //!< the name in tables and trial keys ([A-Za-z0-9_.-]+, unique)
  std::string policy;  //!< a `gptpolicy run --policy` value (scripted, noop, openai-responses...)
  std::optional<std::string> model, base_url;
  //! Further `run` options as {"flag": value} without the dashes (e.g. {"temperature": 0.2});
  //! checked against the flags `run` accepts.
  nlohmann::json options = nlohmann::json::object();
};

struct Plan {
  std::string name;
  std::vector<PlanTask> tasks;
  std::vector<PlanPolicy> policies;
  int repetitions = 1;                   //!< >= 1
  unsigned seed = 0;                     //!< the base seed
  int max_decisions = 100;               //!< >= 1
  std::string robot = "yam";             //!< a robot profile name or file
  bool stop_on_success = true;           //!< end a trial when the simulator's check passes
  nlohmann::json source;                 //!< the plan as read
  std::string sha256;                    //!< of the canonical dump of `source`
};

//! Parses and validates the whole plan (tasks and conditions against the task files, policies,
//! numbers) before anything runs. `path` only names the file in errors. Throws PlanError.
Plan parse_plan(const std::string& text, const std::string& path);
Plan read_plan(const std::string& path);

//! The `run` flags (without dashes) a policy's options may set: every flag of `run` except those
//! the plan itself sets per trial (task, context, policy, model, base-url, seed, out, ...).
const std::vector<std::string>& plan_option_names();

}  // namespace gptpolicy::eval
