#!/usr/bin/env python3
"""Seed corpus of fuzz_nav2 (corpus/nav2): one byte naming the message
(0 Costmap, 1 CostmapUpdate, 2 OccupancyGrid, 3 TFMessage, 4 Path), then the
sample's payload as Fast DDS hands it over (CDR_LE encapsulation + XCDR1
body), written by hand here (ROS 2 field order, idl/)."""
import math
import os
import struct
import sys


class Cdr:
    def __init__(self):
        self.b = bytearray()

    def align(self, n):
        while len(self.b) % n:
            self.b.append(0)

    def u8(self, v):
        self.b += struct.pack("<B", v)

    def u32(self, v):
        self.align(4)
        self.b += struct.pack("<I", v)

    def i32(self, v):
        self.align(4)
        self.b += struct.pack("<i", v)

    def f32(self, v):
        self.align(4)
        self.b += struct.pack("<f", v)

    def f64(self, v):
        self.align(8)
        self.b += struct.pack("<d", v)

    def string(self, s):
        data = s.encode() + b"\0"
        self.u32(len(data))
        self.b += data

    def octets(self, data):
        self.u32(len(data))
        self.b += bytes(data)

    def header(self, sec, nsec, frame):
        self.i32(sec)
        self.u32(nsec)
        self.string(frame)

    def pose(self, x, y, yaw):
        for v in (x, y, 0.0, 0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)):
            self.f64(v)


def sample(kind, c):
    return bytes([kind]) + b"\x00\x01\x00\x00" + bytes(c.b)


def costmap(frame, sx, sy, data, res=0.5, ox=-1.0, oy=0.0):
    c = Cdr()
    c.header(1, 0, frame)
    c.i32(0); c.u32(0); c.i32(0); c.u32(0)  # map_load_time, update_time
    c.string("master")
    c.f32(res)
    c.u32(sx); c.u32(sy)
    c.pose(ox, oy, 0.0)
    c.octets(data)
    return sample(0, c)


def update(frame, x, y, sx, sy, data):
    c = Cdr()
    c.header(1, 0, frame)
    for v in (x, y, sx, sy):
        c.u32(v)
    c.octets(data)
    return sample(1, c)


def grid(frame, w, h, data):
    c = Cdr()
    c.header(1, 0, frame)
    c.i32(0); c.u32(0)
    c.f32(0.5)
    c.u32(w); c.u32(h)
    c.pose(-1.0, 0.0, 0.0)
    c.octets(data)
    return sample(2, c)


def tf(items):
    c = Cdr()
    c.u32(len(items))
    for parent, child, stamp, x, y, yaw in items:
        c.header(int(stamp), int((stamp % 1) * 1e9), parent)
        c.string(child)
        for v in (x, y, 0.0, 0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)):
            c.f64(v)
    return sample(3, c)


def path(frame, poses):
    c = Cdr()
    c.header(1, 0, frame)
    c.u32(len(poses))
    for pf, st, x, y, yaw in poses:
        c.header(st, 0, pf)
        c.pose(x, y, yaw)
    return sample(4, c)


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "corpus", "nav2")
    os.makedirs(out, exist_ok=True)
    seeds = {
        "costmap_ok": costmap("odom", 4, 2, [0, 254, 253, 255, 100, 0, 0, 252]),
        "costmap_size_mismatch": costmap("odom", 4, 3, [0] * 8),
        "costmap_off_lattice": costmap("odom", 2, 2, [0] * 4, ox=-0.8),
        "costmap_frame": costmap("map", 2, 2, [254] * 4),
        "update_ok": update("odom", 1, 1, 1, 1, [254]),
        "update_outside": update("odom", 3, 0, 2, 1, [0, 0]),
        "grid_ok": grid("odom", 2, 2, [255, 99, 98, 0]),
        "tf_chain": tf([("map", "odom", 0.0, 1.0, 2.0, 1.5), ("odom", "base_link", 5.0, 3.0, 0.0, 0.0),
                        ("odom", "base_link", 6.0, 4.0, 0.0, 0.5)]),
        "tf_loop": tf([("a", "b", 1.0, 0, 0, 0), ("b", "a", 1.0, 0, 0, 0)]),
        "path_ok": path("map", [("map", 0, 1.0, 2.0, 0.0), ("", 0, 1.5, 2.0, 0.1)]),
        "path_back": path("map", [("map", 5, 0.0, 0.0, 0.0), ("map", 4, 1.0, 0.0, 0.0)]),
        "path_unknown": path("camera", [("", 0, 0.0, 0.0, 0.0)]),
    }
    for name, data in seeds.items():
        with open(os.path.join(out, name), "wb") as f:
            f.write(data)


if __name__ == "__main__":
    main()
