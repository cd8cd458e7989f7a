hac_add_gtest(fleet_deadlock_tests
  SOURCES deadlock_test.cpp harness.hpp
  LIBS hac::fleet
  LABELS "integration;actors")

