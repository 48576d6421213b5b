// The row encoding of a recorded action segment (paper card F3b): one column header per
// demonstration, one row per kept sample in that column order, "=" for a joint, pose or gripper
// value equal to the previous row's within the segment (the first row explicit), null for a
// missing value; motion values (joints, poses) rounded to 3 decimals, times and grippers to 6.
#pragma once

#include <nlohmann/json.hpp>
#include <stdexcept>
#include <vector>

#include "gptpolicy/context/demonstration.hpp"

namespace gptpolicy::context {

inline constexpr int kMotionDecimals = 3;  //!< joints and poses
inline constexpr int kValueDecimals = 6;   //!< times, gripper values, capture offsets
//! The text standing for "same as the previous row".
inline constexpr const char* kRepeatMarker = "=";

//! F3b's `action_sample_encoding.columns`: [["control_sample_index"], ["video_frame_index"],
//! ["t_s"], ["recording_t_s"], ["left", "joint_target_rad"], ... ["right",
//! "state_from_top_capture_s"]], always both arms.
nlohmann::ordered_json action_sample_columns();

//! v rounded to decimals places; a whole result is an integer JSON number ("1", not "1.0"), so
//! the text shows no trailing zeros and never "-0".
nlohmann::ordered_json rounded_number(double v, int decimals);
double round_to(double v, int decimals);

//! The segment's samples as rows in column order (the `sample_rows` of F3b).
nlohmann::ordered_json encode_action_rows(const std::vector<ActionSample>& samples);

//! A malformed encoded row: names the row and the column.
class EncodingError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};
//! The inverse of encode_action_rows (samples hold the encoded columns only, rounded); rows
//! are untrusted: a wrong shape throws EncodingError.
std::vector<ActionSample> decode_action_rows(const nlohmann::json& rows);
//! The sample as the encoding keeps it: the encoded columns only, rounded as encoded.
ActionSample encoded_part(const ActionSample& sample);

}  // namespace gptpolicy::context
