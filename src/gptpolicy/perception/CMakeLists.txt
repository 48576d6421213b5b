find_package(JPEG REQUIRED)
find_package(PNG REQUIRED)
# Every source of the room; new concepts need no edit here.
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(gptpolicy_perception ${sources})
target_link_libraries(gptpolicy_perception PUBLIC gptpolicy_geometry nlohmann_json::nlohmann_json
  PRIVATE JPEG::JPEG PNG::PNG)
