#include "gptpolicy/sim/served_scene.hpp"

namespace gptpolicy::sim {

ServedScene::ServedScene(const Task& task, SimRobot& robot, std::uint32_t seed)
    : task_(task), robot_(robot) {
  reset(seed);
}

ServedScene::~ServedScene() { robot_.set_scene_actor(nullptr); }

robot::bridge::SceneInfo ServedScene::info() const {
  return {task_.id(), seed_, task_.has_oracle(), task_.info().interactive};
}

void ServedScene::reset(std::uint32_t seed) {
  robot_.set_scene_actor(nullptr);
  actor_.reset();
  oracle_.reset();
  seed_ = seed;
  task_.reset(robot_, seed);
  actor_ = task_.make_actor(robot_, seed);
  if (actor_) robot_.set_scene_actor(actor_.get());
  if (task_.has_oracle()) oracle_ = task_.make_oracle(robot_);
}

nlohmann::json ServedScene::check() {
  const TaskCheck c = task_.check(robot_);
  return {{"has_criterion", c.has_criterion},
          {"success", c.success},
          {"progress", c.progress},
          {"details", c.details.is_object() ? c.details : nlohmann::json::object()}};
}

std::optional<std::string> ServedScene::oracle_reply() {
  if (!oracle_) return std::nullopt;
  return oracle_->next_reply();
}

nlohmann::json ServedScene::take_messages() {
  nlohmann::json out = nlohmann::json::array();
  if (actor_)
    for (const auto& m : actor_->take_messages()) out.push_back({{"t_s", m.t_s}, {"text", m.text}});
  return out;
}

nlohmann::json ServedScene::partner_record() {
  return actor_ ? actor_->record() : nlohmann::json::object();
}

}  // namespace gptpolicy::sim
