add_library(gptpolicy_robot robot.cpp robot_profile.cpp)
target_link_libraries(gptpolicy_robot PUBLIC gptpolicy_motion gptpolicy_perception gptpolicy_safety)

# The bridge (issue 18): its wire protocol is in the fuzz build too; the WebSocket transport,
# the remote backend and the server need Boost.Beast (libboost-dev, header-only) and threads.
add_library(gptpolicy_robot_bridge_protocol bridge/protocol.cpp)
target_link_libraries(gptpolicy_robot_bridge_protocol PUBLIC gptpolicy_robot)
if(NOT GPTPOLICY_FUZZ)
  find_package(Boost 1.74 REQUIRED)
  find_package(Threads REQUIRED)
  add_library(gptpolicy_robot_bridge bridge/connection.cpp bridge/preflight.cpp bridge/remote_robot.cpp
              bridge/server.cpp)
  target_link_libraries(gptpolicy_robot_bridge PUBLIC gptpolicy_robot_bridge_protocol Boost::headers
                        Threads::Threads)
endif()
