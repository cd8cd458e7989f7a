# Integration tests of the actor runtime: features combined as a user combines them.
hac_add_gtest(runtime_integration_requests
  SOURCES request_semantics_test.cpp
  LIBS hac::runtime hac::runtime_testing
  LABELS "integration;runtime"
  TIMEOUT 120)
hac_add_gtest(runtime_integration_scheduling
  SOURCES scheduling_test.cpp
  LIBS hac::runtime hac::runtime_testing
  LABELS "integration;runtime"
  TIMEOUT 180)
hac_add_gtest(runtime_integration_virtual_external
  SOURCES virtual_external_test.cpp
  LIBS hac::runtime hac::runtime_testing
  LABELS "integration;runtime"
  TIMEOUT 120)
hac_add_gtest(runtime_integration_generation_wrap
  SOURCES generation_wrap_test.cpp
  LIBS hac::runtime hac::runtime_testing
  LABELS "integration;runtime"
  TIMEOUT 300)
hac_add_gtest(runtime_integration_virtual_dead_mail
  SOURCES virtual_dead_mail_test.cpp
  LIBS hac::runtime hac::runtime_testing
  LABELS "integration;runtime"
  TIMEOUT 60)
