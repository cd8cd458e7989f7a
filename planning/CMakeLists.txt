# hac::planning: paths for ground robots (grid A* as an OMPL planner) and drones (RRTConnect).
# Knows nothing of actors. OMPL stays PRIVATE: grid_planner.hpp and drone_planner.hpp hide it
# behind a pimpl; code that uses the OMPL-level headers in hac/planning/ompl/ (tests, bench)
# links ompl::ompl itself.
include(FindOMPLTarget)

hac_add_module(planning
  SOURCES
    hac/planning/plan_error.cpp
    hac/planning/grid_path.cpp
    hac/planning/distance_field.cpp
    hac/planning/grid_planner.cpp
    hac/planning/drone_planner.cpp
    hac/planning/ompl/console.cpp
    hac/planning/ompl/grid_space.cpp
    hac/planning/ompl/grid_astar.cpp
  PUBLIC_DEPS
    hac::mapping
  PRIVATE_DEPS
    ompl::ompl)
