// A loopback HTTP server (cpp-httplib) that speaks a model API's wire format for tests: it
// records every request and answers from a script of responses and injected failures.
#pragma once

#include <httplib.h>

#include <atomic>
#include <chrono>
#include <deque>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

namespace gptpolicy::testing {

struct ScriptedResponse {
  int status = 200;
  std::string body;  //!< sent as is
  std::vector<std::pair<std::string, std::string>> headers;
  double hang_s = 0.0;    //!< sleep before answering (past the client's timeout)
  bool truncate = false;  //!< announce more bytes than sent, then close
  bool endless = false;   //!< stream the body over and over until the client goes away
};

struct RecordedRequest {
  std::string path;
  httplib::Headers headers;
  nlohmann::json body;
  std::string raw;  //!< the body bytes as they arrived
  std::string header(const std::string& name) const {
    const auto it = headers.find(name);
    return it == headers.end() ? "" : it->second;
  }
};

class FakeApiServer {
 public:
  FakeApiServer() {
    auto handler = [this](const httplib::Request& req, httplib::Response& res) {
      ScriptedResponse r;
      {
        std::lock_guard lock(mutex_);
        requests_.push_back(
            {req.path, req.headers, nlohmann::json::parse(req.body, nullptr, false), req.body});
        if (script_.empty()) {
          r.status = 500;
          r.body = R"({"error": {"message": "script exhausted", "type": "server_error"}})";
        } else {
          r = script_.front();
          script_.pop_front();
        }
      }
      // Sleeps in slices so that a server going away does not wait for the whole stall.
      const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(r.hang_s);
      while (!stopping_ && std::chrono::steady_clock::now() < until)
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
      res.status = r.status;
      for (const auto& [k, v] : r.headers) res.set_header(k, v);
      if (r.endless) {
        const std::string chunk = r.body.empty() ? std::string(65536, ' ') : r.body;
        res.set_chunked_content_provider(
            "application/json", [this, chunk](size_t, httplib::DataSink& sink) {
              return !stopping_ && sink.write(chunk.data(), chunk.size());
            });
      } else if (r.truncate) {
        const std::string part = r.body.substr(0, r.body.size() / 2);
        res.set_content_provider(r.body.size(), "application/json",
                                 [part](size_t offset, size_t, httplib::DataSink& sink) {
                                   if (offset == 0) sink.write(part.data(), part.size());
                                   return false;  // close the connection early
                                 });
      } else {
        res.set_content(r.body, "application/json");
      }
    };
    server_.Post(R"(.*)", handler);
    port_ = server_.bind_to_any_port("127.0.0.1");
    thread_ = std::thread([this] { server_.listen_after_bind(); });
    while (!server_.is_running()) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ~FakeApiServer() {
    stopping_ = true;
    server_.stop();
    thread_.join();
  }
  std::string url(const std::string& suffix = "") const {
    return "http://127.0.0.1:" + std::to_string(port_) + suffix;
  }
  void push(ScriptedResponse r) {
    std::lock_guard lock(mutex_);
    script_.push_back(std::move(r));
  }
  void push_json(const nlohmann::json& body, int status = 200) {
    push({status, body.dump(), {}, 0.0, false});
  }
  std::vector<RecordedRequest> requests() const {
    std::lock_guard lock(mutex_);
    return requests_;
  }

 private:
  httplib::Server server_;
  std::atomic<bool> stopping_{false};
  int port_ = 0;
  std::thread thread_;
  mutable std::mutex mutex_;
  std::deque<ScriptedResponse> script_;
  std::vector<RecordedRequest> requests_;
};

// Replies in each API's native shape calling one tool (shaped like the vendors' examples).
inline nlohmann::json responses_call(const std::string& name, const nlohmann::json& args,
                                     const std::string& id) {
  return {{"id", "resp_" + id},
          {"object", "response"},
          {"output",
           {{{"type", "function_call"},
             {"id", "fc_" + id},
             {"call_id", "call_" + id},
             {"name", name},
             {"arguments", args.dump()},
             {"status", "completed"}}}},
          {"usage",
           {{"input_tokens", 1200},
            {"input_tokens_details", {{"cached_tokens", 1000}}},
            {"output_tokens", 40},
            {"output_tokens_details", {{"reasoning_tokens", 12}}},
            {"total_tokens", 1240}}}};
}

inline nlohmann::json chat_call(const std::string& name, const nlohmann::json& args,
                                const std::string& id, bool object_arguments = false) {
  nlohmann::json call = {
      {"type", "function"},
      {"function",
       {{"name", name}, {"arguments", object_arguments ? args : nlohmann::json(args.dump())}}}};
  if (!id.empty()) call["id"] = "call_" + id;
  nlohmann::json body = {
      {"id", "chatcmpl-" + id},
      {"object", "chat.completion"},
      {"choices",
       {{{"index", 0},
         {"finish_reason", "tool_calls"},
         {"message", {{"role", "assistant"}, {"content", nullptr}, {"tool_calls", {call}}}}}}}};
  if (!object_arguments)
    body["usage"] = {{"prompt_tokens", 900}, {"completion_tokens", 30}, {"total_tokens", 930}};
  return body;
}

inline nlohmann::json anthropic_call(const std::string& name, const nlohmann::json& args,
                                     const std::string& id) {
  return {
      {"id", "msg_" + id},
      {"type", "message"},
      {"role", "assistant"},
      {"stop_reason", "tool_use"},
      {"content", {{{"type", "tool_use"}, {"id", "toolu_" + id}, {"name", name}, {"input", args}}}},
      {"usage",
       {{"input_tokens", 1500},
        {"output_tokens", 50},
        {"cache_read_input_tokens", 700},
        {"cache_creation_input_tokens", 0}}}};
}

}  // namespace gptpolicy::testing
