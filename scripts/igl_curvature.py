#!/usr/bin/env python3
"""Times libigl's principal_curvature (radius 5, its default) on an OBJ, the reference the
bake-at-scale benchmark compares the whole bake with (issue #21). Needs PyPI's `libigl`.
Usage: igl_curvature.py MESH.obj"""
import sys
import time

import igl

v, f = igl.read_triangle_mesh(sys.argv[1])
start = time.perf_counter()
igl.principal_curvature(v, f, radius=5)
print(f"libigl principal_curvature: {time.perf_counter() - start:.2f} s ({len(v)} vertices)")
