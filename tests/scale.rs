//! Scale-free decisions (issue 11): a mesh scaled by any power of two from
//! 2^-1000 to 2^1000, or translated far from the origin, gets the same
//! validation result and a certified map; scaled by a power of two, the
//! SAME map, bit for bit, whenever the scaling itself is exact (no
//! coordinate falls below the normal range), because validation rescales the
//! input exactly to unit size before any floating-point step.
//!
//! The fast tests validate every shared mesh at both extremes and
//! translated, and map a few of them plus the generated shapes; the full
//! campaign (every shared mesh mapped at every scale) is
//! `cargo test --release --test scale -- --ignored`.

use glam::DVec3;
use spherize::predicates::scale_pow2;
use spherize::shapes::{self, Shape};
use spherize::{Mesh, Options, Progress, Status, ValidateOptions, certify, spherize};
use std::path::PathBuf;

const SCALES: [i32; 2] = [-1000, 1000];

fn validate(p: &[DVec3], t: &[[u32; 3]]) -> Result<Mesh, spherize::Error> {
    Mesh::new(p.to_vec(), t.to_vec(), &ValidateOptions::default())
}

fn scaled(p: &[DVec3], k: i32) -> Vec<DVec3> {
    p.iter().map(|q| q.map(|x| scale_pow2(x, k))).collect()
}

/// Whether scaling by 2^k is exact on `p` (undone bit for bit).
fn exact(p: &[DVec3], k: i32) -> bool {
    bits(&scaled(&scaled(p, k), -k)) == bits(p)
}

/// `p` moved by 1000, -700 and 300 times its bounding-box diagonal.
fn translated(p: &[DVec3]) -> Vec<DVec3> {
    let (lo, hi) = p.iter().fold(
        (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
        |(lo, hi), q| (lo.min(*q), hi.max(*q)),
    );
    // the diagonal without overflow: of the unit-scaled box
    let k = spherize::predicates::unit_exponent(lo.abs().max(hi.abs()).max_element());
    let d = scale_pow2((hi - lo).map(|x| scale_pow2(x, k)).length(), -k);
    let off = DVec3::new(1000.0, -700.0, 300.0).map(|x| x * d);
    p.iter().map(|q| *q + off).collect()
}

fn bits(v: &[DVec3]) -> Vec<u64> {
    v.iter()
        .flat_map(|p| p.to_array().map(f64::to_bits))
        .collect()
}

fn map(name: &str, p: &[DVec3], t: &[[u32; 3]]) -> spherize::Output {
    let out = spherize(p, t, &Options::default(), &mut Progress::none())
        .unwrap_or_else(|e| panic!("{name}: {e}"));
    // The pipeline certified it; check again, independently.
    let m = validate(p, t).unwrap();
    let outward = m.outward_triangles();
    let c = certify::check(&out.sphere, &outward);
    assert!(c.is_valid(), "{name}: certificate fails: {c:?}");
    out
}

/// Maps `p` unscaled, at 2^-1000 and 2^1000 and translated: the same
/// orientation and a certified map each time, the same map bit for bit
/// (and the same distortion figures) when the scaling is exact.
fn check_scale_free(name: &str, p: &[DVec3], t: &[[u32; 3]]) -> usize {
    let base = map(name, p, t);
    let orientation = validate(p, t).unwrap().orientation();
    let mut identical = 0;
    for k in SCALES {
        let q = scaled(p, k);
        assert_eq!(
            validate(&q, t).unwrap().orientation(),
            orientation,
            "{name} 2^{k}"
        );
        let out = map(&format!("{name} at 2^{k}"), &q, t);
        if exact(p, k) {
            assert_eq!(
                bits(&out.sphere),
                bits(&base.sphere),
                "{name}: map at 2^{k} differs"
            );
            let r = |o: &spherize::Output| {
                [
                    o.report.angle_distortion_sum,
                    o.report.area_distortion,
                    o.report.hausdorff,
                ]
                .map(f64::to_bits)
            };
            assert_eq!(r(&out), r(&base), "{name}: report at 2^{k} differs");
            identical += 1;
        } else {
            println!("{name}: scaling by 2^{k} is inexact (subnormal coordinates): certified only");
        }
        let moved = translated(&q);
        assert_eq!(
            validate(&moved, t).unwrap().orientation(),
            orientation,
            "{name} 2^{k} translated"
        );
        map(&format!("{name} at 2^{k}, translated"), &moved, t);
    }
    identical
}

fn tetra(top: f64) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    (
        vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::new(0.0, 0.0, top)],
        vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
    )
}

#[test]
fn both_tetrahedra_of_issue_11_map_certified() {
    // one vertex at z = 1e300 (refused as ZERO_VOLUME before: diagonal inf)
    let (p, t) = tetra(1e300);
    let inward: Vec<[u32; 3]> = t.iter().map(|f| [f[0], f[2], f[1]]).collect();
    assert_eq!(validate(&p, &t).unwrap().orientation(), 1);
    assert_eq!(validate(&p, &inward).unwrap().orientation(), -1);
    map("tetrahedron with z = 1e300", &p, &t);
    map("inward tetrahedron with z = 1e300", &p, &inward);
    // every coordinate scaled to 1e-300 (refused as DEGENERATE_FACE before)
    let (p, t) = tetra(1.0);
    let tiny: Vec<DVec3> = p.iter().map(|&q| q * 1e-300).collect();
    assert_eq!(validate(&tiny, &t).unwrap().orientation(), 1);
    map("tetrahedron at 1e-300", &tiny, &t);
    map("inward tetrahedron at 1e-300", &tiny, &inward);
    // both extremes in one mesh, and subnormal coordinates
    let mut both = tiny.clone();
    both[3].z = 1e300;
    map("tetrahedron from 1e-300 to 1e300", &both, &t);
    let sub: Vec<DVec3> = p.iter().map(|&q| q * f64::from_bits(1 << 20)).collect();
    map("subnormal tetrahedron", &sub, &t);
    let huge: Vec<DVec3> = p.iter().map(|&q| q * f64::MAX).collect();
    map("tetrahedron at f64::MAX", &huge, &t);
}

#[test]
fn generated_shapes_are_scale_free() {
    let mut all: Vec<Shape> = vec![
        shapes::tetrahedron(),
        shapes::cube(),
        shapes::inward(shapes::cube()),
        shapes::twisted_starfish(2),
        shapes::noisy_blob(2),
        shapes::irregular_ellipsoid(2),
        shapes::bent_dumbbell(2),
    ];
    all.retain(|s| s.positions.len() < 5000);
    let mut identical = 0;
    for s in &all {
        identical += check_scale_free(s.name, &s.positions, &s.triangles);
    }
    // Scaling up by 2^1000 is always exact here; down by 2^-1000 it is not
    // when a coordinate is below 2^-22 (one is, on a generated shape: a
    // sine near zero), and those runs are checked as certified only.
    println!(
        "bit-identical in {identical} of {} scaled runs",
        2 * all.len()
    );
    assert!(identical >= all.len(), "only {identical} exact scalings");
}

#[test]
fn flat_and_invalid_inputs_keep_their_status_at_any_scale() {
    let flat = (
        vec![
            DVec3::new(-1.0, -1.0, 0.0),
            DVec3::new(1.0, -1.0, 0.0),
            DVec3::new(1.0, 1.0, 0.0),
            DVec3::new(-1.0, 1.0, 0.0),
            DVec3::new(0.0, 0.0, 0.0),
        ],
        vec![
            [0, 1, 4],
            [1, 2, 4],
            [2, 3, 4],
            [3, 0, 4],
            [0, 2, 1],
            [0, 3, 2],
        ],
    );
    let (p, mut t) = tetra(1.0);
    let mut collinear = p.clone();
    collinear[3] = DVec3::new(2.0, -1.0, 0.0); // on the line through vertices 1 and 2
    t[3] = [1, 2, 3];
    let cases = [
        (flat.0.clone(), flat.1.clone(), Status::ZeroVolume),
        (collinear, t.clone(), Status::DegenerateFace),
    ];
    for (p, t, status) in cases {
        for k in [-1000, -500, 0, 500, 1000] {
            let q = scaled(&p, k);
            let e = validate(&q, &t).expect_err("refused");
            assert_eq!(e.status, status, "2^{k}: {e}");
            let e = validate(&translated(&q), &t).expect_err("refused when translated");
            assert_eq!(e.status, status, "2^{k} translated: {e}");
        }
    }
}

// ---------------------------------------------------------------------------
// Shared meshes.

/// ../shared/meshes relative to the repository root, or $SPHERIZE_MESHES.
fn shared_meshes() -> Option<PathBuf> {
    let dir = std::env::var_os("SPHERIZE_MESHES")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/meshes"));
    if dir.is_dir() {
        Some(dir)
    } else {
        println!(
            "skipped: {} is absent (the real test meshes live outside the repository)",
            dir.display()
        );
        None
    }
}

/// A minimal OBJ/OFF reader for the tests: positions and polygon faces
/// (fan-triangulated); OBJ faces index positions (`v/vt/vn` -> `v`).
fn load(path: &std::path::Path) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut p = Vec::new();
    let mut polys: Vec<Vec<u32>> = Vec::new();
    let is_off = path.extension().is_some_and(|e| e == "off");
    if is_off {
        let mut lines = text
            .lines()
            .map(|l| l.split('#').next().unwrap().trim())
            .filter(|l| !l.is_empty());
        let head = lines.next().unwrap();
        assert!(head.ends_with("OFF"), "{}: header {head}", path.display());
        let counts: Vec<usize> = lines
            .next()
            .unwrap()
            .split_whitespace()
            .map(|x| x.parse().unwrap())
            .collect();
        for _ in 0..counts[0] {
            let c: Vec<f64> = lines
                .next()
                .unwrap()
                .split_whitespace()
                .take(3)
                .map(|x| x.parse().unwrap())
                .collect();
            p.push(DVec3::new(c[0], c[1], c[2]));
        }
        for _ in 0..counts[1] {
            let f: Vec<u32> = lines
                .next()
                .unwrap()
                .split_whitespace()
                .map(|x| x.parse().unwrap())
                .collect();
            polys.push(f[1..=f[0] as usize].to_vec());
        }
    } else {
        for l in text.lines() {
            let mut it = l.split_whitespace();
            match it.next() {
                Some("v") => {
                    let c: Vec<f64> = it.take(3).map(|x| x.parse().unwrap()).collect();
                    p.push(DVec3::new(c[0], c[1], c[2]));
                }
                Some("f") => {
                    let n = p.len() as i64;
                    polys.push(
                        it.map(|x| {
                            let i: i64 = x.split('/').next().unwrap().parse().unwrap();
                            (if i < 0 { n + i } else { i - 1 }) as u32
                        })
                        .collect(),
                    );
                }
                _ => {}
            }
        }
    }
    let t = polys
        .iter()
        .flat_map(|f| (1..f.len() - 1).map(move |k| [f[0], f[k], f[k + 1]]))
        .collect();
    (p, t)
}

fn shared_files(kind: &str) -> Vec<PathBuf> {
    let Some(dir) = shared_meshes() else {
        return Vec::new();
    };
    let mut names: Vec<_> = std::fs::read_dir(dir.join(kind))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    names.sort();
    names
}

#[test]
fn every_shared_mesh_validates_identically_at_both_extremes_and_translated() {
    for path in shared_files("valid") {
        let (p, t) = load(&path);
        let o = validate(&p, &t).unwrap().orientation();
        for k in SCALES {
            let q = scaled(&p, k);
            for (what, q) in [("scaled", q.clone()), ("translated", translated(&q))] {
                let m = validate(&q, &t)
                    .unwrap_or_else(|e| panic!("{} at 2^{k} {what}: {e}", path.display()));
                assert_eq!(m.orientation(), o, "{} at 2^{k} {what}", path.display());
            }
        }
    }
    for path in shared_files("invalid") {
        let (p, t) = load(&path);
        let e0 = validate(&p, &t).unwrap_err();
        for k in SCALES {
            let q = scaled(&p, k);
            for q in [q.clone(), translated(&q)] {
                let e = validate(&q, &t).unwrap_err();
                assert_eq!(
                    (e.status, &e.message),
                    (e0.status, &e0.message),
                    "{} at 2^{k}",
                    path.display()
                );
            }
        }
    }
}

/// The shared meshes mapped in the fast suite (the others in the long campaign).
const MAPPED_FAST: [&str; 2] = ["cactus.off", "blobby.off"];

#[test]
fn a_few_shared_meshes_map_identically_at_both_extremes() {
    for path in shared_files("valid") {
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        if MAPPED_FAST.contains(&name.as_str()) {
            let (p, t) = load(&path);
            let n = check_scale_free(&name, &p, &t);
            println!(
                "{name}: certified at 2^-1000, 2^1000 and translated; bit-identical at {n} of 2 scales"
            );
        }
    }
}

/// The long campaign: every shared mesh mapped at both extremes and translated.
#[test]
#[ignore = "long (minutes): cargo test --release --test scale -- --ignored"]
fn every_shared_mesh_maps_identically_at_both_extremes() {
    let t0 = std::time::Instant::now();
    for path in shared_files("valid") {
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let (p, t) = load(&path);
        let n = check_scale_free(&name, &p, &t);
        println!(
            "{name}: certified at 2^-1000, 2^1000 and translated; bit-identical at {n} of 2 scales ({:.0} s so far)",
            t0.elapsed().as_secs_f64()
        );
    }
}
