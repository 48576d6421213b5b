// OpenAI Responses API: POST {base}/responses, flat function tools, function_call /
// function_call_output items.
#pragma once

#include "gptpolicy/providers/model_api.hpp"

namespace gptpolicy::providers {

class OpenAiResponsesProvider : public ModelApiProvider {
 public:
  using ModelApiProvider::ModelApiProvider;
  nlohmann::json build_body(const context::Conversation& conversation) const override;

 protected:
  std::string path() const override;
  std::vector<std::pair<std::string, std::string>> auth_headers() const override;
  Expected<Reply, ProviderError> parse(const nlohmann::json& body) const override;
};

}  // namespace gptpolicy::providers
