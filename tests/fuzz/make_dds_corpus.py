#!/usr/bin/env python3
"""Writes the seed corpus of the DDS reception fuzzer (tests/fuzz/corpus/dds/).

Each file: one selector byte (0 odometry, 1 goal, 2 clock, 3 map cloud,
4 diagnostics; see fuzz_dds.cpp) and then a sample payload as Fast DDS hands
it to the type's deserialize: the CDR encapsulation (little or big endian,
XCDR1) and the message body, aligned as CDR requires (relative to the body).
Valid messages, a few refused ones (NaN, unnormalised quaternion, truncated,
huge sequence lengths) and big-endian variants.
Run: python3 tests/fuzz/make_dds_corpus.py
"""
import math
import os
import struct


class Cdr:
    def __init__(self, big=False):
        self.e = ">" if big else "<"
        self.b = bytearray()

    def align(self, n):
        while len(self.b) % n:
            self.b.append(0)

    def put(self, fmt, *v):
        self.align(struct.calcsize(fmt))
        self.b += struct.pack(self.e + fmt, *v)

    def string(self, s):
        raw = s.encode() + b"\0"
        self.put("I", len(raw))
        self.b += raw

    def payload(self):
        return (b"\x00\x00" if self.e == ">" else b"\x00\x01") + b"\x00\x00" + bytes(self.b)


def header(c, sec=12, nsec=500000000, frame="world"):
    c.put("i", sec)
    c.put("I", nsec)
    c.string(frame)


def odometry(big=False, pos=(1.0, 2.0, 3.0), q=(0.0, 0.0, 0.0, 1.0), frame="world", child="base_link", sec=12):
    c = Cdr(big)
    header(c, sec=sec, frame=frame)
    c.string(child)
    for v in pos + q:
        c.put("d", v)
    for i in range(36):
        c.put("d", 0.01 if i % 7 == 0 else 0.0)
    for v in (0.5, -0.2, 0.1, 0.01, 0.02, -0.03):
        c.put("d", v)
    for i in range(36):
        c.put("d", 0.0)
    return bytes([0]) + c.payload()


def goal(big=False, pos=(5.0, 3.0, 1.0)):
    c = Cdr(big)
    header(c)
    for v in pos + (0.0, 0.0, 0.0, 1.0):
        c.put("d", v)
    return bytes([1]) + c.payload()


def clock(big=False, sec=100, nsec=20000000):
    c = Cdr(big)
    c.put("i", sec)
    c.put("I", nsec)
    return bytes([2]) + c.payload()


def cloud(big=False, points=((1.0, 2.0, 0.5), (3.0, -1.0, 1.5)), nan=False, lie_size=None):
    c = Cdr(big)
    header(c, frame="map")
    c.put("I", 1)                 # height
    c.put("I", len(points))       # width
    c.put("I", 3)                 # fields
    for i, name in enumerate("xyz"):
        c.string(name)
        c.put("I", 4 * i)         # offset
        c.put("B", 7)             # FLOAT32
        c.put("I", 1)             # count
    c.put("?", False)             # is_bigendian
    c.put("I", 12)                # point_step
    c.put("I", 12 * len(points))  # row_step
    data = b"".join(struct.pack("<fff", *(float("nan") if nan and i == 0 else v for v in p))
                    for i, p in enumerate(points))
    c.put("I", lie_size if lie_size is not None else len(data))
    c.b += data
    c.put("?", True)              # is_dense
    return bytes([3]) + c.payload()


def diagnostics(big=False):
    c = Cdr(big)
    header(c, frame="")
    c.put("I", 1)
    c.put("B", 0)
    c.string("mppi_sim")
    c.string("finished")
    c.string("sim")
    c.put("I", 2)
    for k, v in (("reason", "goal reached"), ("collided", "false")):
        c.string(k)
        c.string(v)
    return bytes([4]) + c.payload()


def main():
    out = os.path.join(os.path.dirname(os.path.abspath(__file__)), "corpus", "dds")
    os.makedirs(out, exist_ok=True)
    seeds = {
        "odometry.bin": odometry(),
        "odometry_be.bin": odometry(big=True),
        "odometry_nan.bin": odometry(pos=(float("nan"), 0.0, 1.0)),
        "odometry_inf.bin": odometry(q=(0.0, 0.0, 0.0, math.inf)),
        "odometry_quat_2.bin": odometry(q=(0.0, 0.0, 0.0, 2.0)),
        "odometry_frames.bin": odometry(frame="odom", child="x" * 40, sec=-5),
        "odometry_truncated.bin": odometry()[:200],
        "goal.bin": goal(),
        "goal_be.bin": goal(big=True),
        "goal_nan.bin": goal(pos=(float("nan"), 1.0, 1.0)),
        "clock.bin": clock(),
        "clock_be.bin": clock(big=True, sec=-1, nsec=4294967295),
        "cloud.bin": cloud(),
        "cloud_be.bin": cloud(big=True),
        "cloud_nan.bin": cloud(nan=True),
        "cloud_huge_length.bin": cloud(lie_size=0xFFFFFFF0),
        "cloud_empty.bin": cloud(points=()),
        "diagnostics.bin": diagnostics(),
        "diagnostics_be.bin": diagnostics(big=True),
        "empty_payload.bin": bytes([0]),
        "encapsulation_only.bin": bytes([3, 0, 1, 0, 0]),
        "bad_encapsulation.bin": bytes([0, 0, 7, 0, 0]) + odometry()[5:],
    }
    for name, data in sorted(seeds.items()):
        with open(os.path.join(out, name), "wb") as f:
            f.write(data)
    print(f"wrote {len(seeds)} seeds to {out}")


if __name__ == "__main__":
    main()
