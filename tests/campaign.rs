//! The fixed-seed sample of the random-input campaign (`spherize::random`;
//! the long campaign is `cargo run --release --example campaign`): random
//! valid genus-0 meshes (convex hulls of random points, then random flips,
//! moves, collapses and splits: noise, slivers, near-coincident vertices,
//! self-intersections, inward winding, scales from 2^-20 to 2^20) map with
//! every spherical face positively oriented; random corruptions are refused
//! with their exact status and a message naming the element; no panic, no
//! hang (60 s per case).

use std::time::Duration;

use glam::DVec3;
use spherize::random::{Rng, convex_hull, corrupt, outward, random_valid_mesh, run_cases};

#[test]
fn fixed_seed_campaign() {
    let cases = 400;
    let s = run_cases(11, 0..cases, 2, Duration::from_secs(60), &[]);
    assert!(
        s.failures.is_empty(),
        "{} failures:\n{}",
        s.failures.len(),
        s.failures.join("\n")
    );
    assert_eq!(s.run as u64, cases);
    eprintln!(
        "{:?} (slowest: case {} in {:.2} s)",
        s.outcomes, s.slowest.1, s.slowest.0
    );
    // Every kind of corruption came up, and valid meshes too.
    for status in [
        "SPHERIZE_OPEN_BOUNDARY",
        "SPHERIZE_NON_MANIFOLD_EDGE",
        "SPHERIZE_NON_MANIFOLD_VERTEX",
        "SPHERIZE_GENUS_NOT_ZERO",
        "SPHERIZE_INDEX_OUT_OF_RANGE",
        "SPHERIZE_DUPLICATE_FACE",
        "SPHERIZE_DEGENERATE_FACE",
        "SPHERIZE_NON_FINITE_COORDINATE",
        "SPHERIZE_INCONSISTENT_ORIENTATION",
        "SPHERIZE_MULTIPLE_COMPONENTS",
        "SPHERIZE_UNREFERENCED_VERTEX",
    ] {
        assert!(
            s.outcomes.get(status).is_some_and(|&n| n > 0),
            "no {status} case: {:?}",
            s.outcomes
        );
    }
    assert!(
        s.outcomes["valid"] >= cases as usize / 4,
        "{:?}",
        s.outcomes
    );
}

/// The generator's hull is a closed, outward, genus-0 surface with the hull's
/// vertices only: every input point is inside or on it (exact predicate).
#[test]
fn hulls_contain_their_points() {
    for k in 0..50 {
        let mut rng = Rng::for_case(5, 1, k);
        let n = 5 + rng.below(80);
        let (points, kind) = spherize::random::random_points(&mut rng, n);
        let Some((p, t)) = convex_hull(&points) else {
            continue;
        };
        assert_eq!(
            p.len() as i64 - (3 * t.len() / 2) as i64 + t.len() as i64,
            2,
            "{kind}"
        );
        for q in &points {
            for &[a, b, c] in &t {
                let o =
                    spherize::predicates::orient(*q, p[a as usize], p[b as usize], p[c as usize]);
                assert!(
                    o >= 0,
                    "case {k} ({kind}): a point is outside face {a} {b} {c}"
                );
            }
        }
        spherize::Mesh::new(p, t, &Default::default()).expect("a hull is a valid mesh");
    }
}

/// The check of a valid case can fail: a map with one face turned over is
/// caught by the same exact test the campaign applies.
#[test]
fn a_flipped_face_is_caught() {
    let mut rng = Rng::for_case(3, 2, 0);
    let m = random_valid_mesh(&mut rng);
    let out = spherize::spherize(
        &m.positions,
        &m.triangles,
        &Default::default(),
        &mut spherize::Progress::none(),
    )
    .unwrap();
    let tris = outward(&m.positions, &m.triangles);
    let ok = |s: &[DVec3]| {
        tris.iter().all(|&[a, b, c]| {
            spherize::predicates::orient_origin(s[a as usize], s[b as usize], s[c as usize]) == 1
        })
    };
    assert!(ok(&out.sphere));
    let mut bad = out.sphere.clone();
    let [a, _, _] = tris[0];
    bad[a as usize] = -bad[a as usize];
    assert!(!ok(&bad) && !spherize::certify::check(&bad, &tris).is_valid());
    // and a corruption is always found for a mesh of the campaign
    assert!((0..100).any(|_| corrupt(&mut rng, &mut m.clone()).is_some()));
}
