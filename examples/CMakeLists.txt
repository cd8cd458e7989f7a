# Examples built with the project (examples/consumer is a separate CMake project that uses
# an installed hacfrl through find_package; scripts/test.sh builds it).
add_executable(hello_actor hello_actor/main.cpp)
target_link_libraries(hello_actor PRIVATE hac::runtime)
