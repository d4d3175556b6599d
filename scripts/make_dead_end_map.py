#!/usr/bin/env python3
"""Writes the Ackermann dead-end map (config/ground_ackermann_dead_end.yaml) as a map_server map.

A walled 10 m x 9 m map at 0.05 m cells, origin (0, 0): a yard (y < 4) and, off
its top side, a dead-end corridor 1.4 m wide (x 6.3 .. 7.7) that ends at y = 8.
The corridor is narrower than twice the turning radius of the scenario's car
(0.8 m) plus its body, so a car that faces the corridor's end turns round only
by reversing out of it. A pillar (x 2.0 .. 2.8, y 1.2 .. 2.8) stands in the yard.
Occupied pixels 0, free 254 (trinary, negate 0).

Usage: scripts/make_dead_end_map.py [output folder, default config/maps]
"""
import os
import sys

RES = 0.05
W, H = 10.0, 9.0
WALL = 0.2


def occupied(x, y):
    if x < WALL or y < WALL or x > W - WALL or y > H - WALL:
        return True  # the outer wall
    if y >= 4.0:  # above the yard: solid except the corridor
        return not (6.3 <= x <= 7.7 and y <= 8.0)
    if 2.0 <= x <= 2.8 and 1.2 <= y <= 2.8:
        return True  # the pillar
    return False


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else "config/maps"
    nx, ny = int(round(W / RES)), int(round(H / RES))
    rows = []
    for r in range(ny):  # row 0 is the top of the image (largest y)
        y = (ny - 1 - r + 0.5) * RES
        rows.append(bytes(0 if occupied((c + 0.5) * RES, y) else 254 for c in range(nx)))
    with open(os.path.join(out, "dead_end.pgm"), "wb") as f:
        f.write(b"P5\n%d %d\n255\n" % (nx, ny))
        for row in rows:
            f.write(row)
    with open(os.path.join(out, "dead_end.yaml"), "w") as f:
        f.write("# Written by scripts/make_dead_end_map.py: a yard with a pillar and a 1.4 m dead-end corridor.\n"
                "image: dead_end.pgm\nresolution: %.2f\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n"
                "occupied_thresh: 0.65\nfree_thresh: 0.196\nmode: trinary\n" % RES)


if __name__ == "__main__":
    main()
