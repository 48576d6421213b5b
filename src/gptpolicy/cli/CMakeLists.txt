add_executable(gptpolicy main.cpp motion_commands.cpp protocol_commands.cpp)
target_link_libraries(gptpolicy PRIVATE gptpolicy_protocol gptpolicy_motion CLI11::CLI11)
