// A robot demonstration recorded in the simulator (`gptpolicy demo record`): a task's scripted
// oracle episode run by the ordinary EpisodeRunner, with per-camera video frames at a fixed rate
// of simulated time, an action log (context::ActionLog) at a fixed control rate and the stage
// annotations taken from the oracle's notes. MP4 encoding and demo.json are the caller's
// (record/ and context/), so this room stays above them in ARCHITECTURE.md's table.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "gptpolicy/agent/episode.hpp"
#include "gptpolicy/agent/episode_setup.hpp"

namespace gptpolicy::agent {

struct DemoRecordingConfig {
  std::string task;
  unsigned seed = 0;
  std::string robot = "yam";
  double video_fps = 10.0;       //!< frames per simulated second, (0, 60]
  double action_rate_hz = 30.0;  //!< action-log rows per simulated second, (0, 500]
  int max_decisions = 200;
  //! Cameras recorded, in the simulator's order whatever the order given; empty: all of them.
  std::vector<std::string> cameras;
  //! Keyframes the heuristic selection aims at and never exceeds; 0: its default (14).
  int keyframes = 0;
  std::filesystem::path out;  //!< must not exist, or be an empty directory
};

//! The simulator's cameras, top first (what --cameras may name).
const std::vector<std::string>& simulator_cameras();

//! One decision of the scripted policy: its tool and note at its simulated time.
struct StageAnnotation {
  double t_s = 0.0;  //!< demonstration video time (0 = the first video frame)
  std::string tool;
  std::string note;
};

struct DemoRecording {
  std::filesystem::path dir;
  DemoRecordingConfig config;
  std::string instruction;
  std::vector<std::string> cameras;   //!< in the simulator's order, top first
  double video_start_s = 0.0;         //!< action-log time of video frame 0
  std::vector<double> frame_times_s;  //!< action-log time of every video frame
  int action_rows = 0;
  std::vector<StageAnnotation> stages;
  EpisodeResult result;
  nlohmann::json status;  //!< the episode's final status (outcome by the simulator's check)
};

//! Checks every value (and that the task has a scripted oracle and out is unused) before
//! anything is written. Throws ConfigError naming the flag.
ValidatedConfig validate_demo_recording(const DemoRecordingConfig& config);

//! Runs the oracle episode and writes DIR/video/.parts/<camera>/NNNNNN.jpg (encode them with
//! record::encode_videos), DIR/actions.jsonl and DIR/stages.json ([{t_s, tool, note}]).
//! Throws std::runtime_error naming the file when one cannot be written.
DemoRecording record_demonstration(ValidatedConfig validated, const DemoRecordingConfig& config);

//! DIR/recording.json: task, seed, robot, fps, cameras, video start in the log's clock, frame
//! times, outcome; videos as reported by the encoder, demo as the preparation's note.
nlohmann::json recording_manifest(const DemoRecording& recording, const nlohmann::json& videos,
                                  const nlohmann::json& demo);

//! Writes a JSON file through a temporary file renamed into place. Throws std::runtime_error.
void write_json_file(const std::filesystem::path& file, const nlohmann::json& value);

}  // namespace gptpolicy::agent
