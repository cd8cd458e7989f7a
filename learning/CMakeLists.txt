# learning: phi_theta (GRU + Gaussian policy and value towers), Mine Blast initialisation, PPO
# fine-tuning, the versioned weights file and learning-curve output. Pure ML: no actors, no
# robots; the simulator that scores candidates and collects rollouts lives elsewhere.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)

hac_add_module(learning
  SOURCES
    hac/learning/adam.cpp
    hac/learning/bid_policy.cpp
    hac/learning/error.cpp
    hac/learning/learning_curve.cpp
    hac/learning/mine_blast.cpp
    hac/learning/policy_file.cpp
    hac/learning/ppo.cpp
    hac/learning/rng.cpp
    hac/learning/stats.cpp
  PUBLIC_DEPS Eigen3::Eigen)

# Lets GCC vectorise the clamps of the tanh kernel (no value changes: FP traps are never enabled).
set_source_files_properties(hac/learning/bid_policy.cpp PROPERTIES COMPILE_OPTIONS -fno-trapping-math)
