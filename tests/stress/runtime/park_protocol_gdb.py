# gdb -batch -nx -x park_protocol_gdb.py --args runtime_stress_park_protocol
#     --gtest_filter=ParkProtocol.WakeMeantForAWithdrawnParkIsNotLost
#
# Forces one interleaving of ActorSystem::park() and ActorSystem::notify_work() (see
# park_protocol_test.cpp) by holding and releasing threads with scheduler-locking. The
# three breakpoints are found by the text of their lines in actor_system.cpp, so the
# script follows the source as it moves; if a line is gone, the test is skipped (exit 77).
# Exits with the test program's exit code.
import os
import re
import signal
import threading

import gdb

SKIP = 77
SRC = os.environ.get("HAC_RUNTIME_SOURCE", "")


def find_line(text):
    with open(SRC) as f:
        for i, line in enumerate(f, 1):
            if text in line:
                return i
    return None


def quit_with(code, why):
    print(f"[park_protocol_gdb] {why}; exit {code}", flush=True)
    gdb.execute(f"quit {code}")


if not SRC or not os.path.exists(SRC):
    quit_with(SKIP, "HAC_RUNTIME_SOURCE not set")

park_check = find_line("if (work_visible() || impl_->stopping.load(")
claim_store = find_line("target.wake.store(1")
if not (park_check and claim_store):
    quit_with(SKIP, "protocol lines not found in actor_system.cpp (code changed): skipped")

for cmd in ("set pagination off", "set confirm off", "set breakpoint pending on",
            "set print thread-events off", "set print inferior-events off",
            "handle SIGINT stop print nopass", "handle SIGURG nostop noprint pass"):
    gdb.execute(cmd)

state = {"bp": None, "thread": None, "exit": None, "signal": None}


def on_stop(ev):
    state["thread"] = gdb.selected_thread().num if gdb.selected_thread() else None
    state["bp"] = ev.breakpoints[0] if isinstance(ev, gdb.BreakpointEvent) else None
    state["signal"] = ev.stop_signal if isinstance(ev, gdb.SignalEvent) else None


def on_exit(ev):
    state["exit"] = ev.exit_code if hasattr(ev, "exit_code") else -1


gdb.events.stop.connect(on_stop)
gdb.events.exited.connect(on_exit)

base = os.path.basename(SRC)
bp_marker = gdb.Breakpoint("hac_gdb_marker")
bp_park = gdb.Breakpoint(f"{base}:{park_check}")


def claim_store_address():
    """The `wake.store(1)` in notify_work, by instruction: after the claiming CAS, the first
    store of the constant 1. Optimised code has no reliable line entry for it."""
    try:
        asm = gdb.execute("disassemble 'hac::ActorSystem::notify_work'", to_string=True)
    except gdb.error:
        return None
    seen_cas = False
    for line in asm.splitlines():
        if "cmpxchg" in line:
            seen_cas = True
        elif seen_cas and re.search(r"mov[l]?\s+\$0x1,", line):
            m = re.search(r"(0x[0-9a-f]+)", line)
            return m.group(1) if m else None
    return None


gdb.execute("starti", to_string=True)  # load the program so its code can be disassembled
addr = claim_store_address()
bp_claim = gdb.Breakpoint(f"*{addr}" if addr else f"{base}:{claim_store}")
bp_claim.enabled = False
print(f"[park_protocol_gdb] claim breakpoint at {addr or f'line {claim_store}'}", flush=True)
bp_park.enabled = False


def marker_step():
    return int(gdb.parse_and_eval("step"))


def resume(thread_num=None, timeout=20.0):
    """continue; with thread_num, only that thread runs. SIGINT after `timeout`."""
    if thread_num is None:
        gdb.execute("set scheduler-locking off")
    else:
        gdb.execute("set scheduler-locking on")
        gdb.execute(f"thread {thread_num}", to_string=True)
    pid = gdb.selected_inferior().pid
    t = threading.Timer(timeout, lambda: os.kill(pid, signal.SIGINT))
    t.start()
    try:
        gdb.execute("continue", to_string=True)
    finally:
        t.cancel()
    if state["exit"] is not None:
        quit_with(state["exit"] if state["exit"] != 0 else 0,
                  "program exited during the choreography")


def at(bp):
    return state["bp"] is not None and state["bp"].number == bp.number


gdb.execute("continue", to_string=True)
if not (at(bp_marker) and marker_step() == 1):
    quit_with(2, "did not reach marker 1")
MAIN = state["thread"]

# Step 1: W parks and is held after its fence; main runs on to marker 2.
bp_park.enabled = True
resume()
W = None
if at(bp_park):
    W = state["thread"]
    resume(MAIN)
    if not (at(bp_marker) and marker_step() == 2):
        quit_with(2, "main did not reach marker 2")
elif at(bp_marker) and marker_step() == 2:
    others = [t.num for t in gdb.selected_inferior().threads() if t.num != MAIN]
    if len(others) != 1:
        quit_with(2, f"expected one worker thread, found {others}")
    W = others[0]
    resume(W)
    if not at(bp_park):
        quit_with(2, "worker did not park")
else:
    quit_with(2, "unexpected stop after marker 1")
bp_park.enabled = False

# Step 2: main sends; notify_work claims W and is held before wake.store(1).
bp_claim.enabled = True
resume(MAIN)
if not at(bp_claim):
    quit_with(2, "main did not reach the claim in notify_work")
bp_claim.enabled = False

# Step 3: W withdraws, runs the actor, searches and parks again: it blocks in its futex
# wait, so it is interrupted after 3 s. (A fixed runtime may instead block in the first
# park, waiting for the claimed wake: the same interrupt covers that.)
resume(W, timeout=3.0)
print("[park_protocol_gdb] worker after step 3:\n" + gdb.execute("bt 4", to_string=True), flush=True)

# Step 4: main's late wake.store(1) lands in W's second park; main goes on to marker 3.
resume(MAIN)
if not (at(bp_marker) and marker_step() == 3):
    quit_with(2, "main did not reach marker 3")

# Step 5: everyone runs; at marker 4 the counters are printed; the test then checks that
# later sends are still handled.
resume(timeout=60.0)
if at(bp_marker) and marker_step() == 4:
    gdb.execute("up", to_string=True)
    for expr in ("searching", "sleepers"):
        try:
            v = gdb.parse_and_eval(f"(*(hac::ActorSystem::Impl**)&sys.impl_)->{expr}._M_i")
            print(f"[park_protocol_gdb] {expr} = {int(v) & 0xFFFFFFFFFFFFFFFF:#x}", flush=True)
        except gdb.error as e:
            print(f"[park_protocol_gdb] cannot read {expr}: {e}", flush=True)
    bp_marker.enabled = False
    resume(timeout=60.0)
quit_with(2, "program did not exit")
