#!/usr/bin/env bash
# Starts, stops and reports the one iceoryx RouDi that the shared-memory transport needs.
#
#   scripts/roudi.sh start  <state-dir>   start RouDi with transport/roudi.toml, unless one runs
#   scripts/roudi.sh stop   <state-dir>   stop it, but only if `start` with this dir started it
#   scripts/roudi.sh status <state-dir>   exit 0 if a RouDi runs (says who started it), 4 if it
#                                          runs but is deadlocked, else 3
#
# Only one RouDi may run on a machine (a second one aborts: fixed lock and socket names), and
# other people's tests may be using one, so `start` reuses a running RouDi and `stop` leaves
# alone any RouDi it did not start (but adopts one a hac::transport::RoudiGuard started, so
# that the guard's last user cannot stop it under our feet). Every command is idempotent.
# Starts and stops are serialised with RoudiGuard (same lock file): a script and a test
# cannot both start one.
#
# Environment: HAC_ROUDI_CONFIG (default transport/roudi.toml), HAC_ROUDI_BIN (default
# iox-roudi on PATH), HAC_ROUDI_TIMEOUT seconds to wait for "ready" (default 20),
# HAC_ROUDI_SHM_MB free MiB that /dev/shm must have before a start (default 200: the config
# needs about 160 MB, see docs/design/transport.md).
set -euo pipefail

root=$(cd "$(dirname "$0")/.." && pwd)
config=${HAC_ROUDI_CONFIG:-$root/transport/roudi.toml}
roudi_bin=${HAC_ROUDI_BIN:-$(command -v iox-roudi || echo /usr/bin/iox-roudi)}
timeout_s=${HAC_ROUDI_TIMEOUT:-20}
need_mb=${HAC_ROUDI_SHM_MB:-200}
# RouDi holds an flock on this file while it runs (iceoryx 2.0: ROUDI_LOCK_NAME in /tmp).
roudi_lock=/tmp/iox-unique-roudi.lock
# Serialises "is one running? then start one" among this script and RoudiGuard.
start_lock=/tmp/hacfrl-roudi-start.lock
# The pid of a RouDi that a RoudiGuard started (its last user stops it).
guard_record=/tmp/hacfrl-roudi-guard.pid

die() { echo "roudi.sh: error: $*" >&2; exit 1; }
say() { echo "roudi.sh: $*"; }

usage() { echo "usage: $0 start|stop|status <state-dir>" >&2; exit 2; }
[ $# -eq 2 ] || usage
cmd=$1
state=$2
pid_file=$state/roudi.pid      # written only when this state dir started RouDi
log_file=$state/roudi.log

# Pids of iox-roudi processes that have not exited (zombies excluded).
live_roudi_pids() {
  local p
  for p in $(pgrep -x iox-roudi 2>/dev/null); do
    [ "$(awk '{print $3}' "/proc/$p/stat" 2>/dev/null)" != "Z" ] && echo "$p"
  done
  return 0
}

# True if some RouDi runs: its lock is held (any RouDi binary), or an iox-roudi process lives.
roudi_running() {
  if [ -e "$roudi_lock" ] && ! flock -n "$roudi_lock" true 2>/dev/null; then return 0; fi
  [ -n "$(live_roudi_pids)" ]
}

# The pid recorded in the state dir, if that process still is an iox-roudi.
owned_pid() {
  [ -f "$pid_file" ] || return 1
  local pid
  pid=$(cat "$pid_file")
  [[ "$pid" =~ ^[0-9]+$ ]] || return 1
  [ "$(cat "/proc/$pid/comm" 2>/dev/null)" = "iox-roudi" ] || return 1
  [ "$(awk '{print $3}' "/proc/$pid/stat" 2>/dev/null)" != "Z" ] || return 1
  echo "$pid"
}

# The context switches of RouDi's thread "Mon+Discover" (it wakes every 100 ms), or nothing.
monitor_switches() {
  local t
  for t in /proc/"$1"/task/*; do
    if [ "$(cat "$t/comm" 2>/dev/null)" = "Mon+Discover" ]; then
      awk '/^(non)?voluntary_ctxt_switches:/ {s += $2} END {print s}' "$t/status" 2>/dev/null
      return 0
    fi
  done
}

# True if RouDi (pid $1) is deadlocked: its monitoring thread has not run for 1 s. iceoryx 2.0
# ends up so when a process is killed inside publish() (iceoryx issue 1711); it then answers
# nobody and ignores SIGTERM. See docs/design/transport.md.
deadlocked() {
  local first now _
  first=$(monitor_switches "$1")
  [ -n "$first" ] || return 1
  for _ in $(seq 1 20); do
    sleep 0.05
    now=$(monitor_switches "$1")
    [ "$now" = "$first" ] || return 1
  done
  return 0
}

# Dies if RouDi (pid $1) is deadlocked, saying how to restart it.
refuse_deadlocked() {
  if deadlocked "$1"; then
    die "RouDi (pid $1) runs but is deadlocked (iceoryx issue 1711, after a process was killed" \
        "inside publish()): nothing can register with it. $2"
  fi
}

shm_free_mb() { df -Pm /dev/shm | awk 'NR==2 {print $4}'; }

start() {
  mkdir -p "$state"
  exec 9>>"$start_lock"
  flock -w 60 9 || die "could not take $start_lock within 60 s"
  local pid
  if pid=$(owned_pid); then
    refuse_deadlocked "$pid" "Restart it: $0 stop $state; $0 start $state"
    say "RouDi already running (pid $pid, started by this state dir)"
    return 0
  fi
  rm -f "$pid_file"
  if roudi_running; then
    # One a RoudiGuard started would be stopped by its last user, maybe in the middle of our
    # run: adopt it instead (the guards then leave it alone, and our stop stops it).
    local guard_pid
    guard_pid=$(cat "$guard_record" 2>/dev/null || true)
    if [[ "$guard_pid" =~ ^[0-9]+$ ]] && [ "$(cat "/proc/$guard_pid/comm" 2>/dev/null)" = "iox-roudi" ]; then
      echo "$guard_pid" >"$pid_file"
      rm -f "$guard_record"
      say "RouDi already running (pid $guard_pid, started by a RoudiGuard); adopted by this state dir"
      return 0
    fi
    pid=$(live_roudi_pids | head -n1)
    [ -z "$pid" ] || refuse_deadlocked "$pid" "It was not started here: kill -9 $pid, then $0 start $state"
    say "RouDi already running (pid ${pid:-unknown}, not started here); reusing it"
    return 0
  fi
  [ -x "$roudi_bin" ] || die "no RouDi binary at '$roudi_bin' (apt-get install iceoryx)"
  [ -r "$config" ] || die "RouDi config '$config' not readable"
  [ -d /dev/shm ] || die "/dev/shm does not exist"
  local free
  free=$(shm_free_mb)
  if [ "${free:-0}" -lt "$need_mb" ]; then
    die "/dev/shm has ${free:-0} MiB free, RouDi needs about $need_mb MiB" \
        "(enlarge it: mount -o remount,size=512M /dev/shm, or docker run --shm-size=512m)"
  fi
  # Its own session: a Ctrl-C on the caller's terminal must not kill the shared RouDi.
  # -m on: dead apps are detected and their ports freed (a blocked publisher is released).
  # -k 2: apps still registered at shutdown get SIGKILL after 2 s.
  # 9>&-: RouDi must not inherit (and so hold forever) the start lock.
  setsid "$roudi_bin" -c "$config" -m on -k 2 -l warning >"$log_file" 2>&1 </dev/null 9>&- &
  pid=$!
  local waited=0 limit=$((timeout_s * 10))
  until grep -q "RouDi is ready for clients" "$log_file" 2>/dev/null; do
    if ! kill -0 "$pid" 2>/dev/null; then
      echo "--- $log_file" >&2
      cat "$log_file" >&2 || true
      die "RouDi exited during start-up (log above)"
    fi
    if [ "$waited" -ge "$limit" ]; then
      kill -TERM "$pid" 2>/dev/null || true
      die "RouDi not ready after ${timeout_s} s (log: $log_file)"
    fi
    sleep 0.1
    waited=$((waited + 1))
  done
  echo "$pid" >"$pid_file"
  say "RouDi started (pid $pid, config $config, log $log_file)"
}

stop() {
  local pid
  exec 9>>"$start_lock"
  flock -w 60 9 || die "could not take $start_lock within 60 s"
  if ! pid=$(owned_pid); then
    rm -f "$pid_file"
    if roudi_running; then
      say "RouDi not started by '$state'; leaving it running"
    else
      say "no RouDi running"
    fi
    return 0
  fi
  kill -TERM "$pid" 2>/dev/null || true
  # RouDi asks registered apps to stop and SIGKILLs them after -k seconds; then it exits.
  local waited=0
  while [ -n "$(owned_pid)" ]; do
    if [ "$waited" -ge 150 ]; then
      say "RouDi (pid $pid) did not stop after 15 s; sending SIGKILL"
      kill -KILL "$pid" 2>/dev/null || true
      break
    fi
    sleep 0.1
    waited=$((waited + 1))
  done
  rm -f "$pid_file"
  say "RouDi stopped (pid $pid)"
}

status() {
  local pid
  if pid=$(owned_pid); then
    deadlocked "$pid" && { say "running but deadlocked (pid $pid, started by '$state')"; return 4; }
    say "running (pid $pid, started by '$state')"
    return 0
  fi
  if roudi_running; then
    pid=$(live_roudi_pids | head -n1)
    [ -n "$pid" ] && deadlocked "$pid" && { say "running but deadlocked (pid $pid, not started by '$state')"; return 4; }
    say "running (pid ${pid:-unknown}, not started by '$state')"
    return 0
  fi
  say "not running"
  return 3
}

case "$cmd" in
  start) start ;;
  stop) stop ;;
  status) status ;;
  *) usage ;;
esac
