find_package(CURL REQUIRED)
add_library(gptpolicy_providers anthropic.cpp http_client.cpp model_api.cpp offline.cpp
  openai_chat.cpp openai_responses.cpp retry.cpp usage.cpp)
target_link_libraries(gptpolicy_providers PUBLIC gptpolicy_context PRIVATE CURL::libcurl)
