"""Tests of the installed package with the real trimesh, pymeshlab and
dask.distributed (python/package_tests.sh installs them and the wheel into a
virtual environment and runs these). They import the INSTALLED spherize."""

import os
from pathlib import Path

import numpy as np
import pytest

import spherize


def shared_meshes():
    """../shared/meshes beside the repository (or $SPHERIZE_SHARED/meshes); None when absent."""
    root = os.environ.get("SPHERIZE_SHARED")
    base = Path(root) if root else Path(__file__).resolve().parents[2].parent / "shared"
    d = base / "meshes"
    return d if d.is_dir() else None


@pytest.fixture
def meshes_dir():
    d = shared_meshes()
    if d is None:
        pytest.skip("../shared/meshes is absent (the real test meshes live beside the repository)")
    return d


def blob(level=3, seed=0):
    """A star-shaped, genus-0 triangle mesh: an icosphere with its radius
    varied smoothly (so the map has work to do), stretched along x."""
    import trimesh

    ico = trimesh.creation.icosphere(subdivisions=level)
    v = np.array(ico.vertices, dtype=np.float64)
    rng = np.random.default_rng(seed)
    a = rng.uniform(0.15, 0.35, size=3)
    r = 1.0 + a[0] * np.sin(3 * v[:, 0]) * np.cos(2 * v[:, 1]) + a[1] * v[:, 2] ** 3
    v = v * r[:, None] * np.array([2.0, 1.0, 0.7])
    return v, np.array(ico.faces, dtype=np.int64)


def write_obj(path, v, f):
    with open(path, "w") as fh:
        for p in v:
            fh.write(f"v {float(p[0])!r} {float(p[1])!r} {float(p[2])!r}\n")
        for t in f:
            fh.write(f"f {t[0] + 1} {t[1] + 1} {t[2] + 1}\n")


def assert_one_to_one(vertices, faces, sphere):
    sphere = np.asarray(sphere)
    assert np.allclose(np.linalg.norm(sphere, axis=1), 1.0, atol=1e-12)
    d = spherize.measure(vertices, faces, sphere)
    assert d.flipped == 0 and d.degenerate == 0 and d.covering_degree == 1, d
