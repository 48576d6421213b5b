find_package(mujoco REQUIRED)
find_library(OSMESA_LIBRARY OSMesa REQUIRED)
add_library(gptpolicy_sim oracle.cpp renderer.cpp scene.cpp sim_robot.cpp simulator_error.cpp stream_check.cpp task.cpp)
target_link_libraries(gptpolicy_sim PUBLIC gptpolicy_robot mujoco::mujoco PRIVATE ${OSMESA_LIBRARY})
