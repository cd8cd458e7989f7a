set(HAC_SHARED_DIR "${PROJECT_SOURCE_DIR}/../shared" CACHE PATH
    "The read-only shared folder (maps, LoRR instances) that tests may read")

# Each tier mirrors the source tree: tests/<tier>/<module>/.
foreach(tier unit integration stress)
  foreach(module IN LISTS HAC_MODULES)
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${tier}/${module}/CMakeLists.txt)
      add_subdirectory(${tier}/${module})
    endif()
  endforeach()
endforeach()
