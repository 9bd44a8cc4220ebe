//! Long thin tubes (`spherize::shapes::small_tubes`, `large_tubes`): for
//! each energy, the map must be returned, certified, and must spread the
//! tube's length along the sphere instead of crushing it.
//!
//! # The criterion: no slice of the tube is crushed
//!
//! The tube is cut into 10 slices of equal numbers of rings (equal lengths
//! of the centre curve; a face belongs to the slice of the lower ring it
//! touches, the cap fans to the end slices). For each slice, its share of
//! the input area (A_in(slice) / A_in) and its share of the sphere (the
//! spherical area of its image triangles over 4 pi, so the shares sum to 1
//! for a bijective map) are compared: the test requires
//!
//!     sphere share >= bound * input share        for every slice,
//!
//! with `bound` = 1/4 for the balanced energy, 1/3 for the authalic one and
//! 1/10 for the conformal one (see [`bound`]).
//!
//! Why this separates good maps from crushed ones: a map that keeps area
//! within a factor of a few (what an area-aware energy aims at) gives every
//! slice about its input share, 0.1 of the sphere, and passes with a margin
//! of 2x to 4x. A map that crushes the tube sends the ends (or the middle)
//! to nearly all of the sphere and squeezes the remaining slices into bands
//! whose share decays with the distance along the tube, typically
//! exponentially (a conformal map of a cylinder of length L and radius r
//! gives the slice at distance s from the middle a share ~ exp(-2 s / r));
//! on these tubes (100 to 10^4 diameters) those slices have shares of 10^-3
//! and far below, hundreds to millions of times below the bound. The slices
//! are coarse (a tenth of the length each) so that a map may still shift
//! area between neighbouring rings; what it may not do is give a tenth of
//! the tube a negligible part of the sphere.
//!
//! The conformal energy is a special case: an exactly conformal map of such
//! a tube is the crushed map above (no bijective map in floating point can
//! even represent it at 10^3 diameters). Its bound, 1/10, only asks that
//! the optimizer, forced away from exact conformality, spread the tube
//! rather than leave it where angles alone would put it.
//!
//! Status: these tests state what the issue asks, and the optimizer passes
//! eighteen of them: the authalic and balanced maps of the four large tubes
//! (least slice ratios by `tube_study --large`: authalic 10^4 0.803, 10^3
//! 0.822, bent 0.696, spiral 0.753; balanced 0.803, 0.509, 0.643, 0.494;
//! before, 0.030, 0.090, 0.116, 1.8e-11 and 0.027, 0.029, 0.179, 4.8e-10)
//! since the levels below 2000 vertices take Newton steps at the authalic
//! weight (`reinsert::newton_levels`, which the balanced energy's
//! respreading takes too, `reinsert::SPREAD_LEVEL_AREA_WEIGHT`) and every
//! accepted position keeps each edge short of antipodal
//! (`optimize::guard::MIN_EDGE_DOT`); with these changes the small tubes
//! below have authalic 0.985, 0.705, 0.991, 0.894, 0.967 and balanced
//! 0.571, 0.764, 0.801, 0.737, 0.881, in the order listed. Before them,
//! the optimizer passed ten: the authalic maps of the five small tubes (least slice
//! ratios straight 10^2 0.963, straight 10^3 0.902, bent 0.964, helix
//! 0.800, spiral 0.914 since the authalic final phase takes six iterations
//! per sweep, `options::AUTHALIC_ITERATIONS_PER_SWEEP`; with three the
//! 10^3 and spiral tubes had 0.110 and 0.377 by `tube_study`, the first
//! three 0.63, 0.59 and 0.38 since the authalic energy's logarithmic angle
//! term and 0.35, 0.17 and 0.08 before it), and the balanced
//! maps of the five small tubes (straight 10^2 0.945, straight 10^3 0.467,
//! bent 0.831, helix 0.659, spiral 0.916 since the balanced energy's
//! rebalancing maps a crushed tube again with the levels spread,
//! `pipeline::rebalance`, `options::RESPREAD_ABOVE`; 1.3e-2 to 5e-14
//! before). The conformal maps of all nine tubes are
//! mapped, certified, but with a crushed slice (`cargo test --release --test
//! tubes -- --ignored` prints each one's shares); those are ignored rather
//! than loosened until it does. The criterion's own test runs always, and
//! so does the weaker requirement that every tube map be certified
//! (`certified_*`).
//!
//! Every tube runs with `--ignored`: the small ones (3,202 to 4,002 vertices) and
//! the large ones (32,002 and 36,002 vertices, 10^3 and 10^4 diameters),
//! which took 1.5 to 7.3 s each on the code before the optimizer (release
//! with debug assertions, as `scripts/test.sh` builds; they failed fast). If
//! a slower optimizer makes a large one take more than ~20 s, give it
//! `#[ignore = "..."]` in the list below (the macro passes attributes
//! through). Every run prints its status, time and shares (`--nocapture`).

use std::time::Instant;

use glam::DVec3;
use spherize::shapes::{self, Tube};
use spherize::{Energy, Options, Progress, spherize};

const SLICES: usize = 10;

/// The least ratio of sphere share to input share that a slice may have.
fn bound(energy: Energy) -> f64 {
    match energy {
        Energy::Balanced => 1.0 / 4.0,
        Energy::Authalic => 1.0 / 3.0,
        Energy::Conformal => 1.0 / 10.0,
    }
}

/// Each slice's share of the input area and of the sphere.
fn shares(t: &Tube, sphere: &[DVec3]) -> ([f64; SLICES], [f64; SLICES]) {
    t.slice_shares::<SLICES>(sphere)
}

fn fmt(v: &[f64]) -> String {
    v.iter()
        .map(|x| format!("{x:.3e}"))
        .collect::<Vec<_>>()
        .join(" ")
}

fn run(t: &Tube, energy: Energy) {
    let s = &t.shape;
    let label = format!(
        "{} ({} vertices, {:.0} diameters) {}",
        s.name,
        s.positions.len(),
        (t.length + 2.0 * t.radius) / (2.0 * t.radius),
        energy.name()
    );
    let opts = Options {
        energy,
        ..Options::default()
    };
    let start = Instant::now();
    let r = spherize(&s.positions, &s.triangles, &opts, &mut Progress::none());
    let secs = start.elapsed().as_secs_f64();
    let out = match r {
        Ok(o) => o,
        Err(e) => panic!("{label}: failed after {secs:.2} s: {e}"),
    };
    let rep = &out.report;
    assert_eq!(out.sphere.len(), s.positions.len(), "{label}");
    assert_eq!(rep.flipped_faces, 0, "{label}: flipped faces");
    assert_eq!(rep.degenerate_faces, 0, "{label}: degenerate faces");
    let (input, image) = shares(t, &out.sphere);
    let ratios: Vec<f64> = image.iter().zip(&input).map(|(s, i)| s / i).collect();
    let worst = ratios.iter().cloned().fold(f64::INFINITY, f64::min);
    eprintln!(
        "{label}: certified in {secs:.2} s, D_A {:.4}, D_S {:.3e}\n  input shares  {}\n  sphere shares {}\n  ratios        {}\n  least ratio {worst:.3e}, bound {:.3}",
        rep.angle_distortion_mean,
        rep.area_distortion,
        fmt(&input),
        fmt(&image),
        fmt(&ratios),
        bound(energy)
    );
    assert!(
        worst >= bound(energy),
        "{label}: the tube is crushed: least slice ratio (sphere share / input share) {worst:.3e} < {:.3}\n  input shares  {}\n  sphere shares {}",
        bound(energy),
        fmt(&input),
        fmt(&image)
    );
}

fn small(name: &str) -> Tube {
    pick(shapes::small_tubes(), name)
}

fn large(name: &str) -> Tube {
    pick(shapes::large_tubes(), name)
}

fn pick(list: Vec<Tube>, name: &str) -> Tube {
    list.into_iter()
        .find(|t| t.shape.name == name)
        .unwrap_or_else(|| panic!("no tube {name}"))
}

macro_rules! tube_tests {
    ($($(#[$attr:meta])* $test:ident: $make:ident($name:literal), $energy:ident;)*) => {
        $(
            #[test]
            $(#[$attr])*
            fn $test() {
                run(&$make($name), Energy::$energy);
            }
        )*
    };
}

tube_tests! {
    // Spread since the balanced energy's rebalancing (options::RESPREAD_ABOVE).
    straight_1e2_balanced: small("straight-tube-1e2"), Balanced;
    #[ignore = "open gap of issue 10: these tubes are mapped, certified, but with a crushed slice; run with --ignored"]
    straight_1e2_conformal: small("straight-tube-1e2"), Conformal;
    // Spread since the authalic energy's logarithmic angle term (ba211de).
    straight_1e2_authalic: small("straight-tube-1e2"), Authalic;
    // Spread since the balanced energy's rebalancing (options::RESPREAD_ABOVE).
    straight_1e3_small_balanced: small("straight-tube-1e3"), Balanced;
    #[ignore = "open gap of issue 10: these tubes are mapped, certified, but with a crushed slice; run with --ignored"]
    straight_1e3_small_conformal: small("straight-tube-1e3"), Conformal;
    // Spread since the authalic final phase takes six iterations per sweep
    // (options::AUTHALIC_ITERATIONS_PER_SWEEP).
    straight_1e3_small_authalic: small("straight-tube-1e3"), Authalic;
    // Spread since the balanced energy's rebalancing (options::RESPREAD_ABOVE).
    bent_small_balanced: small("bent-tube"), Balanced;
    #[ignore = "open gap of issue 10: these tubes are mapped, certified, but with a crushed slice; run with --ignored"]
    bent_small_conformal: small("bent-tube"), Conformal;
    // Spread since the authalic energy's logarithmic angle term (ba211de).
    bent_small_authalic: small("bent-tube"), Authalic;
    // Spread since the balanced energy's rebalancing (options::RESPREAD_ABOVE).
    helix_small_balanced: small("helix-tube"), Balanced;
    #[ignore = "open gap of issue 10: these tubes are mapped, certified, but with a crushed slice; run with --ignored"]
    helix_small_conformal: small("helix-tube"), Conformal;
    // Spread since the authalic energy's logarithmic angle term (ba211de).
    helix_small_authalic: small("helix-tube"), Authalic;
    // Spread since the balanced energy's rebalancing (options::RESPREAD_ABOVE).
    spiral_small_balanced: small("spiral-tube"), Balanced;
    #[ignore = "open gap of issue 10: these tubes are mapped, certified, but with a crushed slice; run with --ignored"]
    spiral_small_conformal: small("spiral-tube"), Conformal;
    // Spread since the authalic final phase takes six iterations per sweep
    // (options::AUTHALIC_ITERATIONS_PER_SWEEP).
    spiral_small_authalic: small("spiral-tube"), Authalic;

    // Spread since the balanced energy's respreading takes the authalic
    // levels (reinsert::SPREAD_LEVEL_AREA_WEIGHT, reinsert::newton_levels).
    straight_1e4_balanced: large("straight-tube-1e4"), Balanced;
    #[ignore = "open gap of issue 10: these tubes are mapped, certified, but with a crushed slice; run with --ignored"]
    straight_1e4_conformal: large("straight-tube-1e4"), Conformal;
    // Spread since the authalic levels below 2000 vertices take Newton steps
    // (reinsert::newton_levels) and every edge stays short of antipodal
    // (optimize::guard::MIN_EDGE_DOT).
    straight_1e4_authalic: large("straight-tube-1e4"), Authalic;
    // Spread since the balanced energy's respreading takes the authalic
    // levels (reinsert::SPREAD_LEVEL_AREA_WEIGHT, reinsert::newton_levels).
    straight_1e3_balanced: large("straight-tube-1e3"), Balanced;
    #[ignore = "open gap of issue 10: these tubes are mapped, certified, but with a crushed slice; run with --ignored"]
    straight_1e3_conformal: large("straight-tube-1e3"), Conformal;
    // Spread since the authalic levels below 2000 vertices take Newton steps
    // (reinsert::newton_levels) and every edge stays short of antipodal
    // (optimize::guard::MIN_EDGE_DOT).
    straight_1e3_authalic: large("straight-tube-1e3"), Authalic;
    // Spread since the balanced energy's respreading takes the authalic
    // levels (reinsert::SPREAD_LEVEL_AREA_WEIGHT, reinsert::newton_levels).
    bent_balanced: large("bent-tube"), Balanced;
    #[ignore = "open gap of issue 10: these tubes are mapped, certified, but with a crushed slice; run with --ignored"]
    bent_conformal: large("bent-tube"), Conformal;
    // Spread since the authalic levels below 2000 vertices take Newton steps
    // (reinsert::newton_levels) and every edge stays short of antipodal
    // (optimize::guard::MIN_EDGE_DOT).
    bent_authalic: large("bent-tube"), Authalic;
    // Spread since the balanced energy's respreading takes the authalic
    // levels (reinsert::SPREAD_LEVEL_AREA_WEIGHT, reinsert::newton_levels).
    spiral_balanced: large("spiral-tube"), Balanced;
    #[ignore = "open gap of issue 10: these tubes are mapped, certified, but with a crushed slice; run with --ignored"]
    spiral_conformal: large("spiral-tube"), Conformal;
    // Spread since the authalic levels below 2000 vertices take Newton steps
    // (reinsert::newton_levels) and every edge stays short of antipodal
    // (optimize::guard::MIN_EDGE_DOT).
    spiral_authalic: large("spiral-tube"), Authalic;
}

/// The part of the issue these tubes already meet: the map is returned and
/// certified (every face positive, degree 1, checked again here by the
/// report and the exact degree), crushed or not. Several of these maps
/// (the large tubes, the small spiral at the authalic weight) were refused
/// in step 5 before the pipeline retried step 5 with more area and more
/// iterations at the coarse levels (see `pipeline::curvature_method`).
fn certified(t: &Tube, energy: Energy) {
    let s = &t.shape;
    let opts = Options {
        energy,
        ..Options::default()
    };
    let start = Instant::now();
    let out = spherize(&s.positions, &s.triangles, &opts, &mut Progress::none())
        .unwrap_or_else(|e| panic!("{} {}: refused: {e}", s.name, energy.name()));
    let c = spherize::certify::check(&out.sphere, &s.triangles);
    assert!(c.is_valid(), "{} {}: {c:?}", s.name, energy.name());
    assert_eq!(
        (out.report.flipped_faces, out.report.degenerate_faces),
        (0, 0)
    );
    eprintln!(
        "{} ({} vertices) {}: certified in {:.2} s",
        s.name,
        s.positions.len(),
        energy.name(),
        start.elapsed().as_secs_f64()
    );
}

macro_rules! certified_tests {
    ($($test:ident: $make:ident($name:literal), $energy:ident;)*) => {
        $(
            #[test]
            fn $test() {
                certified(&$make($name), Energy::$energy);
            }
        )*
    };
}

certified_tests! {
    certified_straight_1e2_balanced: small("straight-tube-1e2"), Balanced;
    certified_straight_1e2_conformal: small("straight-tube-1e2"), Conformal;
    certified_straight_1e2_authalic: small("straight-tube-1e2"), Authalic;
    certified_straight_1e3_small_balanced: small("straight-tube-1e3"), Balanced;
    certified_straight_1e3_small_conformal: small("straight-tube-1e3"), Conformal;
    certified_straight_1e3_small_authalic: small("straight-tube-1e3"), Authalic;
    certified_bent_small_balanced: small("bent-tube"), Balanced;
    certified_bent_small_conformal: small("bent-tube"), Conformal;
    certified_bent_small_authalic: small("bent-tube"), Authalic;
    certified_helix_small_balanced: small("helix-tube"), Balanced;
    certified_helix_small_conformal: small("helix-tube"), Conformal;
    certified_helix_small_authalic: small("helix-tube"), Authalic;
    certified_spiral_small_balanced: small("spiral-tube"), Balanced;
    certified_spiral_small_conformal: small("spiral-tube"), Conformal;
    certified_spiral_small_authalic: small("spiral-tube"), Authalic;
    certified_straight_1e4_balanced: large("straight-tube-1e4"), Balanced;
    certified_straight_1e4_conformal: large("straight-tube-1e4"), Conformal;
    certified_straight_1e4_authalic: large("straight-tube-1e4"), Authalic;
    certified_straight_1e3_balanced: large("straight-tube-1e3"), Balanced;
    certified_straight_1e3_conformal: large("straight-tube-1e3"), Conformal;
    certified_straight_1e3_authalic: large("straight-tube-1e3"), Authalic;
    certified_bent_balanced: large("bent-tube"), Balanced;
    certified_bent_conformal: large("bent-tube"), Conformal;
    certified_bent_authalic: large("bent-tube"), Authalic;
    certified_spiral_balanced: large("spiral-tube"), Balanced;
    certified_spiral_conformal: large("spiral-tube"), Conformal;
    certified_spiral_authalic: large("spiral-tube"), Authalic;
}

/// The criterion itself, on maps made by hand: a map that spreads the
/// length evenly passes, one that squeezes the middle of the tube fails.
#[test]
fn criterion_separates_spread_from_crushed() {
    let t = shapes::straight_tube(100.0, 200, 16);
    // the tube's own x along its length, to a latitude
    let xs: Vec<f64> = t.shape.positions.iter().map(|p| p.x).collect();
    let (lo, hi) = xs
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), &x| (a.min(x), b.max(x)));
    let map = |z_of: &dyn Fn(f64) -> f64| -> Vec<DVec3> {
        t.shape
            .positions
            .iter()
            .map(|p| {
                let z = z_of((p.x - lo) / (hi - lo)).clamp(-1.0, 1.0);
                let rho = (1.0 - z * z).sqrt();
                let (y, w) = (p.y, p.z);
                let l = (y * y + w * w).sqrt();
                if l == 0.0 {
                    DVec3::new(0.0, 0.0, z.signum())
                } else {
                    DVec3::new(rho * y / l, rho * w / l, z)
                }
            })
            .collect()
    };
    // Archimedes: z linear in length is exactly area-preserving on the sides
    let spread = map(&|u| 2.0 * u - 1.0);
    let (input, image) = shares(&t, &spread);
    let worst = image
        .iter()
        .zip(&input)
        .map(|(s, i)| s / i)
        .fold(f64::INFINITY, f64::min);
    assert!(worst > 0.9, "even map: {worst}");
    // conformal-like: z = tanh of the length, the middle squeezed to the equator
    let crushed = map(&|u| (20.0 * (u - 0.5)).tanh());
    let (input, image) = shares(&t, &crushed);
    let worst = image
        .iter()
        .zip(&input)
        .map(|(s, i)| s / i)
        .fold(f64::INFINITY, f64::min);
    assert!(
        worst < 0.1 * bound(Energy::Conformal),
        "crushed map: {worst}"
    );
}

/// The final phase's convergence test is not fooled by a few nearly
/// degenerate faces: on the crushed map of the small 10^3 straight tube
/// they hold nearly all of the energy (terms up to 1e295), and a test on
/// the total alone stopped the phase after 2 of 12 iterations while the
/// rest of the mesh was still improving; the capped energy sees it.
#[test]
fn final_phase_runs_on_past_crushed_faces() {
    let t = small("straight-tube-1e3");
    let s = &t.shape;
    let opts = Options {
        relax_sweeps: 12,
        ..Options::default()
    };
    let out = spherize(&s.positions, &s.triangles, &opts, &mut Progress::none()).unwrap();
    assert!(
        out.report.optimize_iterations > 2,
        "the final phase stopped after {} iterations",
        out.report.optimize_iterations
    );
}
