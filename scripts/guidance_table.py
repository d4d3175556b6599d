#!/usr/bin/env python3
"""Markdown table of a guidance evaluation (scripts/eval_guidance.sh): one row per
case folder of OUT (trial_NNN/summary.json each). Columns: trials, collisions (sum),
missions complete, completion %, time, distance, mean speed (means over all trials),
longest time without progress (guidance runs: the provider's figure), recoveries (sum),
given up (mission_failed), mean MPPI iteration, highest true speed of any trial."""
import json
import pathlib
import statistics
import sys


def mean_sd(v):
    if not v:
        return "-"
    if len(v) == 1:
        return f"{v[0]:.1f}"
    return f"{statistics.mean(v):.1f} ± {statistics.stdev(v):.1f}"


def main():
    out = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "out/guidance_eval")
    print("| case | trials | N_col (sum) | missions complete | completion % | t [s] | d [m] | v [m/s] | "
          "longest no progress [s] | recoveries (sum) | given up | t_mppi [ms] | max speed [m/s] |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for case in sorted(p for p in out.iterdir() if p.is_dir()):
        rows = []
        for f in sorted(case.glob("trial_*/summary.json")) or sorted(case.glob("summary.json")):  # --trials 1
            try:
                rows.append(json.loads(f.read_text()))
            except (OSError, ValueError):
                pass
        if not rows:
            continue
        m = [r.get("metrics", {}) for r in rows]
        g = lambda k: [x[k] for x in m if isinstance(x.get(k), (int, float))]
        complete = sum(1 for x in m if x.get("mission_complete") == 1)
        gave_up = sum(1 for r in rows if r.get("status") == "mission_failed")
        nop = g("guidance_longest_no_progress_s")
        rec = g("guidance_recoveries")
        vmax = g("max_speed_mps")
        print(f"| {case.name} | {len(rows)} | {int(sum(g('n_collisions')))} | {complete}/{len(rows)} | "
              f"{mean_sd(g('completion_percent'))} | {mean_sd(g('time_s'))} | {mean_sd(g('distance_m'))} | "
              f"{mean_sd2(g('mean_speed_mps'))} | "
              f"{(f'{max(nop):.1f} (max)' if nop else '-')} | {int(sum(rec)) if rec else '-'} | {gave_up} | "
              f"{mean_sd(g('mppi_ms_mean'))} | {(f'{max(vmax):.2f} (max)' if vmax else '-')} |")


def mean_sd2(v):
    if not v:
        return "-"
    if len(v) == 1:
        return f"{v[0]:.2f}"
    return f"{statistics.mean(v):.2f} ± {statistics.stdev(v):.2f}"


if __name__ == "__main__":
    main()
