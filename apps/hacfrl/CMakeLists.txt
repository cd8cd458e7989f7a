# The hacfrl command: `run` (the fleet simulation), `experiment` (sweeps of runs as CSV and a
# table), `demo` (a runtime demonstration).
find_package(CLI11 CONFIG REQUIRED)
add_executable(hacfrl main.cpp demo.cpp experiment.cpp train.cpp)
target_link_libraries(hacfrl PRIVATE hac::fleet hac::runtime hac::mapping CLI11::CLI11)
target_compile_options(hacfrl PRIVATE ${HAC_WARNINGS})
install(TARGETS hacfrl RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
