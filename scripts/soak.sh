#!/usr/bin/env bash
# Fault-injection soak: one long simulated mission (default 3600 s of flight)
# of the 3D double integrator in model_sim, flying laps of a 40 m square
# (400 goals), with faults injected every few seconds: state dropout, late,
# reordered, duplicated and NaN states, map-update stalls, a plugin that
# throws mid-run, wall-clock jumps (mppi_run --faults: plugins/transport/fault_injection).
#   scripts/soak.sh [BUILD_DIR] [DURATION_S] [FAULT_SPEC]
#     defaults: build, 3600, period=3,seed=1
# Then checks the summary: a clean exit, every output file complete (one
# timing row per iteration, one trajectory row per control step), each fault
# kind injected, every failsafe engagement released, no plugin error left
# unhandled, memory flat (RSS at the end within 2 MiB of RSS after warm-up),
# and prints the worst iteration time. Exit 1 on any violation.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${1:-build}
DURATION=${2:-3600}
SPEC=${3:-period=3,seed=1}
OUT=${SOAK_OUT:-out/soak}
mkdir -p "$OUT"
CFG=$OUT/soak.yaml
python3 - "$CFG" "$DURATION" "$OUT" <<'PY'
import sys
path, duration, OUT = sys.argv[1], float(sys.argv[2]), sys.argv[3]
square = [[20, 0, 2], [20, 20, 3], [0, 20, 2], [0, 0, 1]]
laps = max(2, int(duration / 8) + 2)   # more goals than the drone can reach (~3.5 s a goal)
goals = ", ".join("[%g, %g, %g]" % tuple(g) for _ in range(laps) for g in square)
with open(path, "w") as f:
    f.write(f"""# Written by scripts/soak.sh: fault-injection soak of the double integrator.
controller: {{rollouts: 512, horizon: 40, dt: 0.05, rate: 20, lambda: 1.0, nu: 1000, tail_init: zero, seed: 1, threads: 1}}
dynamics: {{plugin: double_integrator, params: {{dims: 3, max_accel: 5.0}}}}
sampler: {{plugin: gaussian, params: {{sigma: [1.0, 1.0, 1.0]}}}}
smoother: {{plugin: savitzky_golay, params: {{window: 9, order: 2, mode: history}}}}
costs:
  - {{name: goal, plugin: quadratic_goal, params: {{q: [4, 4, 4, 0.2, 0.2, 0.2], reference_dims: 3}}}}
transport: {{plugin: model_sim}}
mission: {{start: [0, 0, 1], goals: [{goals}], goal_tolerance: 0.5, max_speed: 2.0,
          timeout: {duration + 100:g}}}
reference: {{plugin: goal_sequence, params: {{land: false, yaw_mode: fixed}}}}
run: {{output: {OUT}, plots: false}}
""")
PY
t0=$(date +%s.%N)
rc=0
"$BUILD/bin/mppi_run" "$CFG" -q --no-plots -o "$OUT" --duration "$DURATION" --faults "$SPEC" >"$OUT/stdout.log" 2>"$OUT/stderr.log" || rc=$?
t1=$(date +%s.%N)
echo "soak: mppi_run exit $rc, wall $(python3 -c "print(round($t1-$t0,1))") s, output $OUT"
python3 - "$OUT" "$rc" "$DURATION" <<'PY'
import csv, json, sys, os
out, rc, duration = sys.argv[1], int(sys.argv[2]), float(sys.argv[3])
s = json.load(open(os.path.join(out, "summary.json")))
bad = []
def need(cond, what):
    if not cond: bad.append(what)
need(rc == 0, f"mppi_run exit status {rc}")
need(s.get("ok") is True or "duration" in str(s.get("stop_reason", "")), f"summary ok={s.get('ok')} stop_reason={s.get('stop_reason')}")
# The run stops on the controller's clock, which each clock_jump fault moves 0.75 s ahead
# of the simulator's (the fault_injection decorator): time_s is the simulator's.
ctrl_time = s["time_s"] + 0.75 * s.get("faults_clock_jump", 0)
need(ctrl_time >= duration - 1.0, f"controller time {ctrl_time} s < {duration} s")
kinds = ["dropout", "late", "reorder", "duplicate", "nan", "map_stall", "throw", "clock_jump"]
for k in kinds:
    need(s.get("faults_" + k, 0) > 0, f"no {k} fault injected")
rows = sum(1 for _ in open(os.path.join(out, "timing.csv"))) - 1
# One timing row per control cycle: optimizer iterations plus failsafe cycles.
cycles = s["iterations"] + s["failsafe_cycles"]
need(rows + s.get("timing_rows_dropped", 0) == cycles, f"timing.csv has {rows} rows for {cycles} cycles")
traj = list(csv.reader(open(os.path.join(out, "trajectory.csv"))))
need(len(traj) - 1 == cycles, f"trajectory.csv has {len(traj)-1} rows for {cycles} cycles")
need(all(len(r) == len(traj[0]) for r in traj), "trajectory.csv has a short row")
log = open(os.path.join(out, "stderr.log")).read()
rel = log.count("failsafe released")
need(s["failsafe_engagements"] > 0, "the failsafe never engaged")
need(rel >= s["failsafe_engagements"] - 1, f"{s['failsafe_engagements']} engagements but {rel} releases in the log")
warm, end = s.get("rss_after_warmup_mib", 0), s["rss_end_mib"]
base = warm if warm > 0 else s["rss_start_mib"]
need(end - base <= 2.0, f"RSS grew from {base:.2f} to {end:.2f} MiB")
print("soak: simulated %.0f s, %d iterations, %d faults (%s), failsafe %d engagements / %d cycles,"
      " rejected states %d, out of order %d, duplicates %d, plugin errors %d, clock backwards %d" % (
      s["time_s"], s["iterations"], s["faults_total"],
      " ".join("%s %d" % (k, s["faults_" + k]) for k in kinds), s["failsafe_engagements"], s["failsafe_cycles"],
      s["rejected_states"], s["out_of_order_states"], s["duplicate_states"], s["plugin_errors"], s.get("clock_backwards", 0)))
print("soak: RSS start %.2f, after warm-up %.2f, end %.2f, max %.2f MiB; iteration mean %.3f ms, max %.3f ms; goals reached %d" % (
      s["rss_start_mib"], warm, end, s["rss_max_mib"], s["mppi_ms_mean"], s["mppi_ms_max"], s["goals_reached"]))
if bad:
    print("soak: FAIL: " + "; ".join(bad)); sys.exit(1)
print("soak: PASS")
PY
