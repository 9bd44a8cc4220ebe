use super::*;
use crate::error::Status;
use crate::mesh::{Mesh, ValidateOptions};
use crate::normalize::pca_normalize;
use crate::shapes;

/// PCA-normalized positions, outward triangles and the bounding-box
/// diagonal, as the pipeline prepares them.
fn prepare(p: Vec<DVec3>, t: Vec<[u32; 3]>) -> (Vec<DVec3>, Vec<[u32; 3]>, f64) {
    let mesh = Mesh::new(p, t, &ValidateOptions::default()).unwrap();
    let tris = mesh.outward_triangles().into_owned();
    let mut pos = mesh.positions().to_vec();
    pca_normalize(&mut pos, None);
    let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
    for q in &pos {
        lo = lo.min(*q);
        hi = hi.max(*q);
    }
    (pos, tris, (hi - lo).length())
}

fn run(pos: &[DVec3], tris: &[[u32; 3]], max_distance: f64) -> Simplified {
    run_on(pos, tris, max_distance, 2)
}

fn run_on(pos: &[DVec3], tris: &[[u32; 3]], max_distance: f64, threads: u32) -> Simplified {
    simplify(
        pos,
        tris,
        &SimplifyOptions { max_distance },
        &Threads::new(threads).unwrap(),
        &mut Progress::none(),
    )
    .unwrap()
}

/// The parallel setup and measurement give the same simplification, bit
/// for bit, on 1, 2 and 3 threads: the same collapses in the same order,
/// the same positions and the same two distances.
#[test]
fn the_result_does_not_depend_on_the_number_of_threads() {
    let b = shapes::noisy_blob(1);
    let mut p = b.positions;
    let t = shapes::subdivide(&mut p, &b.triangles);
    let t = shapes::subdivide(&mut p, &t);
    let t = shapes::subdivide(&mut p, &t);
    let t = shapes::subdivide(&mut p, &t);
    let (pos, tris, diag) = prepare(p, t);
    // Several chunks of the first candidates.
    assert!(tris.len() > 4 * ENTRY_CHUNK, "{} faces", tris.len());
    let key = |s: &Simplified| {
        let collapses: Vec<(u32, u32)> =
            s.pm.collapses()
                .iter()
                .map(|c| (c.kept, c.removed))
                .collect();
        let bits: Vec<[u64; 3]> = s
            .positions
            .iter()
            .map(|q| q.to_array().map(f64::to_bits))
            .collect();
        (
            collapses,
            bits,
            s.distance_input_to_simplified.to_bits(),
            s.distance_simplified_to_input.to_bits(),
        )
    };
    let one = key(&run_on(&pos, &tris, 0.02 * diag, 1));
    assert!(!one.0.is_empty());
    for threads in [2, 3] {
        assert!(
            key(&run_on(&pos, &tris, 0.02 * diag, threads)) == one,
            "{threads} threads differ from 1"
        );
    }
}

fn small_shapes() -> Vec<(&'static str, Vec<DVec3>, Vec<[u32; 3]>)> {
    let mut v = Vec::new();
    for s in [
        shapes::noisy_blob(3),
        shapes::twisted_starfish(3),
        shapes::bent_dumbbell(3),
        shapes::irregular_ellipsoid(3),
        shapes::cube(),
        shapes::tetrahedron(),
        shapes::inward(shapes::noisy_blob(2)),
    ] {
        v.push((s.name, s.positions, s.triangles));
    }
    let (p, t) = shapes::icosphere(3);
    v.push(("icosphere", p, t));
    v
}

/// Max over a barycentric grid on every face of `(sp, st)` of the exact
/// distance to the mesh `(tp, tt)`, by brute force.
fn brute_one_sided(
    sp: &[DVec3],
    st: &[[u32; 3]],
    tp: &[DVec3],
    tt: &[[u32; 3]],
    level: usize,
) -> f64 {
    let mut worst = 0.0f64;
    for f in st {
        let [a, b, c] = f.map(|v| sp[v as usize]);
        for i in 0..=level {
            for j in 0..=level - i {
                let k = level - i - j;
                let x = (a * i as f64 + b * j as f64 + c * k as f64) / level as f64;
                let d = tt
                    .iter()
                    .map(|g| {
                        let [u, v, w] = g.map(|q| tp[q as usize]);
                        dist2_point_tri(x, u, v, w)
                    })
                    .fold(f64::INFINITY, f64::min);
                worst = worst.max(d.sqrt());
            }
        }
    }
    worst
}

fn coarse(s: &Simplified) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    let sub = s.pm.extract();
    let p = sub
        .vertices
        .iter()
        .map(|&v| s.positions[v as usize])
        .collect();
    (p, sub.tris)
}

#[test]
fn coarse_mesh_is_a_valid_unflipped_sphere() {
    for (name, p, t) in small_shapes() {
        let (pos, tris, diag) = prepare(p, t);
        let s = run(&pos, &tris, 0.05 * diag);
        let (cp, ct) = coarse(&s);
        assert!(cp.len() >= 4, "{name}");
        let m = Mesh::new(cp.clone(), ct.clone(), &ValidateOptions::default())
            .unwrap_or_else(|e| panic!("{name}: coarse mesh invalid: {e}"));
        assert_eq!(m.orientation(), 1, "{name}: coarse mesh turned inside out");
        // No zero-area face (exact). Where the shape is thicker than twice
        // the bound, no face may oppose the input surface it stands for:
        // the area-weighted normal of the input triangles whose centroid is
        // nearest to it. (On thinner features the bound allows a coarse
        // sliver across the feature, so the test does not apply there.)
        let thick = !matches!(name, "twisted-starfish" | "bent-dumbbell");
        let mut acc = vec![DVec3::ZERO; ct.len()];
        for g in tris.iter().filter(|_| thick) {
            let [a, b, c] = g.map(|q| pos[q as usize]);
            let x = (a + b + c) / 3.0;
            let nearest = (0..ct.len())
                .min_by(|&i, &j| {
                    let d = |f: usize| {
                        let [u, v, w] = ct[f].map(|q| cp[q as usize]);
                        dist2_point_tri(x, u, v, w)
                    };
                    d(i).total_cmp(&d(j)).then(i.cmp(&j))
                })
                .unwrap();
            acc[nearest] += (b - a).cross(c - a);
        }
        for (f, g) in ct.iter().enumerate() {
            let [a, b, c] = g.map(|q| cp[q as usize]);
            assert!(
                !predicates::collinear(a, b, c),
                "{name}: face {f} degenerate"
            );
            let n = (b - a).cross(c - a);
            assert!(
                acc[f] == DVec3::ZERO || n.dot(acc[f]) > 0.0,
                "{name}: coarse face {f} is flipped against the input"
            );
        }
        assert!(s.distance_input_to_simplified <= 0.05 * diag, "{name}");
        assert!(s.distance_simplified_to_input <= 0.05 * diag, "{name}");
    }
}

#[test]
fn reported_bounds_hold_against_brute_force() {
    for (name, p, t, err) in [
        (
            "blob",
            shapes::noisy_blob(2).positions,
            shapes::noisy_blob(2).triangles,
            0.05,
        ),
        (
            "starfish",
            shapes::twisted_starfish(2).positions,
            shapes::twisted_starfish(2).triangles,
            0.03,
        ),
        (
            "ellipsoid",
            shapes::irregular_ellipsoid(2).positions,
            shapes::irregular_ellipsoid(2).triangles,
            0.02,
        ),
        {
            let b = shapes::noisy_blob(1);
            let mut p = b.positions;
            let t = shapes::subdivide(&mut p, &b.triangles);
            let t = shapes::subdivide(&mut p, &t);
            let t = shapes::subdivide(&mut p, &t);
            ("dense-blob", p, t, 0.3)
        },
    ] {
        let (pos, tris, diag) = prepare(p, t);
        let s = run(&pos, &tris, err * diag);
        assert!(!s.pm.collapses().is_empty(), "{name}: nothing simplified");
        if name == "dense-blob" {
            // This case exercises clusters of several vertices.
            let pm = ProgressiveMesh::new(pos.len(), &tris);
            let st = State::new(&pos, &tris, pm, err * diag, &Threads::new(2).unwrap());
            assert!(
                st.clusters.ccenter.len() * 4 < pos.len() * 3,
                "{name}: {} clusters for {} vertices",
                st.clusters.ccenter.len(),
                pos.len()
            );
        }
        let (cp, ct) = coarse(&s);
        let d1 = brute_one_sided(&pos, &tris, &cp, &ct, 6);
        let d2 = brute_one_sided(&cp, &ct, &pos, &tris, 12);
        let tol = 1e-12 * diag;
        assert!(
            d1 <= s.distance_input_to_simplified + tol,
            "{name}: input->simplified measured {d1}, reported {}",
            s.distance_input_to_simplified
        );
        assert!(
            d2 <= s.distance_simplified_to_input + tol,
            "{name}: simplified->input measured {d2}, reported {}",
            s.distance_simplified_to_input
        );
        assert!(s.distance_input_to_simplified <= err * diag + tol, "{name}");
        assert!(s.distance_simplified_to_input <= err * diag + tol, "{name}");
    }
}

#[test]
fn replaying_the_splits_restores_the_input() {
    let s = shapes::twisted_starfish(3);
    let (pos, tris, diag) = prepare(s.positions, s.triangles);
    let mut r = run(&pos, &tris, 0.05 * diag);
    assert!(r.pm.alive_vertices() < pos.len() / 4);
    // The positions of the removed vertices are the input ones.
    for v in 0..pos.len() as u32 {
        if !r.pm.is_vertex_alive(v) {
            assert_eq!(r.positions[v as usize], pos[v as usize]);
        }
    }
    while r.pm.split().is_some() {}
    let sub = r.pm.extract();
    assert_eq!(sub.tris, tris);
    assert_eq!(sub.faces, (0..tris.len() as u32).collect::<Vec<_>>());
}

#[test]
fn zero_err_makes_no_collapse() {
    for (name, p, t) in small_shapes() {
        let (pos, tris, _) = prepare(p, t);
        let s = run(&pos, &tris, 0.0);
        assert!(s.pm.collapses().is_empty(), "{name}");
        assert_eq!(s.positions, pos, "{name}");
        assert_eq!(s.distance_input_to_simplified, 0.0);
        assert_eq!(s.distance_simplified_to_input, 0.0);
    }
}

#[test]
fn tiny_err_keeps_the_shape_and_large_err_stops_at_a_tetrahedron() {
    let s = shapes::noisy_blob(2);
    let (pos, tris, diag) = prepare(s.positions, s.triangles);
    let tiny = run(&pos, &tris, 1e-9 * diag);
    assert!(tiny.pm.alive_vertices() > pos.len() * 9 / 10);
    for (name, p, t) in small_shapes() {
        let (pos, tris, diag) = prepare(p, t);
        let r = run(&pos, &tris, 10.0 * diag);
        assert!(r.pm.alive_vertices() >= 4, "{name}");
        let (cp, ct) = coarse(&r);
        Mesh::new(cp, ct, &ValidateOptions::default()).unwrap_or_else(|e| panic!("{name}: {e}"));
    }
    // A regular icosphere under a huge bound goes all the way down.
    let (p, t) = shapes::icosphere(2);
    let (pos, tris, diag) = prepare(p, t);
    assert_eq!(run(&pos, &tris, 10.0 * diag).pm.alive_vertices(), 4);
}

#[test]
fn unreferenced_vertices_are_left_alone() {
    let s = shapes::noisy_blob(2);
    let (mut pos, tris, diag) = prepare(s.positions, s.triangles);
    let extra = DVec3::new(5.0, -3.0, 2.0);
    pos.push(extra);
    let r = run(&pos, &tris, 0.05 * diag);
    assert!(!r.pm.collapses().is_empty());
    assert!(!r.pm.is_vertex_alive(pos.len() as u32 - 1));
    assert_eq!(r.positions[pos.len() - 1], extra);
    assert!(
        r.pm.collapses()
            .iter()
            .all(|c| c.removed as usize != pos.len() - 1)
    );
    assert!(r.distance_input_to_simplified <= 0.05 * diag);
}

#[test]
fn deterministic() {
    let s = shapes::bent_dumbbell(3);
    let (pos, tris, diag) = prepare(s.positions, s.triangles);
    let a = run(&pos, &tris, 0.03 * diag);
    let b = run(&pos, &tris, 0.03 * diag);
    assert_eq!(a.pm.collapses(), b.pm.collapses());
    let bits = |v: &[DVec3]| {
        v.iter()
            .flat_map(|p| p.to_array().map(f64::to_bits))
            .collect::<Vec<_>>()
    };
    assert_eq!(bits(&a.positions), bits(&b.positions));
    assert_eq!(
        a.distance_input_to_simplified.to_bits(),
        b.distance_input_to_simplified.to_bits()
    );
    assert_eq!(
        a.distance_simplified_to_input.to_bits(),
        b.distance_simplified_to_input.to_bits()
    );
}

#[test]
fn cancellation_is_reported() {
    let s = shapes::noisy_blob(3);
    let (pos, tris, diag) = prepare(s.positions, s.triangles);
    let mut calls = 0;
    let mut cb = |_: f64, stage: Stage| {
        assert_eq!(stage, Stage::Simplify);
        calls += 1;
        true
    };
    let r = simplify(
        &pos,
        &tris,
        &SimplifyOptions {
            max_distance: 0.05 * diag,
        },
        &Threads::new(1).unwrap(),
        &mut Progress::new(&mut cb),
    );
    assert_eq!(r.unwrap_err().status, Status::Cancelled);
    assert_eq!(calls, 1);
}

#[test]
fn point_triangle_distance_and_covering_radius() {
    // Against dense sampling of the triangle, on acute, right, obtuse
    // and needle triangles.
    let tris = [
        [DVec3::ZERO, DVec3::X, DVec3::new(0.4, 0.9, 0.0)],
        [DVec3::ZERO, DVec3::X, DVec3::Y],
        [
            DVec3::ZERO,
            DVec3::new(3.0, 0.0, 0.0),
            DVec3::new(1.0, 0.3, 0.2),
        ],
        [
            DVec3::ZERO,
            DVec3::new(5.0, 0.01, 0.0),
            DVec3::new(2.5, 0.02, 0.001),
        ],
    ];
    let n = 200;
    for [a, b, c] in tris {
        let mut samples = Vec::new();
        for i in 0..=n {
            for j in 0..=n - i {
                let k = n - i - j;
                samples.push((a * i as f64 + b * j as f64 + c * k as f64) / n as f64);
            }
        }
        // Covering radius: the farthest sample from its nearest corner.
        let cover = samples
            .iter()
            .map(|x| {
                (*x - a)
                    .length()
                    .min((*x - b).length())
                    .min((*x - c).length())
            })
            .fold(0.0, f64::max);
        let r = covering_radius(a, b, c);
        assert!(r >= cover - 1e-12, "covering radius {r} < sampled {cover}");
        assert!(
            r <= cover * 1.02 + 1e-9,
            "covering radius {r} >> sampled {cover}"
        );
        for p in [
            DVec3::new(0.3, 0.2, 0.5),
            DVec3::new(-1.0, -1.0, 0.1),
            DVec3::new(4.0, 2.0, -1.0),
            DVec3::new(1.0, -0.5, 0.0),
        ] {
            let exact = dist2_point_tri(p, a, b, c).sqrt();
            let sampled = samples
                .iter()
                .map(|x| (*x - p).length())
                .fold(f64::INFINITY, f64::min);
            assert!(exact <= sampled + 1e-12);
            assert!(exact >= sampled - 0.05);
        }
    }
}
