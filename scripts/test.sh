#!/usr/bin/env bash
# The README's test command. On a fresh Debian 12 machine (as root) it installs what the
# project needs, builds everything, runs every test through CTest, proves that an outside
# CMake project can use find_package(hacfrl), runs the runtime's tests under
# ThreadSanitizer and AddressSanitizer+UBSan, and the fleet's (Phases 1-3) under
# AddressSanitizer+UBSan. Exit status 0 means everything passed.
#
#   scripts/test.sh            everything (what CI runs)
#   scripts/test.sh --quick    the Release build and its tests only
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD
quick=0
[ "${1:-}" = "--quick" ] && quick=1
jobs=$(nproc)

step() { printf '\n=== %s\n' "$*"; }

step "packages"
"$root/scripts/install-deps.sh"

step "build (Release)"
cmake -S . -B build/release -G Ninja -DCMAKE_BUILD_TYPE=Release -DHAC_BUILD_BENCH=ON >/dev/null
cmake --build build/release -j"$jobs"

# Tests that use shared memory need a RouDi; scripts/roudi.sh starts one (and stops it).
if [ -x scripts/roudi.sh ]; then
  step "RouDi"
  scripts/roudi.sh start build/roudi
  trap 'scripts/roudi.sh stop build/roudi' EXIT
fi

step "tests (Release)"
ctest --test-dir build/release -j2 --output-on-failure --no-tests=error

if [ "$quick" = 1 ]; then exit 0; fi

step "find_package(hacfrl) from an outside project"
rm -rf build/install build/consumer
cmake --install build/release --prefix "$root/build/install" >/dev/null
cmake -S examples/consumer -B build/consumer -G Ninja -DCMAKE_PREFIX_PATH="$root/build/install" >/dev/null
cmake --build build/consumer
build/consumer/hac_consumer

step "runtime tests under ThreadSanitizer"
cmake -S . -B build/tsan -G Ninja -DHAC_RUNTIME_ONLY=ON -DHAC_SANITIZE=thread \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo -DHAC_BUILD_BENCH=OFF >/dev/null
cmake --build build/tsan -j"$jobs"
TSAN_OPTIONS="halt_on_error=1 second_deadlock_stack=1" \
  ctest --test-dir build/tsan -j2 --output-on-failure --no-tests=error -L runtime

step "runtime tests under AddressSanitizer + UndefinedBehaviorSanitizer"
cmake -S . -B build/asan -G Ninja -DHAC_RUNTIME_ONLY=ON -DHAC_SANITIZE=address,undefined \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo -DHAC_BUILD_BENCH=OFF >/dev/null
cmake --build build/asan -j"$jobs"
ASAN_OPTIONS="detect_leaks=1" UBSAN_OPTIONS="print_stacktrace=1" \
  ctest --test-dir build/asan -j2 --output-on-failure --no-tests=error -L runtime

step "fleet tests (Phases 1-3, whole runs) under AddressSanitizer + UndefinedBehaviorSanitizer"
# The fleet's unit, Phase 2 and simulation tests and the deadlock and fault scenarios (not the
# apps, transport or stress suites: the runtime's are above, and CI time is bounded).
fleet_tests="tests/unit/actors/fleet_unit_tests tests/unit/actors/fleet_phase2_tests
  tests/unit/actors/fleet_simulation_tests tests/integration/actors/fleet_deadlock_tests
  tests/integration/actors/fleet_fault_tests"
cmake -S . -B build/asan-fleet -G Ninja -DHAC_SANITIZE=address,undefined \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo -DHAC_BUILD_BENCH=OFF >/dev/null
# shellcheck disable=SC2086 # word splitting wanted: one target per test
cmake --build build/asan-fleet -j"$jobs" --target $(for t in $fleet_tests; do basename "$t"; done)
for t in $fleet_tests; do
  ASAN_OPTIONS="detect_leaks=1" UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1" \
    "build/asan-fleet/$t" --gtest_brief=1
done

step "all tests passed"
