hac_add_gtest(runtime_unit_tests
  SOURCES
    mailbox_test.cpp
    run_queue_test.cpp
    message_pool_test.cpp
    actor_system_test.cpp
    virtual_time_test.cpp
    process_group_test.cpp
    fixture_test.cpp
    transport_test.cpp
    supervisor_test.cpp
  LIBS hac::runtime hac::runtime_testing
  LABELS "unit;runtime")
