//! Study of the optimizer's energies: maps every mesh (default: every mesh
//! of ../shared/meshes/valid) with each area weight and prints the
//! distortion figures and the time of the stages that the optimizer runs in.
//!
//!     cargo run --release -p spherize-cli --example energy_study -- [MESH ...] [--weight W ...] [--iterations N] [--newton] [--rotate K] [--subdivide N]
//!
//! A weight sets `Options::area_weight` on the default (balanced) energy, so
//! its final phase takes gradient steps unless `--newton` is given, and
//! has no rebalancing (`Options::rebalance_iterations`); `--weight balanced`
//! leaves the area weight unset: the default energy as it is, rebalancing
//! included (the `rebalance` column gives its iterations, 0 when it did not run);
//! `--weight conformal` and `--weight authalic` map with those energies as
//! they are (`--iterations N` then sets the sweeps, `Options::relax_sweeps`).
//! They take Newton steps (`Options::final_newton`), and the authalic one
//! six iterations per sweep and then two steep ones
//! (`options::AUTHALIC_STEEP_ITERATIONS_PER_SWEEP`), so the conformal map is
//! that of `--weight 0 --newton`, and `--weight 0.99 --newton --iterations 24`
//! is the authalic map without its steep iterations.
//!
//! `--subdivide N` refines every mesh N times by 1-to-4 midpoint
//! subdivision before mapping (the same shape with 4^N times the faces:
//! large meshes of every shape, for options that depend on the size).
//! `--rotate K` also maps each mesh turned by `k` millionths of a radian
//! (`k` = 1 to `K`, about a fixed oblique axis) and prints, per mesh and
//! weight, the least, median and largest figures of the `K + 1` maps. The
//! PCA normalization turns the mesh back, so those maps differ from the
//! first only by the rounding of its input: the spread is how far a
//! figure can move on a change that is nothing but rounding (a reordered
//! sum in the optimizer moves it as much), and a target met with a smaller
//! margin than that is met by chance. On the meshes with a quoted
//! Praun-Hoppe figure ([`spherize_cli::targets`]) it also says whether the
//! medians, and every map, are at or below both, and counts the meshes
//! per weight.
//!
//! With `WORST=1` in the environment it also prints, per map, the eight
//! largest terms of eq. (5) (which faces dominate the D_A mean).

use std::path::PathBuf;
use std::time::Instant;

use spherize::{Energy, Options, Progress, metrics, spherize};
use spherize_cli::args::energy_or_weight;
use spherize_cli::io::{ReadOptions, read_mesh};
use spherize_cli::targets::reference_of;
use spherize_cli::turn::{least_median_largest, turned};

fn main() {
    let mut meshes = Vec::new();
    let mut weights = Vec::new();
    let mut iterations = None;
    let mut newton = false;
    let mut rotations = 0u32;
    let mut subdivisions = 0u32;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--weight" => weights.push(
                args.next()
                    .and_then(|s| energy_or_weight(&s))
                    .expect("--weight W (a number, or balanced, conformal, authalic)"),
            ),
            "--iterations" => {
                iterations = Some(
                    args.next()
                        .and_then(|s| s.parse().ok())
                        .expect("--iterations N"),
                )
            }
            "--newton" => newton = true,
            "--subdivide" => {
                subdivisions = args
                    .next()
                    .and_then(|s| s.parse().ok())
                    .expect("--subdivide N")
            }
            "--rotate" => {
                rotations = args
                    .next()
                    .and_then(|s| s.parse().ok())
                    .expect("--rotate K")
            }
            _ => meshes.push(PathBuf::from(a)),
        }
    }
    if weights.is_empty() {
        weights.push((Energy::Balanced, Some(0.5)));
    }
    if meshes.is_empty() {
        let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
        let dir = std::env::var_os("SPHERIZE_SHARED")
            .map(PathBuf::from)
            .unwrap_or(root.join("shared"))
            .join("meshes/valid");
        let mut all: Vec<PathBuf> = std::fs::read_dir(&dir)
            .expect("../shared/meshes/valid")
            .filter_map(|e| e.ok().map(|e| e.path()))
            .collect();
        all.sort();
        meshes = all;
    }
    println!(
        "| mesh | weight | V | total s | reinsert | final | log-area std | D_A mean | D_S | levels | moves | rebalance |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
    let mut spreads = Vec::new();
    for path in &meshes {
        let mut read = read_mesh(path, &ReadOptions::default()).expect("readable mesh");
        for _ in 0..subdivisions {
            read.triangles = spherize::shapes::subdivide(&mut read.positions, &read.triangles);
        }
        for &(energy, weight) in &weights {
            let w = weight.map_or(energy.name().to_string(), |w| w.to_string());
            let mut figures: Vec<(f64, f64)> = Vec::new();
            for k in 0..=rotations {
                let m = rotated(&read, k);
                let mut opts = Options {
                    energy,
                    area_weight: weight,
                    ..Options::default()
                };
                if let Some(n) = iterations {
                    opts.relax_sweeps = n;
                }
                opts.newton = newton;
                let t = Instant::now();
                let mut name = path.file_name().unwrap().to_string_lossy().into_owned();
                if k > 0 {
                    name = format!("{name} (turned {k}e-6)");
                }
                match spherize(&m.positions, &m.triangles, &opts, &mut Progress::none()) {
                    Ok(out) => {
                        let wall = t.elapsed().as_secs_f64();
                        let d = metrics::measure(&m.positions, &out.sphere, &m.triangles);
                        let r = &out.report;
                        if std::env::var_os("WORST").is_some() {
                            print_worst_terms(&m, &out.sphere);
                        }
                        println!(
                            "| {name} | {w} | {} | {wall:.3} | {:.3} | {:.3} | {:.3} | {:.4} | {:.3e} | {} | {} | {} |",
                            m.positions.len(),
                            r.time_reinsert,
                            r.time_relax,
                            d.log_area_std,
                            d.angle_mean,
                            d.area,
                            r.optimize_levels,
                            r.relax_moves,
                            r.rebalance_iterations
                        );
                        figures.push((d.log_area_std, d.angle_mean));
                    }
                    Err(e) => println!("| {name} | {w} | {} | failed: {e} |", m.positions.len()),
                }
            }
            if rotations > 0 {
                let name = path.file_name().unwrap().to_string_lossy().into_owned();
                spreads.push((name, w.clone(), figures, rotations + 1));
            }
        }
    }
    if !spreads.is_empty() {
        println!();
        println!(
            "| mesh | weight | maps | log-area std least | median | largest | D_A mean least | median | largest | <= Praun-Hoppe: medians | every map |"
        );
        println!("|---|---|---|---|---|---|---|---|---|---|---|");
        // Per weight: meshes with a Praun-Hoppe figure, and how many meet
        // both figures by the medians and with every map.
        let mut counts: Vec<(String, usize, usize, usize)> = Vec::new();
        for (name, w, figures, runs) in spreads {
            let area = least_median_largest(figures.iter().map(|f| f.0).collect());
            let angle = least_median_largest(figures.iter().map(|f| f.1).collect());
            let all = figures.len() as u32 == runs;
            let verdict = reference_of(&name).map(|rf| {
                let meets = |l: f64, a: f64| rf.balanced(l, a) == (true, true);
                (
                    all && meets(area.1, angle.1),
                    all && figures.iter().all(|f| meets(f.0, f.1)),
                )
            });
            let word = |ok: bool| if ok { "yes" } else { "no" };
            println!(
                "| {name} | {w} | {} of {runs} | {:.3} | {:.3} | {:.3} | {:.4} | {:.4} | {:.4} | {} | {} |",
                figures.len(),
                area.0,
                area.1,
                area.2,
                angle.0,
                angle.1,
                angle.2,
                verdict.map_or("–", |v| word(v.0)),
                verdict.map_or("–", |v| word(v.1)),
            );
            if let Some((median, every)) = verdict {
                let i = counts.iter().position(|c| c.0 == w).unwrap_or_else(|| {
                    counts.push((w.clone(), 0, 0, 0));
                    counts.len() - 1
                });
                let c = &mut counts[i];
                c.1 += 1;
                c.2 += median as usize;
                c.3 += every as usize;
            }
        }
        println!();
        for (w, meshes, median, every) in counts {
            println!(
                "weight {w}: {median} of {meshes} meshes at or below both Praun-Hoppe figures by the medians, {every} with every map"
            );
        }
    }
}

/// The mesh turned by `k` millionths of a radian ([`turned`]).
fn rotated(m: &spherize_cli::io::MeshFile, k: u32) -> spherize_cli::io::MeshFile {
    let mut out = m.clone();
    out.positions = turned(&m.positions, k);
    out
}

/// Prints (to stderr) the eight largest terms of eq. (5) of the map
/// `sphere` of `m`: which faces dominate the D_A mean.
fn print_worst_terms(m: &spherize_cli::io::MeshFile, sphere: &[glam::DVec3]) {
    let mut terms: Vec<(f64, usize, f64, f64, f64)> = Vec::new();
    let total_m: f64 = m
        .triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|v| m.positions[v as usize]);
            0.5 * (b - a).cross(c - a).length()
        })
        .sum();
    for (f, t) in m.triangles.iter().enumerate() {
        let [a, b, c] = t.map(|v| m.positions[v as usize]);
        let [p, q, s] = t.map(|v| sphere[v as usize]);
        let am = [
            (b - a).angle_between(c - a),
            (c - b).angle_between(a - b),
            (a - c).angle_between(b - c),
        ];
        let as_ = [
            (q - p).angle_between(s - p),
            (s - q).angle_between(p - q),
            (p - s).angle_between(q - s),
        ];
        let sh = 0.5 * (q - p).cross(s - p).length()
            / (4.0 * std::f64::consts::PI)
            / (0.5 * (b - a).cross(c - a).length() / total_m);
        for i in 0..3 {
            let x = ((am[i] - as_[i]) / as_[i]).powi(2);
            terms.push((x, f, am[i].to_degrees(), as_[i].to_degrees(), sh));
        }
    }
    terms.sort_by(|a, b| b.0.partial_cmp(&a.0).unwrap());
    let tot: f64 = terms.iter().map(|t| t.0).sum();
    for t in terms.iter().take(8) {
        eprintln!(
            "  term {:.3e} ({:.1}% of sum) face {} input {:.2} deg sphere {:.4} deg area ratio {:.3e}",
            t.0,
            100.0 * t.0 / tot,
            t.1,
            t.2,
            t.3,
            t.4
        );
    }
}
