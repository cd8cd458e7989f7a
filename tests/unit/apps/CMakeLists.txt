# Tests of the hacfrl command: they run the built binary (HACFRL_BIN) with good and bad
# inputs and check exit codes, messages and the files written.
find_package(nlohmann_json 3 REQUIRED)
hac_add_gtest(hacfrl_cli_tests SOURCES cli_test.cpp
              LIBS hac::fleet nlohmann_json::nlohmann_json LABELS "unit;apps" TIMEOUT 300)
target_compile_definitions(hacfrl_cli_tests PRIVATE HACFRL_BIN="$<TARGET_FILE:hacfrl>")
add_dependencies(hacfrl_cli_tests hacfrl)
