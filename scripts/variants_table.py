#!/usr/bin/env python3
"""Markdown table of scripts/eval_variants.sh: one row per case folder of OUT
(trial_NNN/summary.json and trajectory.csv each). Columns: trials, missions
complete, collisions (sum), time, path length (means over the complete missions),
control smoothness (mean |du/dt| per control channel over all trials, from
trajectory.csv's cmd_* columns), MPPI time per iteration (mean of the trials' means)."""
import csv
import json
import pathlib
import statistics
import sys


def mean_sd(v, digits=1):
    if not v:
        return "-"
    if len(v) == 1:
        return f"{v[0]:.{digits}f}"
    return f"{statistics.mean(v):.{digits}f} ± {statistics.stdev(v):.{digits}f}"


def smoothness(path):
    """Mean |du/dt| of every cmd_* column of a trajectory.csv, in its order."""
    with open(path, newline="") as f:
        r = csv.reader(f)
        head = next(r)
        cols = [i for i, h in enumerate(head) if h.startswith("cmd_")]
        ti = head.index("t")
        prev, sums, n = None, [0.0] * len(cols), 0
        for row in r:
            try:
                t = float(row[ti])
                u = [float(row[i]) for i in cols]
            except (ValueError, IndexError):
                continue
            if prev is not None and t > prev[0]:
                dt = t - prev[0]
                for j in range(len(cols)):
                    sums[j] += abs(u[j] - prev[1][j]) / dt
                n += 1
            prev = (t, u)
    return [head[i][4:] for i in cols], [s / n for s in sums] if n else []


def main():
    out = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "out/variants")
    print("| case | trials | complete | N_col (sum) | t [s] (complete) | d [m] (complete) | "
          "mean abs(du/dt) per channel | t_mppi [ms] |")
    print("|---|---|---|---|---|---|---|---|")
    for case in sorted(p for p in out.iterdir() if p.is_dir()):
        rows, smooth, names = [], [], []
        for d in sorted(case.glob("trial_*")):
            try:
                rows.append(json.loads((d / "summary.json").read_text()))
            except (OSError, ValueError):
                continue
            tr = d / "trajectory.csv"
            if tr.exists():
                names, s = smoothness(tr)
                if s:
                    smooth.append(s)
        if not rows:
            continue
        m = [r.get("metrics", r) for r in rows]
        done = [x for x in m if x.get("mission_complete", 0) >= 1 or x.get("success", 0) >= 1]
        col = sum(x.get("n_collisions", 0) for x in m)
        sm = " / ".join(f"{statistics.mean(c):.3g}" for c in zip(*smooth)) if smooth else "-"
        print(f"| {case.name} | {len(m)} | {len(done)}/{len(m)} | {col:.0f} | "
              f"{mean_sd([x['time_s'] for x in done if 'time_s' in x])} | "
              f"{mean_sd([x['distance_m'] if 'distance_m' in x else x.get('path_length_m', 0) for x in done])} | "
              f"{sm} ({', '.join(names)}) | {mean_sd([x['mppi_ms_mean'] for x in m if 'mppi_ms_mean' in x], 2)} |")


if __name__ == "__main__":
    main()
