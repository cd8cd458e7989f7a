# Examples built with the project (examples/consumer is a separate CMake project that uses
# an installed hacfrl through find_package; scripts/test.sh builds it).
add_executable(hello_actor hello_actor/main.cpp)
target_link_libraries(hello_actor PRIVATE hac::runtime)
# A telemetry subscriber using only the iceoryx API (and the plain struct of the sample).
find_package(iceoryx_posh CONFIG REQUIRED)
add_executable(fleet_monitor fleet_monitor/main.cpp)
target_include_directories(fleet_monitor PRIVATE ${PROJECT_SOURCE_DIR}/actors)
target_link_libraries(fleet_monitor PRIVATE iceoryx_posh::iceoryx_posh)
# One robot's control software as a separate process that joins a fleet run over shared
# memory (hacfrl run --embed R); docs/multiprocess.md.
find_package(CLI11 CONFIG REQUIRED)
add_executable(embedded_robot embedded_robot/main.cpp)
target_link_libraries(embedded_robot PRIVATE hac::fleet hac::transport_shm CLI11::CLI11)
