#include "gptpolicy/providers/retry.hpp"

#include <gtest/gtest.h>

namespace gptpolicy::providers {
namespace {

TEST(Retry, StatusesTheSdksRetry) {
  for (long s : {408, 409, 429, 500, 502, 503, 529}) EXPECT_TRUE(should_retry(s, {}, "")) << s;
  for (long s : {400, 401, 403, 404, 422}) EXPECT_FALSE(should_retry(s, {}, "")) << s;
  EXPECT_FALSE(should_retry(429, {}, R"({"error": {"code": "insufficient_quota"}})"));
  EXPECT_TRUE(should_retry(429, {}, R"({"type": "error", "error": {"type": "overloaded_error"}})"));
  EXPECT_FALSE(should_retry(503, {{"x-should-retry", "false"}}, ""));
  EXPECT_TRUE(should_retry(400, {{"x-should-retry", "true"}}, ""));
}

TEST(Retry, ServerDelayFromRetryAfterMsSecondsOrDate) {
  EXPECT_DOUBLE_EQ(*server_delay_s({{"retry-after-ms", "250"}}), 0.25);
  EXPECT_DOUBLE_EQ(*server_delay_s({{"retry-after", "3"}}), 3.0);
  EXPECT_DOUBLE_EQ(*server_delay_s({{"retry-after-ms", "100"}, {"retry-after", "9"}}), 0.1);
  EXPECT_FALSE(
      server_delay_s({{"retry-after", "120"}}).has_value());  // beyond 60 s: back off instead
  EXPECT_FALSE(server_delay_s({}).has_value());
  const auto date = server_delay_s({{"retry-after", "Wed, 21 Oct 2015 07:28:00 GMT"}});
  EXPECT_FALSE(date.has_value());  // in the past
}

TEST(Retry, BackoffDoublesFromHalfASecondCappedAtEightWithJitter) {
  RetryPolicy p;
  std::mt19937 rng(1);
  for (int attempt = 0; attempt < 8; ++attempt) {
    const double expect = std::min(0.5 * (1 << attempt), 8.0);
    for (int k = 0; k < 50; ++k) {
      const double d = retry_delay_s(p, attempt, std::nullopt, rng);
      ASSERT_GT(d, 0.75 * expect - 1e-12);
      ASSERT_LE(d, expect);
    }
  }
  EXPECT_DOUBLE_EQ(retry_delay_s(p, 5, 0.02, rng), 0.02);
}

}  // namespace
}  // namespace gptpolicy::providers
