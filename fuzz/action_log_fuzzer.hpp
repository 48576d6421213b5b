// One harness for the action-log parsers: a log or a DemoError naming a line, never a crash or
// another exception; a parsed log saves as JSONL that parses to the same rows, and its events
// and alignment to a fixed demonstration are computed without fault.
#pragma once

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>

#include "gptpolicy/context/action_log.hpp"

inline int fuzz_action_log(const uint8_t* data, size_t size,
                           gptpolicy::context::ActionLog (*parse)(const std::string&,
                                                                  const std::filesystem::path&)) {
  using namespace gptpolicy::context;
  const std::string text(reinterpret_cast<const char*>(data), size);
  ActionLog log;
  try {
    log = parse(text, "log");
  } catch (const DemoError& e) {
    if (e.field().empty()) __builtin_trap();
    return 0;
  }
  if (log.rows.empty()) __builtin_trap();
  for (std::size_t i = 1; i < log.rows.size(); ++i)
    if (!(log.rows[i].t_s > log.rows[i - 1].t_s) ||
        log.rows[i].t_s - log.rows[i - 1].t_s > kMaxActionLogGapS)
      __builtin_trap();
  (void)action_event_times(log);
  Demonstration demo;
  demo.source = "robot";
  demo.cameras = {"top"};
  for (const double t : {log.rows.front().t_s, log.rows.back().t_s + 0.5}) {
    Keyframe k;
    k.t_s = t;
    k.images["top"] = "a.png";
    demo.keyframes.push_back(k);
  }
  AlignmentOptions options;
  options.video_fps = 30;
  align_actions(demo, log, options);
  if (demo.keyframes[0].action && demo.keyframes[0].action->samples_before_sampling <
                                      static_cast<int>(demo.keyframes[0].action->samples.size()))
    __builtin_trap();
  // The JSONL form of the parsed log reads back to the same rows.
  std::string jsonl;
  for (const auto& row : log.rows) {
    nlohmann::json j = {{"t_s", row.t_s}, {"control_sample_index", row.control_sample_index}};
    for (const auto& [name, arm] : row.arms) {
      auto a = to_json(arm);
      a.erase("command_from_top_capture_s");
      a.erase("state_from_top_capture_s");
      j[name] = a;
    }
    jsonl += j.dump() + "\n";
  }
  const ActionLog back = parse_action_log_jsonl(jsonl, "again.jsonl");
  if (back.rows.size() != log.rows.size()) __builtin_trap();
  for (std::size_t i = 0; i < log.rows.size(); ++i)
    if (back.rows[i].t_s != log.rows[i].t_s) __builtin_trap();
  return 0;
}
