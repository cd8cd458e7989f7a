# Property tests of hac::fleet's Phase 2 (cell reservation) with rapidcheck: whole runs on
# random small maps and fleets must be free of vertex and edge conflicts, account for every
# task, and not depend on the worker count. Each run is small; the binary takes well under a
# minute on 2 cores (RC_PARAMS="max_success=N" sets the cases per property, default 100).
find_package(rapidcheck REQUIRED)
hac_add_gtest(fleet_stress_reservation_properties
  SOURCES reservation_property_test.cpp
  LIBS hac::fleet rapidcheck rapidcheck_gtest
  LABELS "stress;actors"
  TIMEOUT 300)

# The default warehouse at 30% of its free cells occupied: every task ends (about 8 s for
# 3,000 tasks, about 80 s for 10,000).
hac_add_gtest(fleet_stress_high_density
  SOURCES high_density_test.cpp
  LIBS hac::fleet
  LABELS "stress;actors"
  TIMEOUT 600)
