// MuJoCo's fatal errors and physics warnings as C++ values. Without handlers MuJoCo 2.2.2 calls
// exit() on a fatal error and only prints a warning (after a bad qacc it silently resets the
// state), so neither would reach the run's record.
#pragma once

#include <stdexcept>
#include <string>

#include <mujoco/mujoco.h>

namespace gptpolicy::sim {

//! A MuJoCo fatal error (code "simulator_error") or a physics warning that left the simulated
//! state untrustworthy ("simulator_warning"); what() carries MuJoCo's own text.
class SimulatorError : public std::runtime_error {
 public:
  SimulatorError(std::string code, const std::string& message)
      : std::runtime_error(message), code_(std::move(code)) {}
  const std::string& code() const { return code_; }

 private:
  std::string code_;
};

//! Installs the process-wide handlers once: mju_user_error throws SimulatorError (through
//! MuJoCo's C frames, see docs/sim.md) and mju_user_warning keeps the text for this thread.
void install_mujoco_handlers();

//! The physics warnings counted in d since the last call, one line each with MuJoCo's text, or
//! empty when there are none; clears the counts. The renderer's VGEOMFULL is not physics and is
//! cleared without being reported.
std::string take_physics_warnings(mjData* d);

}  // namespace gptpolicy::sim
