# The hacfrl command: `run` (the fleet simulation), `experiment` (sweeps of runs as CSV and a
# table), `demo` (a runtime demonstration).
find_package(CLI11 CONFIG REQUIRED)
find_package(iceoryx_posh CONFIG REQUIRED)
add_executable(hacfrl main.cpp demo.cpp experiment.cpp train.cpp telemetry.cpp procs.cpp)
target_link_libraries(hacfrl PRIVATE hac::fleet hac::runtime hac::mapping hac::transport_shm
                                     iceoryx_posh::iceoryx_posh CLI11::CLI11)
target_compile_options(hacfrl PRIVATE ${HAC_WARNINGS})
install(TARGETS hacfrl RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# iceoryx's cxx::expected accessors trip GCC 12's -Wnull-dereference once inlined (as in
# transport/CMakeLists.txt).
set_source_files_properties(telemetry.cpp procs.cpp PROPERTIES COMPILE_OPTIONS -Wno-null-dereference)
