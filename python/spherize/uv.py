"""Spherical texture coordinates of a sphere map, per face corner (wedge).

The same convention as the command's ``--uv`` (cli/src/uv.rs): for the point
``(x, y, z)`` of a vertex on the sphere, ``u = (atan2(y, x) + pi) / (2 pi)`` and
``v = (atan2(z, hypot(x, y)) + pi / 2) / pi``, both in [0, 1].  A face that
crosses the seam (u = 0 = 1) gets ``u + 1`` on its corners after the largest
gap of its u values, so that its texture spans the short way round; a corner
exactly at a pole (no longitude) takes the mean u of the face's other corners.
"""

from __future__ import annotations

import numpy as np

_POLE = 1e-12


def spherical_uv(sphere, triangles) -> np.ndarray:
    """(3 m, 2) float64 texture coordinates, corners of face ``f`` at rows
    ``3 f``, ``3 f + 1``, ``3 f + 2`` (the layout of MeshLab's wedge coordinates)."""
    s = np.asarray(sphere, dtype=np.float64)
    t = np.asarray(triangles, dtype=np.int64)
    rho = np.hypot(s[:, 0], s[:, 1])
    u_v = (np.arctan2(s[:, 1], s[:, 0]) + np.pi) / (2 * np.pi)
    v_v = (np.arctan2(s[:, 2], rho) + np.pi / 2) / np.pi
    u = u_v[t].copy()  # (m, 3)
    v = v_v[t]
    pole = rho[t] < _POLE
    # Unwrap each face: start the arc after the largest cyclic gap of its u values
    # (poles left out).
    for f in np.nonzero((u.max(axis=1) - u.min(axis=1)) > 0.5)[0]:
        keep = ~pole[f]
        us = np.sort(u[f][keep])
        if len(us) < 2:
            continue
        gaps = np.append(np.diff(us), us[0] + 1.0 - us[-1])
        i = int(np.argmax(gaps))
        if i == len(us) - 1:
            continue  # the largest gap is already the wrap-around one
        start = us[i + 1]
        u[f] = np.where(keep & (u[f] < start), u[f] + 1.0, u[f])
    for f in np.nonzero(pole.any(axis=1))[0]:
        keep = ~pole[f]
        if keep.any():
            u[f][~keep] = u[f][keep].mean()
    return np.stack([u.reshape(-1), v.reshape(-1)], axis=1)
