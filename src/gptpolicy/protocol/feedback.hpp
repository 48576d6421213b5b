// Tool feedback returned to the model as the next previous_result (paper F7).
#pragma once

#include <optional>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "gptpolicy/protocol/reason.hpp"

namespace gptpolicy::protocol {

//! executed: the robot was commanded; rejected: nothing was sent; answered: a query's answer.
enum class ResultStatus { executed, rejected, answered };

std::string_view to_string(ResultStatus s);

struct ToolResult {
  std::string tool;  //!< empty when the reply named no valid tool
  ResultStatus status = ResultStatus::answered;
  std::optional<Rejection> rejection;          //!< set when status is rejected
  nlohmann::json result = nullptr;             //!< tool-specific answer or plan summary
  nlohmann::json execution_feedback = nullptr; //!< requested vs measured, settling, per arm
  nlohmann::json trace = nullptr;              //!< logged but never shown to the model
};

//! A result for a reply that failed normalization or validation.
ToolResult rejected(std::string tool, Rejection why);

//! {"tool", "status", "reason"?, "message"?, "field"?, "result"?, "execution_feedback"?},
//! floats rounded to 1e-6; trace is left out.
nlohmann::json build_feedback(const ToolResult& r);

}  // namespace gptpolicy::protocol
