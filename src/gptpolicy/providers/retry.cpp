#include "gptpolicy/providers/retry.hpp"

#include <curl/curl.h>

#include <cmath>
#include <ctime>
#include <stdexcept>
#include <string>

namespace gptpolicy::providers {

bool should_retry(long status, const std::map<std::string, std::string>& headers,
                  const std::string& body) {
  if (const auto it = headers.find("x-should-retry"); it != headers.end()) {
    if (it->second == "true") return true;
    if (it->second == "false") return false;
  }
  if (status == 429 && body.find("insufficient_quota") != std::string::npos) return false;
  if (body.find("overloaded_error") != std::string::npos) return true;
  return status == 408 || status == 409 || status == 429 || status >= 500;
}

std::optional<double> server_delay_s(const std::map<std::string, std::string>& headers) {
  double d = -1.0;
  if (const auto ms = headers.find("retry-after-ms"); ms != headers.end()) {
    try {
      d = std::stod(ms->second) / 1000.0;
    } catch (...) {
    }
  }
  if (d < 0.0) {
    if (const auto ra = headers.find("retry-after"); ra != headers.end()) {
      try {
        size_t used = 0;
        d = std::stod(ra->second, &used);
        if (used != ra->second.size()) throw std::invalid_argument("date");
      } catch (...) {
        // An HTTP date (RFC 9110 IMF-fixdate and the obsolete forms): libcurl parses them all.
        const std::time_t at = curl_getdate(ra->second.c_str(), nullptr);
        if (at != -1) d = std::difftime(at, std::time(nullptr));
      }
    }
  }
  if (d >= 0.0 && d <= 60.0) return d;
  return std::nullopt;
}

double retry_delay_s(const RetryPolicy& p, int attempt, std::optional<double> server_delay,
                     std::mt19937& rng) {
  if (server_delay) return *server_delay;
  const double base = std::min(p.initial_delay_s * std::pow(2.0, attempt), p.max_delay_s);
  std::uniform_real_distribution<double> jitter(0.75, 1.0);
  return base * jitter(rng);
}

}  // namespace gptpolicy::providers
