// Something in the scene that acts on its own while an episode runs (issue 13): the simulated
// human partner of an interactive task. The simulator steps it after every physics step, so it
// acts while the model thinks (think time is held simulated time) and while the arms move. Its
// hand inside the shared workspace refuses motion requests (human_in_workspace) and stops a
// motion under way (a safety stop).
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace gptpolicy::sim {

class SimRobot;

//! A line the simulated human says (reaches the model through the operator channel).
struct ActorMessage {
  double t_s = 0.0;  //!< simulated time it was said
  std::string text;
};

class SceneActor {
 public:
  virtual ~SceneActor() = default;
  //! After every physics step, at the new robot.now(). May move mocap bodies and switch welds;
  //! must not step the physics itself. Throws std::runtime_error on a broken scene.
  virtual void step(SimRobot& robot) = 0;
  //! Whether any part of the actor is inside the shared workspace now (privileged truth: the
  //! simulator's stand-in for a light curtain or a person detector).
  virtual bool in_workspace() const = 0;
  //! Lines said since the last call, oldest first.
  virtual std::vector<ActorMessage> take_messages() { return {}; }
  //! What the actor did, for the run record (moves, gestures, times): status.json's "partner".
  virtual nlohmann::json record() const { return nlohmann::json::object(); }
};

}  // namespace gptpolicy::sim
