// Why a model reply was refused: a machine-readable code and a message a model can act on.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace gptpolicy::protocol {

enum class Reason {
  too_large,            //!< reply longer than the configured limit (default 1 MiB)
  too_deep,             //!< JSON nested deeper than the configured limit (default 64)
  malformed_json,       //!< not parseable as JSON (or empty)
  multiple_objects,     //!< more than one JSON object or fenced block
  text_outside_object,  //!< prose or other text around the one JSON object
  unknown_tool,         //!< name is not in the tool catalog
  missing_field,        //!< a required field is absent
  unexpected_field,     //!< a field the tool does not define
  wrong_type,           //!< a field has the wrong JSON type
  non_finite,           //!< NaN, Infinity or a number too large for a double
  zero_quaternion,      //!< quaternion with (near) zero norm
  wrong_length,         //!< an array of the wrong length
  out_of_range,         //!< a number or choice outside its allowed range
  empty_note,           //!< note, summary or reason empty or only whitespace
  empty_motion,         //!< every arm null: the request would do nothing
  unknown_arm,          //!< an arm key other than the embodiment's arms
  conflicting_fields,   //!< a pose given both as pose_xyzquat and pose_xyzrpy
  motion_not_executed,  //!< valid request, but planning refused it (IK, limits); nothing moved
  provider_error,       //!< the provider gave no usable reply (several calls, none, bad shape)
  completion_rejected,  //!< a separate completion review did not confirm done
  human_in_workspace,   //!< a person's hand is in the shared workspace: nothing moved
  no_such_observation,  //!< locate_point named a step or camera that has no recorded image
  one_arm_per_call,     //!< a one-arm-per-call embodiment (Kino) got a request for both arms
};

//! The wire name of a reason ("too_large", ...); "invalid_reason" for a value outside the enum.
std::string_view to_string(Reason r);
//! The reason with that wire name, or nullopt for any other text.
std::optional<Reason> reason_from_string(std::string_view name);
//! One line describing when the reason is used.
std::string_view describe(Reason r);
//! Every reason, in declaration order.
const std::vector<Reason>& all_reasons();

//! A refused reply. field is a JSON path such as "arguments.target.left.pose_xyzquat".
struct Rejection {
  Reason reason;
  std::string message;
  std::string field;
};

//! {"reason": code, "message": text, "field": path (when known)}.
nlohmann::json to_json(const Rejection& r);

}  // namespace gptpolicy::protocol
