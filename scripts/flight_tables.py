#!/usr/bin/env python3
"""Table II / Table III (mean +- sd over trials) from the per-trial folders that
scripts/flight_batch.sh writes (NAME/summary.json). Usage: flight_tables.py DIR"""
import json, math, os, sys

KEYS = [("n_collisions", "N_col", "{:.1f}"), ("completion_percent", "completion %", "{:.1f}"),
        ("time_s", "t [s]", "{:.1f}"), ("distance_m", "d [m]", "{:.1f}"),
        ("mean_speed_mps", "v [m/s]", "{:.2f}"), ("energy_wh", "E [Wh]", "{:.2f}"),
        ("mppi_ms_mean", "t_mppi [ms]", "{:.1f}")]


def stats(vals):
    n = len(vals)
    m = sum(vals) / n
    sd = math.sqrt(sum((v - m) ** 2 for v in vals) / (n - 1)) if n > 1 else 0.0
    return m, sd


def main(d):
    groups = {}
    for name in sorted(os.listdir(d)):
        p = os.path.join(d, name, "summary.json")
        if not os.path.isfile(p):
            continue
        try:
            s = json.load(open(p))
        except Exception:
            continue
        m = s.get("metrics", s)
        group = name.rsplit("_s", 1)[0]
        groups.setdefault(group, []).append((name, m, s.get("stop_reason", "?")))
    print("| case | trials | " + " | ".join(k[1] for k in KEYS) + " | stop reasons |")
    print("|" + "---|" * (len(KEYS) + 3))
    for g, rows in groups.items():
        cells = []
        for key, _, fmt in KEYS:
            vals = [float(r[1].get(key, float("nan"))) for r in rows]
            m, sd = stats(vals)
            cells.append((fmt + " ± " + fmt).format(m, sd))
        reasons = ",".join(sorted(set(r[2] for r in rows)))
        print(f"| {g} | {len(rows)} | " + " | ".join(cells) + f" | {reasons} |")


if __name__ == "__main__":
    main(sys.argv[1])
