#!/usr/bin/env python3
"""Writes a torus (R = 2, r = 0.7) of about N vertices as an OBJ (`v` and `f` lines), for the
bake-at-scale benchmark (scripts/bench-scale). Usage: scale_torus.py N OUT.obj"""
import sys

import numpy as np

n, out = int(sys.argv[1]), sys.argv[2]
nu = int(np.sqrt(n * 4))
nv = n // nu
u = np.arange(nu) / nu * 2 * np.pi
v = np.arange(nv) / nv * 2 * np.pi
U, V = np.meshgrid(u, v, indexing="ij")
points = np.stack(
    [(2.0 + 0.7 * np.cos(V)) * np.cos(U), (2.0 + 0.7 * np.cos(V)) * np.sin(U), 0.7 * np.sin(V)], -1
).reshape(-1, 3)
i, j = np.arange(nu)[:, None], np.arange(nv)[None, :]
a, b = i * nv + j, ((i + 1) % nu) * nv + j
c, d = ((i + 1) % nu) * nv + (j + 1) % nv, i * nv + (j + 1) % nv
faces = np.concatenate([np.stack([a, b, c], -1).reshape(-1, 3), np.stack([a, c, d], -1).reshape(-1, 3)]) + 1
with open(out, "w") as f:
    np.savetxt(f, points, fmt="v %.6f %.6f %.6f")
    np.savetxt(f, faces, fmt="f %d %d %d")
print(f"{out}: {nu * nv} vertices, {len(faces)} triangles")
