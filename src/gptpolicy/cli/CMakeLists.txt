add_executable(gptpolicy main.cpp protocol_commands.cpp)
target_link_libraries(gptpolicy PRIVATE gptpolicy_protocol CLI11::CLI11)
