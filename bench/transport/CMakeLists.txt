# Cross-process benchmarks of the shared-memory transport; each re-runs itself as the second
# process and prints one JSON line. They start a RouDi (RoudiGuard) if none runs.
find_package(iceoryx_hoofs CONFIG REQUIRED)  # imported targets are directory-scoped
find_package(iceoryx_posh CONFIG REQUIRED)
foreach(workload pingpong throughput)
  set(target bench_transport_${workload})
  add_executable(${target} ${workload}.cpp bench_child.hpp)
  target_link_libraries(${target} PRIVATE hac::transport_shm)
  target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR}/bench/peers)
  target_compile_options(${target} PRIVATE ${HAC_WARNINGS})
endforeach()
# The raw iceoryx side of the ping-pong; iceoryx's cxx::expected trips -Wnull-dereference
# once inlined.
target_link_libraries(bench_transport_pingpong PRIVATE iceoryx_posh::iceoryx_posh iceoryx_hoofs::iceoryx_hoofs)
set_source_files_properties(pingpong.cpp PROPERTIES COMPILE_OPTIONS -Wno-null-dereference)
