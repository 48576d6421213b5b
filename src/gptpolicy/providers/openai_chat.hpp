// OpenAI Chat Completions (and compatible local servers): POST {base}/chat/completions.
#pragma once

#include "gptpolicy/providers/model_api.hpp"

namespace gptpolicy::providers {

class OpenAiChatProvider : public ModelApiProvider {
 public:
  using ModelApiProvider::ModelApiProvider;
  nlohmann::json build_body(const context::Conversation& conversation) const override;

 protected:
  std::string path() const override;
  std::vector<std::pair<std::string, std::string>> auth_headers() const override;
  Expected<Reply, ProviderError> parse(const nlohmann::json& body) const override;
};

}  // namespace gptpolicy::providers
