# The wire part (turn mapping, response parsers, checked JSON reads) has no HTTP, so the fuzz
# build can link it; the HTTP providers add libcurl on top.
add_library(gptpolicy_providers_wire json_fields.cpp provider.cpp reply_parsers.cpp turn_mapping.cpp)
target_link_libraries(gptpolicy_providers_wire PUBLIC gptpolicy_context)

if(NOT GPTPOLICY_FUZZ)
  find_package(CURL REQUIRED)
  add_library(gptpolicy_providers anthropic.cpp http_client.cpp model_api.cpp offline.cpp
    openai_chat.cpp openai_responses.cpp retry.cpp usage.cpp)
  target_link_libraries(gptpolicy_providers PUBLIC gptpolicy_providers_wire PRIVATE CURL::libcurl)
  # The User-Agent version; public so that tests compare the wire bytes with the CMake version.
  target_compile_definitions(gptpolicy_providers PUBLIC GPTPOLICY_VERSION="${PROJECT_VERSION}")
endif()
