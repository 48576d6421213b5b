// A prepared demonstration (demo.json, schema version 1, with its selected images beside it):
// the keyframes a model sees as a human or robot reference, with, for Video + Action, the
// measured state at each keyframe and the recorded action segment to the next one (paper,
// "Demonstration Data Details"; fields in docs/demonstrations.md).
#pragma once

#include <array>
#include <cstddef>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace gptpolicy::context {

//! Paper: a reference holds 1 to 24 keyframes and at most 48 distinct images.
inline constexpr int kMaxKeyframes = 24;
inline constexpr int kMaxDemoImages = 48;

//! How a robot demonstration is shown: images and annotations only, or with state and actions.
enum class DemoMode { video, video_action };
const char* to_string(DemoMode m);  //!< "video", "video+action"
//! "video" or "video+action"; throws std::invalid_argument.
DemoMode demo_mode_from_string(const std::string& text);

//! One arm at one instant; every field may be missing (null), never zero-filled.
struct ArmRecord {
  std::optional<std::vector<double>> joint_measured_rad, joint_target_rad;
  std::optional<std::array<double, 7>> eef_measured_xyz_xyzw, eef_target_xyz_xyzw;
  std::optional<double> gripper_command, gripper_measured;  //!< normalized, 1 open
  //! Capture-time offsets: command / state time minus the top image's capture time.
  std::optional<double> command_from_top_capture_s, state_from_top_capture_s;
};

//! One recorded control sample of a segment (F3b row).
struct ActionSample {
  long control_sample_index = 0;
  std::optional<long> video_frame_index;
  double t_s = 0.0;                       //!< demonstration video time
  std::optional<double> recording_t_s;    //!< time in the action log
  std::map<std::string, ArmRecord> arms;  //!< "left", "right"
};

//! The action interval from a keyframe to the next (F3b `action`).
struct ActionSegment {
  std::string kind = "recorded_bimanual_segment";
  int next_keyframe = 0;  //!< index of the keyframe the segment leads to
  double sample_period_s = 1.0;
  std::vector<ActionSample> samples;  //!< after context sampling
  int samples_before_sampling = 0;    //!< recorded samples in the interval (paper Table)
};

//! Measured state at a keyframe (F3a `state`).
struct KeyframeState {
  std::optional<double> recording_t_s;
  std::map<std::string, ArmRecord> arms;  //!< measured fields only are shown
};

struct Keyframe {
  double t_s = 0.0;  //!< relative to the demonstration video start
  std::string stage, subtask, observation, result;
  std::map<std::string, std::string> roles;  //!< "left", "right" -> role text
  //! camera ("top", "left_wrist", ...) -> image file relative to the demo directory
  std::map<std::string, std::string> images;
  std::map<std::string, double> image_times_s;  //!< camera -> capture time of its image
  std::optional<KeyframeState> state;           //!< Video + Action only
  nlohmann::json alignment;                     //!< how state was matched (null when none)
  std::optional<ActionSegment> action;          //!< segment to the next keyframe
};

struct Demonstration {
  int schema_version = 1;
  std::string title;
  std::string source;  //!< "human" or "robot"
  std::string demonstrator, coverage, summary, outcome;
  std::string coordinate_frame;      //!< base frames, TCP reference, quaternion order (header text)
  std::string source_robot;          //!< embodiment of a robot demonstration ("yam", ...)
  std::vector<std::string> cameras;  //!< views in order, top first
  std::vector<Keyframe> keyframes;
  std::filesystem::path dir;  //!< where images are resolved (set by load)

  bool has_actions() const;  //!< any keyframe carries state or an action segment
};

//! A demonstration that cannot be used: names the file and the field ("keyframes[3].t_s").
class DemoError : public std::runtime_error {
 public:
  DemoError(const std::filesystem::path& file, const std::string& field, const std::string& why)
      : std::runtime_error(file.string() + ": " + field + ": " + why), field_(field) {}
  const std::string& field() const { return field_; }

 private:
  std::string field_;
};

//! Largest demo.json read (bytes); a larger file is refused before it is parsed.
inline constexpr std::size_t kMaxDemoJsonBytes = 16u << 20;
//! Most joints an arm record may carry.
inline constexpr std::size_t kMaxArmJoints = 16;

//! One arm record from JSON (keys as in to_json; a missing key or null stays missing). Throws
//! DemoError naming field.key for a wrong type, a non-finite value or a wrong arity.
ArmRecord parse_arm_record(const nlohmann::json& j, const std::filesystem::path& file,
                           const std::string& field);
nlohmann::json to_json(const ArmRecord& arm);
//! Writes text to path through a temporary file beside it renamed over it; throws
//! std::runtime_error naming path when it cannot.
void write_file_atomic(const std::filesystem::path& path, const std::string& text);

//! Parses and validates demo.json text (untrusted: every shape handled); file names errors.
Demonstration parse_demonstration(const std::string& text, const std::filesystem::path& file);
//! Loads DIR/demo.json (or the file itself) and checks that every image exists and decodes.
Demonstration load_demonstration(const std::filesystem::path& dir_or_file);
nlohmann::json to_json(const Demonstration& demo);
//! Writes DIR/demo.json atomically (a temporary file renamed): never a partial demo.json.
void save_demonstration(const Demonstration& demo, const std::filesystem::path& dir);

}  // namespace gptpolicy::context
