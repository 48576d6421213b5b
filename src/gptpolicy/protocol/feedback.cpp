#include "gptpolicy/protocol/feedback.hpp"

#include "gptpolicy/protocol/rounding.hpp"

namespace gptpolicy::protocol {

using nlohmann::json;

std::string_view to_string(ResultStatus s) {
  switch (s) {
    case ResultStatus::executed: return "executed";
    case ResultStatus::rejected: return "rejected";
    case ResultStatus::answered: return "answered";
  }
  return "answered";
}

ToolResult rejected(std::string tool, Rejection why) {
  ToolResult r;
  r.tool = std::move(tool);
  r.status = ResultStatus::rejected;
  r.rejection = std::move(why);
  return r;
}

json build_feedback(const ToolResult& r) {
  json j = {{"tool", r.tool.empty() ? json(nullptr) : json(r.tool)}, {"status", to_string(r.status)}};
  if (r.rejection) {
    j["reason"] = to_string(r.rejection->reason);
    j["message"] = r.rejection->message;
    if (!r.rejection->field.empty()) j["field"] = r.rejection->field;
  }
  if (!r.result.is_null()) j["result"] = r.result;
  if (!r.execution_feedback.is_null()) j["execution_feedback"] = r.execution_feedback;
  round_floats(j);
  return j;
}

}  // namespace gptpolicy::protocol
