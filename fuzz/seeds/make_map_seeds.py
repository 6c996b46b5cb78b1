#!/usr/bin/env python3
"""Writes the small map seeds of the fuzz corpus (fuzz/README.md) into map/: PLY (ascii, binary
little- and big-endian), PCD (ascii, binary, binary_compressed) and an OctoMap full tree (.ot), each a
few points or nodes. The .bt seed is mmm-world's own output:
  mmm-world --size 5x5x5 --obstacles 2 --seed 1 --resolution 0.5 -o map/world.bt"""
import math
import os
import struct

os.chdir(os.path.join(os.path.dirname(os.path.abspath(__file__)), "map"))
pts = [(0.1 * i, 0.2 * (i % 3), 0.05 * i) for i in range(12)]

with open("ascii.ply", "w") as f:
    f.write("ply\nformat ascii 1.0\nelement vertex %d\nproperty float x\nproperty float y\nproperty float z\nend_header\n" % len(pts))
    for p in pts:
        f.write("%g %g %g\n" % p)
for name, fmt, endian in (("binary_le.ply", "binary_little_endian", "<"), ("binary_be.ply", "binary_big_endian", ">")):
    with open(name, "wb") as f:
        f.write(("ply\nformat %s 1.0\ncomment seed\nelement vertex %d\nproperty double x\nproperty double y\n"
                 "property double z\nproperty uchar red\nend_header\n" % (fmt, len(pts))).encode())
        for p in pts:
            f.write(struct.pack(endian + "dddB", *p, 7))

def pcd_header(data):
    return ("# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH %d\nHEIGHT 1\n"
            "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS %d\nDATA %s\n" % (len(pts), len(pts), data)).encode()
with open("ascii.pcd", "wb") as f:
    f.write(pcd_header("ascii"))
    for p in pts:
        f.write(("%g %g %g\n" % p).encode())
with open("binary.pcd", "wb") as f:
    f.write(pcd_header("binary"))
    for p in pts:
        f.write(struct.pack("<fff", *p))
with open("compressed.pcd", "wb") as f:
    # binary_compressed: sizes, then LZF of the fields laid out one after another (x..., y..., z...).
    raw = b"".join(struct.pack("<%df" % len(pts), *[p[k] for p in pts]) for k in range(3))
    lzf = b""
    for i in range(0, len(raw), 32):  # LZF literal runs only: a control byte (run length - 1), the bytes
        run = raw[i:i + 32]
        lzf += bytes([len(run) - 1]) + run
    f.write(pcd_header("binary_compressed") + struct.pack("<II", len(lzf), len(raw)) + lzf)

with open("tree.ot", "wb") as f:
    # An OcTree full stream: the root (log-odds value, child mask) with two leaf children.
    f.write(b"# Octomap OcTree file\nid OcTree\nsize 3\nres 0.5\ndata\n")
    f.write(struct.pack("<fB", 0.5, 0b00000101))
    f.write(struct.pack("<fB", 2.0, 0))
    f.write(struct.pack("<fB", -2.0, 0))
