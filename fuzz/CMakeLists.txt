# libFuzzer targets (make fuzz). The libraries above were compiled with the same sanitizers.
add_executable(fuzz_reply reply_fuzzer.cpp)
target_link_libraries(fuzz_reply PRIVATE gptpolicy_protocol)
target_link_options(fuzz_reply PRIVATE -fsanitize=fuzzer,address,undefined)
