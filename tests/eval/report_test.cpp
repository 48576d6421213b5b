// Campaign reports from hand-built trial records: the numbers in summary.csv and summary.json
// recomputed here from the records, Table 1's bold best condition, CSV quoting, HTML escaping of
// hostile names, and report.html in headless Chromium (tables, SVG plots, viewer links, no
// external resource).
#include "gptpolicy/eval/report.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <regex>
#include <set>
#include <tuple>

namespace gptpolicy::eval {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

const std::string kHostile = "<script>alert(1)</script>";
const std::string kHostileModel = "gpt \"4o\", big\nline";
const std::string kBottle = "unscrew_bottle_cap";
const std::string kFruit = "arrange & <fruit>";

fs::path fresh(const std::string& name) {
  const auto d =
      fs::temp_directory_path() / ("gptpolicy_report_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), {});
}

// Successes per cell: repetitions below the count succeed.
int successes_of(const std::string& task, const std::string& condition, const std::string& policy) {
  static const std::map<std::tuple<std::string, std::string, std::string>, int> table = {
      {{kBottle, "none", "scripted"}, 0},
      {{kBottle, "robot_video", "scripted"}, 2},
      {{kBottle, "robot_video_action", "scripted"}, 3},
      // The hostile policy ties none and robot_video on 1/3; robot_video takes fewer decisions.
      {{kBottle, "none", kHostile}, 1},
      {{kBottle, "robot_video", kHostile}, 1},
      {{kBottle, "robot_video_action", kHostile}, 0},
      {{kFruit, "goal_image", "scripted"}, 3},
      {{kFruit, "goal_image", kHostile}, 2}};
  return table.at({task, condition, policy});
}

// A plan's trials enumerated as the plan does (conditions rotated by repetition), each with
// metrics from a formula; three are not finished.
std::vector<TrialRecord> campaign(const fs::path& dir) {
  const std::vector<std::pair<std::string, std::vector<std::string>>> tasks = {
      {kBottle, {"none", "robot_video", "robot_video_action"}}, {kFruit, {"goal_image"}}};
  const std::vector<std::string> policies = {"scripted", kHostile};
  std::vector<TrialRecord> records;
  int index = 0;
  for (int rep = 0; rep < 3; ++rep)
    for (const auto& [task, conditions] : tasks)
      for (size_t k = 0; k < conditions.size(); ++k)
        for (const auto& policy : policies) {
          const std::string& condition = conditions[(k + rep) % conditions.size()];
          TrialRecord r;
          r.trial = {index, task, condition, policy, rep, 100u + rep};
          r.model = policy == "scripted" ? "" : kHostileModel;
          r.state = TrialRecord::State::finished;
          r.attempts = 1;
          TrialMetrics m;
          const bool ok = rep < successes_of(task, condition, policy);
          m.outcome = ok ? "success" : "failure";
          m.outcome_source = "simulator";
          m.model_outcome = ok ? "task_success" : "budget";
          m.decisions = 40 - 3 * static_cast<int>(condition.size()) + 5 * rep;
          m.sim_time_s = 1.25 * m.decisions + 0.1 * rep;
          m.wall_time_s = 60.5 * (rep + 1) + m.decisions;
          if (!(policy == kHostile && rep == 1)) m.progress = ok ? 1.0 : 0.25 * rep;
          if (policy == kHostile) {
            m.model_calls = m.decisions;
            m.input_tokens = 1000LL * m.decisions;
            m.output_tokens = 50LL * m.decisions + rep;
            if (!(condition == "robot_video_action" && rep == 2)) m.cost_usd = 0.01 * m.decisions;
            m.rejections = {{"unreachable", rep}, {"collision", 1}};
            m.safety_interventions = rep;
          }
          r.metrics = m;
          // A run directory whose name needs percent-encoding in a link.
          r.run_dir = index == 0 ? "runs/trial #0 x" : "runs/t" + std::to_string(index);
          if ((task == kFruit && rep == 2) ||
              (task == kFruit && rep == 1 && policy == "scripted")) {
            r.state = rep == 2 && policy == "scripted" ? TrialRecord::State::running
                                                       : TrialRecord::State::pending;
            r.metrics.reset();
            r.run_dir.clear();
          } else {
            fs::create_directories(dir / r.run_dir);
            std::ofstream(dir / r.run_dir / "viewer.html") << "<!doctype html><p>trial</p>";
          }
          records.push_back(r);
          ++index;
        }
  return records;
}

// What a cell should hold, recomputed from the records alone.
struct Expected {
  std::string model;
  int trials = 0, successes = 0;
  double decisions = 0, sim = 0, wall = 0, progress = 0;
  int with_progress = 0, with_cost = 0;
  double cost = 0;
  long long input = 0, output = 0;
};
using CellKey = std::tuple<std::string, std::string, std::string>;

std::map<CellKey, Expected> expected_cells(const std::vector<TrialRecord>& records) {
  std::map<CellKey, Expected> out;
  for (const auto& r : records) {
    if (!r.metrics) continue;
    auto& e = out[{r.trial.task, r.trial.condition, r.trial.policy}];
    e.model = r.model;
    ++e.trials;
    e.successes += r.metrics->outcome == "success";
    e.decisions += r.metrics->decisions;
    e.sim += r.metrics->sim_time_s;
    e.wall += r.metrics->wall_time_s;
    if (r.metrics->progress) e.progress += *r.metrics->progress, ++e.with_progress;
    if (r.metrics->cost_usd) e.cost += *r.metrics->cost_usd, ++e.with_cost;
    e.input += r.metrics->input_tokens;
    e.output += r.metrics->output_tokens;
  }
  return out;
}

// RFC 4180 rows: quoted fields may hold commas, doubled quotes and line breaks.
std::vector<std::vector<std::string>> parse_csv(const std::string& text) {
  std::vector<std::vector<std::string>> rows(1, std::vector<std::string>(1));
  bool quoted = false;
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    auto& field = rows.back().back();
    if (quoted) {
      if (c == '"' && i + 1 < text.size() && text[i + 1] == '"') {
        field += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        field += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      rows.back().emplace_back();
    } else if (c == '\r') {
      continue;
    } else if (c == '\n') {
      rows.emplace_back(1);
    } else {
      field += c;
    }
  }
  if (rows.back().size() == 1 && rows.back()[0].empty()) rows.pop_back();
  return rows;
}

const std::vector<CellKey> kPlanOrder = {{kBottle, "none", "scripted"},
                                         {kBottle, "none", kHostile},
                                         {kBottle, "robot_video", "scripted"},
                                         {kBottle, "robot_video", kHostile},
                                         {kBottle, "robot_video_action", "scripted"},
                                         {kBottle, "robot_video_action", kHostile},
                                         {kFruit, "goal_image", "scripted"},
                                         {kFruit, "goal_image", kHostile}};

TEST(Report, SummaryCsvHoldsTheMeansOfAllFinishedTrialsInPlanOrderWithQuotedNames) {
  const auto dir = fresh("csv");
  const auto records = campaign(dir);
  write_report(dir, "bottle campaign", records);
  const std::string text = slurp(dir / "summary.csv");
  const auto rows = parse_csv(text);
  ASSERT_EQ(rows.size(), 1 + kPlanOrder.size()) << text;
  EXPECT_EQ(rows[0], (std::vector<std::string>{
                         "task", "condition", "policy", "model", "trials", "successes",
                         "success_rate", "mean_decisions", "mean_sim_time_s", "mean_wall_time_s",
                         "mean_progress", "input_tokens", "output_tokens", "cost_usd"}));
  // The model's quotes are doubled and the field quoted (it has a comma and a line break).
  EXPECT_NE(text.find("\"gpt \"\"4o\"\", big\nline\""), std::string::npos) << text;
  EXPECT_EQ(text.find("\"arrange & <fruit>\""), std::string::npos) << "no comma: not quoted";
  EXPECT_NE(text.find("\r\narrange & <fruit>,"), std::string::npos);

  const auto expected = expected_cells(records);
  for (size_t i = 0; i < kPlanOrder.size(); ++i) {
    const auto& row = rows[i + 1];
    ASSERT_EQ(row.size(), 14u) << i;
    const auto& [task, condition, policy] = kPlanOrder[i];
    EXPECT_EQ(row[0], task);
    EXPECT_EQ(row[1], condition);
    EXPECT_EQ(row[2], policy);
    const Expected& e = expected.at(kPlanOrder[i]);
    EXPECT_EQ(row[3], e.model);
    EXPECT_EQ(std::stoi(row[4]), e.trials) << task << condition << policy;
    EXPECT_EQ(std::stoi(row[5]), e.successes) << task << condition << policy;
    EXPECT_NEAR(std::stod(row[6]), double(e.successes) / e.trials, 1e-12);
    EXPECT_NEAR(std::stod(row[7]), e.decisions / e.trials, 1e-9);
    EXPECT_NEAR(std::stod(row[8]), e.sim / e.trials, 1e-9);
    EXPECT_NEAR(std::stod(row[9]), e.wall / e.trials, 1e-9);
    EXPECT_NEAR(std::stod(row[10]), e.progress / e.with_progress, 1e-12);
    EXPECT_EQ(std::stoll(row[11]), e.input);
    EXPECT_EQ(std::stoll(row[12]), e.output);
    if (e.with_cost == e.trials) {
      EXPECT_NEAR(std::stod(row[13]), e.cost, 1e-9) << condition;
    } else {
      EXPECT_EQ(row[13], "") << "a partly priced cell has no cost: " << condition << policy;
    }
  }
  // The unfinished trials count nowhere: fruit/scripted has 1 finished trial, fruit/hostile 2.
  EXPECT_EQ(rows[7][4], "1");
  EXPECT_EQ(rows[8][4], "2");
  fs::remove_all(dir);
}

TEST(Report, SummaryJsonHasTheCellsEveryFinishedTrialAndTheUnfinishedNote) {
  const auto dir = fresh("json");
  const auto records = campaign(dir);
  write_report(dir, "bottle campaign", records);
  const json j = json::parse(slurp(dir / "summary.json"));
  EXPECT_EQ(j["title"], "bottle campaign");
  const auto expected = expected_cells(records);
  ASSERT_EQ(j["cells"].size(), kPlanOrder.size());
  for (size_t i = 0; i < kPlanOrder.size(); ++i) {
    const json& c = j["cells"][i];
    const Expected& e = expected.at(kPlanOrder[i]);
    EXPECT_EQ(c["task"], std::get<0>(kPlanOrder[i]));
    EXPECT_EQ(c["condition"], std::get<1>(kPlanOrder[i]));
    EXPECT_EQ(c["policy"], std::get<2>(kPlanOrder[i]));
    EXPECT_EQ(c["trials"], e.trials);
    EXPECT_EQ(c["successes"], e.successes);
    EXPECT_NEAR(c["mean_decisions"].get<double>(), e.decisions / e.trials, 1e-9);
    EXPECT_NEAR(c["mean_wall_time_s"].get<double>(), e.wall / e.trials, 1e-9);
    EXPECT_EQ(c["input_tokens"], e.input);
    EXPECT_EQ(c["cost_usd"].is_null(), e.with_cost != e.trials);
  }
  int finished = 0;
  for (const auto& r : records) finished += r.metrics.has_value();
  ASSERT_EQ(j["trials"].size(), static_cast<size_t>(finished));
  ASSERT_EQ(j["unfinished"].size(), records.size() - finished);
  EXPECT_EQ(records.size() - finished, 3u);
  EXPECT_EQ(j["notes"], json::array({"3 trials not finished"}));
  // Each trial as it was recorded, keyed as the plan keys trials.
  for (const json& t : j["trials"]) {
    const auto& r = records.at(t["index"].get<size_t>());
    EXPECT_EQ(t["key"], r.trial.task + "." + r.trial.condition + "." + r.trial.policy + ".r" +
                            std::to_string(r.trial.repetition));
    EXPECT_EQ(t["outcome"], r.metrics->outcome);
    EXPECT_EQ(t["decisions"], r.metrics->decisions);
    EXPECT_EQ(t["seed"], r.trial.seed);
    EXPECT_EQ(t["sim_time_s"], r.metrics->sim_time_s);
    EXPECT_EQ(t["wall_time_s"], r.metrics->wall_time_s);
    EXPECT_EQ(t["output_tokens"], r.metrics->output_tokens);
    EXPECT_EQ(t["safety_interventions"], r.metrics->safety_interventions);
    EXPECT_EQ(t["run_dir"], r.run_dir);
    EXPECT_EQ(t["progress"].is_null(), !r.metrics->progress);
    for (const auto& [reason, n] : r.metrics->rejections) EXPECT_EQ(t["rejections"][reason], n);
  }
  fs::remove_all(dir);
}

// The Markdown rows of Table 1 for one policy's table.
std::vector<std::string> table1_rows(const std::string& md, const std::string& heading) {
  std::vector<std::string> rows;
  const auto start = md.find(heading);
  if (start == std::string::npos) return rows;
  const auto header = md.find("| Task | Context | S/T | Decisions | Time (min) |", start);
  auto pos = md.find('\n', md.find('\n', header) + 1) + 1;  // past the header and the rule
  while (pos < md.size() && md[pos] == '|') {
    const auto end = md.find('\n', pos);
    rows.push_back(md.substr(pos, end - pos));
    pos = end + 1;
  }
  return rows;
}

TEST(Report, MarkdownTableOneBoldsTheBestConditionPerTaskAndPolicy) {
  const auto dir = fresh("md");
  const auto records = campaign(dir);
  write_report(dir, "bottle campaign", records);
  const std::string md = slurp(dir / "report.md");
  EXPECT_NE(md.find("3 trials not finished"), std::string::npos) << md;

  const auto scripted = table1_rows(md, "### scripted");
  ASSERT_EQ(scripted.size(), 4u) << md;
  EXPECT_EQ(scripted[0], "| unscrew\\_bottle\\_cap | None | 0/3 | 33.0 | 2.6 |");
  EXPECT_EQ(scripted[1].find("**"), std::string::npos) << scripted[1];
  EXPECT_NE(scripted[2].find("| **Robot Video + Action** | **3/3** |"), std::string::npos)
      << scripted[2];
  EXPECT_EQ(scripted[2].rfind("|  | ", 0), 0u) << "the task's name only on its first row";
  EXPECT_NE(scripted[3].find("| arrange &amp; &lt;fruit&gt; | **Target Image** | **1/1** |"),
            std::string::npos)
      << scripted[3];

  // The hostile policy: 1/3 ties between None and Robot Video; fewer decisions wins.
  const auto hostile = table1_rows(md, "### &lt;script");
  ASSERT_EQ(hostile.size(), 4u) << md;
  EXPECT_EQ(hostile[0].find("**"), std::string::npos) << hostile[0];
  EXPECT_NE(hostile[1].find("**Robot Video**"), std::string::npos) << hostile[1];
  EXPECT_EQ(hostile[2].find("**"), std::string::npos) << hostile[2];
  // No raw HTML from a name reaches the Markdown.
  EXPECT_EQ(md.find("<script>"), std::string::npos);
  EXPECT_NE(md.find("&lt;script&gt;alert(1)&lt;/script&gt;"), std::string::npos);

  // Table 2: progress in percent, run time in minutes, tokens in millions, per trial.
  const auto e = expected_cells(records).at({kBottle, "none", kHostile});
  char row[256];
  std::snprintf(row, sizeof(row), "| None | %.0f%% | %.2f | %.3f |",
                100.0 * e.progress / e.with_progress, e.wall / e.trials / 60.0,
                double(e.input + e.output) / e.trials / 1e6);
  EXPECT_NE(md.find(row), std::string::npos) << row << "\n" << md;
  fs::remove_all(dir);
}

TEST(Report, HtmlEscapesEveryNameFromTheRecords) {
  const auto dir = fresh("escape");
  const auto records = campaign(dir);
  write_report(dir, "<b>title</b> & co", records);
  const std::string html = slurp(dir / "report.html");
  EXPECT_EQ(html.find("<script"), std::string::npos) << "the page has no script at all";
  EXPECT_EQ(html.find("<b>title"), std::string::npos);
  EXPECT_NE(html.find("&lt;b&gt;title&lt;/b&gt; &amp; co"), std::string::npos);
  EXPECT_NE(html.find("&lt;script&gt;alert(1)&lt;/script&gt;"), std::string::npos);
  EXPECT_NE(html.find("arrange &amp; &lt;fruit&gt;"), std::string::npos);
  EXPECT_EQ(html.find("<fruit>"), std::string::npos);
  EXPECT_NE(html.find("gpt &quot;4o&quot;, big"), std::string::npos);
  // Self-contained: nothing is fetched (the SVG namespace is a name, not a request).
  for (const char* needle : {"src=", "<link", "@import", "url(", "https://"})
    EXPECT_EQ(html.find(needle), std::string::npos) << needle;
  fs::remove_all(dir);
}

TEST(Report, NoRecordsGiveEmptyTablesNotAFault) {
  const auto dir = fresh("empty");
  std::vector<TrialRecord> records(2);
  records[1].state = TrialRecord::State::running;
  EXPECT_TRUE(summarize(records).empty());
  write_report(dir, "", records);
  EXPECT_EQ(parse_csv(slurp(dir / "summary.csv")).size(), 1u);
  const json j = json::parse(slurp(dir / "summary.json"));
  EXPECT_TRUE(j["cells"].empty());
  EXPECT_EQ(j["notes"], json::array({"2 trials not finished"}));
  EXPECT_NE(slurp(dir / "report.html").find("2 trials not finished"), std::string::npos);
  fs::remove_all(dir);
}

// Reads what a script found in the loaded page: JSON with <, > and & as \u escapes, so the DOM
// dump leaves it as it is.
const char* const kProbe = R"(<script>
const r = {};
r.tables1 = [...document.querySelectorAll('table.table1')].map(t => ({policy: t.dataset.policy,
  rows: t.tBodies[0].rows.length}));
r.tables2 = [...document.querySelectorAll('table.table2')].map(t => ({task: t.dataset.task,
  rows: t.tBodies[0].rows.length}));
r.best = [...document.querySelectorAll('table.table1 tr')].filter(tr => tr.cells.length == 5 &&
  tr.cells[1].tagName == 'TD').map(tr => ({policy: tr.closest('table').dataset.policy,
  task: tr.dataset.task, condition: tr.dataset.condition,
  weight: getComputedStyle(tr.cells[1]).fontWeight, strong: !!tr.cells[1].querySelector('strong')}));
r.plots = [...document.querySelectorAll('svg.plot')].map(s => ({kind: s.dataset.plot,
  title: s.querySelector('title').textContent, width: s.getBoundingClientRect().width,
  bars: [...s.querySelectorAll('rect.bar')].map(b => ({series: b.dataset.series,
    value: +b.dataset.value, height: b.getBBox().height})),
  dots: [...s.querySelectorAll('circle.dot')].map(c => +c.dataset.value)}));
r.links = [...document.querySelectorAll('a.viewer')].map(a => a.href);
r.scripts = document.scripts.length;
r.resources = performance.getEntriesByType('resource').map(e => e.name);
const pre = document.createElement('pre');
pre.id = 'probe';
pre.textContent = JSON.stringify(r).replace(/[<>&\u00a0]/g,
  c => '\\u' + c.charCodeAt(0).toString(16).padStart(4, '0'));
document.body.appendChild(pre);
</script>)";

TEST(Report, HtmlInHeadlessChromiumHasTheTablesThePlotsAndLinksToEveryViewer) {
  ASSERT_EQ(std::system("command -v chromium > /dev/null"), 0) << "chromium is missing (make deps)";
  const auto dir = fresh("chromium");
  const auto records = campaign(dir);
  write_report(dir, "bottle campaign", records);
  // The probe is the report plus one script, beside it so relative links resolve the same.
  std::string page = slurp(dir / "report.html");
  const auto body_end = page.rfind("</body>");
  ASSERT_NE(body_end, std::string::npos);
  page.insert(body_end, kProbe);
  std::ofstream(dir / "probe.html") << page;
  const std::string cmd =
      // A bounded wait: an injected alert() would block the page for ever.
      "timeout -k 5 120 chromium --headless --no-sandbox --disable-gpu --disable-quic "
      "--no-first-run "
      "--disable-background-networking --disable-component-update --disable-sync "
      "--user-data-dir=" +
      (dir / "chrome-profile").string() + " --virtual-time-budget=5000 --dump-dom 'file://" +
      (dir / "probe.html").string() + "' > '" + (dir / "dom.html").string() + "' 2>/dev/null";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  const std::string dom = slurp(dir / "dom.html");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(dom, m, std::regex("<pre id=\"probe\">([^<]*)</pre>")))
      << dom.substr(0, 3000);
  const json r = json::parse(m[1].str());

  // The hostile names stayed text: the only script is the probe.
  EXPECT_EQ(r["scripts"], 1);
  EXPECT_TRUE(r["resources"].empty()) << r["resources"].dump();
  // Table 1: a table per policy, a row per task x condition.
  ASSERT_EQ(r["tables1"].size(), 2u);
  EXPECT_EQ(r["tables1"][0]["policy"], "scripted");
  EXPECT_EQ(r["tables1"][1]["policy"], kHostile);
  for (const auto& t : r["tables1"]) EXPECT_EQ(t["rows"], 4);
  // Bold exactly where the rule says, as the browser renders it.
  std::set<CellKey> bold;
  for (const auto& row : r["best"]) {
    const bool strong = row["strong"].get<bool>();
    EXPECT_EQ(strong, std::stoi(row["weight"].get<std::string>()) >= 600) << row.dump();
    if (strong)
      bold.insert({row["task"].get<std::string>(), row["condition"].get<std::string>(),
                   row["policy"].get<std::string>()});
  }
  EXPECT_EQ(bold, (std::set<CellKey>{{kBottle, "robot_video_action", "scripted"},
                                     {kBottle, "robot_video", kHostile},
                                     {kFruit, "goal_image", "scripted"},
                                     {kFruit, "goal_image", kHostile}}));
  // Table 2: a table per task, a row per policy x condition.
  ASSERT_EQ(r["tables2"].size(), 2u);
  EXPECT_EQ(r["tables2"][0]["task"], kBottle);
  EXPECT_EQ(r["tables2"][0]["rows"], 6);
  EXPECT_EQ(r["tables2"][1]["task"], kFruit);
  EXPECT_EQ(r["tables2"][1]["rows"], 2);

  // Plots: success bars per task (heights proportional to the rates), the two distributions
  // (one dot per finished trial), tokens per decision per policy.
  const auto expected = expected_cells(records);
  int finished = 0;
  for (const auto& rec : records) finished += rec.metrics.has_value();
  std::map<std::string, int> kinds;
  for (const auto& p : r["plots"]) {
    ++kinds[p["kind"].get<std::string>()];
    EXPECT_GT(p["width"].get<double>(), 100.0) << p["title"];
  }
  EXPECT_EQ(kinds["bars"], 3);
  EXPECT_EQ(kinds["strip"], 2);
  const json* bottle = nullptr;
  const json* tokens = nullptr;
  for (const auto& p : r["plots"]) {
    if (p["title"] == "Success rate: " + kBottle) bottle = &p;
    if (p["title"] == "Tokens per decision") tokens = &p;
    if (p["kind"] == "strip") {
      EXPECT_EQ(p["dots"].size(), static_cast<size_t>(finished));
    }
  }
  ASSERT_NE(bottle, nullptr);
  ASSERT_EQ((*bottle)["bars"].size(), 6u);
  double unit = 0.0;  // pixels per unit of success rate, from the full 3/3 bar
  for (size_t i = 0; i < 6; ++i) {
    const auto& e = expected.at(kPlanOrder[i]);
    const auto& bar = (*bottle)["bars"][i];
    EXPECT_EQ(bar["series"], std::get<2>(kPlanOrder[i]));
    EXPECT_NEAR(bar["value"].get<double>(), double(e.successes) / e.trials, 1e-5);
    if (e.successes == e.trials) unit = bar["height"].get<double>();
  }
  ASSERT_GT(unit, 10.0);
  for (size_t i = 0; i < 6; ++i) {
    const auto& e = expected.at(kPlanOrder[i]);
    EXPECT_NEAR((*bottle)["bars"][i]["height"].get<double>(), unit * e.successes / e.trials, 0.5);
  }
  ASSERT_NE(tokens, nullptr);
  ASSERT_EQ((*tokens)["bars"].size(), 2u);
  long long hostile_tokens = 0, hostile_decisions = 0;
  for (const auto& rec : records)
    if (rec.metrics && rec.trial.policy == kHostile) {
      hostile_tokens += rec.metrics->input_tokens + rec.metrics->output_tokens;
      hostile_decisions += rec.metrics->decisions;
    }
  EXPECT_EQ((*tokens)["bars"][0]["value"], 0.0);
  EXPECT_NEAR((*tokens)["bars"][1]["value"].get<double>(),
              double(hostile_tokens) / hostile_decisions, 0.01);

  // A link per finished trial, each to a viewer that exists beside the report.
  ASSERT_EQ(r["links"].size(), static_cast<size_t>(finished));
  const std::string base = "file://" + dir.string() + "/";
  std::set<std::string> linked;
  for (const auto& link : r["links"]) {
    std::string url = link.get<std::string>();
    url = url.substr(0, url.find_first_of("#?"));  // a fragment or query is not the file
    ASSERT_EQ(url.rfind(base, 0), 0u) << url;
    std::string rel;
    for (size_t i = base.size(); i < url.size(); ++i)
      if (url[i] == '%' && i + 2 < url.size()) {
        rel += static_cast<char>(std::stoi(url.substr(i + 1, 2), nullptr, 16));
        i += 2;
      } else {
        rel += url[i];
      }
    EXPECT_TRUE(fs::is_regular_file(dir / rel)) << rel;
    linked.insert(rel);
  }
  EXPECT_TRUE(linked.count("runs/trial #0 x/viewer.html"));
  for (const auto& rec : records)
    if (rec.metrics) {
      EXPECT_TRUE(linked.count(rec.run_dir + "/viewer.html")) << rec.run_dir;
    }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace gptpolicy::eval
