#!/usr/bin/env python3
"""Writes the seed corpus of fuzz_octomap into tests/fuzz/corpus/octomap/:
the committed tiny tree, and crafted streams (too deep, truncated, trailing
bytes, wrong size, bad headers). Run from the repository root."""
import os
import shutil

out = "tests/fuzz/corpus/octomap"
os.makedirs(out, exist_ok=True)


def header(size, res="0.1", extra=""):
    return ("# Octomap OcTree binary file\n" + extra + "id OcTree\nsize %d\nres %s\ndata\n" % (size, res)).encode()


def chain(levels):
    return b"\x03\x00" * levels + b"\x01\x00"


seeds = {
    "chain15.bt": header(17) + chain(15),
    "chain16_too_deep.bt": header(18) + chain(16),
    "ff_run.bt": header(4000000) + b"\xff" * 256,
    "truncated.bt": header(5) + chain(3)[:5],
    "trailing.bt": header(5) + chain(3) + b"zz",
    "wrong_size.bt": header(6) + chain(3),
    "comment_header.bt": header(5, extra="# a comment\n") + chain(3),
    "bad_res.bt": header(5, res="nan") + chain(3),
    "zero_size.bt": header(0),
    "no_data.bt": b"# Octomap OcTree binary file\nid OcTree\nsize 1\n",
    "eight_leaves.bt": header(9) + b"\x55\xaa",
}
for name, data in seeds.items():
    with open(os.path.join(out, name), "wb") as f:
        f.write(data)
shutil.copy("tests/data/maps/tiny.bt", os.path.join(out, "tiny.bt"))
