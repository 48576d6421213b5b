// Any byte string as a task file (assets/tasks/*.json): a Task, or a std::runtime_error that
// names the field (`task: ...`), never a crash, another exception or undefined behaviour.
#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>

#include "gptpolicy/sim/task.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto spec = nlohmann::json::parse(data, data + size, nullptr, false);
  if (spec.is_discarded()) return 0;
  try {
    const auto task = gptpolicy::sim::make_task_from_spec(spec);
    if (!task) __builtin_trap();
    // What the CLI prints and the scene builder reads are built from the parsed spec alone.
    if (task->info().id.empty() || task->objects_xml().empty()) __builtin_trap();
    (void)task->describe();
  } catch (const std::runtime_error& e) {
    if (std::string(e.what()).rfind("task", 0) != 0) __builtin_trap();
  }
  return 0;
}
