# Benchmarks print one machine-readable JSON line each (see bench/README.md).
# Each sub-folder belongs to one module; peers/ holds the CAF programs.
foreach(sub runtime peers mapping planning learning transport actors)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${sub}/CMakeLists.txt)
    if(sub STREQUAL "peers" OR sub IN_LIST HAC_MODULES)
      add_subdirectory(${sub})
    endif()
  endif()
endforeach()
