#include "gptpolicy/eval/trial.hpp"

#include <cstdlib>
#include <limits>
#include <optional>

namespace gptpolicy::eval {

namespace {

constexpr long long kMaxShards = 100000;

// A whole non-negative decimal number, or -1.
long long whole_number(const std::string& s) {
  if (s.empty() || s.size() > 9) return -1;
  long long n = 0;
  for (char c : s) {
    if (c < '0' || c > '9') return -1;
    n = n * 10 + (c - '0');
  }
  return n;
}

Shard checked(long long index, long long count, const std::string& what) {
  if (count < 1 || count > kMaxShards)
    throw PlanError("--shard: " + what + ": the count must be 1 to " + std::to_string(kMaxShards));
  if (index < 0 || index >= count)
    throw PlanError("--shard: " + what + ": the index must be 0 to " + std::to_string(count - 1));
  return {static_cast<int>(index), static_cast<int>(count)};
}

// An environment variable holding a whole number; throws naming it when malformed.
std::optional<long long> env_number(const char* name) {
  const char* v = std::getenv(name);
  if (!v) return std::nullopt;
  const long long n = whole_number(v);
  if (n < 0)
    throw PlanError(std::string("--shard auto: ") + name + "=\"" + v + "\" is not a whole number");
  return n;
}

}  // namespace

std::string Trial::key() const {
  return task + "." + condition + "." + policy + ".r" + std::to_string(repetition);
}

std::vector<Trial> enumerate_trials(const Plan& plan) {
  std::vector<Trial> out;
  for (int r = 0; r < plan.repetitions; ++r)
    for (const auto& task : plan.tasks) {
      const std::size_t n = task.conditions.size();
      for (std::size_t i = 0; i < n; ++i) {
        const std::string& condition = task.conditions[(static_cast<std::size_t>(r) + i) % n];
        for (const auto& policy : plan.policies) {
          Trial t;
          t.index = static_cast<int>(out.size());
          t.task = task.id;
          t.condition = condition;
          t.policy = policy.id;
          t.repetition = r;
          t.seed = plan.seed + static_cast<unsigned>(r);
          out.push_back(std::move(t));
        }
      }
    }
  return out;
}

Shard parse_shard(const std::string& text) {
  if (text == "auto") {
    if (const auto id = env_number("SLURM_ARRAY_TASK_ID")) {
      const auto count = env_number("SLURM_ARRAY_TASK_COUNT");
      if (!count)
        throw PlanError(
            "--shard auto: SLURM_ARRAY_TASK_ID is set but SLURM_ARRAY_TASK_COUNT is not");
      const long long min = env_number("SLURM_ARRAY_TASK_MIN").value_or(0);
      return checked(*id - min, *count, "SLURM_ARRAY_TASK_ID - SLURM_ARRAY_TASK_MIN");
    }
    if (const auto index = env_number("JOB_COMPLETION_INDEX")) {
      const auto count = env_number("GPTPOLICY_SHARD_COUNT");
      if (!count)
        throw PlanError(
            "--shard auto: JOB_COMPLETION_INDEX is set but GPTPOLICY_SHARD_COUNT is not");
      return checked(*index, *count, "JOB_COMPLETION_INDEX");
    }
    throw PlanError(
        "--shard auto: neither SLURM_ARRAY_TASK_ID (with SLURM_ARRAY_TASK_COUNT) nor "
        "JOB_COMPLETION_INDEX (with GPTPOLICY_SHARD_COUNT) is set");
  }
  const auto slash = text.find('/');
  const long long index = slash == std::string::npos ? -1 : whole_number(text.substr(0, slash));
  const long long count = slash == std::string::npos ? -1 : whole_number(text.substr(slash + 1));
  if (index < 0 || count < 0)
    throw PlanError("--shard: \"" + text + "\" is not I/N (0-based I) or auto");
  return checked(index, count, "\"" + text + "\"");
}

std::vector<Trial> shard_trials(const std::vector<Trial>& trials, const Shard& shard) {
  std::vector<Trial> out;
  if (shard.count < 1) return out;
  for (const auto& t : trials)
    if (t.index % shard.count == shard.index) out.push_back(t);
  return out;
}

}  // namespace gptpolicy::eval
