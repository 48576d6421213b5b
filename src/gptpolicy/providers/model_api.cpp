#include "gptpolicy/providers/model_api.hpp"

#include <sys/stat.h>

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <set>
#include <stdexcept>

#include "gptpolicy/base64.hpp"
#include "gptpolicy/providers/anthropic.hpp"
#include "gptpolicy/providers/openai_chat.hpp"
#include "gptpolicy/providers/openai_responses.hpp"
#include "gptpolicy/providers/retry.hpp"
#include "gptpolicy/providers/usage.hpp"

namespace gptpolicy::providers {

using nlohmann::json;

json ModelApiOptions::to_json() const {
  return {{"api", api}, {"model", model}, {"base_url", base_url.empty() ? default_base_url(api) : base_url},
          {"tool_mode", tool_mode}, {"timeout_s", timeout_s}, {"connect_timeout_s", connect_timeout_s},
          {"max_output_tokens", max_output_tokens}, {"image_detail", image_detail}};
}

std::string default_base_url(const std::string& api) {
  return api == "anthropic" ? "https://api.anthropic.com" : "https://api.openai.com/v1";
}

std::string resolve_api_key(const std::string& api, const std::string& key_file) {
  const char* var = api == "anthropic" ? "ANTHROPIC_API_KEY" : "OPENAI_API_KEY";
  if (!key_file.empty()) {
    struct stat st {};
    if (::stat(key_file.c_str(), &st) != 0) throw std::runtime_error("key file " + key_file + " does not exist");
    if ((st.st_mode & 0077) != 0)
      throw std::runtime_error("key file " + key_file + " must be readable by its owner only (chmod 600)");
    std::ifstream in(key_file);
    std::string key;
    std::getline(in, key);
    while (!key.empty() && (key.back() == '\r' || key.back() == ' ')) key.pop_back();
    if (key.empty()) throw std::runtime_error("key file " + key_file + " is empty");
    return key;
  }
  if (const char* k = std::getenv(var); k && *k) return k;
  throw std::runtime_error(std::string("no API key: set ") + var + " or name a key file (mode 0600)");
}

bool strict_compatible(const json& s) {
  if (s.is_object()) {
    if (s.value("type", json()) == "object" && s.contains("properties")) {
      if (s.value("additionalProperties", true) != false) return false;
      const json req = s.value("required", json::array());
      for (const auto& [k, _] : s["properties"].items())
        if (std::find(req.begin(), req.end(), k) == req.end()) return false;
    }
    for (const auto& [k, v] : s.items())
      if (!strict_compatible(v)) return false;
  } else if (s.is_array()) {
    for (const auto& v : s)
      if (!strict_compatible(v)) return false;
  }
  return true;
}

void set_reply_text(Reply& r, const std::string& text) {
  r.text = r.tool_name ? json{{"name", *r.tool_name}, {"arguments", r.tool_arguments}}.dump() : text;
}

json openai_usage(const json& body, const char* input_key, const char* output_key) {
  const json u = body.value("usage", json::object());
  const std::string in(input_key), out(output_key);
  return {{"input_tokens", u.value(in, 0)},
          {"cached_tokens", u.value(in + "_details", json::object()).value("cached_tokens", 0)},
          {"output_tokens", u.value(out, 0)},
          {"reasoning_tokens", u.value(out + "_details", json::object()).value("reasoning_tokens", 0)},
          {"usage_reported", body.contains("usage")}};
}

json strict_schema(const json& s) {
  static const std::set<std::string> dropped = {"minLength", "maxLength", "minimum", "maximum",
                                                "minItems", "maxItems"};
  if (s.is_array()) {
    json out = json::array();
    for (const auto& v : s) out.push_back(strict_schema(v));
    return out;
  }
  if (!s.is_object()) return s;
  json out = json::object();
  for (const auto& [k, v] : s.items()) {
    if (k == "properties" && v.is_object()) {
      json props = json::object();
      for (const auto& [name, sub] : v.items()) props[name] = strict_schema(sub);
      out[k] = std::move(props);
    } else if (!dropped.count(k)) {
      out[k] = strict_schema(v);
    }
  }
  return out;
}

std::string jpeg_data_url(const context::Block& b) {
  return "data:image/jpeg;base64," +
         base64_encode({reinterpret_cast<const char*>(b.jpeg.data()), b.jpeg.size()});
}

std::string image_caption(const context::Block& b) {
  return "[image " + b.label + ": " + b.source + ", camera " + b.camera + "]";
}

ModelApiProvider::ModelApiProvider(ModelApiOptions options) : options_(std::move(options)) {
  if (options_.base_url.empty()) options_.base_url = default_base_url(options_.api);
  while (!options_.base_url.empty() && options_.base_url.back() == '/') options_.base_url.pop_back();
}

std::string ModelApiProvider::system_text(const context::Conversation& c) const {
  if (options_.tool_mode != "json") return c.system;
  return c.system + "\n\nTools (reply with one JSON object {\"name\": ..., \"arguments\": ...} that "
                    "follows one of these schemas):\n" + c.tools.dump();
}

Expected<Reply, ProviderError> ModelApiProvider::decide(const context::Conversation& conversation) {
  HttpRequest req;
  req.url = options_.base_url + path();
  req.headers = auth_headers();
  req.headers.emplace_back("Content-Type", "application/json");
  req.body = build_body(conversation).dump(-1, ' ', false, json::error_handler_t::replace);
  req.timeout_s = options_.timeout_s;
  req.connect_timeout_s = options_.connect_timeout_s;
  // Budgeting before the request is sent.
  const int image_tokens = estimate_conversation_image_tokens(options_.api, conversation, options_.image_detail);
  const auto start = std::chrono::steady_clock::now();
  auto resp = http_post(req);
  const double latency = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (!resp)
    return unexpected(ProviderError{"unavailable", options_.api + ": " + resp.error().kind + ": " + resp.error().message,
                                    true, std::nullopt, 0});
  const json body = json::parse(resp->body, nullptr, false);
  if (resp->status < 200 || resp->status >= 300) {
    std::string message = "HTTP " + std::to_string(resp->status);
    if (body.is_object() && body.contains("error")) {
      const json& e = body["error"];
      if (e.is_object()) message += ": " + e.value("message", e.dump());
      else message += ": " + e.dump();
    }
    ProviderError err;
    err.http_status = resp->status;
    err.message = options_.api + ": " + message;
    err.retryable = should_retry(resp->status, resp->headers, resp->body);
    err.retry_after_s = server_delay_s(resp->headers);
    const bool quota = resp->body.find("insufficient_quota") != std::string::npos;
    err.code = err.retryable ? (resp->status == 429 ? "rate_limited" : "server_error")
               : quota                 ? "insufficient_quota"
               : resp->status == 401   ? "unauthorized"
               : resp->status == 403   ? "forbidden"
               : resp->status == 400   ? "bad_request"
                                       : "http_error";
    return unexpected(err);
  }
  if (!body.is_object())
    return unexpected(ProviderError{"bad_response", options_.api + ": the response body is not JSON (" +
                                                        std::to_string(resp->body.size()) + " bytes)",
                                    true, std::nullopt, resp->status});
  auto reply = parse(body);
  if (reply) {
    reply->usage["latency_s"] = latency;
    reply->usage["model"] = options_.model;
    reply->usage["estimated_image_tokens"] = image_tokens;
    const auto cost = estimate_cost(price_table(), options_.model, reply->usage);
    reply->usage["estimated_cost_usd"] = cost ? json(*cost) : json(nullptr);
  }
  return reply;
}

std::unique_ptr<ModelApiProvider> make_model_provider(ModelApiOptions options) {
  if (options.api == "openai-responses") return std::make_unique<OpenAiResponsesProvider>(std::move(options));
  if (options.api == "openai-chat") return std::make_unique<OpenAiChatProvider>(std::move(options));
  if (options.api == "anthropic") return std::make_unique<AnthropicProvider>(std::move(options));
  throw std::invalid_argument("unknown model API " + options.api);
}

}  // namespace gptpolicy::providers
