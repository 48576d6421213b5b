// The trials of a plan: every task x condition x policy x repetition, in a deterministic order
// and with a deterministic seed; shards are slices of that list.
#pragma once

#include <string>
#include <vector>

#include "gptpolicy/eval/plan.hpp"

namespace gptpolicy::eval {

struct Trial {
  int index = 0;       //!< position in enumerate_trials()
  std::string task, condition, policy;  //!< policy: PlanPolicy::id
  int repetition = 0;  //!< 0-based
  unsigned seed = 0;   //!< plan.seed + repetition: every condition and policy of a repetition
                       //!< sees the same scene (a paired comparison)
  //! Unique in the plan and safe as a directory name: "<task>.<condition>.<policy>.r<rep>".
  std::string key() const;
};

//! Repetition by repetition, task by task (plan order), the conditions rotated by the repetition
//! (repetition r starts at condition r mod n, as in the paper's protocol), then policy by policy.
std::vector<Trial> enumerate_trials(const Plan& plan);

//! A slice of a plan: shard `index` of `count` (0 <= index < count).
struct Shard {
  int index = 0, count = 1;
  bool operator==(const Shard&) const = default;
};
//! "I/N" (0-based I), or "auto": SLURM_ARRAY_TASK_ID with SLURM_ARRAY_TASK_COUNT (offset by
//! SLURM_ARRAY_TASK_MIN when set), else JOB_COMPLETION_INDEX with the count from
//! GPTPOLICY_SHARD_COUNT. Throws PlanError naming what is missing or malformed.
Shard parse_shard(const std::string& text);
//! The trials of one shard: those whose index is index mod count.
std::vector<Trial> shard_trials(const std::vector<Trial>& trials, const Shard& shard);

}  // namespace gptpolicy::eval
