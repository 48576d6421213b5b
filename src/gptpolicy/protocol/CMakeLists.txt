add_library(gptpolicy_protocol catalog.cpp envelope.cpp feedback.cpp reason.cpp reply.cpp
  request.cpp rounding.cpp schema.cpp)
target_link_libraries(gptpolicy_protocol PUBLIC gptpolicy_geometry nlohmann_json::nlohmann_json)
