# Unit tests of hac::planning. The front-end tests need only hac::planning; the OMPL-level
# ones (grid_astar) include OMPL headers and link ompl::ompl themselves.
include(FindOMPLTarget)
hac_add_gtest(planning_grid_planner_test SOURCES grid_planner.test.cpp planning_test_support.hpp
              LIBS hac::planning LABELS "unit;planning")
hac_add_gtest(planning_shared_maps_test SOURCES shared_maps.test.cpp planning_test_support.hpp
              LIBS hac::planning LABELS "unit;planning")
hac_add_gtest(planning_grid_astar_test SOURCES grid_astar.test.cpp planning_test_support.hpp
              LIBS hac::planning ompl::ompl LABELS "unit;planning")
hac_add_gtest(planning_drone_planner_test SOURCES drone_planner.test.cpp planning_test_support.hpp
              LIBS hac::planning LABELS "unit;planning")
