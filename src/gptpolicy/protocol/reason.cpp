#include "gptpolicy/protocol/reason.hpp"

#include <array>
#include <utility>

namespace gptpolicy::protocol {
namespace {

struct ReasonInfo {
  Reason reason;
  std::string_view name;
  std::string_view description;
};

constexpr std::array kReasons = {
    ReasonInfo{Reason::too_large, "too_large", "reply longer than the configured size limit"},
    ReasonInfo{Reason::too_deep, "too_deep", "JSON nested deeper than the configured limit"},
    ReasonInfo{Reason::malformed_json, "malformed_json", "reply (or its arguments) is not JSON"},
    ReasonInfo{Reason::multiple_objects, "multiple_objects",
               "more than one JSON object or fenced block in one reply"},
    ReasonInfo{Reason::text_outside_object, "text_outside_object",
               "text before or after the single JSON object"},
    ReasonInfo{Reason::unknown_tool, "unknown_tool", "tool name not in the catalog"},
    ReasonInfo{Reason::missing_field, "missing_field", "a required field is absent"},
    ReasonInfo{Reason::unexpected_field, "unexpected_field", "a field the tool does not define"},
    ReasonInfo{Reason::wrong_type, "wrong_type", "a field has the wrong JSON type"},
    ReasonInfo{Reason::non_finite, "non_finite", "NaN, Infinity or an overflowing number"},
    ReasonInfo{Reason::zero_quaternion, "zero_quaternion", "quaternion with zero norm"},
    ReasonInfo{Reason::wrong_length, "wrong_length", "array of the wrong length"},
    ReasonInfo{Reason::out_of_range, "out_of_range", "number or choice outside its allowed range"},
    ReasonInfo{Reason::empty_note, "empty_note", "note, summary or reason empty or blank"},
    ReasonInfo{Reason::empty_motion, "empty_motion", "every arm null: nothing would happen"},
    ReasonInfo{Reason::unknown_arm, "unknown_arm", "arm key other than the embodiment's arms"},
    ReasonInfo{Reason::conflicting_fields, "conflicting_fields",
               "pose given as both pose_xyzquat and pose_xyzrpy"},
    ReasonInfo{Reason::motion_not_executed, "motion_not_executed",
               "planning refused the motion (IK residual, joint limit); nothing moved"},
    ReasonInfo{Reason::provider_error, "provider_error",
               "the reply had several tool calls, none, or an unusable shape"},
    ReasonInfo{Reason::completion_rejected, "completion_rejected",
               "the completion review found the task not done; the episode goes on"},
    ReasonInfo{Reason::human_in_workspace, "human_in_workspace",
               "a person's hand is in the shared workspace; nothing moved, wait until it left"},
    ReasonInfo{Reason::no_such_observation, "no_such_observation",
               "locate_point named a step or camera with no recorded image"},
    ReasonInfo{Reason::one_arm_per_call, "one_arm_per_call",
               "the embodiment moves one arm per call and the request named both; nothing moved"},
};

constexpr bool in_declaration_order() {
  for (size_t i = 0; i < kReasons.size(); ++i)
    if (static_cast<size_t>(kReasons[i].reason) != i) return false;
  return true;
}
static_assert(kReasons.size() == static_cast<size_t>(Reason::one_arm_per_call) + 1 &&
                  in_declaration_order(),
              "one entry per Reason enumerator, in declaration order");

// A value cast from an unknown integer gets a name of its own, never a real code's.
constexpr ReasonInfo kInvalid{static_cast<Reason>(-1), "invalid_reason",
                              "not a reason code (a bug in the code that produced it)"};

const ReasonInfo& info(Reason r) {
  for (const auto& i : kReasons)
    if (i.reason == r) return i;
  return kInvalid;
}

}  // namespace

std::string_view to_string(Reason r) { return info(r).name; }
std::string_view describe(Reason r) { return info(r).description; }

std::optional<Reason> reason_from_string(std::string_view name) {
  for (const auto& i : kReasons)
    if (i.name == name) return i.reason;
  return std::nullopt;
}

const std::vector<Reason>& all_reasons() {
  static const std::vector<Reason> all = [] {
    std::vector<Reason> v;
    for (const auto& i : kReasons) v.push_back(i.reason);
    return v;
  }();
  return all;
}

nlohmann::json to_json(const Rejection& r) {
  nlohmann::json j = {{"reason", to_string(r.reason)}, {"message", r.message}};
  if (!r.field.empty()) j["field"] = r.field;
  return j;
}

}  // namespace gptpolicy::protocol
