// Any byte string as a campaign plan (`gptpolicy eval PLAN`): a Plan whose trials enumerate, or a
// PlanError naming the file (`plan "fuzz.json": ...`), never a crash or another exception.
#include <cstddef>
#include <cstdint>
#include <set>
#include <string>

#include "gptpolicy/eval/plan.hpp"
#include "gptpolicy/eval/trial.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const auto plan = gptpolicy::eval::parse_plan(text, "fuzz.json");
    if (plan.sha256.size() != 64 || plan.tasks.empty() || plan.policies.empty()) __builtin_trap();
    const auto trials = gptpolicy::eval::enumerate_trials(plan);
    std::set<std::string> keys;
    for (const auto& t : trials)
      if (!keys.insert(t.key()).second) __builtin_trap();
  } catch (const gptpolicy::eval::PlanError& e) {
    if (std::string(e.what()).rfind("plan \"fuzz.json\": ", 0) != 0) __builtin_trap();
  }
  return 0;
}
