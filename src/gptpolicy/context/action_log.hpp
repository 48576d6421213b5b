// Recorded robot actions beside a demonstration video (JSONL or CSV, schema in
// docs/demonstrations.md): per timestamp and arm, measured and target joints, measured and
// target TCP pose (xyz + xyzw), gripper command and measured opening. Untrusted input: gaps,
// reversed or duplicate timestamps and bad values are errors naming the file and line.
#pragma once

#include <cstddef>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "gptpolicy/context/demonstration.hpp"

namespace gptpolicy::context {

struct ActionLogRow {
  double t_s = 0.0;  //!< recording time, strictly increasing
  long control_sample_index = 0;
  std::map<std::string, ArmRecord> arms;  //!< "left", "right"; missing channels stay null
};

struct ActionLog {
  std::filesystem::path file;
  std::vector<ActionLogRow> rows;
  std::vector<std::string> warnings;  //!< tolerated oddities (channel drop-outs)
};

//! Largest action log read (bytes) and the longest time between consecutive rows: a longer gap
//! is an error (the log lost data; about one sample per second could not be kept).
inline constexpr std::size_t kMaxActionLogBytes = 128u << 20;
inline constexpr double kMaxActionLogGapS = 1.0;

//! .jsonl or .csv by extension. Throws DemoError (field "line N: <column>").
ActionLog load_action_log(const std::filesystem::path& file);
//! The same with another size limit (bytes).
ActionLog load_action_log(const std::filesystem::path& file, std::size_t max_bytes);
//! The same from text already read (file only names errors).
ActionLog parse_action_log_jsonl(const std::string& text, const std::filesystem::path& file);
ActionLog parse_action_log_csv(const std::string& text, const std::filesystem::path& file);
//! Writes JSONL atomically (temporary file renamed).
void save_action_log(const ActionLog& log, const std::filesystem::path& file);

//! Times of gripper-command changes and of motion stops (targets at rest after moving): the
//! events around which keyframe candidates are added (paper: 0.3 s either side).
std::vector<double> action_event_times(const ActionLog& log);

//! How keyframes are matched to the log (paper, "State-Action Alignment and Sampling").
struct AlignmentOptions {
  double tolerance_s = 0.1;              //!< nearest state within this, else the state stays null
  double sample_period_s = 1.0;          //!< about one action sample per second in a segment
  double log_time_at_video_start = 0.0;  //!< recording time of video t = 0
  double video_fps = 0.0;  //!< frame rate for video_frame_index and capture offsets (0: unknown)
};

//! Gives each keyframe its nearest measured state and the action segment to the next keyframe
//! (endpoints, about 1 Hz, both sides of every gripper-command change, channel drop-outs).
void align_actions(Demonstration& demo, const ActionLog& log, const AlignmentOptions& options = {});

//! Resamples every segment's kept samples to one per sample_period_s (when coarser than its own)
//! by the same rule: endpoints, grid, both sides of gripper changes and drop-outs stay. Returns
//! the samples dropped.
int thin_action_samples(Demonstration& demo, double sample_period_s);
//! Estimated input tokens of all segments' encoded sample rows (bytes / 4).
int estimate_action_row_tokens(const Demonstration& demo);
//! Doubles the sample period (thin_action_samples) until the rows fit token_budget or the
//! period reaches 64 s; returns the period the segments have (0 when none has actions).
double fit_action_samples(Demonstration& demo, int token_budget);

}  // namespace gptpolicy::context
