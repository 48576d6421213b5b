// A simulated task served over the robot bridge (`gptpolicy sim serve`, issue 18): the scene
// service of robot/bridge for a Task on a SimRobot, so that a remote policy side gets the same
// reset, check, oracle and simulated human as an in-process episode.
#pragma once

#include <cstdint>
#include <memory>

#include "gptpolicy/robot/bridge/scene_service.hpp"
#include "gptpolicy/sim/task.hpp"

namespace gptpolicy::sim {

class ServedScene : public robot::bridge::SceneService {
 public:
  //! Resets the task to seed on robot; both must outlive this.
  ServedScene(const Task& task, SimRobot& robot, std::uint32_t seed);
  ~ServedScene() override;
  robot::bridge::SceneInfo info() const override;
  //! As an in-process episode starts: the task's reset, then its simulated human (set on the
  //! robot) and its oracle.
  void reset(std::uint32_t seed) override;
  nlohmann::json check() override;
  std::optional<std::string> oracle_reply() override;
  nlohmann::json take_messages() override;
  nlohmann::json partner_record() override;

 private:
  const Task& task_;
  SimRobot& robot_;
  std::uint32_t seed_ = 0;
  std::unique_ptr<SceneActor> actor_;
  std::unique_ptr<Oracle> oracle_;
};

}  // namespace gptpolicy::sim
