// The sidecar's reading lines (pipe_arm_driver.hpp), apart from the process handling so that the
// fuzz build has the parser (fuzz_bridge_message).
#include <chrono>
#include <cmath>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "gptpolicy/robot/hardware/pipe_arm_driver.hpp"

namespace gptpolicy::robot::hardware {

double steady_seconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

namespace {

Eigen::VectorXd joints(const nlohmann::json& j, const char* key, int dof) {
  const auto it = j.find(key);
  if (it == j.end() || !it->is_array() || it->size() != static_cast<size_t>(dof))
    throw std::runtime_error(std::string("sidecar reading: ") + key + ": must be " +
                             std::to_string(dof) + " numbers");
  Eigen::VectorXd v(dof);
  for (int i = 0; i < dof; ++i) {
    const auto& x = (*it)[static_cast<size_t>(i)];
    if (!x.is_number() || !std::isfinite(x.get<double>()))
      throw std::runtime_error(std::string("sidecar reading: ") + key + "[" + std::to_string(i) +
                               "]: must be a finite number");
    v[i] = x.get<double>();
  }
  return v;
}

double number(const nlohmann::json& j, const char* key, double fallback) {
  const auto it = j.find(key);
  if (it == j.end() || it->is_null()) return fallback;
  if (!it->is_number() || !std::isfinite(it->get<double>()))
    throw std::runtime_error(std::string("sidecar reading: ") + key + ": must be a finite number");
  return it->get<double>();
}

}  // namespace

ArmReading parse_arm_reading(const std::string& line, int dof) {
  if (line.size() > 65536) throw std::runtime_error("sidecar reading: longer than 64 KiB");
  const auto j = nlohmann::json::parse(line, nullptr, false);
  if (j.is_discarded() || !j.is_object()) throw std::runtime_error("sidecar reading: not a JSON object");
  if (const auto e = j.find("error"); e != j.end())
    throw std::runtime_error("sidecar: " + (e->is_string() ? e->get<std::string>() : e->dump()));
  ArmReading r;
  r.q = joints(j, "q", dof);
  r.dq = j.contains("dq") ? joints(j, "dq", dof) : Eigen::VectorXd::Zero(dof);
  r.tau = j.contains("tau") ? joints(j, "tau", dof) : Eigen::VectorXd::Zero(dof);
  r.gripper = number(j, "gripper", 0.0);
  if (r.gripper < -0.05 || r.gripper > 1.05)
    throw std::runtime_error("sidecar reading: gripper: must be a normalized opening in [0, 1]");
  r.gripper_velocity = number(j, "gripper_velocity", 0.0);
  r.gripper_torque = number(j, "gripper_torque", 0.0);
  r.stamp_s = steady_seconds();
  return r;
}

}  // namespace gptpolicy::robot::hardware
