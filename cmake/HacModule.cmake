# One helper per concern: hac_add_module makes a library hac_<name> with the
# alias hac::<name>, its include root, warnings, install rules and export;
# hac_add_gtest makes one GoogleTest executable registered with CTest.
include_guard(GLOBAL)
include(CMakePackageConfigHelpers)

set(HAC_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor
    -Wold-style-cast -Wcast-align -Woverloaded-virtual -Wnull-dereference)

# hac_add_module(<name> SOURCES <files...> [PUBLIC_DEPS <targets...>]
#                [PRIVATE_DEPS <targets...>])
function(hac_add_module name)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  set(target hac_${name})
  add_library(${target} STATIC ${ARG_SOURCES})
  add_library(hac::${name} ALIAS ${target})
  set_target_properties(${target} PROPERTIES
    EXPORT_NAME ${name} POSITION_INDEPENDENT_CODE ON)
  target_compile_features(${target} PUBLIC cxx_std_23)
  target_include_directories(${target} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(${target} PUBLIC ${ARG_PUBLIC_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  target_compile_options(${target} PRIVATE ${HAC_WARNINGS})
  install(TARGETS ${target} EXPORT hacfrlTargets
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
    LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/hac
    DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} FILES_MATCHING PATTERN "*.hpp")
  set_property(GLOBAL APPEND PROPERTY HAC_MODULES ${name})
endfunction()

# hac_add_gtest(<name> SOURCES <files...> LIBS <targets...> LABELS <labels...>
#               [TIMEOUT <seconds>])
# Each test case becomes its own CTest test, labelled for `ctest -L`.
function(hac_add_gtest name)
  cmake_parse_arguments(ARG "" "TIMEOUT" "SOURCES;LIBS;LABELS" ${ARGN})
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 120)
  endif()
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main GTest::gmock)
  target_compile_options(${name} PRIVATE ${HAC_WARNINGS})
  target_compile_definitions(${name} PRIVATE
    HAC_SHARED_DIR="${HAC_SHARED_DIR}" HAC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  # gtest_discover_tests (PRE_TEST) flattens lists, so the labels become one, joined by '-'
  # ("unit-runtime"); `ctest -L` matches regular expressions, so -L unit and -L runtime
  # both select it.
  list(JOIN ARG_LABELS "-" labels)
  gtest_discover_tests(${name}
    DISCOVERY_MODE PRE_TEST
    PROPERTIES LABELS "${labels}" TIMEOUT ${ARG_TIMEOUT})
endfunction()

# Writes hacfrlConfig.cmake and the export set; call once, at the end.
function(hac_install_package)
  get_property(HAC_EXPORTED_MODULES GLOBAL PROPERTY HAC_MODULES)
  if(NOT HAC_EXPORTED_MODULES)
    return()  # nothing built that could be exported
  endif()
  set(cfgdir ${CMAKE_INSTALL_LIBDIR}/cmake/hacfrl)
  install(EXPORT hacfrlTargets NAMESPACE hac:: DESTINATION ${cfgdir})
  configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/hacfrlConfig.cmake.in
    ${PROJECT_BINARY_DIR}/hacfrlConfig.cmake INSTALL_DESTINATION ${cfgdir})
  write_basic_package_version_file(${PROJECT_BINARY_DIR}/hacfrlConfigVersion.cmake
    COMPATIBILITY SameMinorVersion)
  install(FILES ${PROJECT_SOURCE_DIR}/cmake/FindOMPLTarget.cmake
    ${PROJECT_BINARY_DIR}/hacfrlConfig.cmake
    ${PROJECT_BINARY_DIR}/hacfrlConfigVersion.cmake DESTINATION ${cfgdir})
endfunction()
