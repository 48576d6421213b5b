# One test binary per room; one test file per source file.
function(gptpolicy_room_tests room)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${room}/*_test.cpp)
  add_executable(test_${room} ${sources})
  target_link_libraries(test_${room} PRIVATE ${ARGN} GTest::gtest_main GTest::gmock)
  target_compile_definitions(test_${room} PRIVATE
    GPTPOLICY_BINARY="$<TARGET_FILE:gptpolicy>" GPTPOLICY_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  gtest_discover_tests(test_${room} DISCOVERY_TIMEOUT 60)
endfunction()

gptpolicy_room_tests(geometry gptpolicy_geometry)
gptpolicy_room_tests(protocol gptpolicy_protocol)
gptpolicy_room_tests(kinematics gptpolicy_kinematics)
# Motion's tests plan with the shipped embodiment profiles, which robot/ loads.
gptpolicy_room_tests(motion gptpolicy_motion gptpolicy_robot)
gptpolicy_room_tests(robot gptpolicy_robot)
gptpolicy_room_tests(safety gptpolicy_safety gptpolicy_robot)
# The robot bridge (robot/bridge): codecs, the transport, and a served simulator on loopback.
file(GLOB bridge_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/robot/bridge/*_test.cpp)
add_executable(test_robot_bridge ${bridge_tests})
target_link_libraries(test_robot_bridge PRIVATE gptpolicy_robot_bridge gptpolicy_robot_hardware gptpolicy_sim gptpolicy_agent
                      gptpolicy_record GTest::gtest_main GTest::gmock)
target_include_directories(test_robot_bridge PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(test_robot_bridge PRIVATE
  GPTPOLICY_BINARY="$<TARGET_FILE:gptpolicy>" GPTPOLICY_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
add_dependencies(test_robot_bridge gptpolicy)
gtest_discover_tests(test_robot_bridge DISCOVERY_TIMEOUT 60)
# The task tests run their scripted oracles through the agent's episode runner; the human
# demonstrator's tests encode with record's video encoder, as the CLI does.
gptpolicy_room_tests(sim gptpolicy_sim gptpolicy_agent gptpolicy_record)
target_include_directories(test_sim PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
gptpolicy_room_tests(perception gptpolicy_perception)
gptpolicy_room_tests(context gptpolicy_context)
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
gptpolicy_room_tests(providers gptpolicy_providers PkgConfig::HTTPLIB)
gptpolicy_room_tests(mcp gptpolicy_mcp)
target_include_directories(test_providers PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
gptpolicy_room_tests(agent gptpolicy_agent gptpolicy_sim gptpolicy_record PkgConfig::HTTPLIB)
target_include_directories(test_agent PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
gptpolicy_room_tests(record gptpolicy_record gptpolicy_perception PkgConfig::HTTPLIB)
target_include_directories(test_record PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
gptpolicy_room_tests(eval gptpolicy_eval)
# The trial record tests read run directories the binary writes.
target_include_directories(test_eval PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
add_dependencies(test_eval gptpolicy)
gptpolicy_room_tests(cli gptpolicy_protocol gptpolicy_context PkgConfig::HTTPLIB)
target_include_directories(test_cli PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
add_dependencies(test_cli gptpolicy)
