// A simulator's privileged extension of the bridge (sim serve, docs/bridge.md): what only a
// simulator can answer about its scene. Hardware servers have none.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "gptpolicy/robot/bridge/protocol.hpp"

namespace gptpolicy::robot::bridge {

//! The task's reset, its check, its scripted oracle and its simulated human.
class SceneService {
 public:
  virtual ~SceneService() = default;
  virtual SceneInfo info() const = 0;
  //! The task's seeded initial state (and a new oracle and simulated human).
  virtual void reset(std::uint32_t seed) = 0;
  //! {has_criterion, success, progress, details}
  virtual nlohmann::json check() = 0;
  //! The oracle's next reply; nullopt when the task has none.
  virtual std::optional<std::string> oracle_reply() = 0;
  //! [{t_s, text}] said by the simulated human since the last call.
  virtual nlohmann::json take_messages() = 0;
  virtual nlohmann::json partner_record() = 0;
};

}  // namespace gptpolicy::robot::bridge
