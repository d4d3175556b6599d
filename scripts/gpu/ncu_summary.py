#!/usr/bin/env python3
# Per-kernel medians of an Nsight Compute --csv file (scripts/gpu/run_device.sh, phases profile
# and ground_profile): one row per (grid size, kernel name), one column per metric.
import csv, sys, collections, statistics
rows = [r for r in csv.reader(open(sys.argv[1])) if len(r) > 10]
if not rows: sys.exit("no ncu rows")
h = rows[0]; ki = h.index("Kernel Name"); vi = h.index("Metric Value"); gi = h.index("Grid Size") if "Grid Size" in h else None
ui = h.index("Metric Unit") if "Metric Unit" in h else None
scale = {"nsecond": 1e-3, "ns": 1e-3, "usecond": 1.0, "us": 1.0, "msecond": 1e3, "ms": 1e3}
mi = h.index("Metric Name")
d = collections.defaultdict(lambda: collections.defaultdict(list))
for r in rows[1:]:
    try: val = float(r[vi].replace(",", ""))
    except ValueError: continue
    if r[mi] == "gpu__time_duration.sum": val *= scale.get(r[ui] if ui is not None else "ns", 1e-3)
    d[(r[gi] if gi is not None else "", r[ki][:48])][r[mi]].append(val)
names = sorted({m for v in d.values() for m in v})
print("grid               kernel                                           " + "  ".join(n.split("__")[-1][:22] for n in names))
for (g, k), v in sorted(d.items()):
    print(f"{g:18s} {k:48s} " + "  ".join(f"{statistics.median(v[n]):22.4g}" if n in v else " " * 22 for n in names))
