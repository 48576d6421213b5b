// The HTTP client against a loopback server: statuses and headers as sent, timeouts, the body
// limit (also for an endless body) and an operator interrupt during a stalled transfer.
#include "gptpolicy/providers/http_client.hpp"

#include <gtest/gtest.h>

#include <future>
#include <thread>

#include "gptpolicy/interrupt.hpp"
#include "support/fake_api_server.hpp"

namespace gptpolicy::providers {
namespace {

using testing::FakeApiServer;
using testing::ScriptedResponse;

HttpRequest post_to(const FakeApiServer& server, const std::string& body = "{}") {
  HttpRequest r;
  r.url = server.url("/x");
  r.body = body;
  r.headers = {{"Content-Type", "application/json"}, {"X-Probe", "1"}};
  r.timeout_s = 10;
  return r;
}

TEST(HttpClient, StatusHeadersAndBodyComeBackAsSent) {
  FakeApiServer server;
  server.push(
      {418, R"({"error": "teapot"})", {{"Retry-After", "3"}, {"X-Request-Id", "req_9"}}, 0, false});
  const auto r = http_post(post_to(server, R"({"a": 1})"));
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->status, 418);
  EXPECT_EQ(r->body, R"({"error": "teapot"})");
  EXPECT_EQ(r->headers.at("retry-after"), "3");  // names in lower case
  EXPECT_EQ(r->headers.at("x-request-id"), "req_9");
  const auto req = server.requests();
  ASSERT_EQ(req.size(), 1u);
  EXPECT_EQ(req[0].raw, R"({"a": 1})");
  EXPECT_EQ(req[0].header("X-Probe"), "1");
  EXPECT_EQ(req[0].header("User-Agent"), "gptpolicy/" + std::string(GPTPOLICY_VERSION));
}

TEST(HttpClient, ATimeoutAndARefusedConnectionAreFailuresOfTheirKind) {
  FakeApiServer server;
  server.push({200, "{}", {}, 3.0, false});
  auto req = post_to(server);
  req.timeout_s = 0.3;
  const auto slow = http_post(req);
  ASSERT_FALSE(slow);
  EXPECT_EQ(slow.error().kind, HttpFailure::Kind::timeout);
  req.url = "http://127.0.0.1:1/x";  // nothing listens on port 1
  const auto refused = http_post(req);
  ASSERT_FALSE(refused);
  EXPECT_EQ(refused.error().kind, HttpFailure::Kind::connection);
}

TEST(HttpClient, ABodyOverTheLimitIsRefusedAsItArrives) {
  FakeApiServer server;
  server.push({200, std::string(300000, 'a'), {}, 0, false});
  server.push({200, std::string(100000, 'b'), {}, 0, false});
  ScriptedResponse endless;
  endless.endless = true;
  server.push(endless);
  auto req = post_to(server);
  req.max_body_bytes = 200000;
  const auto big = http_post(req);
  ASSERT_FALSE(big);
  EXPECT_EQ(big.error().kind, HttpFailure::Kind::too_large);
  const auto small = http_post(req);
  ASSERT_TRUE(small);
  EXPECT_EQ(small->body.size(), 100000u);
  // An endless body ends at the limit too, long before the 10 s timeout.
  const auto stream = http_post(req);
  ASSERT_FALSE(stream);
  EXPECT_EQ(stream.error().kind, HttpFailure::Kind::too_large);
}

TEST(HttpClient, AnInterruptAbortsAStalledTransfer) {
  interrupt::prepare();
  interrupt::clear();
  FakeApiServer server;
  server.push({200, "{}", {}, 30.0, false});  // stalls far past the test's bound
  auto req = post_to(server);
  req.timeout_s = 60;
  auto call = std::async(std::launch::async, [&] { return http_post(req); });
  while (server.requests().empty()) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  interrupt::request();
  // A generous bound only so that a broken client cannot hang the suite.
  ASSERT_EQ(call.wait_for(std::chrono::seconds(20)), std::future_status::ready);
  const auto r = call.get();
  interrupt::clear();
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().kind, HttpFailure::Kind::interrupted);
}

TEST(HttpClient, KindsHaveNames) {
  EXPECT_EQ(to_string(HttpFailure::Kind::too_large), "too_large");
  EXPECT_EQ(to_string(HttpFailure::Kind::interrupted), "interrupted");
  EXPECT_EQ(user_agent().rfind("gptpolicy/", 0), 0u);
}

}  // namespace
}  // namespace gptpolicy::providers
