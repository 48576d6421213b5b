#include "gptpolicy/eval/trial_record.hpp"

#include <cmath>
#include <fstream>
#include <stdexcept>

#include "gptpolicy/bounded_read.hpp"

namespace gptpolicy::eval {

using nlohmann::json;
namespace fs = std::filesystem;

namespace {

constexpr std::size_t kMaxJsonFileBytes = 64u << 20;
constexpr double kMaxCount = 1e15;

// A malformed run directory: the message names the file and the field.
class RunDirError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

json read_json_file(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw RunDirError(file.filename().string() + ": missing or unreadable");
  const auto read = read_bounded(in, kMaxJsonFileBytes);
  if (read.too_large) throw RunDirError(file.filename().string() + ": too large");
  json j = json::parse(read.bytes, nullptr, false);
  if (j.is_discarded()) throw RunDirError(file.filename().string() + ": not valid JSON");
  if (!j.is_object()) throw RunDirError(file.filename().string() + ": not a JSON object");
  return j;
}

std::string where(const std::string& file, const std::string& field) {
  return file + ": \"" + field + "\"";
}

std::string text_field(const json& j, const std::string& file, const std::string& field) {
  const auto it = j.find(field);
  if (it == j.end()) throw RunDirError(where(file, field) + " missing");
  if (!it->is_string()) throw RunDirError(where(file, field) + " is not a string");
  return it->get<std::string>();
}

// A non-negative finite number; `fallback` when absent (and allowed to be).
double number_field(const json& j, const std::string& file, const std::string& field,
                    std::optional<double> fallback = std::nullopt) {
  const auto it = j.find(field);
  if (it == j.end()) {
    if (fallback) return *fallback;
    throw RunDirError(where(file, field) + " missing");
  }
  if (!it->is_number()) throw RunDirError(where(file, field) + " is not a number");
  const double v = it->get<double>();
  if (!std::isfinite(v) || v < 0.0 || v > kMaxCount)
    throw RunDirError(where(file, field) + " is out of range");
  return v;
}

long long count_field(const json& j, const std::string& file, const std::string& field,
                      std::optional<double> fallback = std::nullopt) {
  const double v = number_field(j, file, field, fallback);
  if (v != std::floor(v)) throw RunDirError(where(file, field) + " is not a whole number");
  return static_cast<long long>(v);
}

void require_one_of(const std::string& value, const std::string& file, const std::string& field,
                    std::initializer_list<const char*> allowed) {
  for (const char* a : allowed)
    if (value == a) return;
  throw RunDirError(where(file, field) + " has an unknown value \"" + value + "\"");
}

void read_status(const fs::path& run, TrialMetrics& m) {
  const json s = read_json_file(run / "status.json");
  const std::string f = "status.json";
  const std::string state = text_field(s, f, "state");
  if (state != "finished") throw RunDirError("the run did not finish (state \"" + state + "\")");
  m.outcome = text_field(s, f, "outcome");
  require_one_of(m.outcome, f, "outcome", {"success", "failure", "unlabeled"});
  m.outcome_source = text_field(s, f, "outcome_source");
  require_one_of(m.outcome_source, f, "outcome_source", {"simulator", "human", "none"});
  m.model_outcome = text_field(s, f, "model_outcome");
  const long long decisions = count_field(s, f, "decisions");
  if (decisions > 100000000) throw RunDirError(where(f, "decisions") + " is out of range");
  m.decisions = static_cast<int>(decisions);
  m.sim_time_s = number_field(s, f, "sim_time_s");
  m.wall_time_s = number_field(s, f, "elapsed_s");
  const auto progress = s.find("task_progress");
  if (progress == s.end()) throw RunDirError(where(f, "task_progress") + " missing");
  if (!progress->is_null()) {
    if (!progress->is_number()) throw RunDirError(where(f, "task_progress") + " is not a number");
    const double p = progress->get<double>();
    if (!(p >= 0.0 && p <= 1.0)) throw RunDirError(where(f, "task_progress") + " is not in [0, 1]");
    m.progress = p;
  }
  // A safety stop ends the trial: one intervention, or the count the run recorded.
  int interventions = m.model_outcome == "safety_stop" ? 1 : 0;
  if (const auto safety = s.find("safety"); safety != s.end() && !safety->is_null()) {
    if (!safety->is_object()) throw RunDirError(where(f, "safety") + " is not an object");
    if (safety->contains("interventions")) {
      const long long n = count_field(*safety, f, "interventions");
      if (n > 100000000) throw RunDirError(where(f, "safety.interventions") + " is out of range");
      interventions = std::max(interventions, static_cast<int>(n));
    }
  }
  m.safety_interventions = interventions;
}

void read_usage(const fs::path& run, TrialMetrics& m) {
  const json u = read_json_file(run / "usage.json");
  const std::string f = "usage.json";
  const auto totals = u.find("totals");
  if (totals == u.end()) throw RunDirError(where(f, "totals") + " missing");
  if (!totals->is_object()) throw RunDirError(where(f, "totals") + " is not an object");
  const auto calls = u.find("calls");
  if (calls == u.end()) throw RunDirError(where(f, "calls") + " missing");
  if (!calls->is_array()) throw RunDirError(where(f, "calls") + " is not an array");
  const long long n = count_field(*totals, f, "calls", 0.0);
  if (n != static_cast<long long>(calls->size()))
    throw RunDirError(where(f, "totals.calls") + " does not match the calls recorded");
  m.model_calls = static_cast<int>(n);
  m.input_tokens = count_field(*totals, f, "input_tokens", 0.0);
  m.output_tokens = count_field(*totals, f, "output_tokens", 0.0);
  // Priced only when every call was: a partial sum would understate the cost.
  bool priced = !calls->empty();
  for (const auto& call : *calls) {
    if (!call.is_object()) throw RunDirError(where(f, "calls") + " holds a non-object");
    const auto c = call.find("estimated_cost_usd");
    if (c == call.end() || !c->is_number()) priced = false;
  }
  if (priced) m.cost_usd = number_field(*totals, f, "estimated_cost_usd");
}

void read_rejections(const fs::path& run, TrialMetrics& m) {
  std::ifstream in(run / "events.jsonl", std::ios::binary);
  if (!in) throw RunDirError("events.jsonl: missing or unreadable");
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (line.empty()) continue;
    // Only tool results can be refusals; the rest is not parsed.
    if (line.find("\"tool_result\"") == std::string::npos) continue;
    const json e = json::parse(line, nullptr, false);
    const std::string at = "events.jsonl line " + std::to_string(number);
    if (!e.is_object()) throw RunDirError(at + ": not a JSON object");
    const auto type = e.find("type");
    if (type == e.end() || !type->is_string() || *type != "tool_result") continue;
    const auto result = e.find("result");
    if (result == e.end() || !result->is_object())
      throw RunDirError(at + ": \"result\" is not an object");
    const auto status = result->find("status");
    if (status == result->end() || !status->is_string())
      throw RunDirError(at + ": \"result.status\" is not a string");
    if (*status != "rejected") continue;
    const auto reason = result->find("reason");
    if (reason == result->end() || !reason->is_string() || reason->get<std::string>().empty())
      throw RunDirError(at + ": a refusal without a reason code");
    ++m.rejections[reason->get<std::string>()];
  }
  if (in.bad()) throw RunDirError("events.jsonl: read failed");
}

template <typename T>
T get_or(const json& j, const char* key, T fallback) {
  const auto it = j.find(key);
  if (it == j.end()) return fallback;
  if constexpr (std::is_same_v<T, std::string>) {
    return it->is_string() ? it->get<std::string>() : fallback;
  } else if constexpr (std::is_same_v<T, bool>) {
    return it->is_boolean() ? it->get<bool>() : fallback;
  } else {
    if (!it->is_number()) return fallback;
    const double v = it->get<double>();
    if (!std::isfinite(v)) return fallback;
    if constexpr (std::is_integral_v<T>) {
      if (v < static_cast<double>(std::numeric_limits<T>::min()) ||
          v > static_cast<double>(std::numeric_limits<T>::max()))
        return fallback;
    }
    return static_cast<T>(v);
  }
}

std::optional<double> optional_number(const json& j, const char* key) {
  const auto it = j.find(key);
  if (it == j.end() || !it->is_number()) return std::nullopt;
  const double v = it->get<double>();
  return std::isfinite(v) ? std::optional<double>(v) : std::nullopt;
}

}  // namespace

TrialMetrics TrialMetrics::from_run_dir(const fs::path& run) {
  TrialMetrics m;
  try {
    read_status(run, m);
    read_usage(run, m);
    read_rejections(run, m);
  } catch (const std::exception& e) {
    // What could be read is kept beside the reason; the trial counts as a fault.
    m.outcome = "fault";
    m.error = e.what();
  }
  return m;
}

json TrialMetrics::to_json() const {
  json rej = json::object();
  for (const auto& [k, v] : rejections) rej[k] = v;
  json j = {{"outcome", outcome},
            {"outcome_source", outcome_source},
            {"model_outcome", model_outcome},
            {"progress", progress ? json(*progress) : json(nullptr)},
            {"decisions", decisions},
            {"sim_time_s", sim_time_s},
            {"wall_time_s", wall_time_s},
            {"model_calls", model_calls},
            {"input_tokens", input_tokens},
            {"output_tokens", output_tokens},
            {"cost_usd", cost_usd ? json(*cost_usd) : json(nullptr)},
            {"rejections", rej},
            {"safety_interventions", safety_interventions}};
  if (!error.empty()) j["error"] = error;
  return j;
}

TrialMetrics TrialMetrics::from_json(const json& j) {
  TrialMetrics m;
  if (!j.is_object()) {
    m.outcome = "fault";
    m.error = "the ledger's metrics are not a JSON object";
    return m;
  }
  m.outcome = get_or<std::string>(j, "outcome", "fault");
  m.outcome_source = get_or<std::string>(j, "outcome_source", "");
  m.model_outcome = get_or<std::string>(j, "model_outcome", "");
  m.progress = optional_number(j, "progress");
  m.decisions = get_or<int>(j, "decisions", 0);
  m.sim_time_s = get_or<double>(j, "sim_time_s", 0.0);
  m.wall_time_s = get_or<double>(j, "wall_time_s", 0.0);
  m.model_calls = get_or<int>(j, "model_calls", 0);
  m.input_tokens = get_or<long long>(j, "input_tokens", 0);
  m.output_tokens = get_or<long long>(j, "output_tokens", 0);
  m.cost_usd = optional_number(j, "cost_usd");
  if (const auto it = j.find("rejections"); it != j.end() && it->is_object())
    for (const auto& [k, v] : it->items())
      if (v.is_number_integer()) m.rejections[k] = get_or<int>(*it, k.c_str(), 0);
  m.safety_interventions = get_or<int>(j, "safety_interventions", 0);
  m.error = get_or<std::string>(j, "error", "");
  return m;
}

}  // namespace gptpolicy::eval
