# hacfrl with other processes over shared memory: the telemetry topic read by
# examples/fleet_monitor (plain iceoryx). The test holds a RoudiGuard (uses the running RouDi,
# which scripts/test.sh starts, or starts one and stops it at the end).
hac_add_gtest(hacfrl_telemetry_tests
  SOURCES telemetry_test.cpp
  LIBS hac::transport_shm nlohmann_json::nlohmann_json
  LABELS "integration;apps"
  TIMEOUT 300)
find_package(nlohmann_json 3 REQUIRED)
target_compile_definitions(hacfrl_telemetry_tests PRIVATE HACFRL_BIN="$<TARGET_FILE:hacfrl>"
                                                          FLEET_MONITOR_BIN="$<TARGET_FILE:fleet_monitor>")
add_dependencies(hacfrl_telemetry_tests hacfrl fleet_monitor)
# `hacfrl run --procs N`: one fleet over N processes, identical results (starts its members
# and, through RoudiGuard, shares the fixture's RouDi).
hac_add_gtest(hacfrl_procs_tests
  SOURCES procs_test.cpp
  LIBS hac::transport_shm
  LABELS "integration;apps"
  TIMEOUT 600)
target_compile_definitions(hacfrl_procs_tests PRIVATE HACFRL_BIN="$<TARGET_FILE:hacfrl>"
                                                       EMBEDDED_ROBOT_BIN="$<TARGET_FILE:embedded_robot>")
add_dependencies(hacfrl_procs_tests hacfrl embedded_robot)

# Both suites share the RouDi of the transport tests' CTest fixture (tests/integration/
# transport), so that no test starts or stops a RouDi another test is using. (gtest_discover
# fills <target>_TESTS at test time, hence an include file.)
set(_apps_fixture ${CMAKE_CURRENT_BINARY_DIR}/apps_roudi_fixture.cmake)
file(WRITE ${_apps_fixture} "")
foreach(_suite hacfrl_telemetry_tests hacfrl_procs_tests)
  file(APPEND ${_apps_fixture}
    "if(${_suite}_TESTS)\n"
    "  set_tests_properties(\${${_suite}_TESTS} PROPERTIES FIXTURES_REQUIRED hac_roudi)\n"
    "endif()\n")
endforeach()
# The split runs alone: each starts several processes, and a RouDi starved of CPU for its
# 1.5 s monitoring window takes live members for dead (docs/multiprocess.md, "Failures"),
# which the runs would then survive as losses, with other results.
file(APPEND ${_apps_fixture}
  "if(hacfrl_procs_tests_TESTS)\n"
  "  set_tests_properties(\${hacfrl_procs_tests_TESTS} PROPERTIES RUN_SERIAL TRUE)\n"
  "endif()\n")
set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${_apps_fixture})
