# Every source of the room; new commands need no edit here.
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(gptpolicy ${sources})
target_link_libraries(gptpolicy PRIVATE gptpolicy_protocol gptpolicy_motion gptpolicy_sim gptpolicy_agent gptpolicy_record CLI11::CLI11)
