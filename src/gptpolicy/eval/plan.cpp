#include "gptpolicy/eval/plan.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <set>

#include "gptpolicy/agent/episode_setup.hpp"
#include "gptpolicy/bounded_read.hpp"
#include "gptpolicy/context/keyframe_cache.hpp"
#include "gptpolicy/sim/task.hpp"

namespace gptpolicy::eval {

using nlohmann::json;

namespace {

constexpr std::size_t kMaxPlanBytes = 4u << 20;
constexpr long long kMaxTrials = 1000000;
constexpr std::size_t kMaxIdLength = 64;

std::string in_quotes(const std::string& s) { return "\"" + s + "\""; }

std::string joined(const std::vector<std::string>& items) {
  std::string out;
  for (const auto& s : items) out += (out.empty() ? "" : ", ") + s;
  return out;
}

// Every error names the file and the entry, e.g. plan "p.json": "tasks[1].id": ...
class Checker {
 public:
  explicit Checker(std::string path) : path_(std::move(path)) {}

  [[noreturn]] void fail(const std::string& field, const std::string& why) const {
    throw PlanError("plan " + in_quotes(path_) + ": " +
                    (field.empty() ? "" : in_quotes(field) + ": ") + why);
  }

  void only_keys(const json& j, const std::string& field,
                 const std::set<std::string>& known) const {
    for (const auto& [k, v] : j.items()) {
      if (known.count(k)) continue;
      std::vector<std::string> names(known.begin(), known.end());
      fail(field.empty() ? k : field + "." + k, "unknown key (known: " + joined(names) + ")");
    }
  }

  const json& member(const json& j, const std::string& field, const std::string& key) const {
    const auto it = j.find(key);
    if (it == j.end()) fail(field.empty() ? key : field + "." + key, "missing");
    return *it;
  }

  std::string string(const json& v, const std::string& field) const {
    if (!v.is_string()) fail(field, "must be a string, not " + std::string(v.type_name()));
    const auto s = v.get<std::string>();
    if (s.empty()) fail(field, "must not be empty");
    return s;
  }

  long long integer(const json& v, const std::string& field, long long lo, long long hi) const {
    if (!v.is_number_integer())
      fail(field, "must be an integer, not " + (v.is_number() ? v.dump() : v.type_name()));
    long long n = 0;
    if (v.is_number_unsigned()) {
      const auto u = v.get<std::uint64_t>();
      if (u > static_cast<std::uint64_t>(hi)) fail(field, "must be at most " + std::to_string(hi));
      n = static_cast<long long>(u);
    } else {
      n = v.get<long long>();
    }
    if (n < lo || n > hi)
      fail(field, "must be between " + std::to_string(lo) + " and " + std::to_string(hi) +
                      ", not " + std::to_string(n));
    return n;
  }

  const json& array(const json& v, const std::string& field) const {
    if (!v.is_array()) fail(field, "must be an array, not " + std::string(v.type_name()));
    if (v.empty()) fail(field, "must not be empty");
    return v;
  }

  void object(const json& v, const std::string& field) const {
    if (!v.is_object()) fail(field, std::string("must be an object, not ") + v.type_name());
  }

 private:
  std::string path_;
};

bool id_char(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ||
         c == '.' || c == '-';
}

PlanTask parse_task(const Checker& c, const json& j, const std::string& field) {
  c.object(j, field);
  c.only_keys(j, field, {"id", "conditions"});
  PlanTask t;
  t.id = c.string(c.member(j, field, "id"), field + ".id");
  const auto ids = sim::task_ids();
  if (std::find(ids.begin(), ids.end(), t.id) == ids.end())
    c.fail(field + ".id", in_quotes(t.id) + " is not a task (" + joined(ids) + ")");
  std::unique_ptr<sim::Task> task;
  try {
    task = sim::make_task(t.id);
  } catch (const std::exception& e) {
    c.fail(field + ".id", "task " + t.id + " cannot be loaded: " + e.what());
  }
  const json& conditions = c.array(c.member(j, field, "conditions"), field + ".conditions");
  for (std::size_t i = 0; i < conditions.size(); ++i) {
    const std::string f = field + ".conditions[" + std::to_string(i) + "]";
    const std::string cond = c.string(conditions[i], f);
    if (!task->supports(cond))
      c.fail(f, in_quotes(cond) + " is not a condition of task " + t.id + " (" +
                    joined(task->info().conditions) + ")");
    if (std::find(t.conditions.begin(), t.conditions.end(), cond) != t.conditions.end())
      c.fail(f, in_quotes(cond) + " is listed twice");
    t.conditions.push_back(cond);
  }
  return t;
}

void check_options(const Checker& c, const json& options, const std::string& field) {
  c.object(options, field);
  const auto& names = plan_option_names();
  for (const auto& [k, v] : options.items()) {
    const std::string f = field + "." + k;
    if (std::find(names.begin(), names.end(), k) == names.end()) {
      std::string dashed = k;
      std::replace(dashed.begin(), dashed.end(), '_', '-');
      const bool near = std::find(names.begin(), names.end(), dashed) != names.end();
      c.fail(f, near ? "not a run option (did you mean " + in_quotes(dashed) + "?)"
                     : "not a run option a plan may set (" + joined(names) + ")");
    }
    if (k == "return-home" || k == "sim-depth") {
      if (!v.is_boolean()) c.fail(f, std::string("must be a boolean, not ") + v.type_name());
    } else if (v.is_number()) {
      if (!std::isfinite(v.get<double>())) c.fail(f, "must be a finite number");
    } else if (!v.is_string()) {
      c.fail(f, std::string("must be a string or a number, not ") + v.type_name());
    }
  }
}

PlanPolicy parse_policy(const Checker& c, const json& j, const std::string& field) {
  c.object(j, field);
  c.only_keys(j, field, {"id", "policy", "model", "base_url", "options"});
  PlanPolicy p;
  p.id = c.string(c.member(j, field, "id"), field + ".id");
  if (p.id.size() > kMaxIdLength || p.id == "." || p.id == ".." ||
      !std::all_of(p.id.begin(), p.id.end(), id_char))
    c.fail(field + ".id", in_quotes(p.id) + " must be 1 to " + std::to_string(kMaxIdLength) +
                              " of [A-Za-z0-9_.-] (it names trial directories)");
  p.policy = c.string(c.member(j, field, "policy"), field + ".policy");
  const auto& all = agent::kPolicyNames;
  if (std::find(all.begin(), all.end(), p.policy) == all.end())
    c.fail(field + ".policy", in_quotes(p.policy) + " is not a policy (" +
                                  joined(std::vector<std::string>(all.begin(), all.end())) + ")");
  const auto& model_policies = agent::kModelPolicyNames;
  const bool calls_model =
      std::find(model_policies.begin(), model_policies.end(), p.policy) != model_policies.end();
  if (const auto it = j.find("model"); it != j.end()) {
    if (!calls_model) c.fail(field + ".model", "policy " + p.policy + " calls no model");
    p.model = c.string(*it, field + ".model");
  } else if (calls_model) {
    c.fail(field + ".model", "missing: policy " + p.policy + " needs a model");
  }
  if (const auto it = j.find("base_url"); it != j.end()) {
    if (!calls_model) c.fail(field + ".base_url", "policy " + p.policy + " calls no model API");
    p.base_url = c.string(*it, field + ".base_url");
    if (p.base_url->rfind("http://", 0) != 0 && p.base_url->rfind("https://", 0) != 0)
      c.fail(field + ".base_url", in_quotes(*p.base_url) + " is not an http(s) URL");
  }
  if (const auto it = j.find("options"); it != j.end()) {
    check_options(c, *it, field + ".options");
    p.options = *it;
  }
  return p;
}

}  // namespace

const std::vector<std::string>& plan_option_names() {
  // `run`'s flags (cli/run_command.cpp) less those every trial gets from the plan or the
  // campaign (--label); test_cli checks each against `run --help`.
  static const std::vector<std::string> names = {"max-protocol-errors",
                                                 "replay",
                                                 "video-fps",
                                                 "return-home",
                                                 "tool-mode",
                                                 "history",
                                                 "key-file",
                                                 "timeout",
                                                 "retries",
                                                 "retry-deadline",
                                                 "max-output-tokens",
                                                 "max-tokens-field",
                                                 "review-policy",
                                                 "review-model",
                                                 "review-base-url",
                                                 "max-reviews",
                                                 "demo",
                                                 "input",
                                                 "history-from",
                                                 "operator-messages",
                                                 "think-time",
                                                 "tools",
                                                 "sim-depth"};
  return names;
}

Plan parse_plan(const std::string& text, const std::string& path) {
  const Checker c(path);
  json source = json::parse(text, nullptr, false);
  if (source.is_discarded()) c.fail("", "not valid JSON");
  c.object(source, "");
  c.only_keys(source, "",
              {"name", "tasks", "policies", "repetitions", "seed", "max_decisions", "robot",
               "stop_on_success"});
  Plan plan;
  plan.name = c.string(c.member(source, "", "name"), "name");

  const json& tasks = c.array(c.member(source, "", "tasks"), "tasks");
  for (std::size_t i = 0; i < tasks.size(); ++i) {
    const std::string f = "tasks[" + std::to_string(i) + "]";
    PlanTask t = parse_task(c, tasks[i], f);
    for (const auto& earlier : plan.tasks)
      if (earlier.id == t.id) c.fail(f + ".id", in_quotes(t.id) + " is listed twice");
    plan.tasks.push_back(std::move(t));
  }

  const json& policies = c.array(c.member(source, "", "policies"), "policies");
  for (std::size_t i = 0; i < policies.size(); ++i) {
    const std::string f = "policies[" + std::to_string(i) + "]";
    PlanPolicy p = parse_policy(c, policies[i], f);
    for (const auto& earlier : plan.policies)
      if (earlier.id == p.id) c.fail(f + ".id", in_quotes(p.id) + " is used twice");
    plan.policies.push_back(std::move(p));
  }

  plan.repetitions =
      static_cast<int>(c.integer(c.member(source, "", "repetitions"), "repetitions", 1, 100000));
  const long long max_seed = std::numeric_limits<unsigned>::max() - (plan.repetitions - 1);
  plan.seed = static_cast<unsigned>(c.integer(c.member(source, "", "seed"), "seed", 0, max_seed));
  plan.max_decisions = static_cast<int>(
      c.integer(c.member(source, "", "max_decisions"), "max_decisions", 1, 100000));
  if (const auto it = source.find("robot"); it != source.end()) plan.robot = c.string(*it, "robot");
  // Every task must be set in the robot's scene (the tabletop rigs, the mobile room).
  {
    std::string scene = "tabletop";
    try {
      scene = robot::load_robot_profile(plan.robot).scene;
    } catch (const std::exception& e) {
      c.fail("robot", e.what());
    }
    for (std::size_t i = 0; i < plan.tasks.size(); ++i) {
      const auto task = sim::make_task(plan.tasks[i].id);
      if (task->info().scene != scene)
        c.fail("tasks[" + std::to_string(i) + "].id",
               "task " + plan.tasks[i].id + " is set in the " + task->info().scene +
                   " scene, robot " + plan.robot + " in the " + scene + " scene");
    }
  }
  if (const auto it = source.find("stop_on_success"); it != source.end()) {
    if (!it->is_boolean())
      c.fail("stop_on_success", std::string("must be a boolean, not ") + it->type_name());
    plan.stop_on_success = it->get<bool>();
  }

  long long trials = plan.repetitions * static_cast<long long>(plan.policies.size());
  long long cells = 0;
  for (const auto& t : plan.tasks) cells += static_cast<long long>(t.conditions.size());
  if (cells > kMaxTrials || trials > kMaxTrials || cells * trials > kMaxTrials)
    c.fail("", "more than " + std::to_string(kMaxTrials) + " trials");

  plan.sha256 = context::content_hash(source.dump(-1, ' ', false, json::error_handler_t::replace));
  plan.source = std::move(source);
  return plan;
}

Plan read_plan(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw PlanError("plan " + in_quotes(path) + ": cannot be read");
  const auto read = read_bounded(in, kMaxPlanBytes);
  if (read.too_large)
    throw PlanError("plan " + in_quotes(path) + ": larger than " + std::to_string(kMaxPlanBytes) +
                    " bytes");
  if (in.bad()) throw PlanError("plan " + in_quotes(path) + ": read failed");
  return parse_plan(read.bytes, path);
}

}  // namespace gptpolicy::eval
