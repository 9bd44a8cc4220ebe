"""`spherize.map_trimesh`: a ``trimesh.Trimesh`` in, its sphere map out as a
``trimesh.Trimesh`` with the same faces (trimesh is imported only here)."""

from __future__ import annotations

from dataclasses import asdict

import numpy as np


_SEAM_HINT = (
    " (this Trimesh has texture coordinates: trimesh splits vertices where they differ, "
    "which opens the surface along the texture seams; load it with "
    "trimesh.load(path, force='mesh', merge_tex=True) or call mesh.merge_vertices(merge_tex=True))"
)


def map_trimesh(mesh, method="curvature", **options):
    """Maps a ``trimesh.Trimesh`` one-to-one onto the unit sphere.

    Returns a new ``trimesh.Trimesh`` whose vertices are the unit vectors of the
    map (one per input vertex, same order) and whose faces are the input's
    faces, unchanged (built with ``process=False``, so nothing is merged or
    reordered). ``sphere.metadata["spherize_report"]`` holds the run's
    `spherize.Report` as a dict. ``method`` and ``options`` are those of
    `spherize.map`.

    The input is used as it is. trimesh splits a textured mesh's vertices
    along its texture seams, which opens the surface: load such a file with
    ``trimesh.load(path, force="mesh", merge_tex=True)`` (the error says so
    when it happens). An input that
    is not closed genus 0 raises `spherize.InvalidMeshError` (the library's
    status and message, naming the face, vertex, edge or genus); other
    failures raise the other `spherize.SpherizeError` subclasses. A
    ``trimesh.Scene`` or anything else than a ``Trimesh`` raises ``TypeError``.
    """
    import trimesh

    from . import map as _map

    if not isinstance(mesh, trimesh.Trimesh):
        hint = ""
        if isinstance(mesh, trimesh.Scene):
            hint = (
                " (a Scene of several geometries: pick one from scene.geometry, or load "
                "with trimesh.load(path, force='mesh'))"
            )
        raise TypeError(f"map_trimesh needs a trimesh.Trimesh, got {type(mesh).__name__}{hint}")
    vertices = np.asarray(mesh.vertices, dtype=np.float64)
    faces = np.asarray(mesh.faces, dtype=np.int64)
    from .errors import InvalidMeshError, Status

    try:
        sphere, report = _map(vertices, faces, method, **options)
    except InvalidMeshError as e:
        if e.status == Status.OPEN_BOUNDARY and getattr(mesh.visual, "uv", None) is not None:
            raise InvalidMeshError(e.status, e.message + _SEAM_HINT) from None
        raise
    out = trimesh.Trimesh(vertices=sphere, faces=faces.copy(), process=False, validate=False)
    out.metadata["spherize_report"] = asdict(report)
    return out
