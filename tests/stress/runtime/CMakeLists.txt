# Stress tests of the actor runtime. Each gtest case is its own ctest process (RSS and CPU
# readings are per test). Run them serially on the 2-core box: `ctest -L stress -j1`.
hac_add_gtest(runtime_stress_million_idle_actors
  SOURCES million_idle_actors_test.cpp
  LIBS hac::runtime hac::runtime_testing
  LABELS "stress;runtime"
  TIMEOUT 300)
hac_add_gtest(runtime_stress_idle_cpu
  SOURCES idle_cpu_test.cpp
  LIBS hac::runtime hac::runtime_testing
  LABELS "stress;runtime"
  TIMEOUT 120)
hac_add_gtest(runtime_stress_chaos
  SOURCES chaos_test.cpp
  LIBS hac::runtime hac::runtime_testing
  LABELS "stress;runtime"
  TIMEOUT 300)
hac_add_gtest(runtime_stress_virtual_determinism
  SOURCES virtual_determinism_test.cpp
  LIBS hac::runtime hac::runtime_testing
  LABELS "stress;runtime"
  TIMEOUT 300)
hac_add_gtest(runtime_stress_queues
  SOURCES queue_stress_test.cpp
  LIBS hac::runtime hac::runtime_testing
  LABELS "stress;runtime"
  TIMEOUT 300)
hac_add_gtest(runtime_stress_lost_wakeup
  SOURCES lost_wakeup_test.cpp
  LIBS hac::runtime hac::runtime_testing
  LABELS "stress;runtime"
  TIMEOUT 600)
hac_add_gtest(runtime_stress_park_protocol
  SOURCES park_protocol_test.cpp
  LIBS hac::runtime hac::runtime_testing
  LABELS "stress;runtime"
  TIMEOUT 60)
# The same test with one interleaving of park()/notify_work() forced by gdb (see the .py).
find_program(HAC_GDB gdb)
if(HAC_GDB AND NOT HAC_SANITIZE)
  add_test(NAME runtime_stress_park_protocol_gdb
    COMMAND ${HAC_GDB} -batch -nx -x ${CMAKE_CURRENT_SOURCE_DIR}/park_protocol_gdb.py
            --args $<TARGET_FILE:runtime_stress_park_protocol>
            --gtest_filter=ParkProtocol.WakeMeantForAWithdrawnParkIsNotLost)
  set_tests_properties(runtime_stress_park_protocol_gdb PROPERTIES
    LABELS "stress-runtime" TIMEOUT 180 SKIP_RETURN_CODE 77
    ENVIRONMENT "HAC_RUNTIME_SOURCE=${PROJECT_SOURCE_DIR}/runtime/hac/runtime/actor_system.cpp")
endif()
hac_add_gtest(runtime_stress_lifecycle
  SOURCES lifecycle_stress_test.cpp
  LIBS hac::runtime hac::runtime_testing
  LABELS "stress;runtime"
  TIMEOUT 400)
