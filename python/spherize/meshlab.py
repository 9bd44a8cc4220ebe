"""MeshLab through pymeshlab: map the current mesh of a ``pymeshlab.MeshSet``.

    import pymeshlab, spherize.meshlab
    ms = pymeshlab.MeshSet()
    ms.load_new_mesh("spot.obj")
    report = spherize.meshlab.map_current_mesh(ms, uv=True)
    ms.save_current_mesh("spot.sphere.ply")        # the sphere is the current mesh now

pymeshlab is imported only here.
"""

from __future__ import annotations

import numpy as np

from .uv import spherical_uv


def map_current_mesh(meshset, method="curvature", *, uv: bool = False, name=None, **options):
    """Maps the current mesh of ``meshset`` one-to-one onto the unit sphere and
    adds the sphere as a new mesh (same vertex order and faces), which becomes
    the current mesh. Returns the run's `spherize.Report`.

    - ``name``: the new mesh's name (default: the original's name + ``" sphere"``).
    - ``uv=True``: also gives the original mesh spherical texture coordinates
      per wedge (longitude and latitude of each corner's sphere point, see
      `spherize.uv`). pymeshlab cannot add texture coordinates to a mesh in
      place, so the original is replaced by a copy with the same vertices,
      faces, name, vertex and face colours plus the coordinates (its id
      changes; the sphere is added after it).
    - ``method`` and ``options``: those of `spherize.map`.

    Raises `spherize.InvalidMeshError` and the other `spherize.SpherizeError`
    subclasses as `spherize.map` does (nothing is added to the MeshSet then);
    ``ValueError`` when the MeshSet has no current mesh.
    """
    import pymeshlab

    from . import map as _map

    if meshset.mesh_number() == 0:
        raise ValueError("the MeshSet has no mesh: load one with meshset.load_new_mesh(path)")
    cur = meshset.current_mesh()
    label = cur.label()
    vertices = np.asarray(cur.vertex_matrix(), dtype=np.float64)
    faces = np.asarray(cur.face_matrix(), dtype=np.int32)
    sphere, report = _map(vertices, faces, method, **options)
    if uv:
        extra = {}
        if cur.has_vertex_color():
            extra["v_color_matrix"] = cur.vertex_color_matrix()
        if cur.has_face_color():
            extra["f_color_matrix"] = cur.face_color_matrix()
        textured = pymeshlab.Mesh(
            vertex_matrix=vertices,
            face_matrix=faces,
            w_tex_coords_matrix=spherical_uv(sphere, faces),
            **extra,
        )
        meshset.delete_current_mesh()
        meshset.add_mesh(textured, label)
    meshset.add_mesh(
        pymeshlab.Mesh(vertex_matrix=np.ascontiguousarray(sphere), face_matrix=faces),
        name if name is not None else f"{label} sphere",
    )
    return report
