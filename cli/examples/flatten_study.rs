//! Study of step 3: how often do rounds of curvature-driven flattening + PCA
//! reach visibility on coarse meshes?
//!
//! ```text
//! cargo run --release -p spherize-cli --example flatten_study -- [--meshes DIR] [--target N] [--rounds R]
//!     [--curvature ks|k|both] [--guard none|visible|all] [--verbose] [--only NAME]
//! ```
//!
//! For every generated hard shape (src/shapes.rs) and every `.obj`/`.off` in
//! DIR (default `../shared/meshes/valid`; skipped with a message when absent):
//! validate, PCA-normalize (step 1), coarsen to about N vertices (default
//! 300), then run R rounds (default 30) of `flatten` + `pca_normalize` exactly
//! as src/pipeline.rs does, and after each round count the faces that are not
//! visible from the centre and the covering degree of the radial projection.
//!
//! Coarsening: until step 2 (src/simplify/) lands, a stand-in: greedy
//! shortest-edge half-edge collapses through `ProgressiveMesh` (link
//! condition), refusing collapses that turn a face normal by more than 90
//! degrees or leave a face of (nearly) zero area. Kept vertices keep their
//! positions.

use std::cmp::Reverse;
use std::collections::BinaryHeap;
use std::time::Instant;

use glam::DVec3;
use spherize::flatten::{FlattenOptions, Guard, flatten};
use spherize::normalize::pca_normalize;
use spherize::progressive::ProgressiveMesh;
use spherize::visibility::{covering_degree, fallback, invisible_faces, kernel_point, project};
use spherize::{Curvature, Mesh, ValidateOptions, shapes};

struct Args {
    meshes: String,
    target: usize,
    rounds: u32,
    curvatures: Vec<Curvature>,
    guards: Vec<Guard>,
    verbose: bool,
    only: Option<String>,
    iterations: u32,
    focus: bool,
}

fn parse_args() -> Args {
    let mut a = Args {
        meshes: "../shared/meshes/valid".into(),
        target: 300,
        rounds: 30,
        curvatures: vec![Curvature::Ks, Curvature::K],
        guards: vec![Guard::None, Guard::Visible],
        verbose: false,
        only: None,
        iterations: 1000,
        focus: false,
    };
    let mut it = std::env::args().skip(1);
    while let Some(k) = it.next() {
        let mut val = || it.next().unwrap_or_else(|| panic!("{k} needs a value"));
        match k.as_str() {
            "--meshes" => a.meshes = val(),
            "--target" => a.target = val().parse().expect("--target N"),
            "--rounds" => a.rounds = val().parse().expect("--rounds R"),
            "--iterations" => a.iterations = val().parse().expect("--iterations It"),
            "--focus" => a.focus = true,
            "--only" => a.only = Some(val()),
            "--verbose" => a.verbose = true,
            "--curvature" => {
                a.curvatures = match val().as_str() {
                    "ks" => vec![Curvature::Ks],
                    "k" => vec![Curvature::K],
                    _ => vec![Curvature::Ks, Curvature::K],
                }
            }
            "--guard" => {
                a.guards = match val().as_str() {
                    "none" => vec![Guard::None],
                    "visible" => vec![Guard::Visible],
                    "fold" => vec![Guard::Fold],
                    _ => vec![Guard::None, Guard::Visible, Guard::Fold],
                }
            }
            other => panic!("unknown argument {other}"),
        }
    }
    a
}

fn read_mesh(path: &std::path::Path) -> Result<(Vec<DVec3>, Vec<[u32; 3]>), String> {
    let m = spherize_cli::io::read_mesh(path, &spherize_cli::io::ReadOptions::default())
        .map_err(|e| e.to_string())?;
    Ok((m.positions, m.triangles))
}

fn normal(a: DVec3, b: DVec3, c: DVec3) -> DVec3 {
    (b - a).cross(c - a)
}

/// Whether collapsing `removed -> kept` (kept stays in place) keeps every
/// surviving face of `removed` turned by less than 90 degrees and not degenerate.
fn no_fold(pm: &ProgressiveMesh, pos: &[DVec3], removed: u32, kept: u32) -> bool {
    for &f in pm.faces_of(removed) {
        let t = pm.tri(f);
        if t.contains(&kept) {
            continue;
        }
        let p = t.map(|v| pos[v as usize]);
        let q = t.map(|v| pos[if v == removed { kept } else { v } as usize]);
        let (n0, n1) = (normal(p[0], p[1], p[2]), normal(q[0], q[1], q[2]));
        if n0.dot(n1) <= 0.0 || n1.length() <= 1e-12 * (q[1] - q[0]).length_squared() {
            return false;
        }
    }
    true
}

/// Stand-in for step 2: greedy shortest-edge half-edge collapses down to `target` vertices.
fn coarsen(pos: &[DVec3], tris: &[[u32; 3]], target: usize) -> ProgressiveMesh {
    // Refused edges may become collapsible later: repeat passes while some collapse happens.
    let mut pm = ProgressiveMesh::new(pos.len(), tris);
    let len = |a: u32, b: u32| (pos[a as usize] - pos[b as usize]).length().to_bits();
    loop {
        // Every edge of the current level; edges created by collapses are pushed as they appear.
        let sub = pm.extract();
        let mut heap = BinaryHeap::new();
        for t in &sub.tris {
            let t = t.map(|l| sub.vertices[l as usize]);
            for i in 0..3 {
                let (a, b) = (t[i], t[(i + 1) % 3]);
                if a < b {
                    heap.push(Reverse((len(a, b), a, b)));
                }
            }
        }
        let mut progressed = false;
        while pm.alive_vertices() > target {
            let Some(Reverse((_, a, b))) = heap.pop() else {
                break;
            };
            let pick = [(a, b), (b, a)]
                .into_iter()
                .find(|&(r, k)| pm.can_collapse(r, k) && no_fold(&pm, pos, r, k));
            let Some((r, k)) = pick else { continue };
            pm.collapse(r, k);
            progressed = true;
            for w in pm.ring(k) {
                let (x, y) = (k.min(w), k.max(w));
                heap.push(Reverse((len(x, y), x, y)));
            }
        }
        if pm.alive_vertices() <= target || !progressed {
            return pm;
        }
    }
}

struct Run {
    invisible: Vec<usize>,
    degree: Vec<i64>,
    first_visible: Option<u32>,
    /// First round (0 = before flattening) whose mesh is visible from some point.
    first_star: Option<u32>,
    ms: Vec<f64>,
    exhausted: u32,
    guarded: u64,
    /// Fallback collapses from the state the pipeline keeps (first visible round, else the last).
    fallback_last: usize,
    /// Fallback collapses from the round with the fewest invisible faces.
    fallback_best: usize,
}

/// Extra collapses `visibility::fallback` needs from the coarse positions `local`.
fn fallback_count(pm: &ProgressiveMesh, vertices: &[u32], local: &[DVec3]) -> usize {
    let mut pm = pm.clone();
    let mut pos = vec![DVec3::ZERO; pm.vertex_count()];
    for (i, &v) in vertices.iter().enumerate() {
        pos[v as usize] = local[i];
    }
    fallback(&mut pm, &mut pos)
}

fn study(
    pm: &ProgressiveMesh,
    vertices: &[u32],
    local0: &[DVec3],
    tris: &[[u32; 3]],
    o: &FlattenOptions,
    rounds: u32,
) -> Run {
    let mut local = local0.to_vec();
    let mut run = Run {
        invisible: vec![invisible_faces(&local, tris).len()],
        degree: vec![],
        first_visible: None,
        first_star: kernel_point(local0, tris).map(|_| 0),
        ms: vec![],
        exhausted: 0,
        guarded: 0,
        fallback_last: 0,
        fallback_best: 0,
    };
    let mut p = local.clone();
    project(&mut p, None);
    run.degree.push(covering_degree(&p, tris).0);
    let mut best = (usize::MAX, local.clone());
    let mut kept = None;
    for round in 1..=rounds {
        let t = Instant::now();
        let st = flatten(&mut local, tris, o);
        run.ms.push(t.elapsed().as_secs_f64() * 1e3);
        run.exhausted += st.exhausted as u32;
        run.guarded += st.guarded;
        pca_normalize(&mut local, None);
        let inv = invisible_faces(&local, tris).len();
        let mut p = local.clone();
        project(&mut p, None);
        let deg = covering_degree(&p, tris).0;
        run.invisible.push(inv);
        run.degree.push(deg);
        if run.first_star.is_none() && kernel_point(&local, tris).is_some() {
            run.first_star = Some(round);
        }
        if inv < best.0 {
            best = (inv, local.clone());
        }
        if run.first_visible.is_none()
            && inv == 0
            && invisible_faces(&p, tris).is_empty()
            && deg == 1
        {
            run.first_visible = Some(round);
            kept = Some(local.clone());
        }
    }
    run.fallback_last = fallback_count(pm, vertices, kept.as_ref().unwrap_or(&local));
    run.fallback_best = fallback_count(pm, vertices, &best.1);
    run
}

fn main() {
    let args = parse_args();
    let mut inputs: Vec<(String, Vec<DVec3>, Vec<[u32; 3]>)> = shapes::hard_shapes()
        .into_iter()
        .chain([
            shapes::twisted_starfish(5),
            shapes::bent_dumbbell(5),
            shapes::noisy_blob(5),
        ])
        .map(|s| {
            let lvl = if s.positions.len() > 5000 { "-l5" } else { "" };
            (format!("{}{lvl}", s.name), s.positions, s.triangles)
        })
        .collect();
    match std::fs::read_dir(&args.meshes) {
        Ok(dir) => {
            let mut files: Vec<_> = dir.filter_map(|e| e.ok().map(|e| e.path())).collect();
            files.sort();
            for f in files {
                match read_mesh(&f) {
                    Ok((p, t)) => {
                        inputs.push((f.file_name().unwrap().to_string_lossy().into_owned(), p, t))
                    }
                    Err(e) => eprintln!("{}: {e}", f.display()),
                }
            }
        }
        Err(_) => println!(
            "# {} not found: real meshes skipped (pass --meshes DIR)",
            args.meshes
        ),
    }
    println!(
        "# target {} coarse vertices, {} rounds of It = {} + PCA; inv@r = invisible faces after round r; \
         min = fewest over rounds 1..R; vis = first round visible with covering degree 1; ker = first round (0 = before) visible from some point (kernel found); fbL/fbB = fallback collapses from the kept state (first visible, else last) / from the best round; exh = rounds ended early; ms = min (median) over the rounds of one flatten call, wall clock",
        args.target, args.rounds, args.iterations
    );
    println!(
        "{:<26} {:>5} {:>3} {:>7} {:>5} {:>5} {:>5} {:>5} {:>5} {:>5} {:>4} {:>4} {:>6} {:>12}",
        "mesh",
        "n",
        "K",
        "guard",
        "inv@0",
        "@1",
        "@5",
        "@10",
        "@20",
        "@last",
        "deg",
        "vis",
        "exh",
        "ms"
    );
    let mut summary = std::collections::BTreeMap::<String, (u32, u32, usize, usize, u32)>::new();
    for (name, pos, tris) in &inputs {
        if args
            .only
            .as_ref()
            .is_some_and(|o| !name.contains(o.as_str()))
        {
            continue;
        }
        let mesh = match Mesh::new(pos.clone(), tris.clone(), &ValidateOptions::default()) {
            Ok(m) => m,
            Err(e) => {
                println!("{name}: refused: {e}");
                continue;
            }
        };
        let tris = mesh.outward_triangles();
        let mut norm = mesh.positions().to_vec();
        pca_normalize(&mut norm, None);
        let pm = coarsen(&norm, &tris, args.target);
        let sub = pm.extract();
        let local: Vec<DVec3> = sub.vertices.iter().map(|&v| norm[v as usize]).collect();
        for &c in &args.curvatures {
            for &g in &args.guards {
                let o = FlattenOptions {
                    iterations: args.iterations,
                    curvature: c,
                    guard: g,
                    focus: args.focus,
                    ..FlattenOptions::default()
                };
                let r = study(&pm, &sub.vertices, &local, &sub.tris, &o, args.rounds);
                let at = |i: usize| r.invisible.get(i).map_or("-".into(), |x| x.to_string());
                let mut ms = r.ms.clone();
                ms.sort_by(f64::total_cmp);
                let (min, median) = (
                    ms.first().copied().unwrap_or(0.0),
                    ms.get(ms.len() / 2).copied().unwrap_or(0.0),
                );
                let key = format!("{c:?}/{g:?}");
                let e = summary.entry(key).or_default();
                e.0 += r.first_visible.is_some() as u32;
                e.1 += 1;
                e.2 += r.fallback_last;
                e.4 += r.first_star.is_some() as u32;
                e.3 += r.fallback_best;
                println!(
                    "{:<26} {:>5} {:>3} {:>10} {:>5} {:>5} {:>5} {:>5} {:>5} {:>5} {:>4} {:>4} {:>4} {:>4} {:>5} {:>5} {:>4} {:>5.2} ({:.2})",
                    name,
                    sub.vertices.len(),
                    format!("{c:?}"),
                    format!("{g:?}"),
                    at(0),
                    at(1),
                    at(5),
                    at(10),
                    at(20),
                    at(args.rounds as usize),
                    r.invisible[1..].iter().min().unwrap_or(&0),
                    r.degree.last().unwrap(),
                    r.first_visible.map_or("-".into(), |x| x.to_string()),
                    r.first_star.map_or("-".into(), |x| x.to_string()),
                    r.fallback_last,
                    r.fallback_best,
                    r.exhausted,
                    min,
                    median
                );
                if args.verbose {
                    println!("    inv: {:?}", r.invisible);
                    println!("    deg: {:?} guarded {}", r.degree, r.guarded);
                }
            }
        }
    }
    println!(
        "# reached visibility (any round <= {}), total fallback collapses (pipeline state / best round):",
        args.rounds
    );
    for (k, (ok, all, fl, fb, star)) in summary {
        println!(
            "#   {k:<16} {ok:>3}/{all:<3} fbL {fl:>5}  fbB {fb:>5}  visible from some point (ker): {star}/{all}"
        );
    }
}
