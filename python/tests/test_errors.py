"""Every kind of refusal: the exception class, the library's status and its message
(which names the offending element), identical through map, validate and measure."""

import numpy as np
import pytest

import spherize
from spherize import Status

from meshes import icosahedron, icosphere, tetrahedron, torus


def _index_out_of_range():
    v, f = icosahedron()
    f = f.copy()
    f[3, 1] = len(v)
    return v, f


def _negative_index():
    v, f = icosahedron()
    f = f.copy()
    f[4, 2] = -1
    return v, f


def _non_finite(value):
    def make():
        v, f = icosahedron()
        v = v.copy()
        v[5, 1] = value
        return v, f

    return make


def _repeated_vertex():
    v, f = icosahedron()
    f = f.copy()
    f[7] = (f[7, 0], f[7, 0], f[7, 2])
    return v, f


def _zero_area():
    # Move vertex 5 onto the segment between vertices 0 and 11: face 0 (0, 11, 5)
    # becomes collinear while the mesh stays closed, manifold and genus 0.
    v, f = icosahedron()
    v = v.copy()
    v[5] = (v[0] + v[11]) / 2
    return v, f


def _duplicate():
    v, f = icosahedron()
    return v, np.vstack([f, f[:1, [1, 2, 0]]])


def _non_manifold_edge():
    # Two tetrahedra glued along edge (0, 1): that edge has 4 faces.
    v, f = tetrahedron()
    v2 = np.vstack([v, [(2.5, 0.0, 0.0), (2.0, 1.5, 0.5)]])
    f2 = np.vstack([f, [(0, 4, 1), (0, 5, 4), (1, 4, 5), (0, 1, 5)]])
    return v2, f2


def _non_manifold_vertex():
    # Two tetrahedra sharing only vertex 0: closed and edge-manifold, pinched at 0.
    v, f = tetrahedron()
    w = -v[1:] + 2 * v[0]
    v2 = np.vstack([v, w])
    g = np.array([(0, 2, 1), (0, 3, 2), (0, 1, 3), (1, 2, 3)])  # reflected copy, reversed
    g = np.where(g == 0, 0, g + 3)
    return v2, np.vstack([f, g])


def _open():
    v, f = icosahedron()
    return v, f[:-1]


def _inconsistent():
    v, f = icosahedron()
    f = f.copy()
    f[6] = f[6, ::-1]
    return v, f


def _components():
    v, f = icosahedron()
    return np.vstack([v, v + 5.0]), np.vstack([f, f + len(v)])


def _too_few_vertices():
    return np.eye(3), np.array([(0, 1, 2)])


def _too_few_faces():
    v, f = tetrahedron()
    return v, f[:3]


def _unreferenced():
    v, f = icosahedron()
    return np.vstack([v, [(0.1, 0.2, 0.3)]]), f


def _zero_volume():
    # A flat square, closed by two different triangulations of its two sides.
    v = np.array([(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0)], dtype=float)
    f = np.array([(0, 1, 2), (0, 2, 3), (1, 0, 3), (1, 3, 2)])
    return v, f


MESH_ERRORS = [
    ("index out of range", _index_out_of_range, Status.INDEX_OUT_OF_RANGE, "face 3 uses vertex 12 but there are 12 vertices"),
    ("negative index", _negative_index, Status.INDEX_OUT_OF_RANGE, "face 4 uses vertex -1"),
    ("nan", _non_finite(np.nan), Status.NON_FINITE_COORDINATE, "vertex 5 has a non-finite coordinate (y"),
    ("inf", _non_finite(np.inf), Status.NON_FINITE_COORDINATE, "vertex 5 has a non-finite coordinate (y"),
    ("repeated vertex", _repeated_vertex, Status.DEGENERATE_FACE, "face 7 uses vertex 11 twice"),
    ("zero area", _zero_area, Status.DEGENERATE_FACE, "face 0 has zero area"),
    ("duplicate", _duplicate, Status.DUPLICATE_FACE, "faces 0 and 20"),
    ("non-manifold edge", _non_manifold_edge, Status.NON_MANIFOLD_EDGE, "edge (0, 1) is shared by 4 faces"),
    ("non-manifold vertex", _non_manifold_vertex, Status.NON_MANIFOLD_VERTEX, "vertex 0 is pinched"),
    ("open", _open, Status.OPEN_BOUNDARY, "the surface is open: 3 boundary edges"),
    ("inconsistent orientation", _inconsistent, Status.INCONSISTENT_ORIENTATION, "orientations disagree"),
    ("components", _components, Status.MULTIPLE_COMPONENTS, "2 connected components"),
    ("genus 1 torus", lambda: torus(), Status.GENUS_NOT_ZERO, "genus is 1"),
    ("too few vertices", _too_few_vertices, Status.TOO_FEW_VERTICES, "3 vertices"),
    ("too few faces", _too_few_faces, Status.TOO_FEW_VERTICES, "3 faces"),
    ("unreferenced", _unreferenced, Status.UNREFERENCED_VERTEX, "vertex 12 is used by no face"),
    ("zero volume", _zero_volume, Status.ZERO_VOLUME, "enclosed volume"),
]


@pytest.mark.parametrize("name,make,status,fragment", MESH_ERRORS, ids=[e[0] for e in MESH_ERRORS])
def test_invalid_mesh_raises_with_status_and_message(name, make, status, fragment):
    v, f = make()
    with pytest.raises(spherize.InvalidMeshError) as e:
        spherize.map(v, f)
    err = e.value
    assert isinstance(err, spherize.SpherizeError) and isinstance(err, ValueError)
    assert err.status is status
    assert fragment in err.message, err.message
    assert str(err) == f"{status.c_name}: {err.message}"
    # validate gives the same status and message (the header's promise).
    with pytest.raises(spherize.InvalidMeshError) as e2:
        spherize.validate(v, f)
    assert (e2.value.status, e2.value.message) == (err.status, err.message)


@pytest.mark.parametrize(
    "name,make,status,fragment",
    [e for e in MESH_ERRORS if e[2] is not Status.UNREFERENCED_VERTEX],
    ids=[e[0] for e in MESH_ERRORS if e[2] is not Status.UNREFERENCED_VERTEX],
)
def test_measure_refuses_the_same_meshes(name, make, status, fragment):
    v, f = make()
    with pytest.raises(spherize.InvalidMeshError) as e:
        spherize.measure(v, f, np.nan_to_num(v))
    assert e.value.status is status


def test_unreferenced_vertex_accepted_on_request():
    v, f = _unreferenced()
    assert spherize.validate(v, f, ignore_unreferenced=True) == spherize.Validation(1, 1)


def test_validate_reports_orientation():
    v, f = icosphere(1)
    assert spherize.validate(v, f).orientation == 1
    assert spherize.validate(v, f[:, ::-1]).orientation == -1


BAD_OPTIONS = [
    (dict(err=2.0), "err is 2"),
    (dict(err=-0.1), "err is -0.1"),
    (dict(err=float("nan")), "err is NaN"),
    (dict(dist=-1.0), "dist is -1"),
    (dict(dist=float("inf")), "dist is inf"),
    (dict(method=7), "method is 7"),
    (dict(curvature=9), "curvature is 9"),
    (dict(method="bogus"), "method is 'bogus'"),
    (dict(curvature="gauss"), "curvature is 'gauss'"),
    (dict(iterations=0), "iterations is 0"),
    (dict(iterations=-5), "iterations is -5"),
    (dict(max_rounds=2**32), "max_rounds is 4294967296"),
    (dict(relax_sweeps=1.5), "relax_sweeps is 1.5"),
    (dict(dist=0.0), "dist = 0"),
    (dict(energy=99), "energy is 99 but must be 0 (default), 1 (SPHERIZE_ENERGY_BALANCED)"),
    (dict(energy="harmonic"), "energy is 'harmonic' but must be one of 'default', 'balanced'"),
    (dict(energy=-1), "energy is -1"),
    (dict(area_weight=-0.5), "area_weight is -0.5 but must be 0 (the energy's own weight) or in (0, 1]"),
    (dict(area_weight=1.5), "area_weight is 1.5"),
    (dict(area_weight=float("nan")), "area_weight is NaN"),
    (dict(area_weight=0), "area_weight = 0 cannot be passed"),
    (dict(area_weight=0.0, energy="authalic"), "energy='conformal'"),
    (dict(area_weight="half"), "area_weight is 'half'"),
    (dict(area_weight=True), "area_weight is True"),
    (dict(threads=5000), "threads is 5000 but must be at most 1024 (0: one per core)"),
    (dict(threads=1025), "threads is 1025"),
    (dict(threads=-1), "threads is -1"),
    (dict(threads=2**32), "threads is 4294967296"),
    (dict(threads=1.5), "threads is 1.5 but must be an integer"),
]


@pytest.mark.parametrize("options,fragment", BAD_OPTIONS, ids=[str(o[0]) for o in BAD_OPTIONS])
def test_bad_option_raises_invalid_option(options, fragment):
    v, f = icosahedron()
    with pytest.raises(spherize.InvalidOptionError) as e:
        spherize.map(v, f, **options)
    assert e.value.status is Status.INVALID_OPTION
    assert fragment in e.value.message, e.value.message


def test_wrong_shapes_and_types_raise_before_the_library():
    v, f = icosahedron()
    with pytest.raises(ValueError, match=r"vertices must have shape \(n, 3\)"):
        spherize.map(v[:, :2], f)
    with pytest.raises(ValueError, match=r"triangles must have shape \(m, 3\)"):
        spherize.map(v, f.ravel())
    with pytest.raises(TypeError, match="triangles must hold integers"):
        spherize.map(v, f.astype(float))
    with pytest.raises(ValueError, match="sphere has 11 points"):
        spherize.measure(v, f, v[:-1])


def test_exception_classes_by_status():
    assert spherize.errors.error_class_for(Status.CANCELLED) is spherize.Cancelled
    assert spherize.errors.error_class_for(Status.NOT_STAR_SHAPED) is spherize.MapFailedError
    assert spherize.errors.error_class_for(Status.DID_NOT_CONVERGE) is spherize.MapFailedError
    assert spherize.errors.error_class_for(Status.PANIC) is spherize.InternalError
    assert spherize.errors.error_class_for(Status.CERTIFICATION_FAILED) is spherize.InternalError
    assert issubclass(spherize.SpherizeMemoryError, MemoryError)
    assert spherize.errors.error_class_for(999) is spherize.SpherizeError
    e = spherize.SpherizeError(999, "x")
    assert e.status == 999 and str(e) == "status 999: x"
