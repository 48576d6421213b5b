// Campaign reports (issue 15) from the ledger's records: summary.csv, summary.json, report.md
// and a self-contained report.html (the paper's Table 1 and Table 2 layouts, inline SVG plots,
// a link to every trial's viewer).
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "gptpolicy/eval/trial_record.hpp"

namespace gptpolicy::eval {

//! One task x condition x policy cell over its finished trials (failures included in the means).
struct ReportCell {
  std::string task, condition, policy, model;
  int trials = 0, successes = 0;
  double mean_decisions = 0.0, mean_sim_time_s = 0.0, mean_wall_time_s = 0.0;
  std::optional<double> mean_progress;
  long long input_tokens = 0, output_tokens = 0;
  std::optional<double> cost_usd;
  nlohmann::json to_json() const;
};

//! Cells in plan order (task, condition, policy) from the finished records.
std::vector<ReportCell> summarize(const std::vector<TrialRecord>& records);

//! Writes the four files into `out` (the campaign directory); `title` is the plan's name.
//! Viewer links are relative to `out` (TrialRecord::run_dir + "/viewer.html").
void write_report(const std::filesystem::path& out, const std::string& title,
                  const std::vector<TrialRecord>& records);

}  // namespace gptpolicy::eval
