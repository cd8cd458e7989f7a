# Unit tests of hac::mapping: one executable per header. They read the shared maps and LoRR
# instances through HAC_SHARED_DIR and write scratch files under the system temp directory.
hac_add_gtest(mapping_movingai_test SOURCES movingai.test.cpp test_files.hpp
              LIBS hac::mapping LABELS "unit;mapping")
hac_add_gtest(mapping_lorr_test SOURCES lorr.test.cpp test_files.hpp
              LIBS hac::mapping LABELS "unit;mapping")
hac_add_gtest(mapping_map_stats_test SOURCES map_stats.test.cpp
              LIBS hac::mapping LABELS "unit;mapping")
hac_add_gtest(mapping_warehouse_generator_test SOURCES warehouse_generator.test.cpp
              LIBS hac::mapping LABELS "unit;mapping")
hac_add_gtest(mapping_occupancy3d_test SOURCES occupancy3d.test.cpp
              LIBS hac::mapping LABELS "unit;mapping")
