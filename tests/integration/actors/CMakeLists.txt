hac_add_gtest(fleet_deadlock_tests
  SOURCES deadlock_test.cpp harness.hpp
  LIBS hac::fleet
  LABELS "integration;actors")

find_package(nlohmann_json 3 REQUIRED)
hac_add_gtest(fleet_fault_tests
  SOURCES faults_test.cpp
  LIBS hac::fleet nlohmann_json::nlohmann_json
  LABELS "integration;actors"
  TIMEOUT 300)
