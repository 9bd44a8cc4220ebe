"""spherize.map on generated meshes: a bijective map onto the unit sphere, the report,
options, progress and cancellation, interleaved (strided) input, threads."""

import threading

import numpy as np
import pytest

import spherize
from spherize import Stage, Status

from meshes import bumpy_sphere, horseshoe, icosahedron, icosphere, orientations


def assert_bijective_on_unit_sphere(sphere, triangles, outward=True):
    assert sphere.dtype == np.float64 and sphere.shape[1] == 3
    assert np.all(np.isfinite(sphere))
    np.testing.assert_allclose(np.linalg.norm(sphere, axis=1), 1.0, atol=1e-12)
    det = orientations(sphere, np.asarray(triangles))
    if outward:
        assert np.all(det > 0), f"{np.sum(det <= 0)} faces flipped or degenerate"
    else:
        assert np.all(det < 0), f"{np.sum(det >= 0)} faces flipped or degenerate"


def test_icosphere_maps_bijectively_with_a_report():
    v, f = icosphere(3)
    sphere, report = spherize.map(2.5 * v + (1.0, -2.0, 0.5), f)
    assert sphere.shape == v.shape
    assert_bijective_on_unit_sphere(sphere, f)
    assert isinstance(report, spherize.Report)
    assert (report.input_vertices, report.input_faces) == (len(v), len(f))
    assert report.flipped_faces == 0 and report.degenerate_faces == 0
    assert report.unreferenced_vertices == 0
    assert isinstance(report.path, spherize.Path)
    assert report.time_total > 0
    d = spherize.measure(v, f, sphere)
    assert d.flipped == 0 and d.degenerate == 0 and d.covering_degree == 1


def test_inward_wound_input_keeps_its_orientation():
    v, f = icosphere(2)
    sphere, _ = spherize.map(v, f[:, ::-1])
    assert_bijective_on_unit_sphere(sphere, f[:, ::-1], outward=False)


def test_ellipsoid_and_bumpy_star_shaped_mesh():
    v, f = icosphere(3)
    sphere, _ = spherize.map(v * (3.0, 1.0, 0.4), f)
    assert_bijective_on_unit_sphere(sphere, f)
    v, f = bumpy_sphere(3)
    sphere, report = spherize.map(v, f)
    assert_bijective_on_unit_sphere(sphere, f)
    assert report.flipped_faces == 0


def test_horseshoe_not_star_shaped():
    # Needs the whole pipeline (simplification, flattening, reinsertion).
    v, f = horseshoe(3)
    sphere, report = spherize.map(v, f)
    assert_bijective_on_unit_sphere(sphere, f)
    assert report.collapses > 0 or report.fallback_collapses > 0


def test_map_is_deterministic():
    v, f = bumpy_sphere(2)
    a, _ = spherize.map(v, f)
    b, _ = spherize.map(v, f)
    assert np.array_equal(a, b)


def test_lists_float32_and_int32_inputs():
    v, f = icosphere(1)
    ref, _ = spherize.map(v, f)
    s, _ = spherize.map(v.tolist(), f.tolist())
    assert np.array_equal(s, ref)
    s32, _ = spherize.map(v.astype(np.float32), f.astype(np.int32))
    assert_bijective_on_unit_sphere(s32, f)
    s_u, _ = spherize.map(v, f.astype(np.uint32))
    assert np.array_equal(s_u, ref)


def test_interleaved_vertex_buffer_is_passed_with_its_stride():
    v, f = bumpy_sphere(2)
    n = len(v)
    # An interleaved buffer: normal (3), position (3), uv (2) per vertex: 64 bytes a row.
    buf = np.random.default_rng(1).normal(size=(n, 8))
    buf[:, 3:6] = v
    view = buf[:, 3:6]
    points = spherize._Points(view, "vertices")
    assert points.stride == 64 and np.shares_memory(points.array, buf), "the view was copied"
    packed, _ = spherize.map(v, f)
    strided, _ = spherize.map(view, f)
    assert np.array_equal(strided, packed)
    # The same for the sphere given to measure, and for validate.
    sbuf = np.zeros((n, 5))
    sbuf[:, 1:4] = packed
    assert spherize.measure(view, f, sbuf[:, 1:4]) == spherize.measure(v, f, packed)
    assert spherize.validate(view, f) == spherize.validate(v, f)
    # A transposed (column-major) array is not a valid stride: it is copied, same result.
    fortran = np.asfortranarray(v)
    assert np.array_equal(spherize.map(fortran, f)[0], packed)


@pytest.mark.parametrize(
    "options",
    [
        dict(err=0),
        dict(err=0.2),
        dict(relax_sweeps=0),
        dict(relax_sweeps=3),
        dict(curvature="k"),
        dict(curvature=spherize.Curvature.KS),
        dict(iterations=10, max_rounds=2, dist=1e-3),
        dict(method=spherize.Method.CURVATURE),
        dict(method="default"),
        dict(energy="balanced"),
        dict(energy="conformal"),
        dict(energy="AUTHALIC"),
        dict(energy="default"),
        dict(energy=spherize.Energy.CONFORMAL),
        dict(energy=3),
        dict(area_weight=0.3),
        dict(area_weight=1.0),
        dict(area_weight=np.float32(0.75), energy="conformal"),
        dict(area_weight=1, energy="authalic", relax_sweeps=0),
        dict(threads=1),
        dict(threads=2, energy="conformal"),
        dict(threads=np.uint8(3)),
        dict(newton=True),
        dict(newton=True, relax_sweeps=8, energy="authalic"),
    ],
    ids=str,
)
def test_options_are_accepted(options):
    v, f = bumpy_sphere(2)
    sphere, report = spherize.map(v, f, **options)
    assert_bijective_on_unit_sphere(sphere, f)
    # the weight the optimizer used: the one asked for, else the energy's preset
    energy = spherize.Energy[options["energy"].upper()] if isinstance(options.get("energy"), str) else (
        spherize.Energy(options.get("energy", spherize.Energy.DEFAULT))
    )
    preset = {
        spherize.Energy.DEFAULT: 0.77,
        spherize.Energy.BALANCED: 0.77,
        spherize.Energy.CONFORMAL: 0.0,
        spherize.Energy.AUTHALIC: 0.99,
    }[energy]
    expected = float(options["area_weight"]) if "area_weight" in options else preset
    assert report.area_weight == expected, (report.area_weight, expected)
    assert 0.0 < report.stretch_efficiency <= 1.0
    assert report.area_ratio_std >= 0.0 and report.log_area_std >= 0.0
    assert isinstance(report.optimize_levels, int) and isinstance(report.optimize_iterations, int)
    if options.get("err") != 0:  # with no simplification there are no levels of step 5
        assert report.optimize_levels > 0
    # relax_sweeps (default 4) bounds the iterations of the final phase, one
    # per sweep and six and two steep ones with the authalic energy; 0
    # (NO_RELAX): none
    per_sweep = 8 if energy == spherize.Energy.AUTHALIC else 1
    assert report.optimize_iterations <= per_sweep * options.get("relax_sweeps", 4)
    if options.get("err") == 0:
        assert report.collapses == 0
    if options.get("relax_sweeps") == 0:
        assert report.relax_moves == 0 and report.optimize_iterations == 0


def test_any_number_of_threads_gives_the_same_map():
    # 5120 faces: more than the optimizer's chunk of 4096 terms per partial sum.
    v, f = bumpy_sphere(4)
    assert len(f) > 4096
    one, r1 = spherize.map(v, f, threads=1)
    assert_bijective_on_unit_sphere(one, f)
    for threads in [2, 3, 0]:
        other, r = spherize.map(v, f, threads=threads)
        assert np.array_equal(one, other), threads
        assert one.tobytes() == other.tobytes(), threads  # also the signs of zeros
        for name in ["relax_moves", "splits", "optimize_levels", "optimize_iterations",
                     "stretch_efficiency", "angle_distortion_sum"]:
            assert getattr(r, name) == getattr(r1, name), (threads, name)
    default, _ = spherize.map(v, f)
    assert np.array_equal(one, default)


@pytest.mark.parametrize("method", ["radial", "alexa"])
def test_baselines_on_a_star_shaped_mesh(method):
    v, f = icosphere(2)
    sphere, _ = spherize.map(v * (1.5, 1.0, 0.8), f, method=method)
    assert_bijective_on_unit_sphere(sphere, f)


def test_radial_refuses_a_mesh_that_is_not_star_shaped():
    v, f = horseshoe(3)
    with pytest.raises(spherize.MapFailedError) as e:
        spherize.map(v, f, method="radial")
    assert e.value.status is Status.NOT_STAR_SHAPED
    assert e.value.message


def test_unreferenced_vertices_accepted_on_request():
    v, f = icosphere(2)
    extra = np.vstack([v, [(0.3, -0.2, 0.1), (5.0, 0.0, 0.0)]])
    sphere, report = spherize.map(extra, f, ignore_unreferenced=True)
    assert report.unreferenced_vertices == 2 and report.input_vertices == len(v) + 2
    assert_bijective_on_unit_sphere(sphere, f)


def test_progress_reports_stages_in_order():
    v, f = bumpy_sphere(2)
    seen = []
    sphere, _ = spherize.map(v, f, progress=lambda fraction, stage: seen.append((fraction, stage)))
    assert_bijective_on_unit_sphere(sphere, f)
    assert seen, "the callback was never called"
    assert all(isinstance(s, Stage) for _, s in seen)
    assert all(0.0 <= x <= 1.0 for x, _ in seen)
    stages = [s for _, s in seen]
    assert stages[0] is Stage.VALIDATE and stages[-1] is Stage.CERTIFY
    assert Stage.NORMALIZE in stages


@pytest.mark.parametrize("at", [Stage.VALIDATE, Stage.NORMALIZE, Stage.CERTIFY])
def test_progress_returning_true_cancels(at):
    v, f = bumpy_sphere(2)
    calls = []

    def cancel(fraction, stage):
        calls.append(stage)
        return stage == at

    with pytest.raises(spherize.Cancelled) as e:
        spherize.map(v, f, progress=cancel)
    assert e.value.status is Status.CANCELLED
    assert "cancel" in e.value.message
    assert calls[-1] == at, "the library called back after the cancel"


def test_exception_in_progress_cancels_and_is_reraised():
    v, f = bumpy_sphere(2)
    calls = []

    def boom(fraction, stage):
        calls.append(stage)
        if stage == Stage.NORMALIZE:
            raise ZeroDivisionError("from the callback")
        return False

    with pytest.raises(ZeroDivisionError, match="from the callback"):
        spherize.map(v, f, progress=boom)
    assert calls[-1] == Stage.NORMALIZE
    # The library is fine afterwards.
    sphere, _ = spherize.map(v, f)
    assert_bijective_on_unit_sphere(sphere, f)


def test_keyboard_interrupt_in_progress_propagates():
    v, f = icosphere(1)

    def interrupt(fraction, stage):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        spherize.map(v, f, progress=interrupt)


def test_simplify_returns_a_closed_submesh_in_input_coordinates():
    v, f = icosphere(3)
    v = v * (2.0, 1.0, 1.0) + (0.0, 3.0, 0.0)
    err = 0.05
    positions, ids, tris = spherize.simplify(v, f, err=err)
    assert len(positions) == len(ids) <= len(v)
    assert len(np.unique(ids)) == len(ids) and ids.max() < len(v)
    assert tris.max() < len(positions)
    # Closed, genus 0 and wound like the input.
    assert spherize.validate(positions, tris).orientation == 1
    # In the input's coordinates: within err * diagonal of the input's bounding box.
    lo, hi = v.min(axis=0), v.max(axis=0)
    slack = err * np.linalg.norm(hi - lo) + 1e-12
    assert np.all(positions >= lo - slack) and np.all(positions <= hi + slack)
    # err = 0: no simplification at all, the input's own positions (PCA undone).
    positions0, ids0, tris0 = spherize.simplify(v, f, err=0)
    assert len(positions0) == len(v) and len(tris0) == len(f)
    np.testing.assert_allclose(positions0, v[ids0], rtol=0, atol=1e-12)


def test_simplify_really_simplifies():
    # Needs step 2 (quadric simplification).
    v, f = icosphere(4)
    positions, ids, tris = spherize.simplify(v, f, err=0.05)
    assert len(positions) < len(v) // 2


def test_simplify_refuses_invalid_meshes_and_can_be_cancelled():
    v, f = icosphere(3)
    with pytest.raises(spherize.InvalidMeshError) as e:
        spherize.simplify(v, f[1:])
    assert e.value.status is Status.OPEN_BOUNDARY
    calls = []
    spherize.simplify(v, f, progress=lambda x, s: calls.append(s))
    if not calls:
        pytest.skip("spherize_simplify did not call the progress callback on this mesh")
    with pytest.raises(spherize.Cancelled):
        spherize.simplify(v, f, progress=lambda x, s: True)


def test_concurrent_calls_in_threads():
    v, f = bumpy_sphere(2)
    ref, _ = spherize.map(v, f)
    results, errors = {}, {}

    def good(i):
        results[i] = spherize.map(v, f)[0]

    def bad(i):
        try:
            spherize.map(v, f[:-1])
        except spherize.SpherizeError as e:
            errors[i] = e

    threads = [threading.Thread(target=good if i % 2 else bad, args=(i,)) for i in range(6)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert all(np.array_equal(r, ref) for r in results.values()) and len(results) == 3
    assert len(errors) == 3 and all(e.status is Status.OPEN_BOUNDARY for e in errors.values())
    assert all("the surface is open" in e.message for e in errors.values())


def test_empty_input_is_refused_not_crashing():
    with pytest.raises(spherize.InvalidMeshError) as e:
        spherize.map(np.zeros((0, 3)), np.zeros((0, 3), dtype=int))
    assert e.value.status is Status.TOO_FEW_VERTICES
