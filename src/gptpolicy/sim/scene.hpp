// Scene assembly: the tabletop template, two arms of an embodiment at their mounting poses, and a
// task's objects, composed into one MJCF document and compiled by MuJoCo.
#pragma once

#include <memory>
#include <string>

#include <mujoco/mujoco.h>

#include "gptpolicy/robot/robot_profile.hpp"

namespace gptpolicy::sim {

//! MJCF text of the scene: assets/scenes/<scene>.xml with the arms and objects inserted.
//! Throws std::runtime_error when a template is missing or malformed.
std::string build_scene_xml(const robot::RobotProfile& profile, const std::string& objects_xml,
                            const std::string& scene = "tabletop");

//! Owns a compiled mjModel.
class SimModel {
 public:
  //! Compiles MJCF text; throws std::runtime_error with MuJoCo's message on failure.
  static std::shared_ptr<SimModel> from_xml(const std::string& xml);
  ~SimModel();
  SimModel(const SimModel&) = delete;
  SimModel& operator=(const SimModel&) = delete;
  const mjModel* get() const { return model_; }
  mjModel* get() { return model_; }

 private:
  explicit SimModel(mjModel* m) : model_(m) {}
  mjModel* model_;
};

}  // namespace gptpolicy::sim
