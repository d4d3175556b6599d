#!/usr/bin/env python3
"""Writes the seed corpus of the ROS 2 request fuzzer (tests/fuzz/corpus/ros2_requests/).

Each file: one selector byte (0 list, 1 describe, 2 get, 3 get_types, 4 set,
5 set_atomically, 6 change_state, 7 get_state, 8 get_available_states,
9 get_available_transitions, 10 follow_path send_goal, 11 cancel_goal;
see fuzz_ros2_requests.cpp) and then a request
payload as Fast DDS hands it to deserialize: the CDR encapsulation (little or
big endian, XCDR1) and the body, aligned as CDR requires (relative to the body).
Valid requests, refused ones (wrong type, out of range, read-only, NaN,
unknown name, bad transition) and undecodable ones (truncated, huge lengths).
Run: python3 tests/fuzz/make_ros2_corpus.py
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

    def strings(self, v):
        self.put("I", len(v))
        for s in v:
            self.string(s)

    def payload(self):
        return (b"\x00\x00" if self.e == ">" else b"\x00\x01") + b"\x00\x00" + bytes(self.b)


def value(c, type_, b=False, i=0, d=0.0, s="", dl=(), il=(), sl=()):
    c.put("B", type_)
    c.put("B", 1 if b else 0)
    c.put("q", i)
    c.put("d", d)
    c.string(s)
    c.put("I", 0)  # byte_array_value
    c.put("I", 0)  # bool_array_value
    c.put("I", len(il))
    for x in il:
        c.put("q", x)
    c.put("I", len(dl))
    for x in dl:
        c.put("d", x)
    c.strings(sl)


def names(sel, v, big=False):
    c = Cdr(big)
    c.strings(v)
    return bytes([sel]) + c.payload()


def set_request(sel, params, big=False):
    c = Cdr(big)
    c.put("I", len(params))
    for name, kw in params:
        c.string(name)
        value(c, **kw)
    return bytes([sel]) + c.payload()


def change_state(tid, label="", big=False):
    c = Cdr(big)
    c.put("B", tid)
    c.string(label)
    return bytes([6]) + c.payload()


def send_goal(poses, frame="map", stamps=None, big=False):
    c = Cdr(big)
    for i in range(16):
        c.put("B", i)
    c.put("i", 0)
    c.put("I", 0)
    c.string(frame)
    c.put("I", len(poses))
    for k, (x, y) in enumerate(poses):
        c.put("i", stamps[k] if stamps else 0)
        c.put("I", 0)
        c.string(frame)
        for v in (x, y, 0.0, 0.0, 0.0, 0.0, 1.0):
            c.put("d", v)
    for s in ("FollowPath", "goal_checker", "progress_checker"):
        c.string(s)
    return bytes([10]) + c.payload()


def empty(sel):
    c = Cdr()
    c.put("B", 0)
    return bytes([sel]) + c.payload()


def main():
    out = os.path.join(os.path.dirname(os.path.abspath(__file__)), "corpus", "ros2_requests")
    os.makedirs(out, exist_ok=True)
    files = {}
    c = Cdr()
    c.strings([])
    c.put("Q", 0)
    files["list_all.bin"] = bytes([0]) + c.payload()
    c = Cdr(big=True)
    c.strings(["costs.p", "controller"])
    c.put("Q", 1)
    files["list_prefix_be.bin"] = bytes([0]) + c.payload()
    files["describe.bin"] = names(1, ["costs.p.gain", "controller.rollouts", "nope"])
    files["get.bin"] = names(2, ["costs.p.weights", "costs.p.m", "controller.lambda", ""])
    files["get_types_be.bin"] = names(3, ["costs.p.flag", "costs.p.names"], big=True)
    files["set_good.bin"] = set_request(4, [("costs.p.gain", dict(type_=3, d=2.5)),
                                            ("costs.p.weights", dict(type_=8, dl=(1.0, 2.0, 3.0)))])
    files["set_bad.bin"] = set_request(4, [("costs.p.gain", dict(type_=3, d=11.0)),
                                           ("costs.p.gain", dict(type_=3, d=math.nan)),
                                           ("costs.p.steps", dict(type_=4, s="5")),
                                           ("costs.p.fixed", dict(type_=3, d=1.0)),
                                           ("controller.rollouts", dict(type_=2, i=5)),
                                           ("costs.p.gian", dict(type_=3, d=1.0)),
                                           ("costs.p.gain", dict(type_=3, d=7.0)),
                                           ("costs.p.mode", dict(type_=4, s="c\n\"'"))])
    files["set_matrix.bin"] = set_request(4, [("costs.p.m", dict(type_=4, s="[[1, 2], [3, 4]]")),
                                              ("costs.p.m", dict(type_=4, s="[[1, 2], [3"))])
    files["set_atomic_good.bin"] = set_request(5, [("costs.p.flag", dict(type_=1, b=True)),
                                                   ("costs.p.names", dict(type_=9, sl=("a", "b")))])
    files["set_atomic_refused.bin"] = set_request(5, [("costs.p.gain", dict(type_=2, i=4)),
                                                      ("costs.p.gain", dict(type_=3, d=7.0))])
    files["change_configure.bin"] = change_state(1)
    files["change_label.bin"] = change_state(0, "activate")
    files["change_bad.bin"] = change_state(99, "x" * 40)
    files["get_state.bin"] = empty(7)
    files["states.bin"] = empty(8)
    files["transitions.bin"] = empty(9)
    files["follow_path_good.bin"] = send_goal([(0.0, 0.0), (1.0, 0.5), (2.0, 1.0)])
    files["follow_path_empty_be.bin"] = send_goal([], big=True)
    files["follow_path_nan.bin"] = send_goal([(0.0, math.nan)])
    files["follow_path_frame.bin"] = send_goal([(1.0, 1.0)], frame="odom")
    files["follow_path_stamps.bin"] = send_goal([(0.0, 0.0), (1.0, 0.0)], stamps=[20, 10])
    c = Cdr()
    for i in range(16):
        c.put("B", 0)
    c.put("i", 0)
    c.put("I", 0)
    files["cancel_all.bin"] = bytes([11]) + c.payload()
    good = files["set_good.bin"]
    files["set_truncated.bin"] = good[: len(good) // 2]
    files["get_huge_length.bin"] = bytes([2]) + b"\x00\x01\x00\x00" + struct.pack("<I", 0x7FFFFFFF) + b"ab"
    files["bad_encapsulation.bin"] = bytes([4]) + b"\x07\x07\x00\x00" + good[5:]
    for name, data in files.items():
        with open(os.path.join(out, name), "wb") as f:
            f.write(data)


if __name__ == "__main__":
    main()
