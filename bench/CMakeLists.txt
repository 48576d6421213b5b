# Google Benchmark targets, one per room (make bench).
add_executable(bench_protocol protocol_bench.cpp)
target_link_libraries(bench_protocol PRIVATE gptpolicy_protocol benchmark::benchmark_main)
add_executable(bench_motion motion_bench.cpp)
target_link_libraries(bench_motion PRIVATE gptpolicy_motion gptpolicy_robot benchmark::benchmark_main)
add_executable(bench_sim sim_bench.cpp)
target_link_libraries(bench_sim PRIVATE gptpolicy_sim benchmark::benchmark_main)
