#include "gptpolicy/eval/report.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <set>
#include <stdexcept>
#include <tuple>

#include "gptpolicy/eval/svg_plot.hpp"

namespace gptpolicy::eval {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

bool finished(const TrialRecord& r) {
  return r.state == TrialRecord::State::finished && r.metrics.has_value();
}

// The trial's key as Trial::key() documents it, built here from the fields.
std::string trial_key(const Trial& t) {
  return t.task + "." + t.condition + "." + t.policy + ".r" + std::to_string(t.repetition);
}

// The shortest text that reads back as the same double; "" when not finite.
std::string shortest(double v) {
  if (!std::isfinite(v)) return "";
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof(buf), v);
  return std::string(buf, res.ptr);
}

std::string fixed(double v, int digits) {
  if (!std::isfinite(v)) return "-";
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", digits, v);
  return buf;
}

json number_or_null(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }
json optional_number(const std::optional<double>& v) {
  return v ? number_or_null(*v) : json(nullptr);
}

// RFC 4180: a field with a comma, quote, CR or LF is quoted, its quotes doubled.
std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\r\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

// Text for a Markdown table cell: no line breaks, no pipes, no markup, no raw HTML.
std::string md_text(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '\n':
      case '\r':
        out += ' ';
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '&':
        out += "&amp;";
        break;
      case '\\':
      case '|':
      case '*':
      case '_':
      case '`':
      case '[':
      case ']':
      case '#':
        out += '\\', out += c;
        break;
      default:
        out += c;
    }
  }
  return out;
}

// The paper's names for the context conditions; other ids are shown as they are.
std::string condition_name(const std::string& id) {
  static const std::map<std::string, std::string> names = {
      {"none", "None"},
      {"human_video", "Human Video"},
      {"robot_video", "Robot Video"},
      {"robot_video_action", "Robot Video + Action"},
      {"goal_image", "Target Image"},
      {"self_history", "Self History"},
      {"hri", "Human-Robot Interaction"}};
  const auto it = names.find(id);
  return it == names.end() ? id : it->second;
}

std::string model_label(const std::string& policy, const std::string& model) {
  return model.empty() || model == policy ? policy : policy + " (" + model + ")";
}

// A link target relative to the report: each path segment percent-encoded.
std::string viewer_href(const fs::path& out, const std::string& run_dir) {
  fs::path rel(run_dir);
  if (rel.is_absolute()) rel = rel.lexically_relative(out);
  const std::string p = (rel / "viewer.html").generic_string();
  static const char* hex = "0123456789ABCDEF";
  std::string href;
  for (unsigned char c : p) {
    if ((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '-' ||
        c == '_' || c == '.' || c == '~' || c == '/') {
      href += static_cast<char>(c);
    } else {
      href += '%';
      href += hex[c >> 4];
      href += hex[c & 15];
    }
  }
  return href;
}

// Writes `text` to a temporary beside `path` and renames it: a reader never sees half a file.
void write_file(const fs::path& path, const std::string& text) {
  const fs::path tmp = path.string() + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    f << text;
    f.flush();
    if (!f) throw std::runtime_error("report: cannot write " + tmp.string());
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) throw std::runtime_error("report: cannot write " + path.string() + ": " + ec.message());
}

struct CellId {
  std::string task, condition, policy;
  auto operator<=>(const CellId&) const = default;
};

// Cells with their finished records, in plan order.
struct Grouped {
  std::vector<ReportCell> cells;
  std::vector<std::vector<const TrialRecord*>> members;        //!< per cell
  std::vector<std::string> tasks, policies;                    //!< plan order
  std::map<std::string, std::vector<std::string>> conditions;  //!< per task, plan order
  int unfinished = 0;
};

Grouped group(const std::vector<TrialRecord>& records) {
  // Plan order from the trials' own order: repetition 0 lists conditions unrotated, so the first
  // (repetition, index) at which a name appears ranks it.
  using Rank = std::pair<int, int>;
  std::map<std::string, Rank> task_rank, policy_rank;
  std::map<std::pair<std::string, std::string>, Rank> condition_rank;
  std::map<CellId, std::vector<const TrialRecord*>> by_cell;
  Grouped g;
  for (const auto& r : records) {
    if (!finished(r)) {
      ++g.unfinished;
      continue;
    }
    const Rank rank{r.trial.repetition, r.trial.index};
    const auto keep_min = [&](auto& m, const auto& key) {
      auto [it, inserted] = m.emplace(key, rank);
      if (!inserted) it->second = std::min(it->second, rank);
    };
    keep_min(task_rank, r.trial.task);
    keep_min(policy_rank, r.trial.policy);
    keep_min(condition_rank, std::make_pair(r.trial.task, r.trial.condition));
    by_cell[{r.trial.task, r.trial.condition, r.trial.policy}].push_back(&r);
  }
  const auto sorted_keys = [](const auto& m) {
    std::vector<std::pair<Rank, std::string>> v;
    for (const auto& [k, rank] : m) v.emplace_back(rank, k);
    std::sort(v.begin(), v.end());
    std::vector<std::string> out;
    for (auto& [rank, k] : v) out.push_back(k);
    return out;
  };
  g.tasks = sorted_keys(task_rank);
  g.policies = sorted_keys(policy_rank);
  {
    std::vector<std::tuple<Rank, std::string, std::string>> v;
    for (const auto& [tc, rank] : condition_rank) v.emplace_back(rank, tc.first, tc.second);
    std::sort(v.begin(), v.end());
    for (auto& [rank, task, condition] : v) g.conditions[task].push_back(condition);
  }
  for (const auto& task : g.tasks)
    for (const auto& condition : g.conditions[task])
      for (const auto& policy : g.policies) {
        const auto it = by_cell.find({task, condition, policy});
        if (it == by_cell.end()) continue;
        ReportCell c;
        c.task = task;
        c.condition = condition;
        c.policy = policy;
        double decisions = 0, sim = 0, wall = 0, progress = 0, cost = 0;
        int with_progress = 0, with_cost = 0;
        for (const TrialRecord* r : it->second) {
          const TrialMetrics& m = *r->metrics;
          if (c.model.empty()) c.model = r->model;
          ++c.trials;
          c.successes += m.outcome == "success";
          decisions += m.decisions;
          sim += m.sim_time_s;
          wall += m.wall_time_s;
          if (m.progress && std::isfinite(*m.progress)) progress += *m.progress, ++with_progress;
          if (m.cost_usd && std::isfinite(*m.cost_usd)) cost += *m.cost_usd, ++with_cost;
          c.input_tokens += m.input_tokens;
          c.output_tokens += m.output_tokens;
        }
        c.mean_decisions = decisions / c.trials;
        c.mean_sim_time_s = sim / c.trials;
        c.mean_wall_time_s = wall / c.trials;
        if (with_progress > 0) c.mean_progress = progress / with_progress;
        // A partial sum would understate the cost: only a cell whose every trial is priced has one.
        if (with_cost == c.trials) c.cost_usd = cost;
        g.cells.push_back(std::move(c));
        g.members.push_back(it->second);
      }
  return g;
}

// Higher success rate first, then fewer mean decisions (Table 1's bold rule).
bool better(const ReportCell& a, const ReportCell& b) {
  const long long lhs = static_cast<long long>(a.successes) * b.trials;
  const long long rhs = static_cast<long long>(b.successes) * a.trials;
  if (lhs != rhs) return lhs > rhs;
  return a.mean_decisions < b.mean_decisions;
}

// Per task and policy, the indices of the best cells (ties on both rules are all bold).
std::set<size_t> best_cells(const std::vector<ReportCell>& cells) {
  std::map<std::pair<std::string, std::string>, std::vector<size_t>> groups;
  for (size_t i = 0; i < cells.size(); ++i) groups[{cells[i].task, cells[i].policy}].push_back(i);
  std::set<size_t> best;
  for (const auto& [key, idx] : groups) {
    size_t top = idx.front();
    for (size_t i : idx)
      if (better(cells[i], cells[top])) top = i;
    for (size_t i : idx)
      if (!better(cells[top], cells[i])) best.insert(i);
  }
  return best;
}

std::string unfinished_note(int n) {
  if (n == 0) return "";
  return std::to_string(n) + (n == 1 ? " trial" : " trials") + " not finished";
}

double tokens_m(const ReportCell& c) {
  return static_cast<double>(c.input_tokens + c.output_tokens) / c.trials / 1e6;
}

std::string progress_text(const ReportCell& c) {
  return c.mean_progress ? fixed(*c.mean_progress * 100.0, 0) + "%" : "-";
}

std::string summary_csv(const Grouped& g) {
  std::string s =
      "task,condition,policy,model,trials,successes,success_rate,mean_decisions,"
      "mean_sim_time_s,mean_wall_time_s,mean_progress,input_tokens,output_tokens,cost_usd\r\n";
  for (const auto& c : g.cells) {
    s += csv_field(c.task) + "," + csv_field(c.condition) + "," + csv_field(c.policy) + "," +
         csv_field(c.model) + "," + std::to_string(c.trials) + "," + std::to_string(c.successes) +
         "," + shortest(static_cast<double>(c.successes) / c.trials) + "," +
         shortest(c.mean_decisions) + "," + shortest(c.mean_sim_time_s) + "," +
         shortest(c.mean_wall_time_s) + "," + (c.mean_progress ? shortest(*c.mean_progress) : "") +
         "," + std::to_string(c.input_tokens) + "," + std::to_string(c.output_tokens) + "," +
         (c.cost_usd ? shortest(*c.cost_usd) : "") + "\r\n";
  }
  return s;
}

json trial_json(const fs::path& out, const TrialRecord& r) {
  json j = {{"key", trial_key(r.trial)},
            {"index", r.trial.index},
            {"task", r.trial.task},
            {"condition", r.trial.condition},
            {"policy", r.trial.policy},
            {"model", r.model},
            {"repetition", r.trial.repetition},
            {"seed", r.trial.seed},
            {"attempts", r.attempts},
            {"run_dir", r.run_dir}};
  if (!r.metrics) {
    j["state"] = r.state == TrialRecord::State::running ? "running" : "pending";
    return j;
  }
  const TrialMetrics& m = *r.metrics;
  j["state"] = "finished";
  j["outcome"] = m.outcome;
  j["outcome_source"] = m.outcome_source;
  j["model_outcome"] = m.model_outcome;
  j["progress"] = optional_number(m.progress);
  j["decisions"] = m.decisions;
  j["sim_time_s"] = number_or_null(m.sim_time_s);
  j["wall_time_s"] = number_or_null(m.wall_time_s);
  j["model_calls"] = m.model_calls;
  j["input_tokens"] = m.input_tokens;
  j["output_tokens"] = m.output_tokens;
  j["cost_usd"] = optional_number(m.cost_usd);
  j["rejections"] = json::object();
  for (const auto& [reason, n] : m.rejections) j["rejections"][reason] = n;
  j["safety_interventions"] = m.safety_interventions;
  if (!m.error.empty()) j["error"] = m.error;
  j["viewer"] = r.run_dir.empty() ? json(nullptr) : json(viewer_href(out, r.run_dir));
  return j;
}

std::string summary_json(const fs::path& out, const std::string& title, const Grouped& g,
                         const std::vector<TrialRecord>& records) {
  json j = {{"title", title},
            {"cells", json::array()},
            {"trials", json::array()},
            {"unfinished", json::array()}};
  for (const auto& c : g.cells) j["cells"].push_back(c.to_json());
  for (const auto& r : records)
    (finished(r) ? j["trials"] : j["unfinished"]).push_back(trial_json(out, r));
  j["notes"] = json::array();
  if (g.unfinished) j["notes"].push_back(unfinished_note(g.unfinished));
  // Names come from a user's plan: invalid UTF-8 is replaced, never a throw.
  return j.dump(2, ' ', false, json::error_handler_t::replace) + "\n";
}

std::string report_md(const std::string& title, const Grouped& g) {
  const auto best = best_cells(g.cells);
  std::string s = "# " + md_text(title.empty() ? "Campaign report" : title) + "\n\n";
  if (g.unfinished) s += "_" + unfinished_note(g.unfinished) + "._\n\n";
  s += "## Results across context conditions\n\n"
       "S/T: successful/total trials; bold: the best condition per task (highest success rate, "
       "then fewer decisions). Decisions and time (wall clock) are averaged over all finished "
       "trials, failures included.\n\n";
  for (const auto& policy : g.policies) {
    if (g.policies.size() > 1) {
      std::string model;
      for (const auto& c : g.cells)
        if (c.policy == policy && !c.model.empty()) model = c.model;
      s += "### " + md_text(model_label(policy, model)) + "\n\n";
    }
    s += "| Task | Context | S/T | Decisions | Time (min) |\n|---|---|:-:|:-:|:-:|\n";
    std::string last_task;
    for (size_t i = 0; i < g.cells.size(); ++i) {
      const auto& c = g.cells[i];
      if (c.policy != policy) continue;
      const bool b = best.count(i) > 0;
      const auto cell = [&](const std::string& text) { return b ? "**" + text + "**" : text; };
      s += "| " + (c.task == last_task ? std::string() : md_text(c.task)) + " | " +
           cell(md_text(condition_name(c.condition))) + " | " +
           cell(std::to_string(c.successes) + "/" + std::to_string(c.trials)) + " | " +
           cell(fixed(c.mean_decisions, 1)) + " | " + cell(fixed(c.mean_wall_time_s / 60.0, 1)) +
           " |\n";
      last_task = c.task;
    }
    s += "\n";
  }
  s += "## Model comparison\n\n"
       "Task progress: mean completion degree, not success rate. Run time and tokens (M: "
       "millions, input + output) are means per trial.\n\n";
  for (const auto& task : g.tasks) {
    s += "### " + md_text(task) + "\n\n";
    s += "| Model | Context | Task progress | Run time (min) | Tokens (M) |\n"
         "|---|---|:-:|:-:|:-:|\n";
    for (const auto& policy : g.policies)
      for (const auto& c : g.cells) {
        if (c.task != task || c.policy != policy) continue;
        s += "| " + md_text(model_label(c.policy, c.model)) + " | " +
             md_text(condition_name(c.condition)) + " | " + progress_text(c) + " | " +
             fixed(c.mean_wall_time_s / 60.0, 2) + " | " + fixed(tokens_m(c), 3) + " |\n";
      }
    s += "\n";
  }
  return s;
}

const char* kStyle = R"CSS(
body{font-family:system-ui,sans-serif;margin:0;padding:16px 24px;color:#1d2330;background:#fafbfc}
h1{font-size:22px}h2{font-size:17px;margin-top:28px}h3{font-size:14px}
table{border-collapse:collapse;margin:8px 0 16px;font-size:13px;background:#fff}
th,td{border-bottom:1px solid #d8dce3;padding:4px 10px;text-align:left}
th{background:#eef1f6}td.num{text-align:center}
tr.best td{font-weight:bold}
p.note{color:#8a4b00}p.caption{font-size:12px;color:#555;max-width:720px}
.plots{display:flex;flex-wrap:wrap;gap:16px}
svg.plot{background:#fff;border:1px solid #d8dce3;font-family:system-ui,sans-serif}
)CSS";

std::string td(const std::string& escaped, bool num = false) {
  return std::string(num ? "<td class=\"num\">" : "<td>") + escaped + "</td>";
}

std::string report_html(const fs::path& out, const std::string& title, const Grouped& g,
                        const std::vector<TrialRecord>& records) {
  const auto best = best_cells(g.cells);
  const std::string name = title.empty() ? "Campaign report" : title;
  std::string s = "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>" +
                  escape_html(name) + "</title><style>" + kStyle + "</style></head><body>\n";
  s += "<h1>" + escape_html(name) + "</h1>\n";
  if (g.unfinished)
    s += "<p class=\"note\" id=\"unfinished\">" + escape_html(unfinished_note(g.unfinished)) +
         ".</p>\n";

  // Table 1.
  s += "<section id=\"table1\"><h2>Results across context conditions</h2>"
       "<p class=\"caption\">S/T: successful/total trials; bold: the best condition per task "
       "(highest success rate, then fewer decisions). Decisions and time (wall clock) are "
       "averaged over all finished trials, failures included.</p>\n";
  for (const auto& policy : g.policies) {
    std::string model;
    for (const auto& c : g.cells)
      if (c.policy == policy && !c.model.empty()) model = c.model;
    if (g.policies.size() > 1) s += "<h3>" + escape_html(model_label(policy, model)) + "</h3>";
    s += "<table class=\"table1\" data-policy=\"" + escape_html(policy) +
         "\"><thead><tr><th>Task</th><th>Context</th><th>S/T</th><th>Decisions</th>"
         "<th>Time (min)</th></tr></thead><tbody>\n";
    std::string last_task;
    for (size_t i = 0; i < g.cells.size(); ++i) {
      const auto& c = g.cells[i];
      if (c.policy != policy) continue;
      const bool b = best.count(i) > 0;
      const auto strong = [&](const std::string& e) {
        return b ? "<strong>" + e + "</strong>" : e;
      };
      s += std::string(b ? "<tr class=\"best\"" : "<tr") + " data-task=\"" + escape_html(c.task) +
           "\" data-condition=\"" + escape_html(c.condition) + "\">" +
           td(c.task == last_task ? "" : escape_html(c.task)) +
           td(strong(escape_html(condition_name(c.condition)))) +
           td(strong(std::to_string(c.successes) + "/" + std::to_string(c.trials)), true) +
           td(strong(fixed(c.mean_decisions, 1)), true) +
           td(strong(fixed(c.mean_wall_time_s / 60.0, 1)), true) + "</tr>\n";
      last_task = c.task;
    }
    s += "</tbody></table>\n";
  }
  s += "</section>\n";

  // Table 2.
  s += "<section id=\"table2\"><h2>Model comparison</h2><p class=\"caption\">Task progress: "
       "mean completion degree, not success rate. Run time and tokens (M: millions, input + "
       "output) are means per trial.</p>\n";
  for (const auto& task : g.tasks) {
    s += "<h3>" + escape_html(task) + "</h3><table class=\"table2\" data-task=\"" +
         escape_html(task) +
         "\"><thead><tr><th>Model</th><th>Context</th><th>Task progress</th>"
         "<th>Run time (min)</th><th>Tokens (M)</th></tr></thead><tbody>\n";
    for (const auto& policy : g.policies)
      for (const auto& c : g.cells) {
        if (c.task != task || c.policy != policy) continue;
        s += "<tr>" + td(escape_html(model_label(c.policy, c.model))) +
             td(escape_html(condition_name(c.condition))) + td(progress_text(c), true) +
             td(fixed(c.mean_wall_time_s / 60.0, 2), true) + td(fixed(tokens_m(c), 3), true) +
             "</tr>\n";
      }
    s += "</tbody></table>\n";
  }
  s += "</section>\n";

  // Plots.
  s += "<section id=\"plots\"><h2>Plots</h2><div class=\"plots\">\n";
  for (const auto& task : g.tasks) {
    std::vector<SvgBarGroup> groups;
    for (const auto& condition : g.conditions.at(task)) {
      SvgBarGroup grp{condition_name(condition), {}};
      for (const auto& c : g.cells)
        if (c.task == task && c.condition == condition)
          grp.bars.push_back({c.policy, static_cast<double>(c.successes) / c.trials,
                              std::to_string(c.successes) + "/" + std::to_string(c.trials)});
      groups.push_back(std::move(grp));
    }
    s += svg_bar_chart("Success rate: " + task, groups, g.policies, 1.0, "success rate") + "\n";
  }
  std::vector<SvgStrip> decisions, minutes;
  for (size_t i = 0; i < g.cells.size(); ++i) {
    const auto& c = g.cells[i];
    const std::string label = c.task + " / " + condition_name(c.condition) + " / " + c.policy;
    SvgStrip d{label, {}}, t{label, {}};
    for (const TrialRecord* r : g.members[i]) {
      d.values.push_back(r->metrics->decisions);
      t.values.push_back(r->metrics->wall_time_s / 60.0);
    }
    decisions.push_back(std::move(d));
    minutes.push_back(std::move(t));
  }
  s += svg_strip_chart("Decisions per trial", decisions, "decisions") + "\n";
  s += svg_strip_chart("Time per trial", minutes, "wall time (min)") + "\n";
  {
    SvgBarGroup grp{"all tasks", {}};
    double top = 0.0;
    for (const auto& policy : g.policies) {
      long long tokens = 0, n = 0;
      for (size_t i = 0; i < g.cells.size(); ++i)
        if (g.cells[i].policy == policy)
          for (const TrialRecord* r : g.members[i]) {
            tokens += r->metrics->input_tokens + r->metrics->output_tokens;
            n += r->metrics->decisions;
          }
      const double per = n > 0 ? static_cast<double>(tokens) / static_cast<double>(n) : 0.0;
      top = std::max(top, per);
      grp.bars.push_back({policy, per, fixed(per, 0)});
    }
    double axis = 1.0;
    while (axis < top) axis *= 10.0;
    s += svg_bar_chart("Tokens per decision", {grp}, g.policies, axis, "tokens / decision") + "\n";
  }
  s += "</div></section>\n";

  // Every trial with its viewer.
  s += "<section id=\"trials\"><h2>Trials</h2><table class=\"trials\"><thead><tr><th>Trial</th>"
       "<th>Model</th><th>Seed</th><th>Outcome</th><th>Progress</th><th>Decisions</th>"
       "<th>Time (min)</th><th>Tokens</th><th>Rejections</th><th>Safety</th><th>Viewer</th></tr>"
       "</thead><tbody>\n";
  for (const auto& r : records) {
    s += "<tr>" + td(escape_html(trial_key(r.trial))) + td(escape_html(r.model)) +
         td(std::to_string(r.trial.seed), true);
    if (finished(r)) {
      const TrialMetrics& m = *r.metrics;
      int rejections = 0;
      for (const auto& [reason, n] : m.rejections) rejections += n;
      s += td(escape_html(m.outcome +
                          (m.model_outcome.empty() ? "" : " (" + m.model_outcome + ")"))) +
           td(m.progress ? fixed(*m.progress * 100.0, 0) + "%" : "-", true) +
           td(std::to_string(m.decisions), true) + td(fixed(m.wall_time_s / 60.0, 2), true) +
           td(std::to_string(m.input_tokens + m.output_tokens), true) +
           td(std::to_string(rejections), true) + td(std::to_string(m.safety_interventions), true);
    } else {
      s += td(r.state == TrialRecord::State::running ? "running" : "pending") +
           "<td></td><td></td><td></td><td></td><td></td><td></td>";
    }
    s += r.run_dir.empty() ? td("")
                           : td("<a class=\"viewer\" href=\"" +
                                escape_html(viewer_href(out, r.run_dir)) + "\">viewer</a>");
    s += "</tr>\n";
  }
  s += "</tbody></table></section>\n</body></html>\n";
  return s;
}

}  // namespace

json ReportCell::to_json() const {
  return {{"task", task},
          {"condition", condition},
          {"policy", policy},
          {"model", model},
          {"trials", trials},
          {"successes", successes},
          {"success_rate", trials > 0 ? json(static_cast<double>(successes) / trials) : json()},
          {"mean_decisions", number_or_null(mean_decisions)},
          {"mean_sim_time_s", number_or_null(mean_sim_time_s)},
          {"mean_wall_time_s", number_or_null(mean_wall_time_s)},
          {"mean_progress", optional_number(mean_progress)},
          {"input_tokens", input_tokens},
          {"output_tokens", output_tokens},
          {"cost_usd", optional_number(cost_usd)}};
}

std::vector<ReportCell> summarize(const std::vector<TrialRecord>& records) {
  return group(records).cells;
}

void write_report(const fs::path& out, const std::string& title,
                  const std::vector<TrialRecord>& records) {
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec) throw std::runtime_error("report: cannot create " + out.string() + ": " + ec.message());
  const Grouped g = group(records);
  write_file(out / "summary.csv", summary_csv(g));
  write_file(out / "summary.json", summary_json(out, title, g, records));
  write_file(out / "report.md", report_md(title, g));
  write_file(out / "report.html", report_html(out, title, g, records));
}

}  // namespace gptpolicy::eval
