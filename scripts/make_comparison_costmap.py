#!/usr/bin/env python3
"""Writes the MPPI comparison task's costmap as a map_server map (YAML + binary PGM, mode raw).

The task (MPPI-Generic's comparison against Nav2's MPPI): an 11 m x 11 m costmap at
0.1 m cells, origin (0, 0), free cells 0, three square obstacles of cost 250 whose
cells start at (8, 8), (4, 6), (6, 5) m with sides 0.4, 0.5, 0.3 m. Cell indices are
computed as the task's code does, in float32: int(position / resolution) and
int(side / resolution) cells from there.

In raw mode a pixel value is the cell value; with `map_values: cost` the
`obstacles` cost reads it as the costmap value itself (250 stays 250).

Usage: scripts/make_comparison_costmap.py [output folder, default config/maps]
"""
import os
import struct
import sys


def f32(v):
    return struct.unpack("f", struct.pack("f", v))[0]


def cells(a, res):
    # float32 division then truncation, as `int obs_x = pos_x / resolution` with floats
    return int(f32(f32(a) / f32(res)))


RES = 0.1
N = cells(11.0, RES)
OBSTACLES = [((8.0, 8.0), 0.4), ((4.0, 6.0), 0.5), ((6.0, 5.0), 0.3)]
COST = 250


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "..", "config", "maps")
    os.makedirs(out, exist_ok=True)
    grid = [[0] * N for _ in range(N)]  # grid[iy][ix], iy = 0 at the minimum y
    for (x, y), side in OBSTACLES:
        x0, y0, n = cells(x, RES), cells(y, RES), cells(side, RES)
        for iy in range(y0, y0 + n):
            for ix in range(x0, x0 + n):
                grid[iy][ix] = COST
    name = "comparison_costmap"
    with open(os.path.join(out, name + ".pgm"), "wb") as f:
        f.write(b"P5\n# MPPI comparison task costmap (raw cell values)\n%d %d\n255\n" % (N, N))
        for row in range(N):  # image row 0 is the top (max y)
            f.write(bytes(grid[N - 1 - row]))
    with open(os.path.join(out, name + ".yaml"), "w") as f:
        f.write("# The MPPI comparison task's costmap (scripts/make_comparison_costmap.py).\n"
                "# mode raw: each pixel value is the cell's costmap value (read with map_values: cost).\n"
                "image: %s.pgm\nresolution: %.1f\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n"
                "occupied_thresh: 0.65\nfree_thresh: 0.196\nmode: raw\n" % (name, RES))


if __name__ == "__main__":
    main()
