// Any byte string as a task input file: a TaskInput or a TaskInputError naming an entry, never a
// crash, another exception or undefined behaviour; a parsed input keeps its own invariants.
#include <cstddef>
#include <cstdint>
#include <string>

#include "gptpolicy/context/task_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace gptpolicy::context;
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const TaskInput t = parse_task_input(text, "/fuzz/task.json");
    // Every path is resolved to an absolute one; every list is within its bound.
    if (t.goal_images.size() > kMaxTaskInputEntries ||
        t.demonstrations.size() > kMaxTaskInputEntries || t.texts.size() > kMaxTaskInputTexts)
      __builtin_trap();
    for (const auto& g : t.goal_images)
      if (!g.path.is_absolute()) __builtin_trap();
    for (const auto& d : t.demonstrations) {
      if (d.prepared() == !d.videos.empty()) __builtin_trap();
      if (d.prepared() && !d.path.is_absolute()) __builtin_trap();
      for (const auto& v : d.videos)
        if (!v.is_absolute()) __builtin_trap();
    }
  } catch (const TaskInputError& e) {
    if (std::string(e.what()).empty()) __builtin_trap();
  }
  return 0;
}
