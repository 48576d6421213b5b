add_library(gptpolicy_geometry pose.cpp rpy.cpp so3.cpp)
target_link_libraries(gptpolicy_geometry PUBLIC gptpolicy_common Eigen3::Eigen)
