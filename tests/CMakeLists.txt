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
gptpolicy_room_tests(motion gptpolicy_motion)
gptpolicy_room_tests(sim gptpolicy_sim)
gptpolicy_room_tests(cli gptpolicy_protocol)
add_dependencies(test_cli gptpolicy)
