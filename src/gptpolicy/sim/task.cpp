#include "gptpolicy/sim/task.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <stdexcept>

#include "gptpolicy/data_paths.hpp"
#include "gptpolicy/sim/block_task.hpp"
#include "gptpolicy/sim/tasks/arrange_fruit.hpp"
#include "gptpolicy/sim/tasks/lemon_to_pink_plate.hpp"
#include "gptpolicy/sim/tasks/movable_exploration.hpp"
#include "gptpolicy/sim/tasks/pick_red_towel.hpp"
#include "gptpolicy/sim/tasks/pick_up_notebook.hpp"
#include "gptpolicy/sim/tasks/pointed_fruit_pickup.hpp"
#include "gptpolicy/sim/tasks/remove_reinsert_plug.hpp"
#include "gptpolicy/sim/tasks/tic_tac_toe.hpp"
#include "gptpolicy/sim/tasks/unscrew_bottle_cap.hpp"

namespace gptpolicy::sim {
namespace {

using nlohmann::json;

bool is_demonstration(const std::string& condition) {
  return condition == "human_video" || condition == "robot_video" ||
         condition == "robot_video_action";
}

// Every context condition a task file may name.
bool is_condition(const std::string& c) {
  return c == "none" || c == "goal_image" || is_demonstration(c) || c == "self_history" ||
         c == "hri";
}

std::unique_ptr<Task> make_blocks(const json& spec, TaskInfo info) {
  return std::make_unique<BlockArrangementTask>(spec, std::move(info));
}

}  // namespace

TaskInfo parse_task_info(const json& spec) {
  TaskInfo info;
  std::string field;  // the field being read, named in the error
  const auto text = [&](const json& value, const std::string& name) {
    field = name;
    if (!value.is_string() || value.get<std::string>().empty())
      throw std::runtime_error("is not a non-empty string");
    return value.get<std::string>();
  };
  const auto member = [&](const json& obj, const std::string& name,
                          const char* key) -> const json& {
    field = name;
    const auto it = obj.find(key);
    if (it == obj.end()) throw std::runtime_error("is missing");
    return *it;
  };
  try {
    if (!spec.is_object()) throw std::runtime_error("is not an object");
    info.id = text(member(spec, "id", "id"), "id");
    info.title = spec.contains("title") ? text(spec["title"], "title") : info.id;
    if (spec.contains("kind")) info.kind = text(spec["kind"], "kind");
    if (spec.contains("scene")) info.scene = text(spec["scene"], "scene");
    const json& instructions = member(spec, "instructions", "instructions");
    if (!instructions.is_object()) throw std::runtime_error("is not an object");
    for (const auto& [condition, value] : instructions.items()) {
      field = "instructions." + condition;
      if (condition != "demonstration" && !is_condition(condition))
        throw std::runtime_error("is not a context condition");
      info.instructions[condition] = text(value, field);
    }
    member(instructions, "instructions.none", "none");
    info.conditions = {"none"};
    if (spec.contains("conditions")) {
      field = "conditions";
      const json& c = spec["conditions"];
      if (!c.is_array()) throw std::runtime_error("is not an array");
      for (std::size_t i = 0; i < c.size(); ++i) {
        const std::string name = text(c[i], "conditions[" + std::to_string(i) + "]");
        if (!is_condition(name)) throw std::runtime_error("is not a context condition");
        if (std::find(info.conditions.begin(), info.conditions.end(), name) ==
            info.conditions.end())
          info.conditions.push_back(name);
      }
    }
    if (spec.contains("references")) {
      field = "references";
      info.references = spec["references"];
      if (!info.references.is_object()) throw std::runtime_error("is not an object");
    }
    if (spec.contains("success_text")) info.success = text(spec["success_text"], "success_text");
    if (spec.contains("progress")) info.progress = text(spec["progress"], "progress");
    if (spec.contains("thresholds")) {
      field = "thresholds";
      info.thresholds = spec["thresholds"];
      if (!info.thresholds.is_object()) throw std::runtime_error("is not an object");
    }
    if (spec.contains("interaction")) {
      field = "interaction";
      const json& i = spec["interaction"];
      if (!i.is_object()) throw std::runtime_error("is not an object");
      info.interactive = true;
      field = "interaction.offline_think_time_s";
      const json& t = member(i, field, "offline_think_time_s");
      // An offline policy answers at once: without a think time the partner would never act.
      if (!t.is_number() || !std::isfinite(t.get<double>()) || t.get<double>() < 0.1 ||
          t.get<double>() > 30.0)
        throw std::runtime_error("must be a number of seconds in [0.1, 30]");
      info.offline_think_time_s = t.get<double>();
    }
  } catch (const std::exception& e) {
    throw std::runtime_error("task: field \"" + field + "\": " + e.what());
  }
  return info;
}

const std::string& Task::instruction_for(const std::string& condition) const {
  if (const auto it = info_.instructions.find(condition); it != info_.instructions.end())
    return it->second;
  if (is_demonstration(condition))
    if (const auto it = info_.instructions.find("demonstration"); it != info_.instructions.end())
      return it->second;
  return instruction();
}

bool Task::supports(const std::string& condition) const {
  return std::find(info_.conditions.begin(), info_.conditions.end(), condition) !=
         info_.conditions.end();
}

std::unique_ptr<Oracle> Task::make_oracle(SimRobot& /*robot*/) const { return nullptr; }

std::unique_ptr<SceneActor> Task::make_actor(SimRobot& /*robot*/, std::uint32_t /*seed*/) const {
  return nullptr;
}

perception::Image Task::render_goal(const robot::RobotProfile& /*profile*/, std::uint32_t /*seed*/,
                                    int /*width*/, int /*height*/) const {
  throw std::logic_error("task " + info_.id + " has no goal image");
}

nlohmann::json Task::describe() const {
  json d = {{"id", info_.id},
            {"title", info_.title},
            {"kind", info_.kind},
            {"conditions", info_.conditions},
            {"instructions", info_.instructions},
            {"success", info_.success},
            {"progress", info_.progress},
            {"thresholds", info_.thresholds},
            {"references", info_.references},
            {"oracle", has_oracle_},
            {"interactive", info_.interactive},
            {"scene", info_.scene}};
  if (info_.interactive) d["offline_think_time_s"] = info_.offline_think_time_s;
  return d;
}

HumanScript Task::human_script(SimRobot&, std::uint32_t) const {
  throw std::logic_error("task " + id() + " has no scripted human demonstration");
}

const std::map<std::string, TaskFactory>& task_kinds() {
  // A new kind of task adds its line here; nothing else outside sim/ changes.
  static const std::map<std::string, TaskFactory> kinds = {
      {"blocks", &make_blocks},
      {"bottle_cap", &tasks::make_unscrew_bottle_cap},
      {"plug", &tasks::make_plug_task},
      {"fruit", &tasks::make_arrange_fruit},
      {"towel", &tasks::make_pick_red_towel},
      {"notebook", &tasks::make_pick_up_notebook},
      {"hidden_plate", &tasks::make_hidden_plate},
      {"movable_exploration", &tasks::make_movable_exploration},
      {"pointed_fruit", &tasks::make_pointed_fruit_pickup},
      {"tic_tac_toe", &tasks::make_tic_tac_toe},
  };
  return kinds;
}

std::unique_ptr<Task> make_task_from_spec(const json& spec) {
  TaskInfo info = parse_task_info(spec);
  const auto& kinds = task_kinds();
  const auto it = kinds.find(info.kind);
  if (it == kinds.end()) {
    std::string known;
    for (const auto& [name, factory] : kinds) known += (known.empty() ? "" : ", ") + name;
    throw std::runtime_error("task: field \"kind\": \"" + info.kind + "\" is not a task kind (" +
                             known + ")");
  }
  return it->second(spec, std::move(info));
}

std::unique_ptr<Task> make_task(const std::string& id) {
  const auto path = asset_dir() / "tasks" / (id + ".json");
  std::ifstream in(path);
  if (!in) {
    std::string known;
    for (const auto& t : task_ids()) known += (known.empty() ? "" : ", ") + t;
    throw std::invalid_argument("unknown task \"" + id + "\"; tasks: " + known);
  }
  const json spec = json::parse(in, nullptr, false);
  if (spec.is_discarded()) throw std::runtime_error("task: " + path.string() + " is not JSON");
  try {
    auto task = make_task_from_spec(spec);
    if (task->id() != id)
      throw std::runtime_error("task: field \"id\": is \"" + task->id() + "\", not the file's \"" +
                               id + "\"");
    return task;
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(path.string() + ": " + e.what());
  }
}

std::vector<std::string> task_ids() {
  std::vector<std::string> ids;
  const auto dir = asset_dir() / "tasks";
  if (std::filesystem::exists(dir))
    for (const auto& e : std::filesystem::directory_iterator(dir))
      if (e.path().extension() == ".json") ids.push_back(e.path().stem().string());
  std::sort(ids.begin(), ids.end());
  return ids;
}

double block_yaw(const Eigen::Quaterniond& q) {
  const Eigen::Vector3d x = q * Eigen::Vector3d::UnitX();
  return std::atan2(x.y(), x.x());
}

double quarter_turn_wrap(double yaw) { return yaw - M_PI / 2 * std::round(yaw / (M_PI / 2)); }

}  // namespace gptpolicy::sim
