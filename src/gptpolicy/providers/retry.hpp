// Retry rules of the official OpenAI and Anthropic SDKs: which failures to retry and how long to
// wait (retry-after-ms, retry-after, else exponential backoff from 0.5 s capped at 8 s, jitter).
#pragma once

#include <map>
#include <optional>
#include <random>
#include <string>

namespace gptpolicy::providers {

struct RetryPolicy {
  int max_retries = 2;              //!< per decision, after the first attempt
  double total_deadline_s = 300.0;  //!< no retry starts after this much time on one decision
  double initial_delay_s = 0.5;
  double max_delay_s = 8.0;
};

//! Whether an HTTP answer is worth retrying: 408, 409, 429, >= 500 (529 included), an
//! Anthropic overloaded_error body, unless x-should-retry says otherwise; never an
//! insufficient_quota 429.
bool should_retry(long status, const std::map<std::string, std::string>& headers,
                  const std::string& body);

//! The server's requested delay (retry-after-ms, retry-after seconds or HTTP date), when it is
//! within (0, 60] s.
std::optional<double> server_delay_s(const std::map<std::string, std::string>& headers);

//! Delay before retry number attempt (0-based): the server's, or backoff with jitter (0.75, 1].
double retry_delay_s(const RetryPolicy& policy, int attempt, std::optional<double> server_delay,
                     std::mt19937& rng);

}  // namespace gptpolicy::providers
