// Model APIs over HTTP: shared options, API keys, one request per decision and the error
// classification every adapter uses. Retries are the episode runner's (it re-captures the
// observation for the same step and never repeats motion).
#pragma once

#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "gptpolicy/providers/http_client.hpp"
#include "gptpolicy/providers/provider.hpp"

namespace gptpolicy::providers {

struct ModelApiOptions {
  std::string api;       //!< openai-responses, openai-chat, anthropic
  std::string model;
  std::string base_url;  //!< empty: the vendor's (OpenAI's includes /v1, Anthropic's does not)
  std::string api_key;   //!< resolved by resolve_api_key; never logged or written
  std::string tool_mode = "native";  //!< native tools, or "json": one JSON object in text
  double timeout_s = 600.0;
  double connect_timeout_s = 5.0;
  int max_output_tokens = 4096;
  std::string image_detail = "auto";

  //! The options as recorded: everything but the key.
  nlohmann::json to_json() const;
};

//! The key from OPENAI_API_KEY / ANTHROPIC_API_KEY, or from key_file, which must be mode 0600.
//! Throws std::runtime_error naming what is missing (never the key).
std::string resolve_api_key(const std::string& api, const std::string& key_file = "");

std::string default_base_url(const std::string& api);

//! Tool definitions are sent "strict" where every object lists all its properties as required.
bool strict_compatible(const nlohmann::json& schema);

//! The schema without the length and range keywords strict decoding does not take everywhere
//! (minLength, maxLength, minimum, maximum, minItems, maxItems); our validator still checks them.
nlohmann::json strict_schema(const nlohmann::json& schema);

class ModelApiProvider : public Provider {
 public:
  explicit ModelApiProvider(ModelApiOptions options);
  std::string name() const override { return options_.api; }
  Expected<Reply, ProviderError> decide(const context::Conversation& conversation) override;
  //! The request body this provider would send (tests and `check`).
  virtual nlohmann::json build_body(const context::Conversation& conversation) const = 0;
  const ModelApiOptions& options() const { return options_; }

 protected:
  virtual std::string path() const = 0;
  virtual std::vector<std::pair<std::string, std::string>> auth_headers() const = 0;
  virtual Expected<Reply, ProviderError> parse(const nlohmann::json& body) const = 0;
  //! System text, with the tool catalog spelled out in json tool mode.
  std::string system_text(const context::Conversation& c) const;
  ModelApiOptions options_;
};

//! The provider for options.api; throws std::invalid_argument for an unknown API.
std::unique_ptr<ModelApiProvider> make_model_provider(ModelApiOptions options);

//! Sets reply.text: the native call as {"name", "arguments"}, or the model's text.
void set_reply_text(Reply& reply, const std::string& text);

//! Usage of an OpenAI-style body: input/output token fields and their *_details objects.
nlohmann::json openai_usage(const nlohmann::json& body, const char* input_key, const char* output_key);

//! Data URL of a JPEG block.
std::string jpeg_data_url(const context::Block& b);
//! The caption put before every image so the model knows its source and camera.
std::string image_caption(const context::Block& b);

}  // namespace gptpolicy::providers
