#include "gptpolicy/protocol/rounding.hpp"

#include <limits>

#include <gtest/gtest.h>

namespace gptpolicy::protocol {
namespace {

TEST(Rounding, RoundsToMicroUnitsAndPrintsShortDecimals) {
  EXPECT_DOUBLE_EQ(round_to(0.12345649), 0.123456);
  EXPECT_DOUBLE_EQ(round_to(0.1234565), 0.123457);
  EXPECT_DOUBLE_EQ(round_to(-1.0000004), -1.0);
  EXPECT_EQ(nlohmann::json(round_to(0.1234564999)).dump(), "0.123456");
  const double neg_zero = round_to(-1e-9);
  EXPECT_FALSE(std::signbit(neg_zero));
}

TEST(Rounding, WalksNestedJsonAndLeavesIntegersAndStrings) {
  nlohmann::json j = {{"a", {1.23456789, 2}}, {"b", {{"c", 0.0000004}}}, {"s", "0.1234567"},
                      {"n", std::numeric_limits<double>::infinity()}};
  round_floats(j);
  EXPECT_EQ(j.dump(), R"({"a":[1.234568,2],"b":{"c":0.0},"n":null,"s":"0.1234567"})");
}

}  // namespace
}  // namespace gptpolicy::protocol
