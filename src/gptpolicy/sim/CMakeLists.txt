find_package(mujoco REQUIRED)
# OSMesa is opened with dlopen on the first render (renderer.cpp): only its header is needed here.
find_path(OSMESA_INCLUDE_DIR GL/osmesa.h REQUIRED)
add_library(gptpolicy_sim oracle.cpp renderer.cpp scene.cpp sim_robot.cpp simulator_error.cpp stream_check.cpp task.cpp)
target_include_directories(gptpolicy_sim PRIVATE ${OSMESA_INCLUDE_DIR})
target_link_libraries(gptpolicy_sim PUBLIC gptpolicy_robot mujoco::mujoco PRIVATE ${CMAKE_DL_LIBS})
