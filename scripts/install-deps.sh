#!/usr/bin/env bash
# Installs every Debian package hacfrl needs to build, test and benchmark.
# Idempotent: packages already present are skipped, and `apt-get update` runs
# at most once per invocation (and not at all when nothing is missing).
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config git ca-certificates
  # shared-memory transport
  iceoryx libiceoryx-posh-dev libiceoryx-hoofs-dev
  # planning: OMPL needs the three Boost libraries it links but does not depend on
  libompl-dev libboost-serialization-dev libboost-filesystem-dev libboost-system-dev
  # mapping: 3D occupancy and distance maps
  liboctomap-dev libdynamicedt3d-dev
  # numerics and logging
  libeigen3-dev libspdlog-dev libfmt-dev
  # across machines
  cyclonedds-dev cyclonedds-tools
  # tests and benchmarks
  libgtest-dev libgmock-dev libbenchmark-dev librapidcheck-dev
  # command line, configuration and results
  libcli11-dev nlohmann-json3-dev libyaml-cpp-dev zlib1g-dev
  # assignment (optimal allocator) and graphs
  liblemon-dev libboost-graph-dev
  # peer actor runtime for the benchmarks
  libcaf-dev
  # plots of learning curves
  gnuplot-nox
  # benchmark runner and plots
  python3
  # tooling
  clang-format clang-tidy
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

if [ "$(id -u)" -ne 0 ]; then SUDO=sudo; else SUDO=; fi
echo "install-deps: installing ${#missing[@]} packages: ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
