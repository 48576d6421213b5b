add_executable(gptpolicy main.cpp motion_commands.cpp protocol_commands.cpp sim_commands.cpp)
target_link_libraries(gptpolicy PRIVATE gptpolicy_protocol gptpolicy_motion gptpolicy_sim CLI11::CLI11)
