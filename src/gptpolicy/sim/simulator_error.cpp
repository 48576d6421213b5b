#include "gptpolicy/sim/simulator_error.hpp"

#include <mutex>

namespace gptpolicy::sim {
namespace {

// The text MuJoCo passed to the warning handler (it adds the simulated time).
thread_local std::string last_warning;

// Throws through MuJoCo's C frames: libmujoco.so.2.2.2 has unwind tables (.eh_frame) for all
// of them, and none owns a lock or a destructor, so unwinding only skips them (docs/sim.md).
void throw_on_error(const char* message) {
  throw SimulatorError("simulator_error", std::string("MuJoCo: ") + (message ? message : "?"));
}

void keep_warning(const char* message) { last_warning = message ? message : ""; }

}  // namespace

void install_mujoco_handlers() {
  static std::once_flag once;
  std::call_once(once, [] {
    mju_user_error = throw_on_error;
    mju_user_warning = keep_warning;
  });
}

std::string take_physics_warnings(mjData* d) {
  std::string out;
  for (int i = 0; i < mjNWARNING; ++i) {
    if (d->warning[i].number == 0) continue;
    if (i != mjWARN_VGEOMFULL) {
      if (!out.empty()) out += "; ";
      out += std::string("MuJoCo warning: ") + mju_warningText(i, d->warning[i].lastinfo) + " (" +
             std::to_string(d->warning[i].number) + " times)";
    }
    d->warning[i].number = 0;
    d->warning[i].lastinfo = 0;
  }
  if (!out.empty() && !last_warning.empty()) out += " [" + last_warning + "]";
  last_warning.clear();
  return out;
}

}  // namespace gptpolicy::sim
