#include "gptpolicy/protocol/reason.hpp"

#include <gtest/gtest.h>

#include <set>

namespace gptpolicy::protocol {
namespace {

TEST(Reason, EveryCodeHasAUniqueWireNameAndDescription) {
  std::set<std::string> names;
  for (Reason r : all_reasons()) {
    EXPECT_FALSE(describe(r).empty());
    EXPECT_TRUE(names.insert(std::string(to_string(r))).second) << to_string(r);
  }
  EXPECT_EQ(names.size(), static_cast<size_t>(Reason::one_arm_per_call) + 1);
  for (const char* required :
       {"unknown_tool", "malformed_json", "multiple_objects", "text_outside_object",
        "missing_field", "unexpected_field", "wrong_type", "non_finite", "zero_quaternion",
        "wrong_length", "out_of_range", "empty_note", "empty_motion", "unknown_arm", "too_large"})
    EXPECT_TRUE(names.count(required)) << required;
}

TEST(Reason, EveryCodeRoundTripsThroughItsWireName) {
  for (Reason r : all_reasons()) {
    const auto back = reason_from_string(to_string(r));
    ASSERT_TRUE(back.has_value()) << to_string(r);
    EXPECT_EQ(*back, r) << to_string(r);
  }
  EXPECT_FALSE(reason_from_string("too_larg").has_value());
  EXPECT_FALSE(reason_from_string("").has_value());
  EXPECT_FALSE(reason_from_string("invalid_reason").has_value());
}

TEST(Reason, AValueOutsideTheEnumIsNotReportedAsARealCode) {
  const Reason bogus = static_cast<Reason>(999);
  EXPECT_EQ(to_string(bogus), "invalid_reason");
  EXPECT_NE(describe(bogus), describe(Reason::too_large));
  EXPECT_EQ(to_json({bogus, "m", ""})["reason"], "invalid_reason");
}

TEST(Reason, JsonCarriesCodeMessageAndField) {
  const auto j = to_json({Reason::wrong_type, "bad", "arguments.note"});
  EXPECT_EQ(j["reason"], "wrong_type");
  EXPECT_EQ(j["message"], "bad");
  EXPECT_EQ(j["field"], "arguments.note");
  EXPECT_FALSE(to_json({Reason::too_large, "x", ""}).contains("field"));
}

}  // namespace
}  // namespace gptpolicy::protocol
