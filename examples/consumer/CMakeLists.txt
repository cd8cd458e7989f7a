# An outside project using an installed hacfrl: proves find_package(hacfrl) and hac::runtime.
cmake_minimum_required(VERSION 3.25)
project(hac_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 23)
find_package(hacfrl 0.1 REQUIRED)
add_executable(hac_consumer main.cpp)
target_link_libraries(hac_consumer PRIVATE hac::runtime)
