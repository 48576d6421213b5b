// `gptpolicy tasks [--json]` and `gptpolicy tasks references`: what every task is, and its own
// references made (or found in the cache) reproducibly.
#include <algorithm>
#include <iostream>
#include <map>
#include <memory>

#include "gptpolicy/cli/commands.hpp"
#include "gptpolicy/cli/task_references.hpp"
#include "gptpolicy/sim/task.hpp"

namespace gptpolicy::cli {
namespace {

using nlohmann::json;

std::string joined(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

// A threshold's value as written in the task file (numbers bare, anything else as JSON).
std::string shown(const json& v) { return v.is_string() ? v.get<std::string>() : v.dump(); }

void print_task(const sim::Task& t, std::ostream& out) {
  const auto& info = t.info();
  out << info.id << ": " << info.title << "\n";
  out << "  kind: " << info.kind << "\n";
  out << "  conditions: " << joined(info.conditions) << "\n";
  out << "  instructions:\n";
  // The conditions' order first, then any other entry ("demonstration").
  std::vector<std::string> order = info.conditions;
  for (const auto& [condition, text] : info.instructions)
    if (std::find(order.begin(), order.end(), condition) == order.end()) order.push_back(condition);
  for (const auto& condition : order)
    if (const auto it = info.instructions.find(condition); it != info.instructions.end())
      out << "    " << condition << ": " << it->second << "\n";
  out << "  success: " << (info.success.empty() ? "(not described)" : info.success) << "\n";
  out << "  thresholds:";
  if (info.thresholds.empty()) out << " none";
  for (const auto& [name, value] : info.thresholds.items())
    if (name.rfind('$', 0) != 0) out << " " << name << "=" << shown(value);  // $comment: prose
  out << "\n";
  out << "  progress: " << (info.progress.empty() ? "(not described)" : info.progress) << "\n";
  out << "  references:";
  if (info.references.empty()) out << " none";
  out << "\n";
  for (const auto& [condition, spec] : info.references.items())
    out << "    " << condition << ": " << spec.dump() << "\n";
  out << "  oracle: " << (t.has_oracle() ? "yes" : "no") << "\n";
}

struct ReferenceOptions {
  std::vector<std::string> tasks;
  std::string robot = "yam";
  bool refresh = false;
};

// Each task's recorded references (one entry per distinct spec), made or found; goal images
// are rendered from the run's seed and have nothing to cache.
void make_references(const ReferenceOptions& o) {
  const auto profile = [&] {
    try {
      return robot::load_robot_profile(o.robot);
    } catch (const std::exception& e) {
      throw agent::ConfigError("--robot", e.what());
    }
  }();
  const auto ids = o.tasks.empty() ? sim::task_ids() : o.tasks;
  std::vector<std::unique_ptr<sim::Task>> tasks;
  for (const auto& id : ids) {
    try {
      tasks.push_back(sim::make_task(id));
    } catch (const std::exception& e) {
      throw agent::ConfigError("--task", e.what());
    }
  }
  for (const auto& t : tasks) {
    std::map<std::string, TaskReference> made;  // by key: the two robot modes share one
    for (const auto& condition : t->info().conditions) {
      if (condition == "goal_image") {
        std::cout << t->id() << "\tgoal_image\trendered from the run's seed (top camera)\n";
        continue;
      }
      if (!is_recorded_condition(condition)) continue;
      const ReferenceSpec spec = reference_spec(*t, condition);
      const std::string key = task_reference_key(*t, profile, spec);
      if (!made.count(key))
        made[key] = ensure_task_reference(*t, profile, o.robot, spec, o.refresh, std::cerr);
      std::cout << t->id() << "\t" << condition << "\t"
                << made[key].for_condition(condition).string() << "\n";
    }
  }
}

}  // namespace

void add_task_commands(CLI::App& app) {
  auto json_out = std::make_shared<bool>(false);
  auto* tasks = app.add_subcommand("tasks", "List the tasks (and make their references)");
  tasks->add_flag("--json", *json_out, "As JSON (Task::describe() of every task)");
  tasks->require_subcommand(0, 1);
  auto ro = std::make_shared<ReferenceOptions>();
  auto* refs = tasks->add_subcommand(
      "references",
      "Record and prepare the tasks' own robot demonstrations (cached), print their paths");
  refs->add_option("--task", ro->tasks, "Task id (repeatable; default: every task)");
  refs->add_option("--robot", ro->robot, "yam, arx_x5, or a profile .json")->capture_default_str();
  refs->add_flag("--refresh", ro->refresh, "Make them again even when cached");
  refs->callback([ro] { make_references(*ro); });
  tasks->callback([json_out, refs] {
    if (refs->parsed()) return;
    json all = json::array();
    bool first = true;
    for (const auto& id : sim::task_ids()) {
      const auto t = sim::make_task(id);
      all.push_back(t->describe());
      if (*json_out) continue;
      if (!first) std::cout << "\n";
      first = false;
      print_task(*t, std::cout);
    }
    if (*json_out) std::cout << all.dump(2) << "\n";
  });
}

}  // namespace gptpolicy::cli
