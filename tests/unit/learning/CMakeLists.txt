hac_add_gtest(test_learning
  SOURCES
    algorithm2_test.cpp
    bid_policy_test.cpp
    gradient_check_test.cpp
    learning_curve_test.cpp
    mine_blast_test.cpp
    policy_file_test.cpp
    ppo_test.cpp
    rng_test.cpp
    stats_test.cpp
  LIBS hac::learning
  LABELS "unit;learning")

# Its own executable: it replaces malloc to count heap allocations during evaluate().
hac_add_gtest(test_learning_allocation
  SOURCES evaluate_allocation_test.cpp
  LIBS hac::learning
  LABELS "unit;learning")
