#!/usr/bin/env python3
"""Summarises `mppi_run --trials` folders of ground scenarios as Markdown table rows.

For each folder (a --trials output: trial_*/summary.json) prints one row: the label,
trials, successes, collisions (summed), then mean ± sd over the trials of the metrics
named by --metrics (summary.json keys of ground_sim and the core).

Usage: scripts/ground_trials_table.py [--metrics k1,k2,...] LABEL=FOLDER [LABEL=FOLDER ...]
"""
import glob
import json
import math
import os
import sys

DEFAULT = "time_s,path_length_m,reverse_distance_m,reverse_time_share,min_clearance_m,mppi_ms_mean"


def stats(v):
    if not v:
        return "-"
    m = sum(v) / len(v)
    sd = math.sqrt(sum((x - m) ** 2 for x in v) / (len(v) - 1)) if len(v) > 1 else 0.0
    digits = 3 if abs(m) < 1 else (2 if abs(m) < 10 else 1)
    return "%.*f ± %.*f" % (digits, m, digits, sd)


def main(argv):
    metrics = DEFAULT.split(",")
    args = []
    i = 0
    while i < len(argv):
        if argv[i] == "--metrics":
            metrics = argv[i + 1].split(",")
            i += 2
            continue
        args.append(argv[i])
        i += 1
    print("| case | trials | successes | collisions | " + " | ".join(metrics) + " |")
    print("|---" * (4 + len(metrics)) + "|")
    for a in args:
        label, folder = a.split("=", 1)
        rows = []
        for f in sorted(glob.glob(os.path.join(folder, "trial_*", "summary.json"))):
            with open(f) as fh:
                d = json.load(fh)
            rows.append(d.get("metrics", d))
        succ = sum(1 for r in rows if r.get("success", 0) >= 1)
        coll = sum(int(r.get("n_collisions", 0)) for r in rows)
        cells = [stats([r[m] for r in rows if m in r]) for m in metrics]
        print("| %s | %d | %d | %d | %s |" % (label, len(rows), succ, coll, " | ".join(cells)))


if __name__ == "__main__":
    main(sys.argv[1:])
