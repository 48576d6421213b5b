# Every source of the room; new commands need no edit here.
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
# The digests of what a recorded task reference depends on (task_references.cpp's cache key)
# and of all code and data (a campaign's identity), remade whenever one of those files changes.
set(digest_root ${PROJECT_SOURCE_DIR})
file(GLOB_RECURSE digest_inputs CONFIGURE_DEPENDS ${digest_root}/src/*
     ${digest_root}/assets/* ${digest_root}/configs/*)
set(digest_header ${CMAKE_CURRENT_BINARY_DIR}/generated/gptpolicy/cli/reference_inputs_digest.hpp)
add_custom_command(
  OUTPUT ${digest_header}
  COMMAND ${CMAKE_COMMAND} -DROOT=${digest_root} -DOUT=${digest_header}
          -P ${digest_root}/scripts/digest_files.cmake
  DEPENDS ${digest_inputs} ${digest_root}/scripts/digest_files.cmake
  COMMENT "Digests of the task references' inputs and of the code")
add_executable(gptpolicy ${sources} ${digest_header})
target_include_directories(gptpolicy PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(gptpolicy PRIVATE gptpolicy_protocol gptpolicy_motion gptpolicy_sim gptpolicy_agent gptpolicy_record gptpolicy_eval gptpolicy_mcp_http gptpolicy_robot_hardware CLI11::CLI11)
