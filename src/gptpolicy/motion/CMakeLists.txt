add_library(gptpolicy_motion body_plan.cpp path.cpp planner.cpp profile.cpp settle.cpp
  time_scaling.cpp)
target_link_libraries(gptpolicy_motion PUBLIC gptpolicy_kinematics nlohmann_json::nlohmann_json)
