find_package(JPEG REQUIRED)
find_package(PNG REQUIRED)
add_library(gptpolicy_perception camera.cpp image.cpp triangulation.cpp)
target_link_libraries(gptpolicy_perception PUBLIC gptpolicy_geometry nlohmann_json::nlohmann_json
  PRIVATE JPEG::JPEG PNG::PNG)
