"""spherize.map_meshset (spherize.meshlab.map_current_mesh) with the real pymeshlab."""

import numpy as np
import pymeshlab
import pytest
from conftest import assert_one_to_one, blob

import spherize
import spherize.meshlab
import spherize.uv


def meshset_with_blob():
    v, f = blob()
    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(vertex_matrix=v, face_matrix=f.astype(np.int32)), "blob")
    return ms, v, f


def test_map_adds_the_sphere_as_a_new_current_mesh():
    ms, v, f = meshset_with_blob()
    report = spherize.map_meshset(ms)
    assert report.flipped_faces == 0
    assert ms.mesh_number() == 2
    sphere = ms.current_mesh()
    assert sphere.label() == "blob sphere"
    assert np.array_equal(sphere.face_matrix(), f)
    assert_one_to_one(v, f, sphere.vertex_matrix())
    direct, _ = spherize.map(v, f)
    assert np.array_equal(sphere.vertex_matrix(), direct)
    # The original is unchanged.
    orig = ms.mesh(0)
    assert np.array_equal(orig.vertex_matrix(), v)
    assert not orig.has_wedge_tex_coord()


def test_uv_on_the_original(tmp_path):
    ms, v, f = meshset_with_blob()
    spherize.map_meshset(ms, uv=True, name="S")
    assert ms.mesh_number() == 2
    assert ms.current_mesh().label() == "S"
    sphere = ms.current_mesh().vertex_matrix()
    orig = [ms.mesh(i) for i in range(10) if ms.mesh_id_exists(i) and ms.mesh(i).label() == "blob"]
    assert len(orig) == 1
    orig = orig[0]
    assert np.array_equal(orig.vertex_matrix(), v)
    assert np.array_equal(orig.face_matrix(), f)
    assert orig.has_wedge_tex_coord()
    uv = orig.wedge_tex_coord_matrix()
    assert uv.shape == (3 * len(f), 2)
    # MeshLab keeps texture coordinates in single precision.
    assert np.allclose(uv, spherize.uv.spherical_uv(sphere, f), rtol=0, atol=1e-6)
    assert uv[:, 1].min() >= 0 and uv[:, 1].max() <= 1
    assert uv[:, 0].min() >= 0 and uv[:, 0].max() < 2
    # Each face spans less than half the longitudes (seam faces were unwrapped),
    # except at most one around each pole.
    spans = np.ptp(uv[:, 0].reshape(-1, 3), axis=1)
    assert (spans > 0.5).sum() <= 2
    # The longitude of a corner is its sphere point's.
    lon = (np.arctan2(sphere[f[:, 0], 1], sphere[f[:, 0], 0]) + np.pi) / (2 * np.pi)
    assert np.allclose(np.mod(uv[0::3, 0], 1.0), lon, rtol=0, atol=1e-6)
    # MeshLab writes them.
    ms.set_current_mesh(orig.id())
    out = tmp_path / "uv.obj"
    ms.save_current_mesh(str(out))
    assert sum(line.startswith("vt ") for line in out.read_text().splitlines()) > 0


def test_invalid_mesh_adds_nothing():
    ms = pymeshlab.MeshSet()
    ms.create_torus()
    with pytest.raises(spherize.InvalidMeshError) as e:
        spherize.map_meshset(ms)
    assert e.value.status == spherize.Status.GENUS_NOT_ZERO
    assert ms.mesh_number() == 1
    with pytest.raises(ValueError, match="no mesh"):
        spherize.map_meshset(pymeshlab.MeshSet())


def test_meshlab_primitive_sphere():
    ms = pymeshlab.MeshSet()
    ms.create_sphere(subdiv=3)
    v = ms.current_mesh().vertex_matrix()
    f = ms.current_mesh().face_matrix()
    spherize.map_meshset(ms, threads=1)
    assert_one_to_one(v, f, ms.current_mesh().vertex_matrix())


@pytest.mark.parametrize("name", ["spot.obj", "cactus.off"])
def test_shared_meshes_loaded_by_meshlab(meshes_dir, name):
    ms = pymeshlab.MeshSet()
    ms.load_new_mesh(str(meshes_dir / "valid" / name))
    m = ms.current_mesh()
    v, f = m.vertex_matrix(), m.face_matrix()
    spherize.map_meshset(ms, uv=True)
    assert_one_to_one(v, f, ms.current_mesh().vertex_matrix())
