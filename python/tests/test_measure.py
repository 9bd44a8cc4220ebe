"""spherize.measure against closed forms (identity, similarity, mirror) and against
an independent numpy evaluation of the header's formulas."""

import numpy as np
import pytest

import spherize

from meshes import icosphere


def corner_angles(p, t):
    a, b, c = (p[t[:, i]] for i in range(3))

    def angle(x, y, z):  # at x, between y - x and z - x
        u, w = y - x, z - x
        cos = np.einsum("ij,ij->i", u, w) / (np.linalg.norm(u, axis=1) * np.linalg.norm(w, axis=1))
        return np.arccos(np.clip(cos, -1, 1))

    return np.stack([angle(a, b, c), angle(b, c, a), angle(c, a, b)], axis=1)


def areas(p, t):
    a, b, c = (p[t[:, i]] for i in range(3))
    return 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)


def local_coords(p, t):
    """2x2 matrix per face: the edges b - a and c - a in an orthonormal frame of the face."""
    a, b, c = (p[t[:, i]] for i in range(3))
    e1, e2 = b - a, c - a
    u = e1 / np.linalg.norm(e1, axis=1, keepdims=True)
    w = e2 - np.einsum("ij,ij->i", e2, u)[:, None] * u
    w /= np.linalg.norm(w, axis=1, keepdims=True)
    m = np.empty((len(t), 2, 2))
    m[:, 0, 0] = np.einsum("ij,ij->i", e1, u)
    m[:, 1, 0] = 0.0
    m[:, 0, 1] = np.einsum("ij,ij->i", e2, u)
    m[:, 1, 1] = np.einsum("ij,ij->i", e2, w)
    return m


def reference_distortion(mesh, sphere, t):
    am, as_ = corner_angles(mesh, t), corner_angles(sphere, t)
    Am, As = areas(mesh, t), areas(sphere, t)
    rel = (am - as_) / as_
    log_ratio = np.log((As / As.sum()) / (Am / Am.sum()))
    jac = local_coords(sphere, t) @ np.linalg.inv(local_coords(mesh, t))
    sv = np.linalg.svd(jac, compute_uv=False)
    k = sv[:, 0] / sv[:, 1]
    # Sander's L2 stretch of the inverse map (sphere -> mesh): singular values 1 / sv
    l2_face = (sv[:, 0] ** -2 + sv[:, 1] ** -2) / 2
    l2 = (np.sum(Am * l2_face) / Am.sum()) * (As.sum() / Am.sum())
    ratio = (As / As.sum()) / (Am / Am.sum())
    return dict(
        angle_sum=np.sum(rel**2),
        angle_mean=np.mean(rel**2),
        area=np.sum((Am / Am.sum() - As / As.sum()) ** 2),
        log_area_mean=np.mean(log_ratio),
        log_area_std=np.std(log_ratio),
        angle_error_mean_deg=np.degrees(np.mean(np.abs(am - as_))),
        conformal_mean=np.sum(Am * k) / Am.sum(),
        conformal_max=np.max(k),
        stretch_efficiency=1 / l2,
        area_ratio_std=np.std(ratio),
    )


def test_identity_is_distortion_free():
    v, f = icosphere(2)
    d = spherize.measure(v, f, v)
    assert isinstance(d, spherize.Distortion)
    assert (d.flipped, d.degenerate, d.covering_degree) == (0, 0, 1)
    for name in ["angle_sum", "angle_mean", "area", "log_area_mean", "log_area_std", "angle_error_mean_deg"]:
        assert abs(getattr(d, name)) < 1e-12, (name, getattr(d, name))
    assert d.conformal_mean == pytest.approx(1.0, abs=1e-12)
    assert d.conformal_max == pytest.approx(1.0, abs=1e-12)
    assert d.stretch_efficiency == pytest.approx(1.0, abs=1e-12) and d.stretch_efficiency <= 1.0
    assert abs(d.area_ratio_std) < 1e-12


def test_similarity_is_distortion_free_and_sphere_need_not_be_unit():
    v, f = icosphere(2)
    mesh = 0.3 * v + (4.0, 5.0, -1.0)
    c, s = np.cos(0.7), np.sin(0.7)
    rot = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    d = spherize.measure(mesh, f, 3.0 * v @ rot.T)
    assert (d.flipped, d.degenerate, d.covering_degree) == (0, 0, 1)
    assert d.angle_sum < 1e-12 and d.area < 1e-12 and d.angle_error_mean_deg < 1e-9
    # sigma_max / sigma_min from (sqrt(F + 2D) +- sqrt(F - 2D)) / 2 (F = |J|^2, D = det J)
    # carries an error of order sqrt(machine epsilon) ~ 1.5e-8 when F - 2D is ~0.
    assert d.conformal_max == pytest.approx(1.0, abs=1e-7)
    assert d.stretch_efficiency == pytest.approx(1.0, abs=1e-12) and d.area_ratio_std < 1e-12


def test_mirror_flips_every_face():
    v, f = icosphere(1)
    d = spherize.measure(v, f, v * (-1.0, 1.0, 1.0))
    assert d.flipped == len(f) and d.degenerate == 0 and d.covering_degree == -1
    assert d.angle_sum < 1e-12 and d.area < 1e-12


def test_inward_input_is_measured_in_its_own_orientation():
    v, f = icosphere(1)
    d = spherize.measure(v, f[:, ::-1], v)
    assert (d.flipped, d.degenerate) == (0, 0)


def test_degenerate_faces_are_counted_not_refused():
    v, f = icosphere(1)
    sphere = v.copy()
    sphere[f[0, 2]] = 0.0  # the origin: every face around this vertex is coplanar with it
    d = spherize.measure(v, f, sphere)
    around = np.sum(np.any(f == f[0, 2], axis=1))
    assert d.degenerate == around


def test_collapsed_sphere_gives_the_documented_nans():
    v, f = icosphere(1)
    d = spherize.measure(v, f, np.tile([0.0, 0.0, 1.0], (len(v), 1)))
    assert d.degenerate == len(f)
    for name in ["stretch_efficiency", "area_ratio_std", "log_area_std", "angle_mean", "area"]:
        assert np.isnan(getattr(d, name)), name


def test_stretched_mesh_matches_the_header_formulas():
    v, f = icosphere(2)
    mesh = v * (2.0, 1.0, 0.5)
    d = spherize.measure(mesh, f, v)
    ref = reference_distortion(mesh, v, f)
    assert ref["angle_sum"] > 1e-3  # a real distortion, not a trivial zero
    assert ref["stretch_efficiency"] < 0.9 and ref["area_ratio_std"] > 0.1
    for name, value in ref.items():
        assert getattr(d, name) == pytest.approx(value, rel=1e-9, abs=1e-12), name
    assert (d.flipped, d.degenerate, d.covering_degree) == (0, 0, 1)


def test_non_finite_sphere_point_is_refused():
    v, f = icosphere(1)
    s = v.copy()
    s[3, 2] = np.inf
    with pytest.raises(spherize.InvalidMeshError) as e:
        spherize.measure(v, f, s)
    assert e.value.status is spherize.Status.NON_FINITE_COORDINATE
    assert "sphere point 3" in e.value.message


def test_report_distortion_matches_measure_of_the_map():
    v, f = icosphere(2)
    mesh = v * (1.5, 1.0, 0.8)
    sphere, report = spherize.map(mesh, f)
    d = spherize.measure(mesh, f, sphere)
    assert report.angle_distortion_sum == pytest.approx(d.angle_sum, rel=1e-9, abs=1e-15)
    assert report.angle_distortion_mean == pytest.approx(d.angle_mean, rel=1e-9, abs=1e-15)
    assert report.area_distortion == pytest.approx(d.area, rel=1e-9, abs=1e-15)
    for name in ["stretch_efficiency", "area_ratio_std", "log_area_std"]:
        assert getattr(report, name) == pytest.approx(getattr(d, name), rel=1e-9, abs=1e-15), name
    assert 0 < d.stretch_efficiency < 1
