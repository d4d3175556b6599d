#!/usr/bin/env python3
"""Writes the Ackermann parking map (config/ground_ackermann_parking.yaml) as a map_server map.

A walled 12 m x 8 m map at 0.05 m cells, origin (0, 0): a yard (x < 6) and, off
its right side, a dead-end bay 1.6 m wide (y 3.0 .. 4.6) that ends at x = 11.
A car-like robot whose turning circle does not fit in the bay reaches a goal at
the bay's end facing back out only by reversing: it turns round in the yard and
backs in, or drives in and turns on the spot with forward and reverse moves.
Occupied pixels 0, free 254 (trinary, negate 0).

Usage: scripts/make_parking_map.py [output folder, default config/maps]
"""
import os
import sys

RES = 0.05
W, H = 12.0, 8.0
WALL = 0.2


def occupied(x, y):
    if x < WALL or y < WALL or x > W - WALL or y > H - WALL:
        return True  # the outer wall
    if x >= 6.0:  # right of the yard: solid except the bay
        return not (3.0 <= y <= 4.6 and x <= 11.0)
    return False


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else "config/maps"
    nx, ny = int(round(W / RES)), int(round(H / RES))
    rows = []
    for r in range(ny):  # row 0 is the top of the image (largest y)
        y = (ny - 1 - r + 0.5) * RES
        rows.append(bytes(0 if occupied((c + 0.5) * RES, y) else 254 for c in range(nx)))
    with open(os.path.join(out, "parking_bay.pgm"), "wb") as f:
        f.write(b"P5\n%d %d\n255\n" % (nx, ny))
        for row in rows:
            f.write(row)
    with open(os.path.join(out, "parking_bay.yaml"), "w") as f:
        f.write("# Written by scripts/make_parking_map.py: a yard and a 1.6 m dead-end bay.\n"
                "image: parking_bay.pgm\nresolution: %.2f\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n"
                "occupied_thresh: 0.65\nfree_thresh: 0.196\nmode: trinary\n" % RES)


if __name__ == "__main__":
    main()
