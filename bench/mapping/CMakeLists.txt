# bench_mapping_load: load times of the shared maps and LoRR instances, the generator and the
# 3D occupancy build. Prints one JSON line.
if(NOT DEFINED HAC_SHARED_DIR)
  set(HAC_SHARED_DIR "${PROJECT_SOURCE_DIR}/../shared")
endif()
add_executable(bench_mapping_load bench_mapping_load.cpp)
target_link_libraries(bench_mapping_load PRIVATE hac::mapping)
target_compile_options(bench_mapping_load PRIVATE ${HAC_WARNINGS})
target_compile_definitions(bench_mapping_load PRIVATE HAC_SHARED_DIR="${HAC_SHARED_DIR}")
