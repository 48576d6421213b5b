# libFuzzer targets (make fuzz). The libraries above were compiled with the same sanitizers.
add_executable(fuzz_reply reply_fuzzer.cpp)
target_link_libraries(fuzz_reply PRIVATE gptpolicy_protocol)
target_link_options(fuzz_reply PRIVATE -fsanitize=fuzzer,address,undefined)

# The three model APIs' response parsers.
foreach(api openai_responses openai_chat anthropic)
  add_executable(fuzz_${api} ${api}_fuzzer.cpp)
  target_link_libraries(fuzz_${api} PRIVATE gptpolicy_providers_wire)
  target_link_options(fuzz_${api} PRIVATE -fsanitize=fuzzer,address,undefined)
endforeach()

# The keyframe selector's model replies.
add_executable(fuzz_keyframe_reply keyframe_reply_fuzzer.cpp)
target_link_libraries(fuzz_keyframe_reply PRIVATE gptpolicy_context)
target_link_options(fuzz_keyframe_reply PRIVATE -fsanitize=fuzzer,address,undefined)

# demo.json (with F3b sample rows) and the two action-log formats.
foreach(target demo_json action_log_jsonl action_log_csv)
  add_executable(fuzz_${target} ${target}_fuzzer.cpp)
  target_link_libraries(fuzz_${target} PRIVATE gptpolicy_context)
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer,address,undefined)
endforeach()

# The task input file of `gptpolicy run --input`.
add_executable(fuzz_task_input task_input_fuzzer.cpp)
target_link_libraries(fuzz_task_input PRIVATE gptpolicy_context)
target_link_options(fuzz_task_input PRIVATE -fsanitize=fuzzer,address,undefined)

# The task files (assets/tasks/*.json) of every task kind.
add_executable(fuzz_task_spec task_spec_fuzzer.cpp)
target_link_libraries(fuzz_task_spec PRIVATE gptpolicy_sim)
target_link_options(fuzz_task_spec PRIVATE -fsanitize=fuzzer,address,undefined)

# Campaign plans (gptpolicy eval PLAN); the eval room's SQLite part is not in the fuzz build.
add_executable(fuzz_plan plan_fuzzer.cpp ${CMAKE_SOURCE_DIR}/src/gptpolicy/eval/plan.cpp ${CMAKE_SOURCE_DIR}/src/gptpolicy/eval/trial.cpp)
target_link_libraries(fuzz_plan PRIVATE gptpolicy_sim gptpolicy_context)
target_link_options(fuzz_plan PRIVATE -fsanitize=fuzzer,address,undefined)

# A profile's "safety" section (issue 16).
add_executable(fuzz_safety_settings safety_settings_fuzzer.cpp)
target_link_libraries(fuzz_safety_settings PRIVATE gptpolicy_safety)
target_link_options(fuzz_safety_settings PRIVATE -fsanitize=fuzzer,address,undefined)

# `geometry triangulate` input and camera calibration files (issue 17).
add_executable(fuzz_triangulation_input triangulation_input_fuzzer.cpp)
target_link_libraries(fuzz_triangulation_input PRIVATE gptpolicy_perception)
target_link_options(fuzz_triangulation_input PRIVATE -fsanitize=fuzzer,address,undefined)

# An MCP client's messages through the JSON-RPC parser and the session (issue 19).
add_executable(fuzz_mcp_message mcp_message_fuzzer.cpp)
target_link_libraries(fuzz_mcp_message PRIVATE gptpolicy_mcp)
target_link_options(fuzz_mcp_message PRIVATE -fsanitize=fuzzer,address,undefined)

# Embodiment profile files, the mobile body's section included (issue 14).
add_executable(fuzz_robot_profile robot_profile_fuzzer.cpp)
target_link_libraries(fuzz_robot_profile PRIVATE gptpolicy_robot)
target_link_options(fuzz_robot_profile PRIVATE -fsanitize=fuzzer,address,undefined)

# Everything either side of the robot bridge reads from the wire (issue 18).
add_executable(fuzz_bridge_message bridge_message_fuzzer.cpp)
target_link_libraries(fuzz_bridge_message PRIVATE gptpolicy_robot_bridge_protocol)
target_link_options(fuzz_bridge_message PRIVATE -fsanitize=fuzzer,address,undefined)
