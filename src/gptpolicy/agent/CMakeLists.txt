# Every source of the room; new concepts need no edit here.
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(gptpolicy_agent ${sources})
target_link_libraries(gptpolicy_agent PUBLIC gptpolicy_robot gptpolicy_robot_bridge gptpolicy_providers gptpolicy_sim)
