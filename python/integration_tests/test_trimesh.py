"""spherize.map_trimesh with the real trimesh package."""

import numpy as np
import pytest
import trimesh
from conftest import assert_one_to_one, blob

import spherize


def test_map_trimesh_returns_the_sphere_with_the_same_faces():
    v, f = blob()
    mesh = trimesh.Trimesh(vertices=v, faces=f, process=False)
    sphere = spherize.map_trimesh(mesh)
    assert isinstance(sphere, trimesh.Trimesh)
    assert np.array_equal(sphere.faces, mesh.faces)
    assert sphere.vertices.shape == mesh.vertices.shape
    assert_one_to_one(v, f, sphere.vertices)
    # The same map as the array API, bit for bit.
    direct, report = spherize.map(v, f)
    assert np.array_equal(np.asarray(sphere.vertices), direct)
    meta = sphere.metadata["spherize_report"]
    assert meta["input_vertices"] == len(v) and meta["flipped_faces"] == 0
    assert meta["angle_distortion_mean"] == report.angle_distortion_mean
    # Input untouched.
    assert np.array_equal(mesh.vertices, v)


def test_map_trimesh_passes_options():
    v, f = blob(level=2)
    mesh = trimesh.Trimesh(vertices=v, faces=f, process=False)
    s = spherize.map_trimesh(mesh, "alexa")
    assert_one_to_one(v, f, s.vertices)
    s = spherize.map_trimesh(mesh, energy="conformal", threads=1)
    assert s.metadata["spherize_report"]["area_weight"] == 0.0
    with pytest.raises(spherize.InvalidOptionError):
        spherize.map_trimesh(mesh, threads=5000)


def test_invalid_trimesh_raises_the_package_errors():
    torus = trimesh.creation.torus(major_radius=1.0, minor_radius=0.3)
    with pytest.raises(spherize.InvalidMeshError) as e:
        spherize.map_trimesh(torus)
    assert e.value.status == spherize.Status.GENUS_NOT_ZERO
    assert "genus is 1" in str(e.value)
    box = trimesh.creation.box()
    open_box = trimesh.Trimesh(vertices=box.vertices, faces=box.faces[1:], process=False)
    with pytest.raises(spherize.InvalidMeshError) as e:
        spherize.map_trimesh(open_box)
    assert e.value.status == spherize.Status.OPEN_BOUNDARY
    assert "boundary" in str(e.value)


def test_not_a_trimesh_is_a_type_error():
    scene = trimesh.Scene([trimesh.creation.box(), trimesh.creation.icosphere()])
    with pytest.raises(TypeError, match="Scene"):
        spherize.map_trimesh(scene)
    with pytest.raises(TypeError, match="ndarray"):
        spherize.map_trimesh(np.zeros((4, 3)))


@pytest.mark.parametrize("name", ["spot.obj", "cactus.off", "dino.off", "blobby.off"])
def test_shared_meshes_loaded_by_trimesh(meshes_dir, name):
    # merge_tex: one vertex per position even where texture coordinates differ.
    mesh = trimesh.load(meshes_dir / "valid" / name, force="mesh", merge_tex=True)
    assert len(mesh.vertices) == {"spot.obj": 2930, "cactus.off": 620, "dino.off": 3916,
                                  "blobby.off": 2027}[name]
    sphere = spherize.map_trimesh(mesh)
    assert np.array_equal(sphere.faces, mesh.faces)
    assert_one_to_one(mesh.vertices, mesh.faces, sphere.vertices)


def test_shared_invalid_meshes_loaded_by_trimesh(meshes_dir):
    files = sorted((meshes_dir / "invalid").iterdir())
    assert files
    for path in files:
        mesh = trimesh.load(path, process=False, force="mesh")
        with pytest.raises(spherize.InvalidMeshError) as e:
            spherize.map_trimesh(mesh)
        assert e.value.status != spherize.Status.OK, path
        assert str(e.value), path


def test_texture_seams_split_by_trimesh_get_a_hint(meshes_dir):
    # trimesh splits spot's vertices along its texture seams (3225 instead of 2930):
    # the surface is open there, and the error says how to load it.
    mesh = trimesh.load(meshes_dir / "valid" / "spot.obj", process=False, force="mesh")
    assert len(mesh.vertices) == 3225
    with pytest.raises(spherize.InvalidMeshError) as e:
        spherize.map_trimesh(mesh)
    assert e.value.status == spherize.Status.OPEN_BOUNDARY
    assert "boundary edges" in str(e.value) and "merge_tex=True" in str(e.value)
