add_executable(gptpolicy main.cpp motion_commands.cpp protocol_commands.cpp run_command.cpp sim_commands.cpp)
target_link_libraries(gptpolicy PRIVATE gptpolicy_protocol gptpolicy_motion gptpolicy_sim gptpolicy_agent gptpolicy_record CLI11::CLI11)
