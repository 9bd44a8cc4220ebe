//! Benchmark and distortion study of step 5 (reinsertion) and the
//! optimizer's final phase ("relax" below), independent of step 2: the hierarchy is built here by greedy
//! shortest-edge collapses (link condition only) down to ~2% of the
//! vertices (meshes above 3000 vertices), then the visibility fallback of
//! step 4 until the level projects.
//!
//!     cargo run --release -p spherize-cli --example bench_reinsert -- --meshes ../shared/meshes/valid
//!     cargo run --release -p spherize-cli --example bench_reinsert -- --big      # nefertiti x16 (~800k vertices) only
//!     cargo run --release -p spherize-cli --example bench_reinsert -- --only nefertiti --no-place
//!     cargo run --release -p spherize-cli --example bench_reinsert -- --set area_weight=0.9,level_sweeps=2
//!     cargo run --release -p spherize-cli --example bench_reinsert -- --greedy-to 4   # greedy all the way down
//!
//! Variants: `place` (placement only: the eps construction), `local` (the
//! default reinsertion), each without and with the optimizer's default final phase.
//! Distortion: eq. 5 (D_A, printed as the sum and the mean per angle) and
//! eq. 6 (D_S) of the paper, on the planar triangles of both meshes; plus the
//! smallest sphere angle and the count of angles below 1 degree ("made
//! bad": faces with such an angle whose input angles are all above 5 degrees).

use std::path::Path;
use std::time::Instant;

use glam::DVec3;
use spherize::certify::certify;
use spherize::normalize::pca_normalize;
use spherize::optimize::{OptimizeOptions, Threads, optimize};
use spherize::progress::Progress;
use spherize::progressive::ProgressiveMesh;
use spherize::reinsert::{ReinsertOptions, reinsert_with, shortest_edge_collapses};
use spherize::visibility::fallback;
use spherize::{Mesh, ValidateOptions, shapes};
use spherize_cli::io::{ReadOptions, read_mesh};

fn parse(path: &Path) -> Result<(Vec<DVec3>, Vec<[u32; 3]>), String> {
    let m = read_mesh(path, &ReadOptions::default()).map_err(|e| e.to_string())?;
    Ok((m.positions, m.triangles))
}

#[derive(Default, Clone, Copy)]
struct Dist {
    da_sum: f64,
    da_mean: f64,
    ds: f64,
    min_angle: f64,
    below_1deg: usize,
    /// Faces with a sphere angle below 1 degree whose reference angles are all above 5 degrees.
    made_bad: usize,
}

fn distortion(orig: &[DVec3], sph: &[DVec3], tris: &[[u32; 3]]) -> Dist {
    let area = |p: &[DVec3], t: &[u32; 3]| {
        0.5 * (p[t[1] as usize] - p[t[0] as usize])
            .cross(p[t[2] as usize] - p[t[0] as usize])
            .length()
    };
    let angles = |p: &[DVec3], t: &[u32; 3]| {
        let mut a = [0.0; 3];
        for i in 0..3 {
            let o = p[t[i] as usize];
            let u = p[t[(i + 1) % 3] as usize] - o;
            let w = p[t[(i + 2) % 3] as usize] - o;
            a[i] = u.cross(w).length().atan2(u.dot(w));
        }
        a
    };
    let tm: f64 = tris.iter().map(|t| area(orig, t)).sum();
    let ts: f64 = tris.iter().map(|t| area(sph, t)).sum();
    let mut d = Dist {
        min_angle: f64::INFINITY,
        ..Dist::default()
    };
    for t in tris {
        let (am, as_) = (angles(orig, t), angles(sph, t));
        if as_.iter().any(|&a| a < 1f64.to_radians()) && am.iter().all(|&a| a > 5f64.to_radians()) {
            d.made_bad += 1;
        }
        for i in 0..3 {
            d.min_angle = d.min_angle.min(as_[i]);
            d.below_1deg += (as_[i] < 1f64.to_radians()) as usize;
            let r = (am[i] - as_[i]) / as_[i];
            d.da_sum += r * r;
        }
        let r = area(orig, t) / tm - area(sph, t) / ts;
        d.ds += r * r;
    }
    d.da_mean = d.da_sum / (3 * tris.len()) as f64;
    d
}

struct Case {
    name: String,
    positions: Vec<DVec3>,
    triangles: Vec<[u32; 3]>,
}

fn run_case(
    case: &Case,
    variants: &[(&str, ReinsertOptions, Option<OptimizeOptions>)],
    greedy_to: Option<usize>,
) {
    let t = Instant::now();
    let mesh = match Mesh::new(
        case.positions.clone(),
        case.triangles.clone(),
        &ValidateOptions::default(),
    ) {
        Ok(m) => m,
        Err(e) => {
            println!("{}: invalid input: {e}", case.name);
            return;
        }
    };
    let tris = mesh.outward_triangles();
    let mut reference = mesh.positions().to_vec();
    pca_normalize(&mut reference, None);
    let t_validate = t.elapsed().as_secs_f64();
    let n = reference.len();

    let t = Instant::now();
    let mut pm = ProgressiveMesh::new(n, &tris);
    match greedy_to {
        Some(t) => shortest_edge_collapses(&mut pm, &reference, t),
        None if n > 3000 => shortest_edge_collapses(&mut pm, &reference, (n / 50).max(200)),
        None => {}
    }
    let t_greedy = t.elapsed().as_secs_f64();
    let greedy_collapses = pm.collapses().len();
    let t = Instant::now();
    let mut base = reference.clone();
    let extra = fallback(&mut pm, &mut base);
    let t_fallback = t.elapsed().as_secs_f64();
    println!(
        "{} V={} F={}: validate+pca {:.3}s, greedy {} collapses {:.3}s, fallback {} collapses {:.3}s, base {} vertices",
        case.name,
        n,
        tris.len(),
        t_validate,
        greedy_collapses,
        t_greedy,
        extra,
        t_fallback,
        pm.alive_vertices()
    );
    let threads = Threads::new(0).expect("threads");
    for (label, ropts, relax) in variants {
        let mut pm = pm.clone();
        let mut sphere = base.clone();
        let t = Instant::now();
        let stats = match reinsert_with(
            &mut pm,
            &mut sphere,
            &reference,
            ropts,
            &threads,
            &mut Progress::none(),
        ) {
            Ok(s) => s,
            Err(e) => {
                println!("  {label:<14} reinsert FAILED: {e}");
                continue;
            }
        };
        let t_re = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let mut moves = 0;
        if let Some(ro) = relax {
            moves = optimize(
                &mut sphere,
                &reference,
                &tris,
                ro,
                &threads,
                &mut Progress::none(),
            )
            .expect("optimize")
            .moves;
        }
        let t_rel = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let cert = certify(&sphere, &tris);
        let t_cert = t.elapsed().as_secs_f64();
        let d = distortion(&reference, &sphere, &tris);
        println!(
            "  {label:<14} reinsert {:.3}s ({} splits: {} centrings, {} pair, {} direct, {} eps, {} rescued, {} zooms, {} reembeds, {} moves, min eps {:.1e})  relax {:.3}s ({} moves)  certify {:.3}s {}  D_A sum {:.4e} mean {:.5}  D_S {:.4e}  min angle {:.1e} deg, {} below 1 deg ({} made bad)",
            t_re,
            stats.splits,
            stats.centrings,
            stats.pair,
            stats.direct,
            stats.eps,
            stats.rescued,
            stats.zooms,
            stats.reembeds,
            stats.moves,
            stats.min_eps,
            t_rel,
            moves,
            t_cert,
            if cert.is_ok() { "OK" } else { "FAILED" },
            d.da_sum,
            d.da_mean,
            d.ds,
            d.min_angle.to_degrees(),
            d.below_1deg,
            d.made_bad
        );
        if let Err(e) = cert {
            println!("    {e}");
        }
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let big = args.iter().any(|a| a == "--big");
    let only = args
        .iter()
        .position(|a| a == "--only")
        .and_then(|i| args.get(i + 1))
        .cloned();

    let place = ReinsertOptions::placement_only();
    let mut local = ReinsertOptions::default();
    let mut relax_opts = OptimizeOptions::default();
    // --set key=value,... overrides options of the "local" and "relax" variants.
    if let Some(sets) = args
        .iter()
        .position(|a| a == "--set")
        .and_then(|i| args.get(i + 1))
    {
        for kv in sets.split(',') {
            let (k, v) = kv.split_once('=').expect("--set key=value");
            let f: f64 = v.parse().expect("number");
            match k {
                "rounds" => local.local_rounds = f as u32,
                "neighbours" => local.neighbours = f as u32,
                "halvings" => local.halvings = f as u32,
                "blend" => local.area_blend = f,
                "pair" => local.pair = f != 0.0,
                "target_first" => local.target_first = f != 0.0,
                "move_kept" => local.move_kept = f != 0.0,
                "level_sweeps" => local.level_sweeps = f as u32,
                "level_ratio" => local.level_ratio = f,
                "mobius" => local.mobius = f != 0.0,
                "centroids" => local.centroids = f != 0.0,
                "reembed" => local.reembed = f != 0.0,
                "needle_fraction" => local.needle_fraction = f,
                "max_reembeds" => local.max_reembeds = f as u32,
                "area_weight" => {
                    local.area_weight = f;
                    relax_opts.area_weight = f;
                }
                "relax_iterations" | "sweeps" => relax_opts.iterations = f as u32,
                "relax_min_angle" => relax_opts.min_angle_deg = f,
                "relax_min_share" => relax_opts.min_share = f,
                _ => panic!("unknown option {k}"),
            }
        }
    }
    let variants: Vec<(&str, ReinsertOptions, Option<OptimizeOptions>)> = vec![
        ("place", place, None),
        ("place+relax", place, Some(relax_opts)),
        ("local", local, None),
        ("local+relax", local, Some(relax_opts)),
    ];

    let mut cases: Vec<Case> = shapes::hard_shapes()
        .into_iter()
        .map(|s| Case {
            name: s.name.to_string(),
            positions: s.positions,
            triangles: s.triangles,
        })
        .collect();
    let (ip, it) = shapes::icosphere(4);
    cases.push(Case {
        name: "icosphere".into(),
        positions: ip,
        triangles: it,
    });
    let dir = args
        .iter()
        .position(|a| a == "--meshes")
        .and_then(|i| args.get(i + 1))
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/meshes/valid"));
    match std::fs::read_dir(&dir) {
        Ok(rd) => {
            let mut files: Vec<_> = rd.filter_map(|e| e.ok()).map(|e| e.path()).collect();
            files.sort();
            for f in files {
                match parse(&f) {
                    Ok((positions, triangles)) => cases.push(Case {
                        name: f.file_name().unwrap().to_string_lossy().into_owned(),
                        positions,
                        triangles,
                    }),
                    Err(e) => println!("skipping {e}"),
                }
            }
        }
        Err(_) => println!("{} is absent: real meshes skipped", dir.display()),
    }
    if big {
        if let Some(c) = cases.iter().find(|c| c.name == "nefertiti.obj") {
            let mut positions = c.positions.clone();
            let t1 = shapes::subdivide(&mut positions, &c.triangles);
            let t2 = shapes::subdivide(&mut positions, &t1);
            cases.push(Case {
                name: "nefertiti-x16".into(),
                positions,
                triangles: t2,
            });
        }
    }
    let skip_place = args.iter().any(|a| a == "--no-place");
    let greedy_to: Option<usize> = args
        .iter()
        .position(|a| a == "--greedy-to")
        .and_then(|i| args.get(i + 1))
        .and_then(|s| s.parse().ok());
    let variants: Vec<_> = variants
        .into_iter()
        .filter(|v| !(skip_place && v.0.starts_with("place")))
        .collect();
    for case in &cases {
        if let Some(o) = &only {
            if !case.name.contains(o.as_str()) {
                continue;
            }
        }
        if big && only.is_none() && case.name != "nefertiti-x16" {
            continue;
        }
        run_case(case, &variants, greedy_to);
    }
}
