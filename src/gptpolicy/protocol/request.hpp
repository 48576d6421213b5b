// Typed tool requests and the normalization of a model reply into one of them.
#pragma once

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "gptpolicy/expected.hpp"
#include "gptpolicy/geometry/pose.hpp"
#include "gptpolicy/protocol/catalog.hpp"
#include "gptpolicy/protocol/reason.hpp"
#include "gptpolicy/protocol/reply.hpp"

namespace gptpolicy::protocol {

//! One optional target per arm slot (arm_names order); nullopt holds that arm.
using ArmTargets = std::vector<std::optional<geometry::Pose>>;

struct MoveTo {
  ArmTargets target;
  std::string note;
};
struct MoveEefChunk {
  std::vector<ArmTargets> poses;
  std::string note;
};
struct CheckPath {
  std::vector<ArmTargets> poses;
  std::string note;
};
struct SetGripper {
  std::vector<std::optional<double>> openings;  //!< per arm slot, normalized [0, 1]
  std::string note;
};
struct LocatePoint {
  std::string camera;
  Eigen::Vector2d pixel_xy;
  std::optional<int> reference_step;                  //!< default: this step
  std::optional<std::string> reference_camera;        //!< default: camera
  std::optional<Eigen::Vector2d> reference_pixel_xy;  //!< set iff either of the two is
  std::string note;
};
//! Hold the arms for a while, then observe again (the optional `wait` tool).
struct Wait {
  double seconds = 0.0;  //!< [0.5, 10], from the schema
  std::string note;
};
//! A mobile body's tools (issue 14): move_base (relative to the base's pose now), turn_head and
//! move_waist (absolute angles); limits are the profile's, checked by the executor.
struct MoveBody {
  enum class Part { base, head, waist };
  Part part = Part::base;
  double forward_m = 0.0, left_m = 0.0, turn_rad = 0.0;  //!< move_base
  double pan_rad = 0.0, tilt_rad = 0.0;                  //!< turn_head
  double pitch_rad = 0.0;                                //!< move_waist
  std::string note;
};
struct Done {
  std::string summary;
  std::string hindsight;
};
struct GiveUp {
  std::string reason;
  std::string hindsight;
};

using Request = std::variant<MoveTo, MoveEefChunk, CheckPath, SetGripper, LocatePoint, Wait,
                             MoveBody, Done, GiveUp>;

//! A normalized, validated tool call: name, arguments as JSON (pose_xyzrpy converted,
//! quaternions normalized) and the typed request.
struct ToolCall {
  std::string name;
  nlohmann::json arguments;
  Request request;

  //! {"name": ..., "arguments": ...}
  nlohmann::json to_json() const;
};

//! A model's text reply {"name", "arguments"} (bare, fenced, or with arguments JSON-encoded).
Expected<ToolCall, Rejection> normalize_reply(std::string_view text, const ToolCatalog& catalog,
                                              const ReplyLimits& limits = {});

//! A native tool call: name plus arguments as an object or a JSON-encoded string.
Expected<ToolCall, Rejection> normalize_call(std::string_view name, const nlohmann::json& arguments,
                                             const ToolCatalog& catalog,
                                             const ReplyLimits& limits = {});

}  // namespace gptpolicy::protocol
