#!/usr/bin/env python3
"""Writes the seed corpus of the manifest-reader fuzzer (tests/fuzz/corpus/manifest/).

Small synthetic ELF64 images laid out like tests/registry/elf_builder.hpp: one
valid image with two records, one whose second record has a bad magic, and one
cut short inside its section header table. Run: python3 tests/fuzz/make_corpus.py
"""
import os
import struct

MAGIC = 0x314E414D4950504D  # "MPPIMAN1"
ABI = 1
ALIGN = 16


def field(text, size):
    raw = text.encode()
    assert len(raw) < size
    return raw + b"\0" * (size - len(raw))


def manifest(name, kind, magic=MAGIC):
    rec = struct.pack("<QIIII", magic, ABI, kind, ALIGN, 0)
    rec += field(name, 64) + field("1.0.0", 24) + field("mppi_factory_" + name, 72)
    rec += field("GNU 12.2.0", 80) + field("seed corpus", 248)
    assert len(rec) == 512
    return rec


def elf(payload, section=".mppi_manifest"):
    strtab = b"\0.shstrtab\0" + section.encode() + b"\0"
    name_off = len(b"\0.shstrtab\0")
    img = bytearray(64)
    img[0:8] = b"\x7fELF\x02\x01\x01\x00"
    struct.pack_into("<HHI", img, 0x10, 3, 62, 1)
    struct.pack_into("<H", img, 0x34, 64)
    strtab_off = len(img)
    img += strtab
    while len(img) % 8:
        img += b"\0"
    payload_off = len(img)
    img += payload
    while len(img) % 8:
        img += b"\0"
    shoff = len(img)
    img += bytes(3 * 64)
    for i, (nm, typ, off, size) in ((1, (1, 3, strtab_off, len(strtab))),
                                    (2, (name_off, 1, payload_off, len(payload)))):
        at = shoff + i * 64
        struct.pack_into("<II", img, at, nm, typ)
        struct.pack_into("<QQ", img, at + 24, off, size)
        struct.pack_into("<Q", img, at + 48, 1)
    struct.pack_into("<Q", img, 0x28, shoff)
    struct.pack_into("<HHH", img, 0x3A, 64, 3, 1)
    return bytes(img)


def main():
    out = os.path.join(os.path.dirname(os.path.abspath(__file__)), "corpus", "manifest")
    os.makedirs(out, exist_ok=True)
    good = elf(manifest("alpha", 2) + manifest("beta", 6))
    files = {
        "valid_two_records.elf": good,
        "bad_magic.elf": elf(manifest("alpha", 2) + manifest("beta", 3, magic=MAGIC ^ 1)),
        "truncated_headers.elf": good[:-100],
    }
    for name, data in files.items():
        with open(os.path.join(out, name), "wb") as f:
            f.write(data)


if __name__ == "__main__":
    main()
