#!/usr/bin/env bash
# Runs the generated completion sets of Phase 2 (docs/design/phase2.md, "What this does not
# do"): for each seed N in FROM..TO, 2,000 generated warehouses and fleets
# (HAC_COMPLETION_RUNS=2000 HAC_COMPLETION_SEED=N), JOBS seeds at a time. Prints the seeds
# that left a case unfinished, with its size, and the total.
#
#   scripts/completion-sets.sh 1 400                 # 800,000 cases, about 7 min on 2 cores
#   scripts/completion-sets.sh --build-dir build/dbg --unfinished-dir /tmp/cases 30 30
#
# --unfinished-dir DIR writes each unfinished case's configuration there, for
# `hacfrl run --config`. Exit status: 0 measured (unfinished cases are a result, not an
# error); 1 a test binary failed or printed no result; 2 bad usage.
set -euo pipefail

build_dir=build/release
unfinished_dir=""
usage() { echo "usage: $0 [--build-dir DIR] [--unfinished-dir DIR] FROM TO [JOBS]" >&2; exit 2; }
while [[ $# -gt 0 && $1 == --* ]]; do
  case $1 in
    --build-dir) [[ $# -ge 2 ]] || usage; build_dir=$2; shift 2 ;;
    --unfinished-dir) [[ $# -ge 2 ]] || usage; unfinished_dir=$2; shift 2 ;;
    *) usage ;;
  esac
done
[[ $# -ge 2 && $# -le 3 ]] || usage
from=$1 to=$2 jobs=${3:-2}
for v in "$from" "$to" "$jobs"; do [[ $v =~ ^[0-9]+$ ]] || { echo "$0: not a number: $v" >&2; exit 2; }; done
(( from <= to && jobs >= 1 )) || { echo "$0: need FROM <= TO and JOBS >= 1" >&2; exit 2; }
bin=$build_dir/tests/stress/actors/fleet_stress_reservation_properties
[[ -x $bin ]] || { echo "$0: no test binary $bin (build the tests first)" >&2; exit 2; }
if [[ -n $unfinished_dir ]]; then mkdir -p "$unfinished_dir"; export HAC_UNFINISHED_DIR=$unfinished_dir; fi

out=$(mktemp)
trap 'rm -f "$out"' EXIT
export bin
# One line per seed: "seed N: K of 2000 runs ended every task; unfinished: [...]", or FAILED.
seq "$from" "$to" | xargs -P "$jobs" -I{} bash -c '
  line=$(HAC_COMPLETION_RUNS=2000 HAC_COMPLETION_SEED={} "$bin" --gtest_filter="ReservationCompletion.At*" 2>&1 | grep "runs ended" || true)
  if [[ -z $line ]]; then echo "seed {}: FAILED (no result)"; else echo "seed {}: $line"; fi' > "$out"
grep -v " 2000 of 2000 " "$out" | sort -t: -k1,1 -V || true
failed=$(grep -c FAILED "$out" || true)
unfinished=$(awk '$3 ~ /^[0-9]+$/ && $4 == "of" { n += $5 - $3 } END { print n + 0 }' "$out")
echo "unfinished: $unfinished of $(( (to - from + 1) * 2000 )) cases (seeds $from to $to)"
(( failed == 0 )) || { echo "$0: $failed seeds gave no result" >&2; exit 1; }
