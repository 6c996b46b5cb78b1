"""Reads meshes with Open3D (Debian python3-open3d) for tests/test_export_interop.cpp.

Usage: open3d_read.py FILE... ; prints one JSON object: for each file, its vertex and triangle
counts and every vertex (x, y, z) as Open3D decoded it.
"""
import json
import sys

import numpy as np
import open3d as o3d

out = {}
for path in sys.argv[1:]:
    mesh = o3d.io.read_triangle_mesh(path)
    v = np.asarray(mesh.vertices)
    out[path] = {"vertices": int(len(v)), "triangles": int(len(mesh.triangles)), "xyz": v.tolist()}
json.dump(out, sys.stdout)
