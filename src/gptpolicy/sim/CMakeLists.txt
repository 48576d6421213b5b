find_package(mujoco REQUIRED)
# OSMesa is opened with dlopen on the first render (renderer.cpp): only its header is needed here.
find_path(OSMESA_INCLUDE_DIR GL/osmesa.h REQUIRED)
# Task kinds live in tasks/ (one header and source per kind), globbed like the other rooms.
file(GLOB GPTPOLICY_SIM_TASKS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tasks/*.cpp)
add_library(gptpolicy_sim block_task.cpp cloth.cpp hand_gestures.cpp human_demonstrator.cpp human_partner.cpp oracle.cpp oracle_calls.cpp renderer.cpp scene.cpp sim_robot.cpp task_support.cpp
            served_scene.cpp simulator_error.cpp stream_check.cpp task.cpp task_spec_reader.cpp ${GPTPOLICY_SIM_TASKS})
target_include_directories(gptpolicy_sim PRIVATE ${OSMESA_INCLUDE_DIR})
target_link_libraries(gptpolicy_sim PUBLIC gptpolicy_robot gptpolicy_robot_bridge_protocol mujoco::mujoco PRIVATE ${CMAKE_DL_LIBS})
