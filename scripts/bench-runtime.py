#!/usr/bin/env python3
"""Runs hacfrl's four runtime benchmarks and their CAF peers side by side.

For each workload the hacfrl program and the CAF program run alternately, --rounds
times each. Every program prints one JSON line; the medians per implementation are
compared against the targets in WORKLOADS, printed as a table and written, with every
raw run, to --out.

  scripts/bench-runtime.py --build-dir build/release            # full spec counts
  scripts/bench-runtime.py --quick --rounds 1                   # CI smoke run

Exit status: 0 fine; 1 a program failed (crash, timeout, bad output); 2 bad usage or
build dir; a missing program is skipped, and is an error (1) only with --require-all.
Unmet targets are reported, not treated as failures.
"""

import argparse
import datetime
import json
import os
import platform
import statistics
import subprocess
import sys
from dataclasses import dataclass, field

IMPLS = ("hacfrl", "caf")
# Executable name and the build sub-folder it is expected in, per implementation.
PROGRAM = {
    "hacfrl": ("bench_runtime_{}", os.path.join("bench", "runtime")),
    "caf": ("peer_caf_{}", os.path.join("bench", "peers")),
}


@dataclass
class Metric:
    name: str
    higher_is_better: bool
    min_ratio: float | None = None   # target: ratio (times better than CAF) >= this
    max_value: float | None = None   # target: hacfrl's own median <= this (a cost)


@dataclass
class Workload:
    name: str
    n: int          # the spec's count, passed as --n
    quick_n: int    # the --quick count
    metrics: list[Metric] = field(default_factory=list)


# --n means: round trips, worker actors (100 requests each), actors spawned, token hops.
WORKLOADS = [
    Workload("pingpong", 1_000_000, 100_000, [Metric("round_trips_per_s", True, min_ratio=5)]),
    Workload("request_reply", 10_000, 1_000, [Metric("msgs_per_s", True, min_ratio=5)]),
    Workload("spawn", 100_000, 10_000, [
        Metric("us_per_actor", False, max_value=0.2),
        Metric("rss_bytes_per_actor", False, max_value=128),
    ]),
    Workload("ring", 1_000_000, 100_000, [Metric("hops_per_s", True, min_ratio=5)]),
]


def find_program(build_dir, impl, workload):
    """Path of the impl's executable for workload under build_dir, or None.

    Searches the whole tree by name; prefers a match in the expected sub-folder."""
    pattern, subdir = PROGRAM[impl]
    name = pattern.format(workload)
    matches = []
    for root, dirs, files in os.walk(build_dir):
        dirs[:] = [d for d in dirs if d != "CMakeFiles"]
        if name in files:
            path = os.path.join(root, name)
            if os.access(path, os.X_OK):
                matches.append(path)
    if not matches:
        return None
    expected = [m for m in matches if os.path.dirname(m).endswith(subdir)]
    return sorted(expected or matches, key=os.path.getmtime)[-1]


def run_once(program, impl, workload, n, timeout):
    """Runs one program; returns a run record (ok, result or error, wall time)."""
    command = [program, "--n", str(n)]
    record = {"impl": impl, "command": command, "ok": False, "result": None, "error": None}
    start = datetime.datetime.now()
    try:
        proc = subprocess.run(command, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        record["error"] = f"timed out after {timeout} s"
        return record
    except OSError as exc:
        record["error"] = f"could not start: {exc}"
        return record
    record["wall_s"] = (datetime.datetime.now() - start).total_seconds()
    if proc.returncode != 0:
        tail = proc.stderr.strip().splitlines()[-5:]
        record["error"] = f"exit status {proc.returncode}: " + " | ".join(tail)
        return record
    lines = [line for line in proc.stdout.splitlines() if line.strip()]
    if len(lines) != 1:
        record["error"] = f"expected one JSON line on stdout, got {len(lines)} lines"
        return record
    try:
        result = json.loads(lines[0])
    except json.JSONDecodeError as exc:
        record["error"] = f"stdout is not JSON ({exc}): {lines[0][:200]}"
        return record
    problems = []
    if result.get("bench") != workload.name:
        problems.append(f"bench is {result.get('bench')!r}, expected {workload.name!r}")
    if result.get("impl") != impl:
        problems.append(f"impl is {result.get('impl')!r}, expected {impl!r}")
    for metric in workload.metrics:
        value = result.get(metric.name)
        if not isinstance(value, (int, float)) or isinstance(value, bool):
            problems.append(f"metric {metric.name} missing or not a number")
    record["result"] = result
    if problems:
        record["error"] = "; ".join(problems)
    else:
        record["ok"] = True
    return record


def ratio_of(metric, hacfrl, caf):
    """How many times better hacfrl is: hacfrl/CAF for throughput, CAF/hacfrl for costs."""
    if hacfrl is None or caf is None:
        return None
    numerator, denominator = (hacfrl, caf) if metric.higher_is_better else (caf, hacfrl)
    return numerator / denominator if denominator > 0 else None


def verdict(metric, hacfrl, ratio):
    """True/False when the target can be judged, None when data is missing."""
    if metric.max_value is not None:
        return None if hacfrl is None else hacfrl <= metric.max_value
    if metric.min_ratio is not None:
        return None if ratio is None else ratio >= metric.min_ratio
    return None


def target_text(metric):
    if metric.max_value is not None:
        return f"<= {metric.max_value:g} (abs)"
    return f"ratio >= {metric.min_ratio:g}"


def fmt(value, suffix=""):
    """Three significant digits with k/M/G, '-' for missing."""
    if value is None:
        return "-"
    for scale, unit in ((1e9, "G"), (1e6, "M"), (1e3, "k")):
        if abs(value) >= scale:
            return f"{value / scale:.3g}{unit}{suffix}"
    return f"{value:.3g}{suffix}"


def parse_args():
    parser = argparse.ArgumentParser(
        description="Run hacfrl's runtime benchmarks and the CAF peers side by side.")
    parser.add_argument("--build-dir", default="build/release",
                        help="CMake build dir holding bench/runtime and bench/peers")
    parser.add_argument("--rounds", type=int, default=3, help="runs per program (default 3)")
    parser.add_argument("--out", default="bench-results/runtime.json",
                        help="JSON results file (default bench-results/runtime.json)")
    parser.add_argument("--quick", action="store_true",
                        help="scaled-down counts (about 1/10) for CI smoke runs")
    parser.add_argument("--workloads", default=",".join(w.name for w in WORKLOADS),
                        help="comma-separated subset of: %(default)s")
    parser.add_argument("--timeout", type=float, default=600, help="seconds per run")
    parser.add_argument("--require-all", action="store_true",
                        help="fail (exit 1) when a program is missing instead of skipping it")
    args = parser.parse_args()
    if args.rounds < 1:
        parser.error("--rounds must be at least 1")
    known = {w.name: w for w in WORKLOADS}
    chosen = [name.strip() for name in args.workloads.split(",") if name.strip()]
    unknown = [name for name in chosen if name not in known]
    if unknown or not chosen:
        parser.error(f"unknown workload(s) {unknown}; choose from {sorted(known)}")
    args.workloads = [known[name] for name in chosen]
    return args


def main():
    args = parse_args()
    if not os.path.isdir(args.build_dir):
        print(f"error: build dir {args.build_dir!r} does not exist (see --build-dir)",
              file=sys.stderr)
        return 2

    failed = missing = False
    report = {
        "created": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "host": platform.node(),
        "cpus": os.cpu_count(),
        "build_dir": os.path.abspath(args.build_dir),
        "rounds": args.rounds,
        "quick": args.quick,
        "ratio_definition": "times better for hacfrl: throughput hacfrl/caf, costs caf/hacfrl",
        "workloads": {},
    }
    rows = []
    for workload in args.workloads:
        n = workload.quick_n if args.quick else workload.n
        programs = {impl: find_program(args.build_dir, impl, workload.name) for impl in IMPLS}
        for impl, program in programs.items():
            if program is None:
                missing = True
                name = PROGRAM[impl][0].format(workload.name)
                print(f"[{workload.name}] {impl}: no executable '{name}' under "
                      f"{args.build_dir}; skipped", file=sys.stderr)

        # Interleaved: hacfrl, CAF, hacfrl, CAF, ... so drifting machine load hits both.
        runs = []
        for round_no in range(1, args.rounds + 1):
            for impl in IMPLS:
                if programs[impl] is None:
                    continue
                record = run_once(programs[impl], impl, workload, n, args.timeout)
                record["round"] = round_no
                runs.append(record)
                if record["ok"]:
                    shown = ", ".join(f"{m.name}={fmt(record['result'][m.name])}"
                                      for m in workload.metrics)
                else:
                    failed = True
                    shown = "FAILED: " + record["error"]
                print(f"[{workload.name}] round {round_no}/{args.rounds} {impl}: {shown}",
                      file=sys.stderr)

        threads = {r["impl"]: r["result"].get("threads") for r in runs if r["ok"]}
        if len(set(threads.values())) > 1:
            print(f"[{workload.name}] warning: thread counts differ: {threads}", file=sys.stderr)

        metrics = {}
        for metric in workload.metrics:
            median = {}
            for impl in IMPLS:
                values = [r["result"][metric.name] for r in runs if r["ok"] and r["impl"] == impl]
                median[impl] = statistics.median(values) if values else None
            ratio = ratio_of(metric, median["hacfrl"], median["caf"])
            met = verdict(metric, median["hacfrl"], ratio)
            metrics[metric.name] = {
                "better": "higher" if metric.higher_is_better else "lower",
                "median": median,
                "ratio": ratio,
                "ratio_is": "hacfrl/caf" if metric.higher_is_better else "caf/hacfrl",
                "target": ({"hacfrl_max": metric.max_value} if metric.max_value is not None
                           else {"ratio_min": metric.min_ratio}),
                "met": met,
            }
            rows.append((workload.name, metric.name, fmt(median["hacfrl"]), fmt(median["caf"]),
                         fmt(ratio, "x"), target_text(metric),
                         {True: "yes", False: "NO", None: "n/a"}[met]))
        report["workloads"][workload.name] = {
            "n": n, "programs": programs, "runs": runs, "metrics": metrics}

    header = ("workload", "metric", "hacfrl", "CAF", "ratio", "target", "met?")
    widths = [max(len(row[i]) for row in rows + [header]) for i in range(len(header))]
    for row in [header] + rows:
        print("  ".join(cell.ljust(width) for cell, width in zip(row, widths)).rstrip())
    print(f"medians of {args.rounds} run(s); ratio = times better for hacfrl "
          "(throughput: hacfrl/CAF, costs: CAF/hacfrl); (abs) targets apply to hacfrl's median")

    out_dir = os.path.dirname(args.out)
    if out_dir:
        os.makedirs(out_dir, exist_ok=True)
    with open(args.out, "w", encoding="utf-8") as out:
        json.dump(report, out, indent=2)
        out.write("\n")
    print(f"results written to {args.out}")

    if failed or (missing and args.require_all):
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
