# Every source of the room; new commands need no edit here.
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
# The digest of what a recorded task reference depends on (task_references.cpp's cache key),
# remade whenever one of those files changes.
set(digest_root ${PROJECT_SOURCE_DIR})
file(GLOB_RECURSE reference_inputs CONFIGURE_DEPENDS
     ${digest_root}/src/gptpolicy/sim/*.cpp ${digest_root}/src/gptpolicy/sim/*.hpp
     ${digest_root}/src/gptpolicy/motion/*.cpp ${digest_root}/src/gptpolicy/motion/*.hpp
     ${digest_root}/src/gptpolicy/kinematics/*.cpp ${digest_root}/src/gptpolicy/kinematics/*.hpp
     ${digest_root}/src/gptpolicy/agent/*.cpp ${digest_root}/src/gptpolicy/agent/*.hpp
     ${digest_root}/src/gptpolicy/context/*.cpp ${digest_root}/src/gptpolicy/context/*.hpp
     ${digest_root}/src/gptpolicy/record/*.cpp ${digest_root}/src/gptpolicy/record/*.hpp
     ${digest_root}/assets/scenes/* ${digest_root}/assets/robots/*)
set(digest_header ${CMAKE_CURRENT_BINARY_DIR}/generated/gptpolicy/cli/reference_inputs_digest.hpp)
add_custom_command(
  OUTPUT ${digest_header}
  COMMAND ${CMAKE_COMMAND} -DROOT=${digest_root} -DOUT=${digest_header}
          -P ${digest_root}/scripts/digest_files.cmake
  DEPENDS ${reference_inputs} ${digest_root}/scripts/digest_files.cmake
  COMMENT "Digest of the task references' inputs")
add_executable(gptpolicy ${sources} ${digest_header})
target_include_directories(gptpolicy PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(gptpolicy PRIVATE gptpolicy_protocol gptpolicy_motion gptpolicy_sim gptpolicy_agent gptpolicy_record gptpolicy_eval CLI11::CLI11)
