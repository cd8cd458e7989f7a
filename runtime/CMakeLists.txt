# hac::runtime: the actor runtime. Knows nothing of robots.
hac_add_module(runtime
  SOURCES
    hac/runtime/actor_system.cpp
    hac/runtime/message_pool.cpp
    hac/runtime/process_group.cpp
  PUBLIC_DEPS Threads::Threads spdlog::spdlog)

# Test support (the deterministic fixture); links GoogleTest, so only tests use it.
if(HAC_BUILD_TESTS)
  add_library(hac_runtime_testing INTERFACE)
  add_library(hac::runtime_testing ALIAS hac_runtime_testing)
  target_link_libraries(hac_runtime_testing INTERFACE hac::runtime GTest::gtest)
endif()
