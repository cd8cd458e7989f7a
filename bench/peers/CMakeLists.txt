# CAF 0.17 peer benchmarks: the four runtime workloads written for CAF, one executable
# each (peer_caf_<workload>), printing one JSON line like bench/runtime's programs.
# Built from bench/CMakeLists.txt, or on its own: cmake -S bench/peers -B build-peers
cmake_minimum_required(VERSION 3.25)
if(CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)
  project(hacfrl_caf_peers LANGUAGES CXX)
  if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
    set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
  endif()
endif()
find_package(Threads REQUIRED)

# Timings of instrumented code mean nothing, and CAF itself is not instrumented.
if(HAC_SANITIZE)
  message(STATUS "hacfrl: CAF peers skipped in sanitizer builds")
  return()
endif()

# Debian's libcaf-dev ships no CAFConfig.cmake: use a config package if there is one,
# else find the header and library ourselves. Either way the target is caf::core.
find_package(CAF QUIET CONFIG COMPONENTS core)
if(TARGET CAF::core)
  set(_caf_version "${CAF_VERSION}")
  add_library(caf::core INTERFACE IMPORTED)
  target_link_libraries(caf::core INTERFACE CAF::core)
else()
  find_path(CAF_INCLUDE_DIR caf/all.hpp DOC "Directory holding caf/all.hpp")
  find_library(CAF_CORE_LIBRARY caf_core DOC "CAF core library (libcaf_core)")
  if(NOT CAF_INCLUDE_DIR OR NOT CAF_CORE_LIBRARY)
    message(WARNING "hacfrl: CAF not found (apt-get install libcaf-dev); CAF peers skipped")
    return()
  endif()
  # caf/config.hpp: #define CAF_VERSION 1706  ->  0.17.6
  file(STRINGS "${CAF_INCLUDE_DIR}/caf/config.hpp" _caf_define REGEX "^#define CAF_VERSION [0-9]+")
  string(REGEX REPLACE ".* ([0-9]+)$" "\\1" _caf_number "${_caf_define}")
  math(EXPR _caf_major "${_caf_number} / 10000")
  math(EXPR _caf_minor "(${_caf_number} / 100) % 100")
  math(EXPR _caf_patch "${_caf_number} % 100")
  set(_caf_version "${_caf_major}.${_caf_minor}.${_caf_patch}")
  add_library(caf::core UNKNOWN IMPORTED)
  set_target_properties(caf::core PROPERTIES
    IMPORTED_LOCATION "${CAF_CORE_LIBRARY}"
    INTERFACE_INCLUDE_DIRECTORIES "${CAF_INCLUDE_DIR}"
    INTERFACE_LINK_LIBRARIES Threads::Threads)
endif()

# The programs use the 0.17 API (atom_constant and friends), removed in CAF 0.18.
if(_caf_version VERSION_LESS 0.17 OR _caf_version VERSION_GREATER_EQUAL 0.18)
  message(WARNING "hacfrl: CAF ${_caf_version} found, the peers need 0.17.x; skipped")
  return()
endif()
message(STATUS "hacfrl: CAF peers built against CAF ${_caf_version}")

foreach(workload pingpong request_reply spawn ring)
  set(target peer_caf_${workload})
  add_executable(${target} caf_${workload}.cpp peer_util.hpp)
  target_link_libraries(${target} PRIVATE caf::core)
  # CAF 0.17 was written for C++11/17: compile its users as C++17, not the project's 23.
  set_target_properties(${target} PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON
                                             CXX_EXTENSIONS OFF)
  target_compile_options(${target} PRIVATE ${HAC_WARNINGS})
endforeach()
