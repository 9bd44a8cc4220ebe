//! Every validation case of `Mesh::new`, on meshes built here, with the exact
//! status and message (each names the element and the numbers). The real
//! meshes of ../shared/meshes are checked in cli/tests/shared_meshes.rs, read
//! by the command's own readers.

use glam::DVec3;
use spherize::shapes::{self, Shape};
use spherize::{Mesh, Options, Progress, Status, ValidateOptions};

fn validate(positions: &[DVec3], triangles: &[[u32; 3]]) -> Result<Mesh, spherize::Error> {
    Mesh::new(
        positions.to_vec(),
        triangles.to_vec(),
        &ValidateOptions::default(),
    )
}

/// Asserts the refusal: status and full message.
fn refused(positions: &[DVec3], triangles: &[[u32; 3]], status: Status, message: &str) {
    match validate(positions, triangles) {
        Ok(_) => panic!("accepted, but should fail with {status:?}: {message}"),
        Err(e) => {
            assert_eq!(e.status, status, "message: {}", e.message);
            assert_eq!(e.message, message);
        }
    }
}

fn tetra() -> (Vec<DVec3>, Vec<[u32; 3]>) {
    let s = shapes::tetrahedron();
    (s.positions, s.triangles)
}

fn cube() -> (Vec<DVec3>, Vec<[u32; 3]>) {
    let s = shapes::cube();
    (s.positions, s.triangles)
}

/// `b` appended to `a`, translated by `offset`.
fn join(
    a: &(Vec<DVec3>, Vec<[u32; 3]>),
    b: &(Vec<DVec3>, Vec<[u32; 3]>),
    offset: DVec3,
) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    let n = a.0.len() as u32;
    let mut p = a.0.clone();
    p.extend(b.0.iter().map(|&q| q + offset));
    let mut t = a.1.clone();
    t.extend(b.1.iter().map(|f| f.map(|v| v + n)));
    (p, t)
}

/// A torus of `n x m` quads, two triangles each, outward wound: genus 1.
fn torus(n: u32, m: u32) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    use std::f64::consts::TAU;
    let mut p = Vec::new();
    for i in 0..n {
        for j in 0..m {
            let (u, v) = (TAU * i as f64 / n as f64, TAU * j as f64 / m as f64);
            p.push(DVec3::new(
                (2.0 + v.cos()) * u.cos(),
                (2.0 + v.cos()) * u.sin(),
                v.sin(),
            ));
        }
    }
    let id = |i: u32, j: u32| (i % n) * m + (j % m);
    let mut t = Vec::new();
    for i in 0..n {
        for j in 0..m {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            t.push([a, b, c]);
            t.push([a, c, d]);
        }
    }
    (p, t)
}

/// Two tori joined by a triangular tube (the connected sum): genus 2.
fn double_torus() -> (Vec<DVec3>, Vec<[u32; 3]>) {
    let a = torus(6, 8);
    let (mut p, mut t) = join(&a, &a, DVec3::new(8.0, 0.0, 0.0));
    let n = a.0.len() as u32;
    // Remove the last face of each torus; the tube's half-edges run opposite
    // to the boundaries left behind.
    let second = t.remove(t.len() - 1);
    let first = t.remove(a.1.len() - 1);
    assert!(second.iter().all(|&v| v >= n) && first.iter().all(|&v| v < n));
    let pp = first;
    let s = [second[0], second[2], second[1]];
    for i in 0..3 {
        let j = (i + 1) % 3;
        t.push([pp[i], pp[j], s[j]]);
        t.push([pp[i], s[j], s[i]]);
    }
    p.shrink_to_fit();
    (p, t)
}

#[test]
fn a_tetrahedron_a_cube_and_an_icosphere_are_valid() {
    for (p, t) in [tetra(), cube(), shapes::icosphere(2)] {
        let m = validate(&p, &t).unwrap();
        assert_eq!(m.orientation(), 1);
        assert!(m.unreferenced().is_empty());
        assert_eq!(m.edge_count(), 3 * t.len() / 2);
        // Connectivity: twins pair opposite half-edges; rings are closed fans.
        for h in 0..3 * t.len() as u32 {
            let g = m.twin(h);
            assert_eq!(m.twin(g), h);
            assert_eq!((m.origin(g), m.dest(g)), (m.dest(h), m.origin(h)));
        }
        let valence_sum: usize = (0..p.len() as u32).map(|v| m.valence(v)).sum();
        assert_eq!(valence_sum, 2 * m.edge_count());
    }
}

#[test]
fn index_out_of_range() {
    let (p, mut t) = tetra();
    t[2][1] = 7;
    refused(
        &p,
        &t,
        Status::IndexOutOfRange,
        "face 2 uses vertex 7 but there are 4 vertices",
    );
    t[2][1] = u32::MAX;
    refused(
        &p,
        &t,
        Status::IndexOutOfRange,
        "face 2 uses vertex 4294967295 but there are 4 vertices",
    );
}

#[test]
fn non_finite_coordinates() {
    let (mut p, t) = tetra();
    p[2].y = f64::NAN;
    refused(
        &p,
        &t,
        Status::NonFiniteCoordinate,
        "vertex 2 has a non-finite coordinate (y = NaN)",
    );
    let (mut p, t) = tetra();
    p[3].z = f64::NEG_INFINITY;
    refused(
        &p,
        &t,
        Status::NonFiniteCoordinate,
        "vertex 3 has a non-finite coordinate (z = -inf)",
    );
}

#[test]
fn a_face_repeating_a_vertex() {
    let (p, mut t) = tetra();
    t[1] = [0, 3, 0];
    refused(
        &p,
        &t,
        Status::DegenerateFace,
        "face 1 uses vertex 0 twice (0, 3, 0)",
    );
    t[1] = [3, 1, 1];
    refused(
        &p,
        &t,
        Status::DegenerateFace,
        "face 1 uses vertex 1 twice (3, 1, 1)",
    );
}

#[test]
fn a_zero_area_face_with_collinear_corners() {
    // Vertex 2 of the cube moved onto the segment from vertex 0 to vertex 3.
    let (mut p, t) = cube();
    assert_eq!(t[0], [0, 2, 3]);
    p[2] = (p[0] + p[3]) / 2.0;
    refused(
        &p,
        &t,
        Status::DegenerateFace,
        "face 0 has zero area: its corners (vertices 0, 2, 3) are collinear",
    );
}

#[test]
fn a_duplicate_face() {
    // The same corners in the same cyclic order.
    let (p, mut t) = tetra();
    t.push([2, 0, 1]);
    refused(
        &p,
        &t,
        Status::DuplicateFace,
        "faces 0 and 4 both use vertices (0, 1, 2), in the same order",
    );
}

#[test]
fn a_fold_is_a_non_manifold_edge() {
    // The same corners in opposite orders: the surface folds back on itself.
    let (p, mut t) = tetra();
    t.push([1, 0, 2]);
    refused(
        &p,
        &t,
        Status::NonManifoldEdge,
        "edge (0, 1) is shared by 3 faces (faces 0, 1, 4); 3 such edges in all; \
         faces 0 and 4 use the same three vertices in opposite orders (the surface folds back on itself)",
    );
}

#[test]
fn a_non_manifold_edge() {
    let (mut p, mut t) = tetra();
    p.push(DVec3::new(2.0, 2.0, 2.0));
    t.push([0, 1, 4]);
    refused(
        &p,
        &t,
        Status::NonManifoldEdge,
        "edge (0, 1) is shared by 3 faces (faces 0, 1, 4); 1 such edges in all",
    );
}

#[test]
fn a_vertex_pinching_two_tetrahedra() {
    // Two tetrahedra that share vertex 0 only.
    let (mut p, mut t) = join(&tetra(), &tetra(), DVec3::new(2.0, 0.0, 0.0));
    // vertex 4 (the copy of 0) becomes 0; vertex 7 moves into slot 4.
    for v in t.iter_mut().flatten() {
        *v = match *v {
            4 => 0,
            7 => 4,
            x => x,
        };
    }
    p[4] = p[7];
    p.truncate(7);
    refused(
        &p,
        &t,
        Status::NonManifoldVertex,
        "vertex 0 is pinched: its link has 2 components (6 faces meet there)",
    );
}

#[test]
fn a_pinched_vertex_within_one_connected_surface() {
    // The icosahedron with two opposite vertices (0 and 3, no common
    // neighbour) merged into one: closed, edge-manifold and connected through
    // its edges, V - E + F = 1, and vertex 0 has two fans.
    let (mut p, mut t) = shapes::icosphere(0);
    for v in t.iter_mut().flatten() {
        *v = match *v {
            3 => 0,
            11 => 3,
            x => x,
        };
    }
    p[3] = p[11];
    p.truncate(11);
    refused(
        &p,
        &t,
        Status::NonManifoldVertex,
        "vertex 0 is pinched: its link has 2 components (10 faces meet there)",
    );
}

#[test]
fn an_open_boundary() {
    let (p, mut t) = cube();
    assert_eq!(t.pop(), Some([1, 7, 5]));
    refused(
        &p,
        &t,
        Status::OpenBoundary,
        "the surface is open: 3 boundary edges, the first is edge (1, 5) of face 4, used by no other face",
    );
}

#[test]
fn inconsistent_orientation() {
    let (p, mut t) = tetra();
    t[3].swap(1, 2);
    refused(
        &p,
        &t,
        Status::InconsistentOrientation,
        "faces 0 and 3 both traverse edge (1, 2) from vertex 1 to vertex 2: their orientations disagree",
    );
}

#[test]
fn multiple_components() {
    let two = join(&tetra(), &tetra(), DVec3::new(5.0, 0.0, 0.0));
    refused(
        &two.0,
        &two.1,
        Status::MultipleComponents,
        "the faces form 2 connected components (face 0 and face 4 are in different ones)",
    );
    let three = join(&two, &cube(), DVec3::new(0.0, 9.0, 0.0));
    refused(
        &three.0,
        &three.1,
        Status::MultipleComponents,
        "the faces form 3 connected components (face 0 and face 4 are in different ones)",
    );
}

#[test]
fn genus_one() {
    let (p, t) = torus(6, 8);
    refused(
        &p,
        &t,
        Status::GenusNotZero,
        "genus is 1 (V - E + F = 48 - 144 + 96 = 0), only genus 0 can be mapped to the sphere",
    );
}

#[test]
fn genus_two() {
    let (p, t) = double_torus();
    refused(
        &p,
        &t,
        Status::GenusNotZero,
        "genus is 2 (V - E + F = 96 - 294 + 196 = -2), only genus 0 can be mapped to the sphere",
    );
}

#[test]
fn too_few_vertices_or_faces() {
    let (p, t) = tetra();
    refused(
        &p[..3],
        &t[..1],
        Status::TooFewVertices,
        "the mesh has 3 vertices; a closed triangulated surface needs at least 4",
    );
    refused(
        &p,
        &t[..3],
        Status::TooFewVertices,
        "the mesh has 3 faces; a closed triangulated surface needs at least 4",
    );
    refused(
        &[],
        &[],
        Status::TooFewVertices,
        "the mesh has 0 vertices; a closed triangulated surface needs at least 4",
    );
}

#[test]
fn unreferenced_vertices_refused_or_accepted_with_the_option() {
    let (mut p, t) = tetra();
    p.push(DVec3::new(0.5, 0.25, 3.0));
    p.push(DVec3::new(0.0, 0.0, 0.0));
    refused(
        &p,
        &t,
        Status::UnreferencedVertex,
        "vertex 4 is used by no face (2 such vertices; set the ignore-unreferenced option to accept them)",
    );
    let m = Mesh::new(
        p.clone(),
        t.clone(),
        &ValidateOptions {
            ignore_unreferenced: true,
        },
    )
    .unwrap();
    assert_eq!(m.unreferenced(), &[4, 5]);
    assert!(!m.is_referenced(4) && m.is_referenced(3));
    assert_eq!(m.orientation(), 1);

    // The whole pipeline accepts them with the option and maps them to unit vectors.
    let opts = Options {
        ignore_unreferenced: true,
        ..Options::default()
    };
    let out = spherize::spherize(&p, &t, &opts, &mut Progress::none()).unwrap();
    assert_eq!(out.sphere.len(), 6);
    assert_eq!(out.report.unreferenced_vertices, 2);
    for q in &out.sphere {
        assert!((q.length() - 1.0).abs() < 1e-12, "{q}");
    }
    // Vertex 5 sits exactly at the centroid: it goes to (0, 0, 1), as documented
    // for SPHERIZE_FLAG_IGNORE_UNREFERENCED.
    assert_eq!(out.sphere[5], DVec3::Z);
}

#[test]
fn zero_volume() {
    // A flat, closed, double-sided square: a fan on top, two triangles below.
    let p = vec![
        DVec3::new(-1.0, -1.0, 0.0),
        DVec3::new(1.0, -1.0, 0.0),
        DVec3::new(1.0, 1.0, 0.0),
        DVec3::new(-1.0, 1.0, 0.0),
        DVec3::new(0.0, 0.0, 0.0),
    ];
    let t = vec![
        [0, 1, 4],
        [1, 2, 4],
        [2, 3, 4],
        [3, 0, 4],
        [0, 2, 1],
        [0, 3, 2],
    ];
    let e = validate(&p, &t).unwrap_err();
    assert_eq!(e.status, Status::ZeroVolume, "{}", e.message);
    let diag = (8.0f64).sqrt();
    assert_eq!(
        e.message,
        format!(
            "the enclosed volume is 0e0 (bounding-box diagonal {diag:e}): the surface is flat, so its orientation is undefined"
        )
    );
}

#[test]
fn inward_wound_input_is_accepted_with_orientation_minus_one() {
    for s in [
        shapes::inward(shapes::cube()),
        shapes::inward(tetra_shape()),
    ] {
        let m = validate(&s.positions, &s.triangles).unwrap();
        assert_eq!(m.orientation(), -1, "{}", s.name);
        let outward = m.outward_triangles();
        for (o, i) in outward.iter().zip(&s.triangles) {
            assert_eq!(*o, [i[0], i[2], i[1]]);
        }
        // The map keeps the input's orientation: every input face is negative on the sphere.
        let out = spherize::spherize(
            &s.positions,
            &s.triangles,
            &Options::default(),
            &mut Progress::none(),
        )
        .unwrap();
        for t in &s.triangles {
            let [a, b, c] = t.map(|v| out.sphere[v as usize]);
            assert!(a.dot(b.cross(c)) < 0.0, "{}: face {t:?}", s.name);
        }
    }
}

fn tetra_shape() -> Shape {
    shapes::tetrahedron()
}

/// The first failing check wins, in the documented order: counts, indices,
/// coordinates, repeated vertices, duplicates, edges (non-manifold, boundary,
/// orientation), unreferenced, pinched vertices, components, genus, zero
/// area, volume.
#[test]
fn checks_run_in_the_documented_order() {
    // Index out of range beats a NaN coordinate.
    let (mut p, mut t) = tetra();
    p[0].x = f64::NAN;
    t[0][0] = 9;
    assert_eq!(
        validate(&p, &t).unwrap_err().status,
        Status::IndexOutOfRange
    );
    // A non-manifold edge beats the boundary edges it comes with.
    let (mut p, mut t) = tetra();
    p.push(DVec3::ONE * 2.0);
    t.push([0, 1, 4]);
    assert_eq!(
        validate(&p, &t).unwrap_err().status,
        Status::NonManifoldEdge
    );
    // Two separate tori: more than one component is reported before the genus.
    let two = join(&torus(6, 8), &torus(6, 8), DVec3::new(10.0, 0.0, 0.0));
    assert_eq!(
        validate(&two.0, &two.1).unwrap_err().status,
        Status::MultipleComponents
    );
}

/// The checks of single elements run in parallel (20,480 faces: many
/// pieces of work); each still names the first offending element in
/// index order, whatever the number of threads.
#[test]
fn on_many_threads_the_first_fault_is_named() {
    let (p, t) = shapes::icosphere(5);
    assert_eq!(t.len(), 20480);
    let named = |p: &[DVec3], t: &[[u32; 3]]| {
        let messages: Vec<String> = [1, 2, 3]
            .into_iter()
            .map(|threads| {
                let opts = Options {
                    threads,
                    ..Options::default()
                };
                match spherize::spherize(p, t, &opts, &mut Progress::none()) {
                    Ok(_) => panic!("accepted"),
                    Err(e) => e.message,
                }
            })
            .collect();
        assert!(messages.iter().all(|m| *m == messages[0]), "{messages:?}");
        assert_eq!(
            validate(p, t).err().map(|e| e.message),
            Some(messages[0].clone())
        );
        messages[0].clone()
    };
    let n = p.len();
    let mut bad = t.clone();
    bad[15000][2] = n as u32 + 5;
    bad[9000][1] = n as u32 + 1;
    assert_eq!(
        named(&p, &bad),
        format!("face 9000 uses vertex {} but there are {n} vertices", n + 1)
    );
    let mut q = p.clone();
    q[8000].x = f64::INFINITY;
    q[3000].z = f64::NAN;
    assert_eq!(
        named(&q, &t),
        "vertex 3000 has a non-finite coordinate (z = NaN)"
    );
    let mut bad = t.clone();
    bad[20000] = [bad[20000][0], bad[20000][0], bad[20000][2]];
    bad[12000] = [bad[12000][0], bad[12000][1], bad[12000][1]];
    let r = bad[12000];
    assert_eq!(
        named(&p, &bad),
        format!(
            "face 12000 uses vertex {} twice ({}, {}, {})",
            r[1], r[0], r[1], r[2]
        )
    );
    // Two vertices moved onto a neighbour: the faces holding both have no area.
    let mut q = p.clone();
    let (far, near) = (t[18000], t[6000]);
    q[far[1] as usize] = q[far[0] as usize];
    q[near[1] as usize] = q[near[0] as usize];
    let first = (0..t.len())
        .find(|&f| {
            [far, near]
                .iter()
                .any(|e| t[f].contains(&e[0]) && t[f].contains(&e[1]))
        })
        .unwrap();
    let s = t[first];
    assert_eq!(
        named(&q, &t),
        format!(
            "face {first} has zero area: its corners (vertices {}, {}, {}) are collinear",
            s[0], s[1], s[2]
        )
    );
}
