# hac::fleet: the warehouse fleet on the actor runtime (robot, task and cell actors, the
# HAC-FRL protocol, the simulated world and its independent validator).
find_package(nlohmann_json 3 REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(lemon CONFIG REQUIRED)  # LEMON_INCLUDE_DIRS, LEMON_LIBRARIES (no target)
hac_add_module(fleet
  SOURCES
    hac/fleet/config.cpp
    hac/fleet/config_io.cpp
    hac/fleet/results_io.cpp
    hac/fleet/progress.cpp
    hac/fleet/assignment.cpp
    hac/fleet/bid.cpp
    hac/fleet/world.cpp
    hac/fleet/driver.cpp
    hac/fleet/robot.cpp
    hac/fleet/task.cpp
    hac/fleet/cell.cpp
    hac/fleet/edge_server.cpp
    hac/fleet/dispatcher.cpp
    hac/fleet/task_source.cpp
    hac/fleet/simulation.cpp
    hac/fleet/learned_bid.cpp
    hac/fleet/training.cpp
  PUBLIC_DEPS hac::runtime hac::mapping hac::planning hac::learning
  PRIVATE_DEPS nlohmann_json::nlohmann_json yaml-cpp ${LEMON_LIBRARIES})
target_include_directories(hac_fleet PRIVATE ${LEMON_INCLUDE_DIRS})
