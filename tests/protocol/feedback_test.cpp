#include "gptpolicy/protocol/feedback.hpp"

#include <gtest/gtest.h>

namespace gptpolicy::protocol {
namespace {

TEST(Feedback, RejectionCarriesReasonMessageAndField) {
  const auto j = build_feedback(
      rejected("move_to", {Reason::zero_quaternion, "quaternion is zero", "arguments.target.left"}));
  EXPECT_EQ(j["tool"], "move_to");
  EXPECT_EQ(j["status"], "rejected");
  EXPECT_EQ(j["reason"], "zero_quaternion");
  EXPECT_EQ(j["message"], "quaternion is zero");
  EXPECT_EQ(j["field"], "arguments.target.left");
}

TEST(Feedback, UnknownToolIsNullAndTraceIsNeverShown) {
  ToolResult r = rejected("", {Reason::malformed_json, "bad", ""});
  r.trace = {{"internal", 1}};
  const auto j = build_feedback(r);
  EXPECT_TRUE(j["tool"].is_null());
  EXPECT_FALSE(j.contains("trace"));
  EXPECT_FALSE(j.contains("field"));
}

TEST(Feedback, ExecutedResultIsRoundedToMicroUnits) {
  ToolResult r;
  r.tool = "move_to";
  r.status = ResultStatus::executed;
  r.result = {{"planned_duration_s", 1.23456789}};
  r.execution_feedback = {{"right", {{"translation_error_m", 0.00012345678}}}};
  const auto j = build_feedback(r);
  EXPECT_EQ(j["status"], "executed");
  EXPECT_FALSE(j.contains("reason"));
  EXPECT_DOUBLE_EQ(j["result"]["planned_duration_s"].get<double>(), 1.234568);
  EXPECT_DOUBLE_EQ(j["execution_feedback"]["right"]["translation_error_m"].get<double>(), 0.000123);
  EXPECT_EQ(to_string(ResultStatus::answered), "answered");
}

}  // namespace
}  // namespace gptpolicy::protocol
