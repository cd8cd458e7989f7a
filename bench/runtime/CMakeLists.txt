# hacfrl's side of the four runtime workloads (peers: bench/peers, same CLI and JSON line),
# plus a Google Benchmark of the mailbox. Run them side by side: scripts/bench-runtime.py.
foreach(workload pingpong request_reply spawn ring)
  add_executable(bench_runtime_${workload} ${workload}.cpp)
  target_link_libraries(bench_runtime_${workload} PRIVATE hac::runtime)
  target_include_directories(bench_runtime_${workload} PRIVATE ${PROJECT_SOURCE_DIR}/bench/peers)
  target_compile_options(bench_runtime_${workload} PRIVATE ${HAC_WARNINGS})
endforeach()

find_package(benchmark REQUIRED)
add_executable(bench_mailbox mailbox.cpp)
target_link_libraries(bench_mailbox PRIVATE hac::runtime benchmark::benchmark)
