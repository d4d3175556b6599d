#!/usr/bin/env python3
"""Writes the seed corpus of the PX4 reception fuzzer (tests/fuzz/corpus/px4/).

Each file: one selector byte (0 VehicleOdometry, 1 VehicleStatus,
2 VehicleCommandAck, 3 OffboardControlMode, 4 VehicleThrustSetpoint,
5 ActuatorMotors, 6 VehicleCommand; see fuzz_px4.cpp) and then a sample
payload: CDR encapsulation (little endian, XCDR1) and the body, aligned as
CDR requires. Valid samples and refused ones (NaN, zero quaternion, FRD
frames, truncated).
Run: python3 tests/fuzz/make_px4_corpus.py
"""
import os
import struct


class Cdr:
    def __init__(self):
        self.b = bytearray()

    def align(self, n):
        while len(self.b) % n:
            self.b.append(0)

    def put(self, fmt, *v):
        self.align(struct.calcsize(fmt[-1]))
        self.b += struct.pack("<" + fmt, *v)

    def payload(self):
        return b"\x00\x01\x00\x00" + bytes(self.b)


def odometry(ts=1000000, pose_frame=1, q=(1.0, 0.0, 0.0, 0.0), velocity_frame=1, pos=(1.0, 2.0, -3.0)):
    c = Cdr()
    c.put("Q", ts)
    c.put("Q", ts)
    c.put("B", pose_frame)
    c.put("3f", *pos)
    c.put("4f", *q)
    c.put("B", velocity_frame)
    for v in [(0.5, 0.0, 0.0), (0.0, 0.1, 0.0), (0, 0, 0), (0, 0, 0), (0, 0, 0)]:
        c.put("3f", *v)
    c.put("B", 0)
    c.put("B", 0)
    return c.payload()


def status(arming=2, nav=14, failsafe=False):
    c = Cdr()
    for v in (1000000, 0, 0):
        c.put("Q", v)
    c.put("B", arming)
    c.put("B", 0)
    c.put("B", 0)
    c.put("Q", 1000000)
    c.put("B", nav)
    c.put("B", nav)
    c.put("B", 0)
    c.put("I", 0)
    c.put("I", 0)
    c.put("H", 0)
    c.put("B", 0)
    c.put("B", 1)
    c.put("B", 1 if failsafe else 0)
    for _ in range(23):
        c.put("B", 0)
    return c.payload()


def ack(command=176, result=0):
    c = Cdr()
    c.put("Q", 1000000)
    c.put("I", command)
    c.put("B", result)
    c.put("B", 0)
    c.put("i", 0)
    c.put("B", 1)
    c.put("H", 1)
    c.put("B", 1)
    return c.payload()


def control_mode(flags):
    c = Cdr()
    c.put("Q", 1000000)
    for f in flags:
        c.put("B", f)
    return c.payload()


def thrust(xyz):
    c = Cdr()
    c.put("Q", 1000000)
    c.put("Q", 1000000)
    c.put("3f", *xyz)
    return c.payload()


def motors(values):
    c = Cdr()
    c.put("Q", 1000000)
    c.put("Q", 1000000)
    c.put("H", 0)
    c.put("12f", *values)
    return c.payload()


def command(cmd=400, p1=1.0, p2=0.0):
    c = Cdr()
    c.put("Q", 1000000)
    for p in (p1, p2, 0.0, 0.0):
        c.put("f", p)
    c.put("d", 0.0)
    c.put("d", 0.0)
    c.put("f", 0.0)
    c.put("I", cmd)
    for v in (1, 1, 1):
        c.put("B", v)
    c.put("H", 1)
    c.put("B", 0)
    c.put("B", 1)
    return c.payload()


nan = float("nan")
seeds = {
    "odometry.bin": (0, odometry()),
    "odometry_nan.bin": (0, odometry(pos=(nan, 0.0, 0.0))),
    "odometry_q_nan.bin": (0, odometry(q=(nan, 0.0, 0.0, 0.0))),
    "odometry_zero_q.bin": (0, odometry(q=(0.0, 0.0, 0.0, 0.0))),
    "odometry_frd.bin": (0, odometry(pose_frame=2)),
    "odometry_body_velocity.bin": (0, odometry(velocity_frame=3)),
    "odometry_truncated.bin": (0, odometry()[:30]),
    "status_offboard.bin": (1, status()),
    "status_disarmed.bin": (1, status(arming=1, nav=4)),
    "status_failsafe.bin": (1, status(failsafe=True)),
    "ack_denied.bin": (2, ack(result=2)),
    "control_mode_thrust_torque.bin": (3, control_mode([0, 0, 0, 0, 0, 1, 0])),
    "control_mode_position.bin": (3, control_mode([1, 0, 0, 0, 0, 0, 0])),
    "thrust.bin": (4, thrust((0.0, 0.0, -0.3))),
    "thrust_nan.bin": (4, thrust((nan, 0.0, -0.3))),
    "motors.bin": (5, motors([0.3] * 4 + [nan] * 8)),
    "command_offboard.bin": (6, command(176, 1.0, 6.0)),
    "command_arm.bin": (6, command(400, 1.0, 0.0)),
}
out = os.path.join(os.path.dirname(os.path.abspath(__file__)), "corpus", "px4")
os.makedirs(out, exist_ok=True)
for name, (sel, data) in seeds.items():
    with open(os.path.join(out, name), "wb") as f:
        f.write(bytes([sel]) + data)
print(f"{len(seeds)} files in {out}")
