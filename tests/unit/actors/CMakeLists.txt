# Unit tests of hac::fleet. fleet_io_tests: configuration files, result files, the progress
# bar; they write scratch files under the system temp directory and read
# examples/configs/default.yaml and docs/config.md through HAC_SOURCE_DIR.
find_package(nlohmann_json 3 REQUIRED)
hac_add_gtest(fleet_io_tests
              SOURCES config_io_test.cpp results_io_test.cpp progress_test.cpp scratch_dir.hpp
              LIBS hac::fleet nlohmann_json::nlohmann_json LABELS "unit;actors")
# more fleet tests below
hac_add_gtest(fleet_unit_tests
  SOURCES
    bid_test.cpp
    task_actor_test.cpp
    robot_test.cpp
    world_test.cpp
    assignment_test.cpp
    wire_size_test.cpp
  LIBS hac::fleet hac::runtime_testing
  LABELS "unit;actors")
hac_add_gtest(fleet_simulation_tests
  SOURCES simulation_test.cpp
  LIBS hac::fleet
  LABELS "unit;actors"
  TIMEOUT 300)
# Phase 2 (cell reservation): the cell actor and the zone's edge server, message by message.
hac_add_gtest(fleet_phase2_tests
  SOURCES
    cell_test.cpp
    edge_server_test.cpp
  LIBS hac::fleet hac::runtime_testing
  LABELS "unit;actors")
# The learned bid adjustment in the fleet, and training on simulator episodes.
hac_add_gtest(fleet_learning_tests
  SOURCES learned_bid_test.cpp
  LIBS hac::fleet
  LABELS "unit;actors"
  TIMEOUT 300)
