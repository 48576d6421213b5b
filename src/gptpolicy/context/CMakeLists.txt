# Every source of the room; new concepts need no edit here.
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(gptpolicy_context ${sources})
target_link_libraries(gptpolicy_context PUBLIC gptpolicy_protocol gptpolicy_perception)
