find_package(orocos_kdl REQUIRED)
find_library(URDFDOM_MODEL_LIBRARY urdfdom_model REQUIRED)
add_library(gptpolicy_kinematics arm_model.cpp ik.cpp)
target_include_directories(gptpolicy_kinematics PUBLIC ${orocos_kdl_INCLUDE_DIRS})
target_link_libraries(gptpolicy_kinematics PUBLIC gptpolicy_geometry ${orocos_kdl_LIBRARIES}
  ${URDFDOM_MODEL_LIBRARY})
