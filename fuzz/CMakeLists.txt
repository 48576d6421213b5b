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

# The task input file of `gptpolicy run --input`.
add_executable(fuzz_task_input task_input_fuzzer.cpp)
target_link_libraries(fuzz_task_input PRIVATE gptpolicy_context)
target_link_options(fuzz_task_input PRIVATE -fsanitize=fuzzer,address,undefined)
