# bench_grid_planning: GridAStar vs OMPL's RRTConnect on one map, same queries, same
# SpaceInformation (grid-exact motion validator). Prints one JSON line.
include(FindOMPLTarget)
if(NOT DEFINED HAC_SHARED_DIR)
  set(HAC_SHARED_DIR "${PROJECT_SOURCE_DIR}/../shared")
endif()
add_executable(bench_grid_planning bench_grid_planning.cpp)
target_link_libraries(bench_grid_planning PRIVATE hac::planning hac::mapping ompl::ompl)
target_compile_options(bench_grid_planning PRIVATE ${HAC_WARNINGS})
target_compile_definitions(bench_grid_planning PRIVATE HAC_SHARED_DIR="${HAC_SHARED_DIR}")
