add_library(gptpolicy_robot robot.cpp robot_profile.cpp)
target_link_libraries(gptpolicy_robot PUBLIC gptpolicy_motion gptpolicy_perception gptpolicy_safety)

# The bridge (issue 18): its wire protocol is in the fuzz build too; the WebSocket transport,
# the remote backend and the server need Boost.Beast (libboost-dev, header-only) and threads.
add_library(gptpolicy_robot_bridge_protocol bridge/protocol.cpp hardware/arm_reading.cpp)
target_link_libraries(gptpolicy_robot_bridge_protocol PUBLIC gptpolicy_robot)
if(NOT GPTPOLICY_FUZZ)
  find_package(Boost 1.74 REQUIRED)
  find_package(Threads REQUIRED)
  add_library(gptpolicy_robot_bridge bridge/connection.cpp bridge/preflight.cpp bridge/remote_robot.cpp
              bridge/server.cpp)
  target_link_libraries(gptpolicy_robot_bridge PUBLIC gptpolicy_robot_bridge_protocol Boost::headers
                        Threads::Threads)
endif()

# Real arms (issue 18, docs/hardware.md): the backend, the sidecar driver (I2RT's Python SDK) and
# FFmpeg cameras; the ARX X5 driver only where ARX's SDK is installed (-DGPTPOLICY_ARX5_SDK=ON).
if(NOT GPTPOLICY_FUZZ)
  add_library(gptpolicy_robot_hardware hardware/hardware_robot.cpp hardware/pipe_arm_driver.cpp
              hardware/ffmpeg_camera.cpp)
  target_link_libraries(gptpolicy_robot_hardware PUBLIC gptpolicy_robot Threads::Threads)
  option(GPTPOLICY_ARX5_SDK "Build the ARX X5 driver against ARX's arx5-sdk" OFF)
  if(GPTPOLICY_ARX5_SDK)
    find_package(arx5-sdk REQUIRED)
    target_sources(gptpolicy_robot_hardware PRIVATE hardware/arx5_driver.cpp)
    target_link_libraries(gptpolicy_robot_hardware PUBLIC arx5-sdk::arx5-sdk)
    target_compile_definitions(gptpolicy_robot_hardware PUBLIC GPTPOLICY_WITH_ARX5_SDK=1)
  endif()
endif()
