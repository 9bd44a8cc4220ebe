//! End-to-end runs of the default method on the generated hard shapes
//! (always run: no files needed). Every run must return a certified map;
//! these tests re-check the certificate independently of the pipeline.

use glam::DVec3;
use spherize::certify;
use spherize::predicates::orient_origin;
use spherize::shapes::{self, Shape};
use spherize::{Curvature, Options, Path, Progress, Stage, Status, spherize};

fn run(s: &Shape, opts: &Options) -> spherize::Output {
    spherize(&s.positions, &s.triangles, opts, &mut Progress::none())
        .unwrap_or_else(|e| panic!("{}: {e}", s.name))
}

/// Every face has the sign `expect` against the origin, every point is on the
/// unit sphere, and the faces cover the sphere once.
fn assert_bijective(name: &str, sphere: &[DVec3], tris: &[[u32; 3]], expect: i32) {
    assert_eq!(sphere.len(), sphere.len());
    for (f, t) in tris.iter().enumerate() {
        let o = orient_origin(
            sphere[t[0] as usize],
            sphere[t[1] as usize],
            sphere[t[2] as usize],
        );
        assert_eq!(o, expect, "{name}: face {f} has orientation {o}");
    }
    for (v, p) in sphere.iter().enumerate() {
        assert!(
            (p.length() - 1.0).abs() <= 1e-12,
            "{name}: vertex {v} off the sphere: {}",
            p.length()
        );
    }
    let outward: Vec<[u32; 3]> = if expect > 0 {
        tris.to_vec()
    } else {
        tris.iter().map(|t| [t[0], t[2], t[1]]).collect()
    };
    assert!(
        certify::check(sphere, &outward).is_valid(),
        "{name}: certificate fails"
    );
}

#[test]
fn every_hard_shape_maps_bijectively() {
    for s in shapes::hard_shapes() {
        let out = run(&s, &Options::default());
        let expect = if s.name.ends_with("inward") { -1 } else { 1 };
        assert_bijective(s.name, &out.sphere, &s.triangles, expect);
        let r = &out.report;
        assert_eq!(r.input_vertices as usize, s.positions.len());
        assert_eq!(r.flipped_faces, 0, "{}", s.name);
        assert_eq!(
            r.splits,
            r.collapses + r.fallback_collapses,
            "{}: every collapse is replayed",
            s.name
        );
        // Input -> simplified is a true upper bound and the stopping test is
        // exact; simplified -> input is checked on sampled pieces (see
        // src/simplify/), within the 10% sampling slack of the issue.
        let err = Options::default().err;
        assert!(
            r.hausdorff_input_to_simplified <= err,
            "{}: input->simplified {}",
            s.name,
            r.hausdorff_input_to_simplified
        );
        assert!(
            r.hausdorff_simplified_to_input <= 1.1 * err,
            "{}: simplified->input {}",
            s.name,
            r.hausdorff_simplified_to_input
        );
        if r.path == Path::Normal {
            assert_eq!(r.fallback_collapses, 0);
        }
    }
}

#[test]
fn options_change_the_run_but_never_validity() {
    let s = shapes::bent_dumbbell(3);
    for opts in [
        Options {
            err: 0.01,
            ..Options::default()
        },
        Options {
            err: 0.2,
            ..Options::default()
        },
        Options {
            curvature: Curvature::K,
            ..Options::default()
        },
        Options {
            iterations: 10,
            max_rounds: 1,
            ..Options::default()
        },
        Options {
            relax_sweeps: 0,
            ..Options::default()
        },
    ] {
        let out = run(&s, &opts);
        assert_bijective(s.name, &out.sphere, &s.triangles, 1);
    }
}

#[test]
fn deterministic_bit_for_bit() {
    for s in [shapes::twisted_starfish(3), shapes::noisy_blob(3)] {
        let a = run(&s, &Options::default());
        let b = run(&s, &Options::default());
        let bits = |v: &[DVec3]| {
            v.iter()
                .flat_map(|p| p.to_array().map(f64::to_bits))
                .collect::<Vec<_>>()
        };
        assert_eq!(bits(&a.sphere), bits(&b.sphere), "{}", s.name);
    }
}

#[test]
fn cancel_from_the_progress_callback() {
    let s = shapes::twisted_starfish(3);
    for stop_at in [Stage::Validate, Stage::Simplify, Stage::Reinsert] {
        let mut cb = |_: f64, stage: Stage| stage == stop_at;
        let e = spherize(
            &s.positions,
            &s.triangles,
            &Options::default(),
            &mut Progress::new(&mut cb),
        )
        .unwrap_err();
        assert_eq!(e.status, Status::Cancelled, "{stop_at:?}: {e}");
    }
}

#[test]
fn invalid_options_are_refused() {
    let s = shapes::cube();
    for opts in [
        Options {
            err: -1.0,
            ..Options::default()
        },
        Options {
            dist: f64::NAN,
            ..Options::default()
        },
        Options {
            max_rounds: 0,
            ..Options::default()
        },
    ] {
        let e = spherize(&s.positions, &s.triangles, &opts, &mut Progress::none()).unwrap_err();
        assert_eq!(e.status, Status::InvalidOption, "{e}");
    }
}

#[test]
fn unreferenced_vertices_only_with_the_option() {
    let mut s = shapes::noisy_blob(2);
    s.positions.push(DVec3::new(0.3, 0.2, 0.1));
    let e = spherize(
        &s.positions,
        &s.triangles,
        &Options::default(),
        &mut Progress::none(),
    )
    .unwrap_err();
    assert_eq!(e.status, Status::UnreferencedVertex);
    let out = run(
        &s,
        &Options {
            ignore_unreferenced: true,
            ..Options::default()
        },
    );
    assert_eq!(out.report.unreferenced_vertices, 1);
    assert!((out.sphere.last().unwrap().length() - 1.0).abs() < 1e-12);
    assert_bijective(s.name, &out.sphere, &s.triangles, 1);
}

/// From `order::SPATIAL_ORDER_FROM` vertices on, steps 2 to 5 and the final
/// phase run on a copy of the mesh in a spatial order, and the map comes
/// back in the input's numbering: certified there (the faces as given),
/// the same bit for bit on 1 and 2 threads, and a vertex no face uses (put
/// first, so that every other index moves) at the radial projection of its
/// normalized position, as below that size.
#[test]
fn a_large_mesh_maps_in_a_spatial_order_and_comes_back_in_the_input_numbering() {
    let mut s = shapes::noisy_blob(7);
    assert!(s.positions.len() >= spherize::order::SPATIAL_ORDER_FROM);
    s.positions.insert(0, DVec3::new(0.0, 0.0, 0.0));
    for t in &mut s.triangles {
        *t = t.map(|v| v + 1);
    }
    let opts = |threads| Options {
        threads,
        ignore_unreferenced: true,
        ..Options::default()
    };
    let one = run(&s, &opts(1));
    assert_bijective(s.name, &one.sphere[1..], &shift_back(&s.triangles), 1);
    assert_eq!(
        one.sphere[0],
        DVec3::Z,
        "the unreferenced vertex at the origin"
    );
    assert_eq!(one.report.unreferenced_vertices, 1);
    assert_eq!(one.report.flipped_faces, 0);
    let two = run(&s, &opts(2));
    let bits = |v: &[DVec3]| -> Vec<[u64; 3]> {
        v.iter().map(|p| p.to_array().map(f64::to_bits)).collect()
    };
    assert!(
        bits(&one.sphere) == bits(&two.sphere),
        "1 and 2 threads differ"
    );
}

/// The faces over vertices 1.. renumbered from 0.
fn shift_back(t: &[[u32; 3]]) -> Vec<[u32; 3]> {
    t.iter().map(|f| f.map(|v| v - 1)).collect()
}

#[test]
fn the_balanced_energy_rebalances_shrunk_limbs_and_only_them() {
    use spherize::metrics::{log_area_std, measure};
    use spherize::options::{REBALANCE_ABOVE, REBALANCE_ITERATIONS_PER_SWEEP};
    // The starfish's arms shrink at the area weight 0.77 alone (the same
    // weight given by the caller: no rebalancing).
    let at_fixed_weight = Options {
        area_weight: Some(spherize::options::BALANCED_AREA_WEIGHT),
        ..Options::default()
    };
    let s = shapes::twisted_starfish(3);
    let fixed = run(&s, &at_fixed_weight);
    assert_eq!(fixed.report.rebalance_iterations, 0);
    let before = measure(&s.positions, &fixed.sphere, &s.triangles);
    assert!(
        before.log_area_std > REBALANCE_ABOVE,
        "{}",
        before.log_area_std
    );
    // The light figure that decides is the metric's.
    let light = log_area_std(&s.positions, &fixed.sphere, &s.triangles);
    assert!(
        (light - before.log_area_std).abs() <= 1e-12,
        "{light} {}",
        before.log_area_std
    );
    let out = run(&s, &Options::default());
    assert_bijective(s.name, &out.sphere, &s.triangles, 1);
    let r = &out.report;
    assert!(
        r.rebalance_iterations > 0
            && r.rebalance_iterations <= u64::from(2 * 4 * REBALANCE_ITERATIONS_PER_SWEEP),
        "{}",
        r.rebalance_iterations
    );
    // 1.112 against 1.361 (run 1 only: below RESPREAD_ABOVE after it).
    let after = measure(&s.positions, &out.sphere, &s.triangles);
    assert!(
        after.log_area_std < 0.9 * before.log_area_std,
        "log-area std {} after rebalancing, {} before",
        after.log_area_std,
        before.log_area_std
    );
    assert_eq!(r.log_area_std, after.log_area_std);
    // A compact shape keeps its map: the same as at the fixed weight.
    let blob = shapes::noisy_blob(3);
    let a = run(&blob, &Options::default());
    let b = run(&blob, &at_fixed_weight);
    assert_eq!(a.report.rebalance_iterations, 0);
    assert_eq!(a.sphere, b.sphere);
    // No final phase, no rebalancing.
    let none = run(
        &s,
        &Options {
            relax_sweeps: 0,
            ..Options::default()
        },
    );
    assert_eq!(none.report.rebalance_iterations, 0);
}

#[test]
fn the_progress_of_the_final_phase_only_rises_through_the_rebalancing() {
    let s = shapes::twisted_starfish(3);
    let mut relax = Vec::new();
    let mut cb = |f: f64, stage: Stage| {
        if stage == Stage::Relax {
            relax.push(f);
        }
        false
    };
    let out = spherize(
        &s.positions,
        &s.triangles,
        &Options::default(),
        &mut Progress::new(&mut cb),
    )
    .unwrap();
    assert!(out.report.rebalance_iterations > 0);
    assert!(relax.windows(2).all(|w| w[0] <= w[1]), "{relax:?}");
    assert!(relax.iter().any(|&f| f > 0.5 && f < 1.0), "{relax:?}");
    assert_eq!(relax.last(), Some(&1.0));
}

#[test]
fn only_the_balanced_energy_at_its_own_weight_rebalances() {
    use spherize::Energy;
    let with = |energy, area_weight, relax_sweeps| {
        Options {
            energy,
            area_weight,
            relax_sweeps,
            ..Options::default()
        }
        .rebalance_iterations()
    };
    assert_eq!(with(Energy::Balanced, None, 4), 12);
    assert_eq!(with(Energy::Balanced, None, 1), 3);
    assert_eq!(with(Energy::Balanced, None, 0), 0);
    assert_eq!(with(Energy::Balanced, Some(0.77), 4), 0);
    assert_eq!(with(Energy::Conformal, None, 4), 0);
    assert_eq!(with(Energy::Authalic, None, 4), 0);
}
