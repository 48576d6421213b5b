// HTTPS POST through libcurl with the SDKs' timeouts; failures are values, never exceptions.
#pragma once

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
};

struct HttpResponse {
  long status = 0;
  std::map<std::string, std::string> headers;  //!< names in lower case
  std::string body;
};

struct HttpFailure {
  std::string kind;  //!< timeout, connection, tls, other
  std::string message;
};

//! One POST; TLS peers and host names are verified.
Expected<HttpResponse, HttpFailure> http_post(const HttpRequest& request);

}  // namespace gptpolicy::providers
