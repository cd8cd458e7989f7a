# Inference cost of phi_theta, evaluated once per bid on every robot (target <= 2 us).
find_package(benchmark REQUIRED)

# Google Benchmark suite: evaluate(), adjustment(), update_memory() and a training step.
add_executable(bench_policy_evaluate bench_policy_evaluate.cpp)
target_link_libraries(bench_policy_evaluate PRIVATE hac::learning benchmark::benchmark)
target_compile_options(bench_policy_evaluate PRIVATE ${HAC_WARNINGS})

# The one-JSON-line program (see bench/README.md), using the shared peer helpers.
add_executable(bench_policy_inference bench_policy_inference.cpp)
target_link_libraries(bench_policy_inference PRIVATE hac::learning)
target_include_directories(bench_policy_inference PRIVATE ${PROJECT_SOURCE_DIR}/bench/peers)
target_compile_options(bench_policy_inference PRIVATE ${HAC_WARNINGS})
