// HTTPS POST through libcurl with the SDKs' timeouts; failures are values, never exceptions.
// The response body is bounded, and an operator interrupt aborts a transfer in progress.
#pragma once

#include <cstddef>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "gptpolicy/expected.hpp"

namespace gptpolicy::providers {

struct HttpRequest {
  std::string url;
  std::vector<std::pair<std::string, std::string>> headers;  //!< may hold secrets: never logged
  std::string body;
  double connect_timeout_s = 5.0;
  double timeout_s = 600.0;
  std::size_t max_body_bytes = std::size_t{32} << 20;  //!< a longer response body is too_large
};

struct HttpResponse {
  long status = 0;
  std::map<std::string, std::string> headers;  //!< names in lower case
  std::string body;
};

struct HttpFailure {
  enum class Kind { timeout, connection, tls, too_large, interrupted, other };
  Kind kind = Kind::other;
  std::string message;
};

std::string to_string(HttpFailure::Kind kind);

//! "gptpolicy/<version>", sent as User-Agent.
std::string user_agent();

//! One POST; TLS peers and host names are verified. interrupt::requested() aborts it within
//! about a second (interrupted); a body over max_body_bytes is dropped as it arrives (too_large).
Expected<HttpResponse, HttpFailure> http_post(const HttpRequest& request);

}  // namespace gptpolicy::providers
