# Two processes over the shared-memory transport: the test program is node 1, transport_peer
# (spawned by each test) node 2.
find_package(iceoryx_hoofs CONFIG REQUIRED)  # imported targets are directory-scoped
find_package(iceoryx_posh CONFIG REQUIRED)

add_executable(transport_peer transport_peer.cpp peer_protocol.hpp)
target_link_libraries(transport_peer PRIVATE hac::transport_shm)
target_compile_options(transport_peer PRIVATE ${HAC_WARNINGS})

hac_add_gtest(transport_integration_tests
  SOURCES shm_transport_test.cpp peer_protocol.hpp
  LIBS hac::transport_shm iceoryx_posh::iceoryx_posh iceoryx_hoofs::iceoryx_hoofs
  LABELS "integration;transport"
  TIMEOUT 300)
target_compile_definitions(transport_integration_tests PRIVATE
  TRANSPORT_PEER_BIN="$<TARGET_FILE:transport_peer>")
add_dependencies(transport_integration_tests transport_peer)
# The test publishes raw chunks; iceoryx's cxx::expected trips -Wnull-dereference once inlined.
set_source_files_properties(shm_transport_test.cpp PROPERTIES COMPILE_OPTIONS -Wno-null-dereference)

# One RouDi for all of them: a CTest fixture around scripts/roudi.sh, which reuses a running
# RouDi (scripts/test.sh starts one) and stops only the one it started. hac_add_gtest cannot
# pass FIXTURES_REQUIRED to the discovered tests, so an include file that CTest reads after
# the discovery sets it on every test of the list gtest_discover_tests fills.
add_test(NAME transport_roudi_start
  COMMAND ${PROJECT_SOURCE_DIR}/scripts/roudi.sh start ${CMAKE_BINARY_DIR}/roudi-ctest)
add_test(NAME transport_roudi_stop
  COMMAND ${PROJECT_SOURCE_DIR}/scripts/roudi.sh stop ${CMAKE_BINARY_DIR}/roudi-ctest)
set_tests_properties(transport_roudi_start PROPERTIES FIXTURES_SETUP hac_roudi LABELS "integration-transport")
set_tests_properties(transport_roudi_stop PROPERTIES FIXTURES_CLEANUP hac_roudi LABELS "integration-transport")
set(_fixture_file ${CMAKE_CURRENT_BINARY_DIR}/transport_roudi_fixture.cmake)
file(WRITE ${_fixture_file}
  "if(transport_integration_tests_TESTS)\n"
  "  set_tests_properties(\${transport_integration_tests_TESTS} PROPERTIES FIXTURES_REQUIRED hac_roudi)\n"
  "endif()\n")
set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${_fixture_file})
