# Google Benchmark targets, one per room (make bench).
add_executable(bench_protocol protocol_bench.cpp)
target_link_libraries(bench_protocol PRIVATE gptpolicy_protocol benchmark::benchmark_main)
add_executable(bench_motion motion_bench.cpp)
target_link_libraries(bench_motion PRIVATE gptpolicy_motion gptpolicy_robot benchmark::benchmark_main)
add_executable(bench_sim sim_bench.cpp)
target_link_libraries(bench_sim PRIVATE gptpolicy_sim gptpolicy_agent benchmark::benchmark_main)
add_executable(bench_startup startup_bench.cpp)
target_link_libraries(bench_startup PRIVATE benchmark::benchmark_main)
target_compile_definitions(bench_startup PRIVATE GPTPOLICY_BINARY="$<TARGET_FILE:gptpolicy>")
add_dependencies(bench_startup gptpolicy)
# Request sizes per context and history policy (issue 10), then the default policy's host time.
add_executable(bench_context context_bench.cpp)
target_link_libraries(bench_context PRIVATE gptpolicy_agent benchmark::benchmark)
# The campaign ledger's cost per trial (issue 15); reads one real run of the binary.
add_executable(bench_eval eval_bench.cpp)
target_link_libraries(bench_eval PRIVATE gptpolicy_eval benchmark::benchmark_main)
target_compile_definitions(bench_eval PRIVATE GPTPOLICY_BINARY="$<TARGET_FILE:gptpolicy>")
add_dependencies(bench_eval gptpolicy)
# The plan-time safety check's cost next to the plan it checks (issue 16).
add_executable(bench_safety safety_bench.cpp)
target_link_libraries(bench_safety PRIVATE gptpolicy_safety gptpolicy_robot benchmark::benchmark_main)
# The robot bridge's cost per decision on loopback against in-process (issue 18).
add_executable(bench_bridge bridge_bench.cpp)
target_link_libraries(bench_bridge PRIVATE gptpolicy_robot_bridge gptpolicy_sim benchmark::benchmark_main)
