# The transport's parts that need no RouDi: chunk framing and RoudiGuard's checks.
hac_add_gtest(transport_unit_tests
  SOURCES
    batch_format_test.cpp
    roudi_guard_test.cpp
  LIBS hac::transport_shm
  LABELS "unit;transport")
