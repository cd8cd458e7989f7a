# Fleet benchmarks: the assignment solvers, and whole fleet runs at scale.
add_executable(assignment_bench assignment_bench.cpp)
target_link_libraries(assignment_bench PRIVATE hac::fleet)
target_compile_options(assignment_bench PRIVATE ${HAC_WARNINGS})

add_executable(bench_fleet fleet.cpp)
target_link_libraries(bench_fleet PRIVATE hac::fleet)
target_include_directories(bench_fleet PRIVATE ${PROJECT_SOURCE_DIR}/bench/peers)
target_compile_options(bench_fleet PRIVATE ${HAC_WARNINGS})
