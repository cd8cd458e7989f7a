#!/usr/bin/env bash
# The README's run command: installs what is needed, builds hacfrl (Release) and runs its
# main job on the embedded default warehouse. Arguments go to `hacfrl run`.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh >/dev/null
cmake -S . -B build/release -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build/release -j"$(nproc)" --target hacfrl
exec build/release/apps/hacfrl/hacfrl run "$@"
