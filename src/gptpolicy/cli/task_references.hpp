// A task's own references for the demonstration conditions (issue 11): the task's scripted
// oracle recorded with `demo record` from the seed its file names (references.<condition>:
// {"seed", "cameras", "keyframes", "fps", "max_decisions"}), prepared in Video and in
// Video + Action from the same keyframes; for human_video (issue 12: {"seed", "keyframes",
// "fps"}) the task's human demonstration rendered and prepared as a human video; cached by content
// (task file, robot profile, reference spec, kTaskReferenceVersion, and the digest of the code and
// assets that make a recording: kReferenceInputsDigest) so that it is made once and reproducibly.
#pragma once

#include <filesystem>
#include <iosfwd>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "gptpolicy/agent/episode_setup.hpp"
#include "gptpolicy/robot/robot_profile.hpp"
#include "gptpolicy/sim/human_demonstrator.hpp"
#include "gptpolicy/sim/task.hpp"

namespace gptpolicy::cli {

//! Changes whenever the recorder, the preparation or the layout of an entry changes what a
//! reference holds; part of every cache key.
inline constexpr const char* kTaskReferenceVersion = "task-reference/1";

//! How a recorded reference is made (one task file entry, untrusted).
struct ReferenceSpec {
  unsigned seed = 1000;
  std::vector<std::string> cameras;  //!< empty: all, top first
  int keyframes = 0;                 //!< 0: the heuristic selector's default
  double fps = 2.0;                  //!< video frames per simulated second
  int max_decisions = 200;
  //! "robot": the scripted oracle recorded (robot_video, robot_video_action); "human": the
  //! task's scripted human demonstration rendered (human_video; one view, no actions).
  std::string source = "robot";
  nlohmann::json to_json() const;
};

//! The demonstration conditions a task reference made in the simulator serves: robot_video and
//! robot_video_action (recorded), human_video (rendered by the human demonstrator).
bool is_recorded_condition(const std::string& condition);

//! references.<condition> of the task; throws agent::ConfigError("--context") when the task does
//! not list the condition, has no entry for it, or the entry is malformed (naming the field).
ReferenceSpec reference_spec(const sim::Task& task, const std::string& condition);

//! The human demonstrator's video encoder: record::encode_video (H.264, checked by ffprobe).
sim::HumanVideoEncoder human_video_encoder();

//! $GPTPOLICY_CACHE_DIR/task_references, else $XDG_CACHE_HOME/gptpolicy/task_references, else
//! ~/.cache/gptpolicy/task_references (empty without HOME).
std::filesystem::path task_reference_cache_dir();

//! The content key of a reference: task file, robot profile, spec and version.
std::string task_reference_key(const sim::Task& task, const robot::RobotProfile& profile,
                               const ReferenceSpec& spec);

//! One cache entry: DIR/recording (videos, actions.jsonl, stages.json, recording.json),
//! DIR/video and DIR/video_action (demo.json with the same images), DIR/reference.json; a human
//! one: DIR/human (human.mp4, human.json, stages.json), DIR/video (demo.json, source human),
//! DIR/reference.json.
struct TaskReference {
  std::filesystem::path dir;
  bool generated = false;  //!< made now (false: found in the cache)
  std::filesystem::path video() const { return dir / "video"; }
  std::filesystem::path video_action() const { return dir / "video_action"; }
  //! The prepared demonstration a condition shows.
  std::filesystem::path for_condition(const std::string& condition) const;
};

//! The cached entry, or a new one recorded and prepared in a temporary directory renamed into
//! place (refresh: made again); a failure or Ctrl+C leaves no entry. Progress goes to progress.
//! Throws agent::ConfigError for a task or robot that cannot make it, std::runtime_error for a
//! recording or preparation that failed.
TaskReference ensure_task_reference(const sim::Task& task, const robot::RobotProfile& profile,
                                    const std::string& robot_option, const ReferenceSpec& spec,
                                    bool refresh, std::ostream& progress);

//! For agent::EpisodeConfig::task_demonstration: the robot option as given to `run`.
agent::TaskDemonstrationSource task_demonstration_source(const std::string& robot_option,
                                                         std::ostream& progress);

}  // namespace gptpolicy::cli
