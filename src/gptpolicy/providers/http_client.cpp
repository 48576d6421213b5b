#include "gptpolicy/providers/http_client.hpp"

#include <curl/curl.h>

#include <algorithm>
#include <cctype>
#include <memory>
#include <mutex>

#include "gptpolicy/interrupt.hpp"

#ifndef GPTPOLICY_VERSION
#error "GPTPOLICY_VERSION comes from the CMake project version"
#endif

namespace gptpolicy::providers {
namespace {

struct Transfer {
  HttpResponse* response = nullptr;
  std::size_t limit = 0;
  bool too_large = false;
  std::size_t header_bytes = 0;
};

size_t on_body(char* data, size_t size, size_t n, void* user) {
  auto* t = static_cast<Transfer*>(user);
  const size_t bytes = size * n;
  if (t->response->body.size() + bytes > t->limit) {
    t->too_large = true;
    return 0;  // curl aborts the transfer with CURLE_WRITE_ERROR: nothing more is buffered
  }
  t->response->body.append(data, bytes);
  return bytes;
}

size_t on_header(char* data, size_t size, size_t n, void* user) {
  auto* t = static_cast<Transfer*>(user);
  const size_t bytes = size * n;
  t->header_bytes += bytes;
  if (t->header_bytes > 256 * 1024) {  // headers are bounded too
    t->too_large = true;
    return 0;
  }
  std::string line(data, bytes);
  const size_t colon = line.find(':');
  if (colon != std::string::npos) {
    std::string name = line.substr(0, colon);
    std::transform(name.begin(), name.end(), name.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    std::string value = line.substr(colon + 1);
    const size_t b = value.find_first_not_of(" \t"), e = value.find_last_not_of(" \t\r\n");
    t->response->headers[name] = b == std::string::npos ? "" : value.substr(b, e - b + 1);
  }
  return bytes;
}

// curl calls this about once a second even while the transfer is idle, and often while it moves.
int on_progress(void*, curl_off_t, curl_off_t, curl_off_t, curl_off_t) {
  return interrupt::requested() ? 1 : 0;
}

void init_once() {
  static std::once_flag once;
  std::call_once(once, [] { curl_global_init(CURL_GLOBAL_DEFAULT); });
}

HttpFailure::Kind kind_of(CURLcode rc) {
  using K = HttpFailure::Kind;
  switch (rc) {
    case CURLE_OPERATION_TIMEDOUT:
      return K::timeout;
    case CURLE_COULDNT_CONNECT:
    case CURLE_RECV_ERROR:
    case CURLE_SEND_ERROR:
    case CURLE_GOT_NOTHING:
    case CURLE_PARTIAL_FILE:
    case CURLE_COULDNT_RESOLVE_HOST:
      return K::connection;
    case CURLE_SSL_CONNECT_ERROR:
    case CURLE_PEER_FAILED_VERIFICATION:
      return K::tls;
    default:
      return K::other;
  }
}

}  // namespace

std::string to_string(HttpFailure::Kind kind) {
  switch (kind) {
    case HttpFailure::Kind::timeout:
      return "timeout";
    case HttpFailure::Kind::connection:
      return "connection";
    case HttpFailure::Kind::tls:
      return "tls";
    case HttpFailure::Kind::too_large:
      return "too_large";
    case HttpFailure::Kind::interrupted:
      return "interrupted";
    case HttpFailure::Kind::other:
      break;
  }
  return "other";
}

std::string user_agent() { return std::string("gptpolicy/") + GPTPOLICY_VERSION; }

Expected<HttpResponse, HttpFailure> http_post(const HttpRequest& request) {
  init_once();
  if (interrupt::requested())
    return unexpected(
        HttpFailure{HttpFailure::Kind::interrupted, "interrupted before the request"});
  std::unique_ptr<CURL, decltype(&curl_easy_cleanup)> curl(curl_easy_init(), &curl_easy_cleanup);
  if (!curl) return unexpected(HttpFailure{HttpFailure::Kind::other, "libcurl could not start"});
  HttpResponse response;
  Transfer transfer{&response, request.max_body_bytes};
  curl_slist* raw_headers = nullptr;
  bool agent = false;
  for (const auto& [k, v] : request.headers) {
    raw_headers = curl_slist_append(raw_headers, (k + ": " + v).c_str());
    std::string lower = k;
    std::transform(lower.begin(), lower.end(), lower.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    agent = agent || lower == "user-agent";
  }
  std::unique_ptr<curl_slist, decltype(&curl_slist_free_all)> headers(raw_headers,
                                                                      &curl_slist_free_all);
  const std::string ua = user_agent();
  char error[CURL_ERROR_SIZE] = {0};
  CURL* c = curl.get();
  curl_easy_setopt(c, CURLOPT_URL, request.url.c_str());
  curl_easy_setopt(c, CURLOPT_POST, 1L);
  curl_easy_setopt(c, CURLOPT_POSTFIELDS, request.body.data());
  curl_easy_setopt(c, CURLOPT_POSTFIELDSIZE_LARGE, static_cast<curl_off_t>(request.body.size()));
  curl_easy_setopt(c, CURLOPT_HTTPHEADER, headers.get());
  if (!agent) curl_easy_setopt(c, CURLOPT_USERAGENT, ua.c_str());
  curl_easy_setopt(c, CURLOPT_CONNECTTIMEOUT_MS,
                   static_cast<long>(request.connect_timeout_s * 1000));
  curl_easy_setopt(c, CURLOPT_TIMEOUT_MS, static_cast<long>(request.timeout_s * 1000));
  curl_easy_setopt(c, CURLOPT_SSL_VERIFYPEER, 1L);
  curl_easy_setopt(c, CURLOPT_SSL_VERIFYHOST, 2L);
  curl_easy_setopt(c, CURLOPT_NOSIGNAL, 1L);
  curl_easy_setopt(c, CURLOPT_WRITEFUNCTION, on_body);
  curl_easy_setopt(c, CURLOPT_WRITEDATA, &transfer);
  curl_easy_setopt(c, CURLOPT_HEADERFUNCTION, on_header);
  curl_easy_setopt(c, CURLOPT_HEADERDATA, &transfer);
  curl_easy_setopt(c, CURLOPT_NOPROGRESS, 0L);
  curl_easy_setopt(c, CURLOPT_XFERINFOFUNCTION, on_progress);
  curl_easy_setopt(c, CURLOPT_ERRORBUFFER, error);
  const CURLcode rc = curl_easy_perform(c);
  curl_easy_getinfo(c, CURLINFO_RESPONSE_CODE, &response.status);
  if (rc == CURLE_OK) return response;
  if (rc == CURLE_ABORTED_BY_CALLBACK)
    return unexpected(HttpFailure{HttpFailure::Kind::interrupted, "the transfer was interrupted"});
  if (transfer.too_large)
    return unexpected(HttpFailure{
        HttpFailure::Kind::too_large,
        "the response is larger than " + std::to_string(request.max_body_bytes) + " bytes"});
  return unexpected(HttpFailure{kind_of(rc), error[0] ? error : curl_easy_strerror(rc)});
}

}  // namespace gptpolicy::providers
