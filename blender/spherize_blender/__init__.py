"""Spherize: a Blender add-on over the spherize library.

Object > Spherize (operator ``object.spherize``) maps the active mesh object,
which must be closed, connected, manifold and of genus 0, one-to-one onto the
unit sphere: the faces are triangulated through Blender's loop triangles, the
spherical positions are stored in a shape key "Sphere" (after a "Basis" key,
added when missing) and a UV map "Sphere" gets longitude / latitude, unwrapped
per face so that no face wraps around the seam. When the library refuses the
mesh (open, genus 1, non-manifold, ...), its message is reported in Blender's
interface and nothing is changed.

Where the Python package ``spherize`` (python/spherize in the repository) is
taken from, first found first:
1. a copy bundled inside this add-on's folder (``spherize_blender/spherize/``,
   how a packaged add-on or extension ships it);
2. the repository checkout this add-on lives in (``<repo>/python``, added to
   ``sys.path``) for developers running from the source tree;
3. an installed ``spherize`` on Blender's ``sys.path``.
The package then finds the shared library itself: ``$SPHERIZE_LIBRARY``, its
own folder, the system, or the repository's ``target/release``.
"""

import importlib
import math
import os
import sys

import bpy
from bpy.props import BoolProperty, EnumProperty, FloatProperty, IntProperty

bl_info = {
    "name": "Spherize",
    "author": "spherize contributors",
    "version": (0, 1, 0),
    "blender": (3, 0, 0),
    "location": "View3D > Object > Spherize",
    "description": "Map a closed genus-0 mesh one-to-one onto the unit sphere "
    "(a 'Sphere' shape key and a 'Sphere' UV map)",
    "category": "Mesh",
}

SHAPE_KEY = "Sphere"
UV_MAP = "Sphere"
_STAGES = 9  # values of spherize.Stage, for the progress bar


def import_spherize():
    """The ``spherize`` Python package (see the module docstring for the order)."""
    here = os.path.dirname(os.path.abspath(__file__))
    if os.path.isfile(os.path.join(here, "spherize", "__init__.py")):
        return importlib.import_module(".spherize", __package__)
    repo_python = os.path.join(os.path.dirname(os.path.dirname(here)), "python")
    if os.path.isfile(os.path.join(repo_python, "spherize", "__init__.py")):
        if repo_python not in sys.path:
            sys.path.insert(0, repo_python)
    return importlib.import_module("spherize")


# ---------------------------------------------------------------------------
# Mesh data <-> numpy.


def mesh_arrays(mesh):
    """(positions (n, 3) float64, triangles (m, 3) int64) of a mesh's loop triangles."""
    import numpy as np

    n = len(mesh.vertices)
    co = np.empty(3 * n, dtype=np.float32)
    mesh.vertices.foreach_get("co", co)
    mesh.calc_loop_triangles()
    m = len(mesh.loop_triangles)
    tri = np.empty(3 * m, dtype=np.int32)
    mesh.loop_triangles.foreach_get("vertices", tri)
    return co.reshape(n, 3).astype(np.float64), tri.reshape(m, 3).astype(np.int64)


def loop_polygons(mesh):
    """(vertex index of each loop, polygon index of each loop)."""
    import numpy as np

    nl, npoly = len(mesh.loops), len(mesh.polygons)
    loop_vertex = np.empty(nl, dtype=np.int32)
    mesh.loops.foreach_get("vertex_index", loop_vertex)
    start = np.empty(npoly, dtype=np.int32)
    total = np.empty(npoly, dtype=np.int32)
    mesh.polygons.foreach_get("loop_start", start)
    mesh.polygons.foreach_get("loop_total", total)
    poly_of_loop = np.full(nl, -1, dtype=np.int64)
    offsets = np.arange(total.sum()) - np.repeat(np.cumsum(total) - total, total)
    poly_of_loop[np.repeat(start, total) + offsets] = np.repeat(np.arange(npoly), total)
    return loop_vertex, poly_of_loop


def sphere_uvs(sphere, loop_vertex, poly_of_loop, npoly):
    """Per-loop (u, v): u = longitude / 2 pi + 1/2, v = latitude / pi + 1/2.

    u is unwrapped per polygon, to within 1/2 of the polygon's mean longitude, so
    that no polygon wraps around the seam (the seam is split per loop). A corner at
    a pole (undefined longitude) takes the polygon's mean longitude."""
    import numpy as np

    p = sphere[loop_vertex]
    lon = np.arctan2(p[:, 1], p[:, 0])
    lat = np.arcsin(np.clip(p[:, 2] / np.linalg.norm(p, axis=1), -1.0, 1.0))
    pole = np.hypot(p[:, 0], p[:, 1]) < 1e-9
    w = (~pole).astype(np.float64)
    s = np.bincount(poly_of_loop, weights=w * np.sin(lon), minlength=npoly)
    c = np.bincount(poly_of_loop, weights=w * np.cos(lon), minlength=npoly)
    ref = (np.arctan2(s, c) / (2 * math.pi) + 0.5)[poly_of_loop]
    u = lon / (2 * math.pi) + 0.5
    u = u + np.round(ref - u)
    u[pole] = ref[pole]
    v = lat / math.pi + 0.5
    return np.stack([u, v], axis=1)


def write_shape_key(obj, positions):
    """Stores positions in the shape key "Sphere" (adding "Basis" first when missing)."""
    import numpy as np

    mesh = obj.data
    if mesh.shape_keys is None:
        obj.shape_key_add(name="Basis", from_mix=False)
    keys = mesh.shape_keys
    key = keys.key_blocks.get(SHAPE_KEY)
    if key is None or key == keys.reference_key:
        key = obj.shape_key_add(name=SHAPE_KEY, from_mix=False)
    key.data.foreach_set("co", positions.astype(np.float32).ravel())
    key.relative_key = keys.reference_key
    mesh.update()
    return key


def write_uv_map(mesh, uv):
    import numpy as np

    layer = mesh.uv_layers.get(UV_MAP)
    if layer is None:
        layer = mesh.uv_layers.new(name=UV_MAP)
    if layer is None:
        return None  # Blender's limit of UV maps per mesh
    layer.data.foreach_set("uv", uv.astype(np.float32).ravel())
    mesh.update()
    return layer


def flipped_after_rounding(sphere64, sphere32, triangles):
    """Faces whose orientation seen from the origin, evaluated on the float32 values
    Blender stores, is not the sign of the (bijective) double-precision map."""
    import numpy as np

    def det(p):
        a, b, c = (p[triangles[:, i]].astype(np.float64) for i in range(3))
        return np.einsum("ij,ij->i", a, np.cross(b, c))

    sign = 1.0 if det(sphere64).sum() > 0 else -1.0
    return int(np.sum(sign * det(sphere32) <= 0))


# ---------------------------------------------------------------------------
# The operator.


class SPHERIZE_OT_spherize(bpy.types.Operator):
    """Map the active mesh (closed, genus 0) one-to-one onto the unit sphere: a "Sphere"
    shape key and a "Sphere" UV map (longitude, latitude)"""

    bl_idname = "object.spherize"
    bl_label = "Spherize"
    bl_options = {"REGISTER", "UNDO"}

    method: EnumProperty(
        name="Method",
        items=[
            ("CURVATURE", "Curvature", "The paper's curvature-driven method (always bijective)"),
            ("ALEXA", "Alexa", "Alexa's spherical relaxation (baseline; may not converge)"),
            ("RADIAL", "Radial", "Radial projection from the centroid (star-shaped meshes only)"),
        ],
        default="CURVATURE",
    )
    err: FloatProperty(
        name="Simplification",
        description="Largest Hausdorff distance of the simplification, as a fraction of the "
        "bounding-box diagonal (0: no simplification)",
        default=0.05,
        min=0.0,
        max=1.0,
        precision=3,
    )
    iterations: IntProperty(
        name="Iterations", description="Flattening iterations per round", default=1000, min=1
    )
    curvature: EnumProperty(
        name="Curvature",
        items=[
            ("KS", "K_S", "Eq. (3): angle defect over mean face area plus a third of the 1-ring area"),
            ("K", "K", "Eq. (1): 3 x angle defect over the 1-ring area"),
        ],
        default="KS",
    )
    energy: EnumProperty(
        name="Energy",
        description="What the optimizer of the sphere embedding minimizes",
        items=[
            ("BALANCED", "Balanced", "Angle and area distortion together (area weight 0.77; 0.9 after the final phase where limbs shrink)"),
            ("CONFORMAL", "Conformal", "Angle distortion only (area weight 0): as conformal as "
             "bijectivity allows (its final phase always takes Newton steps)"),
            ("AUTHALIC", "Authalic", "Area preservation (area weight 0.99; a small angle term "
             "keeps triangles healthy; its final phase always takes Newton steps)"),
        ],
        default="BALANCED",
    )
    custom_area_weight: BoolProperty(
        name="Custom Area Weight",
        description="Use the area weight below instead of the energy's own",
        default=False,
    )
    area_weight: FloatProperty(
        name="Area Weight",
        description="Weight of area against angles in the optimizer's energy, from 0 (angles "
        "only, the conformal energy) to 1 (area only); used when Custom Area Weight is on",
        default=0.5,
        min=0.0,
        max=1.0,
        precision=3,
    )
    threads: IntProperty(
        name="Threads",
        description="Threads of the optimizer (0: one per core). The map is the same, bit for "
        "bit, for any number",
        default=0,
        min=0,
        max=1024,
        soft_max=64,
    )
    newton: BoolProperty(
        name="Newton Final Phase",
        description="The optimizer's final phase takes projected Newton steps, with 12 "
        "iterations instead of 4: lower distortion (most of all on limbs), several times slower",
        default=False,
    )
    radius: FloatProperty(
        name="Radius", description="Radius of the sphere in the shape key", default=1.0, min=1e-6
    )
    ignore_loose: BoolProperty(
        name="Accept Loose Vertices",
        description="Place vertices used by no face radially instead of refusing the mesh",
        default=True,
    )
    uv_map: BoolProperty(name="UV Map", description='Write the "Sphere" UV map', default=True)

    @classmethod
    def poll(cls, context):
        obj = context.active_object
        return obj is not None and obj.type == "MESH"

    def execute(self, context):
        obj = context.active_object
        try:
            sp = import_spherize()
        except Exception as e:  # noqa: BLE001 - reported in the interface
            self.report({"ERROR"}, f"spherize: cannot import the spherize package: {e}")
            return {"CANCELLED"}
        edit = obj.mode == "EDIT"
        if edit:
            bpy.ops.object.mode_set(mode="OBJECT")
        try:
            return self._spherize(context, obj, sp)
        finally:
            if edit:
                bpy.ops.object.mode_set(mode="EDIT")

    def energy_options(self):
        """The ``energy`` and ``area_weight`` arguments of ``spherize.map``. A custom weight
        of 0 is the conformal energy (the library's 0 means "the energy's own weight")."""
        if not self.custom_area_weight:
            return self.energy.lower(), None
        if self.area_weight <= 0.0:
            return "conformal", None
        return self.energy.lower(), float(self.area_weight)

    def _spherize(self, context, obj, sp):
        mesh = obj.data
        positions, triangles = mesh_arrays(mesh)
        wm = context.window_manager

        def progress(fraction, stage):
            wm.progress_update(int(100 * (int(stage) + fraction) / _STAGES))
            return False

        energy, area_weight = self.energy_options()
        wm.progress_begin(0, 100)
        try:
            sphere, report = sp.map(
                positions,
                triangles,
                method=self.method.lower(),
                err=self.err,
                iterations=self.iterations,
                curvature=self.curvature.lower(),
                energy=energy,
                area_weight=area_weight,
                threads=int(self.threads),
                newton=bool(self.newton),
                relax_sweeps=12 if self.newton else None,
                ignore_unreferenced=self.ignore_loose,
                progress=progress,
            )
        except sp.SpherizeError as e:
            self.report({"ERROR"}, e.message)
            return {"CANCELLED"}
        except sp.LibraryNotFoundError as e:
            self.report({"ERROR"}, f"spherize: {e}")
            return {"CANCELLED"}
        finally:
            wm.progress_end()

        scaled = sphere * self.radius
        write_shape_key(obj, scaled)
        import numpy as np

        stored = np.asarray(scaled, dtype=np.float32)
        bad = flipped_after_rounding(sphere, stored, triangles)
        if bad:
            self.report(
                {"WARNING"},
                f"{bad} faces are flipped or degenerate after rounding the map to Blender's "
                "single precision (the double-precision map is bijective)",
            )
        if self.uv_map:
            loop_vertex, poly_of_loop = loop_polygons(mesh)
            uv = sphere_uvs(sphere, loop_vertex, poly_of_loop, len(mesh.polygons))
            if write_uv_map(mesh, uv) is None:
                self.report({"WARNING"}, 'no room for the "Sphere" UV map (8 UV maps at most)')
        loose = f", {report.unreferenced_vertices} loose vertices placed radially" if report.unreferenced_vertices else ""
        rebalanced = (
            f" (rebalanced at 0.9, {report.rebalance_iterations} iterations)"
            if report.rebalance_iterations
            else ""
        )
        optimizer = (
            f"{energy} energy, area weight {report.area_weight:.3g}{rebalanced}, "
            if self.method == "CURVATURE"
            else ""
        )
        self.report(
            {"INFO"},
            f"Spherize: {report.input_vertices} vertices, {report.input_faces} triangles "
            f"in {report.time_total:.3f} s{loose}; {optimizer}"
            f"stretch efficiency {report.stretch_efficiency:.3f}",
        )
        return {"FINISHED"}


def _menu(self, context):
    self.layout.operator(SPHERIZE_OT_spherize.bl_idname)


def register():
    bpy.utils.register_class(SPHERIZE_OT_spherize)
    bpy.types.VIEW3D_MT_object.append(_menu)


def unregister():
    bpy.types.VIEW3D_MT_object.remove(_menu)
    bpy.utils.unregister_class(SPHERIZE_OT_spherize)
