"""Tests of the Spherize add-on inside real Blender (headless):

    blender -b --factory-startup --python-exit-code 1 --python blender/tests/test_addon.py

Registers the add-on from blender/spherize_blender, builds meshes with Blender's own
primitives, runs the operator object.spherize and checks the "Sphere" shape key (on the
unit sphere, no flipped loop triangle, in the mesh's winding), the "Sphere" UV map, and
that open / genus-1 meshes are refused with the library's own message. Exits non-zero on
any failure. The library is found as the Python package finds it ($SPHERIZE_LIBRARY, ...).
"""

import math
import os
import sys
import time
import traceback

import bpy
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
# With $SPHERIZE_ADDON_ZIP (made by blender/package.sh) the zip is installed through
# Blender's preferences (into $BLENDER_USER_SCRIPTS: point it at a temporary folder) and
# enabled with addon_utils; it must then use its bundled package and library. Otherwise
# the add-on is imported from blender/ in this checkout and registered directly.
ADDON_ZIP = os.environ.get("SPHERIZE_ADDON_ZIP")
spherize_blender = None

RESULTS = []


def case(fn):
    RESULTS.append(fn)
    return fn


def reset_scene():
    if bpy.context.object is not None and bpy.context.object.mode != "OBJECT":
        bpy.ops.object.mode_set(mode="OBJECT")
    for obj in list(bpy.data.objects):
        bpy.data.objects.remove(obj)
    for mesh in list(bpy.data.meshes):
        bpy.data.meshes.remove(mesh)


def positions_of(mesh):
    co = np.empty(3 * len(mesh.vertices), dtype=np.float32)
    mesh.vertices.foreach_get("co", co)
    return co.reshape(-1, 3).astype(np.float64)


def key_positions(key):
    co = np.empty(3 * len(key.data), dtype=np.float32)
    key.data.foreach_get("co", co)
    return co.reshape(-1, 3).astype(np.float64)


def loop_triangles(mesh):
    mesh.calc_loop_triangles()
    t = np.empty(3 * len(mesh.loop_triangles), dtype=np.int32)
    mesh.loop_triangles.foreach_get("vertices", t)
    return t.reshape(-1, 3)


def dets(p, t):
    a, b, c = (p[t[:, i]] for i in range(3))
    return np.einsum("ij,ij->i", a, np.cross(b, c))


def winding(p, t):
    """+1 when the faces wind outward (positive signed volume), -1 inward."""
    return 1 if dets(p - p.mean(axis=0), t).sum() > 0 else -1


def set_positions(obj, p):
    obj.data.vertices.foreach_set("co", p.astype(np.float32).ravel())
    obj.data.update()


def spherize_active(**kw):
    return bpy.ops.object.spherize(**kw)


def check_sphere_key(obj, original):
    """The checks every successful run must pass; returns the key's positions."""
    mesh = obj.data
    keys = mesh.shape_keys
    assert keys is not None, "no shape keys"
    names = [k.name for k in keys.key_blocks]
    assert names[0] == "Basis" and "Sphere" in names, names
    assert names.count("Sphere") == 1, names
    assert keys.reference_key.name == "Basis"
    basis = key_positions(keys.key_blocks["Basis"])
    assert np.array_equal(basis, original), "the Basis key is not the original mesh"
    assert np.array_equal(positions_of(mesh), original), "the mesh's own positions changed"
    sphere = key_positions(keys.key_blocks["Sphere"])
    r = np.linalg.norm(sphere, axis=1)
    assert np.all(np.abs(r - 1.0) < 1e-6), f"off the unit sphere by {np.abs(r - 1).max():.3g}"
    t = loop_triangles(mesh)
    w = winding(original, t)
    d = dets(sphere, t) * w
    # The float32 corners are exact in float64; det's own rounding is below 1e-15 here.
    bad = np.flatnonzero(d <= 1e-14)
    assert bad.size == 0, f"{bad.size} loop triangles flipped or degenerate (first {bad[:5]}, min det {d.min():.3g})"
    return sphere, t


def check_uv_map(obj, sphere):
    mesh = obj.data
    layer = mesh.uv_layers.get("Sphere")
    assert layer is not None, "no UV map 'Sphere'"
    uv = np.empty(2 * len(mesh.loops), dtype=np.float32)
    layer.data.foreach_get("uv", uv)
    uv = uv.reshape(-1, 2).astype(np.float64)
    loop_vertex, poly_of_loop = spherize_blender.loop_polygons(mesh)
    p = sphere[loop_vertex]
    lat = np.arcsin(np.clip(p[:, 2], -1, 1))
    assert np.all(np.abs(uv[:, 1] - (lat / math.pi + 0.5)) < 1e-5), "v is not the latitude"
    lon = np.arctan2(p[:, 1], p[:, 0]) / (2 * math.pi) + 0.5
    away = np.hypot(p[:, 0], p[:, 1]) > 1e-3
    du = (uv[:, 0] - lon)[away]
    assert np.all(np.abs(du - np.round(du)) < 1e-5), "u is not the longitude (mod 1)"
    # Seam split per loop: within every face that does not contain a pole, u spans less
    # than half a turn (a face around a pole spans every longitude whatever is done).
    npoly = len(mesh.polygons)
    umin = np.full(npoly, np.inf)
    umax = np.full(npoly, -np.inf)
    np.minimum.at(umin, poly_of_loop, uv[:, 0])
    np.maximum.at(umax, poly_of_loop, uv[:, 0])
    around_pole = polygons_around_poles(mesh, sphere)
    wraps = (umax - umin >= 0.5) & ~around_pole
    assert not wraps.any(), f"{wraps.sum()} faces wrap around the seam: {np.flatnonzero(wraps)[:5]}"
    assert around_pole.sum() <= 2 * 4, f"{around_pole.sum()} faces around the poles"
    # The seam is really cut somewhere: some faces sit across u = 0 or u = 1.
    assert (umin < 0).any() or (umax > 1).any()


def polygons_around_poles(mesh, sphere):
    """Polygons one of whose loop triangles contains (or touches) a pole (0, 0, +-1)."""
    t = loop_triangles(mesh)
    poly = np.empty(len(t), dtype=np.int32)
    mesh.loop_triangles.foreach_get("polygon_index", poly)
    w = np.sign(dets(sphere, t).sum())
    out = np.zeros(len(mesh.polygons), dtype=bool)
    for pole in ((0.0, 0.0, 1.0), (0.0, 0.0, -1.0)):
        q = np.broadcast_to(np.array(pole), (len(t), 3))
        a, b, c = (sphere[t[:, i]] for i in range(3))
        inside = np.ones(len(t), dtype=bool)
        for x, y in ((a, b), (b, c), (c, a)):
            inside &= w * np.einsum("ij,ij->i", x, np.cross(y, q)) >= -1e-9
        out[poly[inside]] = True
    return out


def expected_refusal(obj):
    """The library's own message for this mesh (through the Python package)."""
    sp = spherize_blender.import_spherize()
    p, t = spherize_blender.mesh_arrays(obj.data)
    try:
        sp.validate(p, t, ignore_unreferenced=True)
    except sp.InvalidMeshError as e:
        return e.message
    raise AssertionError("the library accepts this mesh")


def check_refused(obj, fragment):
    message = expected_refusal(obj)
    assert fragment in message, message
    try:
        spherize_active()
    except RuntimeError as e:
        text = str(e)
    else:
        raise AssertionError("the operator did not refuse the mesh")
    assert message in text, f"the library's message {message!r} is not in {text!r}"
    assert obj.data.shape_keys is None, "a shape key was added to a refused mesh"
    assert obj.data.uv_layers.get("Sphere") is None, "a UV map was added to a refused mesh"
    print(f"    refused: {text.strip()}")


# ---------------------------------------------------------------------------


@case
def operator_is_registered():
    assert hasattr(bpy.types, "OBJECT_OT_spherize") or "spherize" in dir(bpy.ops.object)
    assert spherize_blender.bl_info["blender"] >= (3, 0, 0)
    manifest = os.path.join(os.path.dirname(spherize_blender.__file__), "blender_manifest.toml")
    text = open(manifest).read()
    assert 'id = "spherize"' in text and 'blender_version_min = "4.2.0"' in text


@case
def deformed_icosphere():
    bpy.ops.mesh.primitive_ico_sphere_add(subdivisions=4, radius=1.0)
    obj = bpy.context.active_object
    p = positions_of(obj.data)
    u = p / np.linalg.norm(p, axis=1, keepdims=True)
    bumps = 1.0 + 0.3 * np.sin(4 * u[:, 0]) * np.cos(3 * u[:, 1]) * np.sin(5 * u[:, 2] + 1)
    p = u * bumps[:, None] * (1.6, 1.0, 0.7) + (0.3, -0.2, 0.1)
    set_positions(obj, p)
    original = positions_of(obj.data)
    assert spherize_active() == {"FINISHED"}
    sphere, t = check_sphere_key(obj, original)
    check_uv_map(obj, sphere)
    # The key holds what the library computes (rounded to float32).
    sp = spherize_blender.import_spherize()
    ref, _ = sp.map(original, t, ignore_unreferenced=True)
    assert np.abs(sphere - ref).max() < 1e-6
    # Running again reuses the key and the UV map.
    assert spherize_active() == {"FINISHED"}
    check_sphere_key(obj, original)
    assert [l.name for l in obj.data.uv_layers].count("Sphere") == 1


@case
def cube_of_quads():
    bpy.ops.mesh.primitive_cube_add(size=2.0)
    obj = bpy.context.active_object
    original = positions_of(obj.data)
    assert spherize_active() == {"FINISHED"}
    sphere, _ = check_sphere_key(obj, original)
    check_uv_map(obj, sphere)


@case
def uv_sphere_with_poles():
    bpy.ops.mesh.primitive_uv_sphere_add(segments=24, ring_count=12, radius=2.0)
    obj = bpy.context.active_object
    p = positions_of(obj.data) * (1.0, 0.6, 1.3)
    set_positions(obj, p)
    original = positions_of(obj.data)
    assert spherize_active() == {"FINISHED"}
    sphere, _ = check_sphere_key(obj, original)
    check_uv_map(obj, sphere)


def horseshoe(subdivisions):
    """An ico sphere stretched and bent by 300 degrees: its centroid lies outside it, so
    it is not star-shaped and radial projection would flip faces."""
    bpy.ops.mesh.primitive_ico_sphere_add(subdivisions=subdivisions, radius=1.0)
    obj = bpy.context.active_object
    u = positions_of(obj.data)
    angle = np.radians(300.0) * (3.0 * u[:, 0]) / 6.0
    radius = 2.0 + 0.45 * u[:, 1]
    p = np.stack([radius * np.sin(angle), radius * np.cos(angle), 0.45 * u[:, 2]], axis=1)
    set_positions(obj, p)
    original = positions_of(obj.data)
    assert spherize_active() == {"FINISHED"}
    sphere, _ = check_sphere_key(obj, original)
    check_uv_map(obj, sphere)


@case
def horseshoe_162_vertices():
    horseshoe(3)


@case
def horseshoe_642_vertices():
    # Needs the whole pipeline (simplification, flattening, reinsertion).
    horseshoe(4)


@case
def inward_wound_mesh_keeps_its_winding():
    bpy.ops.mesh.primitive_ico_sphere_add(subdivisions=2, radius=1.0)
    obj = bpy.context.active_object
    bpy.ops.object.mode_set(mode="EDIT")
    bpy.ops.mesh.select_all(action="SELECT")
    bpy.ops.mesh.flip_normals()
    bpy.ops.object.mode_set(mode="OBJECT")
    original = positions_of(obj.data)
    assert winding(original, loop_triangles(obj.data)) == -1
    assert spherize_active() == {"FINISHED"}
    check_sphere_key(obj, original)


class RecordedMap:
    """Replaces spherize.map (the add-on's own spherize module) by a wrapper that records the
    keyword arguments of each call and the report it returned; restores it on exit."""

    def __init__(self, sp):
        self.sp, self.real, self.calls = sp, sp.map, []

    def __enter__(self):
        def recording_map(*args, **kwargs):
            result = self.real(*args, **kwargs)
            self.calls.append((kwargs, result[1]))
            return result

        self.sp.map = recording_map
        return self

    def __exit__(self, *exc):
        self.sp.map = self.real
        return False

    def run(self, props):
        """Runs the operator with `props`; returns the one call's (kwargs, report)."""
        self.calls.clear()
        assert spherize_active(**props) == {"FINISHED"}, props
        assert len(self.calls) == 1, (props, self.calls)
        return self.calls[0]


# The area weight of each energy when none is asked for (Energy.area_weight in the library).
PRESETS = {"balanced": 0.77, "conformal": 0.0, "authalic": 0.99}


@case
def energy_and_area_weight_reach_the_library():
    bpy.ops.mesh.primitive_ico_sphere_add(subdivisions=3, radius=1.0)
    obj = bpy.context.active_object
    set_positions(obj, positions_of(obj.data) * (1.5, 1.0, 0.7))
    original = positions_of(obj.data)
    sp = spherize_blender.import_spherize()
    t = loop_triangles(obj.data)
    with RecordedMap(sp) as recorded:
        for props, energy, weight in [
            ({}, "balanced", None),
            ({"energy": "CONFORMAL"}, "conformal", None),
            ({"energy": "AUTHALIC"}, "authalic", None),
            ({"energy": "AUTHALIC", "area_weight": 0.3}, "authalic", None),  # box unticked
            ({"energy": "AUTHALIC", "custom_area_weight": True, "area_weight": 0.3}, "authalic", 0.3),
            ({"custom_area_weight": True, "area_weight": 1.0}, "balanced", 1.0),
            # 0 is angles only: the conformal energy (the library's 0 is "the energy's own")
            ({"energy": "AUTHALIC", "custom_area_weight": True, "area_weight": 0.0}, "conformal", None),
        ]:
            kwargs, report = recorded.run(props)
            assert kwargs["energy"] == energy, (props, kwargs)
            if weight is None:
                assert kwargs["area_weight"] is None, (props, kwargs)
                # the optimizer used the energy's preset
                assert report.area_weight == PRESETS[energy], (props, report.area_weight)
            else:
                assert abs(kwargs["area_weight"] - weight) < 1e-6, (props, kwargs)
                # ... or exactly the weight passed (the float32 property, widened)
                assert report.area_weight == kwargs["area_weight"], (props, report.area_weight)
            assert 0.0 < report.stretch_efficiency <= 1.0, report
            # the default relax_sweeps (4) bounds the optimizer's final phase:
            # one iteration per sweep, six and two steep ones with the authalic energy
            assert report.optimize_iterations <= (32 if energy == "authalic" else 4), report
            sphere, _ = check_sphere_key(obj, original)
            # The key holds what the library computes with these options (float32).
            ref, _ = recorded.real(
                original, t, ignore_unreferenced=True, energy=energy, area_weight=kwargs["area_weight"]
            )
            assert np.abs(sphere - ref).max() < 1e-6, props
    # The operator's properties as Blender sees them: the weight is held in [0, 1].
    rna = bpy.ops.object.spherize.get_rna_type().properties
    assert [i.identifier for i in rna["energy"].enum_items] == ["BALANCED", "CONFORMAL", "AUTHALIC"]
    assert rna["energy"].default == "BALANCED" and rna["custom_area_weight"].default is False
    assert (rna["area_weight"].hard_min, rna["area_weight"].hard_max) == (0.0, 1.0)


@case
def threads_reach_the_library_and_do_not_change_the_key():
    # 5120 faces (Blender's subdivisions=1 is the icosahedron): more than the optimizer's
    # chunk of 4096 terms per partial sum.
    bpy.ops.mesh.primitive_ico_sphere_add(subdivisions=5, radius=1.0)
    obj = bpy.context.active_object
    p = positions_of(obj.data)
    set_positions(obj, p * (1.0 + 0.15 * np.sin(5 * p[:, :1]) * np.cos(4 * p[:, 1:2])) * (1.5, 1.0, 0.7))
    original = positions_of(obj.data)
    t = loop_triangles(obj.data)
    assert len(t) > 4096
    sp = spherize_blender.import_spherize()
    first = None
    with RecordedMap(sp) as recorded:
        for props, threads in [({}, 0), ({"threads": 1}, 1), ({"threads": 2}, 2), ({"threads": 3}, 3)]:
            kwargs, report = recorded.run(props)
            assert kwargs["threads"] == threads and type(kwargs["threads"]) is int, (props, kwargs)
            sphere, _ = check_sphere_key(obj, original)
            if first is None:
                first = (sphere, report)
            else:
                # the same map, bit for bit, for any number of threads
                assert np.array_equal(sphere, first[0]), props
                assert report.optimize_iterations == first[1].optimize_iterations, props
                assert report.relax_moves == first[1].relax_moves, props
        # the library's own map with one thread: what the key holds (float32)
        ref, _ = recorded.real(original, t, ignore_unreferenced=True, threads=1)
        assert np.abs(first[0] - ref).max() < 1e-6
    rna = bpy.ops.object.spherize.get_rna_type().properties
    assert rna["threads"].default == 0, rna["threads"].default
    assert (rna["threads"].hard_min, rna["threads"].hard_max) == (0, 1024)


@case
def edit_mode_is_restored():
    bpy.ops.mesh.primitive_ico_sphere_add(subdivisions=2, radius=1.0)
    obj = bpy.context.active_object
    original = positions_of(obj.data)
    bpy.ops.object.mode_set(mode="EDIT")
    assert spherize_active() == {"FINISHED"}
    assert obj.mode == "EDIT"
    bpy.ops.object.mode_set(mode="OBJECT")
    check_sphere_key(obj, original)


@case
def loose_vertex():
    bpy.ops.mesh.primitive_ico_sphere_add(subdivisions=2, radius=1.0)
    obj = bpy.context.active_object
    obj.data.vertices.add(1)
    obj.data.vertices[-1].co = (0.1, 0.2, 0.3)
    obj.data.update()
    try:
        spherize_active(ignore_loose=False)
    except RuntimeError as e:
        assert "is used by no face" in str(e), str(e)
    else:
        raise AssertionError("a loose vertex was accepted with ignore_loose=False")
    original = positions_of(obj.data)
    assert spherize_active(ignore_loose=True) == {"FINISHED"}
    check_sphere_key(obj, original)


@case
def open_suzanne_is_refused_with_the_librarys_message():
    bpy.ops.mesh.primitive_monkey_add()
    check_refused(bpy.context.active_object, "")


@case
def genus_one_torus_is_refused():
    bpy.ops.mesh.primitive_torus_add()
    check_refused(bpy.context.active_object, "genus is 1")


@case
def open_grid_is_refused():
    bpy.ops.mesh.primitive_grid_add()
    check_refused(bpy.context.active_object, "open")


@case
def non_mesh_object_is_not_accepted():
    bpy.ops.object.camera_add()
    assert not bpy.ops.object.spherize.poll()


def load_addon():
    global spherize_blender
    if ADDON_ZIP:
        import addon_utils

        assert os.environ.get("BLENDER_USER_SCRIPTS"), "set BLENDER_USER_SCRIPTS to a temporary folder"
        assert bpy.ops.preferences.addon_install(filepath=ADDON_ZIP, overwrite=True) == {"FINISHED"}
        spherize_blender = addon_utils.enable("spherize_blender", default_set=False, handle_error=None)
        assert spherize_blender is not None, "addon_utils.enable failed"
        installed = os.path.dirname(os.path.abspath(spherize_blender.__file__))
        assert installed.startswith(os.path.abspath(os.environ["BLENDER_USER_SCRIPTS"])), installed
        sp = spherize_blender.import_spherize()
        assert os.path.dirname(os.path.abspath(sp.__file__)) == os.path.join(installed, "spherize"), sp.__file__
        assert os.path.dirname(os.path.abspath(sp.library_path())) == os.path.join(installed, "spherize")
        print(f"installed {ADDON_ZIP} into {installed}")
        return lambda: addon_utils.disable("spherize_blender", default_set=False)
    sys.path.insert(0, os.path.dirname(HERE))  # blender/: the add-on package
    import spherize_blender as module

    spherize_blender = module
    spherize_blender.register()
    return spherize_blender.unregister


def main():
    unload = load_addon()
    sp = spherize_blender.import_spherize()
    print(f"spherize {sp.version()} from {sp.library_path()}; package {os.path.dirname(sp.__file__)}")
    print(f"Blender {bpy.app.version_string}, Python {sys.version.split()[0]}, numpy {np.__version__}")
    failures = []
    for fn in RESULTS:
        reset_scene()
        t0 = time.perf_counter()
        try:
            fn()
        except Exception:  # noqa: BLE001 - collected and reported
            failures.append(fn.__name__)
            print(f"FAIL {fn.__name__}")
            traceback.print_exc()
        else:
            print(f"ok   {fn.__name__} ({time.perf_counter() - t0:.2f} s)")
    unload()
    print(f"spherize blender tests: {len(RESULTS) - len(failures)} passed, {len(failures)} failed")
    if failures:
        raise SystemExit(f"failed: {', '.join(failures)}")


main()
