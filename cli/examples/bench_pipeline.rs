//! Benchmark of the default method, end to end, with the time of every stage
//! and the peak memory of the process, so that the slow stage is plain.
//!
//!     cargo run --release -p spherize-cli --example bench_pipeline -- [MESH ...] [--subdivide N] [--shuffle SEED] [--repeat R] [--threads T]
//!
//! Without a mesh it runs ../shared/meshes/nefertiti.obj (49,971 vertices).
//! `--subdivide N` refines every mesh N times by 1-to-4 midpoint subdivision
//! before mapping (nefertiti twice: 799,506 vertices). Each mesh is mapped
//! `--repeat` times (default 3) and the fastest run is printed. `--threads T`
//! is `Options::threads` (default 0: one per core). `--stage-memory` also
//! prints (to stderr) each stage's peak of the library's resident memory,
//! sampled every 2 ms by a thread of the benchmark (so a peak shorter than
//! that can be missed; the "library MB" column cannot miss one).
//! `--shuffle SEED` renumbers the vertices and reorders the faces of every
//! (refined) mesh by a seeded random permutation before mapping or saving
//! it: the same surface with a numbering unrelated to its geometry (the
//! case `src/order.rs` is for).
//! `--save PATH` writes the (refined) mesh to PATH (OBJ or PLY, 17
//! significant digits) instead of mapping it: the input of
//! scripts/cli_overhead.sh. Peak memory is
//! the process's high-water mark (VmHWM), which includes reading the file;
//! run one mesh per process to attribute it. "library MB" is the library's
//! own peak: the high-water mark of resident memory during the call
//! (reset before it through /proc/self/clear_refs) minus the resident
//! memory just before it (the caller's arrays, the file's data and the
//! program), the largest over the repeats. Resident, not reserved: the
//! memory estimate that a call probes before it starts is not touched.

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

use spherize::{Options, Progress, Stage, spherize};
use spherize_cli::io::{ReadOptions, read_mesh};

/// A field of /proc/self/status, in MB (NaN if absent).
fn status_mb(field: &str) -> f64 {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    status
        .lines()
        .find(|l| l.starts_with(field))
        .and_then(|l| l.split_whitespace().nth(1))
        .and_then(|kb| kb.parse::<f64>().ok())
        .map_or(f64::NAN, |kb| kb / 1024.0)
}

fn peak_memory_mb() -> f64 {
    status_mb("VmHWM:")
}

unsafe extern "C" {
    /// glibc: returns the freed memory it still holds to the system.
    fn malloc_trim(pad: usize) -> i32;
}

/// Returns freed memory to the system (so that the library cannot reuse
/// resident pages the caller freed, which would hide them from its peak),
/// resets the high-water mark of resident memory to the current resident
/// memory (Linux: "5" to /proc/self/clear_refs) and returns it; NaN when
/// the reset is refused, so that no wrong figure is printed.
fn reset_peak_mb() -> f64 {
    // SAFETY: malloc_trim takes no pointer and only releases free memory.
    unsafe { malloc_trim(0) };
    match std::fs::write("/proc/self/clear_refs", "5") {
        Ok(()) => status_mb("VmRSS:"),
        Err(_) => f64::NAN,
    }
}

/// Resident memory in bytes (/proc/self/statm), 0 if unreadable.
fn resident_bytes() -> u64 {
    let statm = std::fs::read_to_string("/proc/self/statm").unwrap_or_default();
    let pages: u64 = statm
        .split_whitespace()
        .nth(1)
        .and_then(|x| x.parse().ok())
        .unwrap_or(0);
    pages * 4096
}

/// The stages in the order of their values.
const STAGES: [&str; 9] = [
    "validate",
    "normalize",
    "simplify",
    "flatten",
    "project",
    "reinsert",
    "final phase",
    "certify",
    "baseline",
];

/// Samples the resident memory while a call runs and keeps, per stage (as
/// the progress callback last reported it), the largest sample.
struct StageMemory {
    stage: Arc<AtomicU64>,
    peaks: Arc<Vec<AtomicU64>>,
    stop: Arc<AtomicBool>,
    sampler: Option<std::thread::JoinHandle<()>>,
}

impl StageMemory {
    fn start() -> StageMemory {
        let stage = Arc::new(AtomicU64::new(0));
        let peaks: Arc<Vec<AtomicU64>> =
            Arc::new(STAGES.iter().map(|_| AtomicU64::new(0)).collect());
        let stop = Arc::new(AtomicBool::new(false));
        let (st, pk, sp) = (stage.clone(), peaks.clone(), stop.clone());
        let sampler = std::thread::spawn(move || {
            while !sp.load(Ordering::Relaxed) {
                let s = st.load(Ordering::Relaxed) as usize;
                pk[s].fetch_max(resident_bytes(), Ordering::Relaxed);
                std::thread::sleep(Duration::from_millis(2));
            }
        });
        StageMemory {
            stage,
            peaks,
            stop,
            sampler: Some(sampler),
        }
    }

    /// Stops sampling; the peaks in MB above `before_mb` (None: not sampled).
    fn finish(mut self, before_mb: f64) -> Vec<Option<f64>> {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(h) = self.sampler.take() {
            let _ = h.join();
        }
        self.peaks
            .iter()
            .map(|p| {
                let b = p.load(Ordering::Relaxed);
                (b > 0).then(|| b as f64 / 1048576.0 - before_mb)
            })
            .collect()
    }
}

/// A random permutation of `0..n` (Fisher-Yates).
fn permutation(rng: &mut spherize::random::Rng, n: usize) -> Vec<u32> {
    let mut p: Vec<u32> = (0..n as u32).collect();
    for i in (1..n).rev() {
        p.swap(i, rng.below(i + 1));
    }
    p
}

/// The mesh with its vertices renumbered and its faces reordered at random.
fn shuffled(
    positions: Vec<glam::DVec3>,
    triangles: Vec<[u32; 3]>,
    seed: u64,
) -> (Vec<glam::DVec3>, Vec<[u32; 3]>) {
    let mut rng = spherize::random::Rng::new(seed);
    // new vertex i is old vertex old[i]
    let old = permutation(&mut rng, positions.len());
    let mut new_of = vec![0u32; old.len()];
    for (i, &o) in old.iter().enumerate() {
        new_of[o as usize] = i as u32;
    }
    let faces = permutation(&mut rng, triangles.len());
    (
        old.iter().map(|&o| positions[o as usize]).collect(),
        faces
            .iter()
            .map(|&f| triangles[f as usize].map(|v| new_of[v as usize]))
            .collect(),
    )
}

fn main() {
    let mut meshes = Vec::new();
    let mut levels = 0;
    let mut repeat = 3;
    let mut threads = 0;
    let mut stage_memory = false;
    let mut save: Option<PathBuf> = None;
    let mut shuffle: Option<u64> = None;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--subdivide" => {
                levels = args
                    .next()
                    .and_then(|s| s.parse().ok())
                    .expect("--subdivide N")
            }
            "--repeat" => {
                repeat = args
                    .next()
                    .and_then(|s| s.parse().ok())
                    .expect("--repeat R")
            }
            "--threads" => {
                threads = args
                    .next()
                    .and_then(|s| s.parse().ok())
                    .expect("--threads T")
            }
            "--stage-memory" => stage_memory = true,
            "--shuffle" => {
                shuffle = Some(
                    args.next()
                        .and_then(|s| s.parse().ok())
                        .expect("--shuffle SEED"),
                )
            }
            "--save" => save = Some(PathBuf::from(args.next().expect("--save PATH"))),
            _ => meshes.push(PathBuf::from(a)),
        }
    }
    if meshes.is_empty() {
        let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
        let shared = std::env::var_os("SPHERIZE_SHARED")
            .map(PathBuf::from)
            .unwrap_or(root.join("shared"));
        meshes.push(shared.join("meshes/valid/nefertiti.obj"));
    }
    println!(
        "| mesh | vertices | total s | validate | normalize | simplify | flatten | project | reinsert | relax | certify | base V | fallback | D_A mean | D_S | peak MB | library MB |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for path in meshes {
        let m = match read_mesh(&path, &ReadOptions::default()) {
            Ok(m) => m,
            Err(e) => {
                eprintln!("{e}");
                std::process::exit(3);
            }
        };
        let (mut positions, mut triangles) = (m.positions, m.triangles);
        for _ in 0..levels {
            triangles = spherize::shapes::subdivide(&mut positions, &triangles);
        }
        if let Some(seed) = shuffle {
            (positions, triangles) = shuffled(positions, triangles, seed);
        }
        if let Some(out) = &save {
            if let Err(e) = spherize_cli::io::write_mesh(out, &positions, &triangles, None, "") {
                eprintln!("{e}");
                std::process::exit(4);
            }
            eprintln!(
                "wrote {} ({} vertices, {} faces)",
                out.display(),
                positions.len(),
                triangles.len()
            );
            continue;
        }
        let mut best: Option<(f64, spherize::Report)> = None;
        let mut library = f64::NEG_INFINITY;
        let mut process = 0f64;
        for _ in 0..repeat.max(1) {
            process = process.max(peak_memory_mb());
            let before = reset_peak_mb();
            let sampling = stage_memory.then(StageMemory::start);
            let stage = sampling.as_ref().map(|m| m.stage.clone());
            let mut callback = |_: f64, s: Stage| {
                if let Some(st) = &stage {
                    st.store(s as u64, Ordering::Relaxed);
                }
                false
            };
            let t = Instant::now();
            let out = match spherize(
                &positions,
                &triangles,
                &Options {
                    threads,
                    ..Options::default()
                },
                &mut Progress::new(&mut callback),
            ) {
                Ok(o) => o,
                Err(e) => {
                    eprintln!("{}: {e}", path.display());
                    std::process::exit(5);
                }
            };
            let wall = t.elapsed().as_secs_f64();
            library = library.max(peak_memory_mb() - before);
            if let Some(m) = sampling {
                let peaks = m.finish(before);
                let cells: Vec<String> = STAGES
                    .iter()
                    .zip(&peaks)
                    .filter_map(|(name, p)| p.map(|mb| format!("{name} {mb:.0}")))
                    .collect();
                eprintln!(
                    "{}: library MB per stage (sampled): {}",
                    path.display(),
                    cells.join(", ")
                );
            }
            drop(out.sphere);
            if best.as_ref().is_none_or(|b| wall < b.0) {
                best = Some((wall, out.report));
            }
        }
        let (wall, r) = best.expect("at least one run");
        let name = path.file_name().map_or_else(
            || path.display().to_string(),
            |n| n.to_string_lossy().into_owned(),
        );
        println!(
            "| {name}{} | {} | {wall:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {} | {} | {:.4} | {:.6} | {:.0} | {:.0} |",
            if levels > 0 {
                format!(" x{levels}")
            } else {
                String::new()
            },
            positions.len(),
            r.time_validate,
            r.time_normalize,
            r.time_simplify,
            r.time_flatten,
            r.time_project,
            r.time_reinsert,
            r.time_relax,
            r.time_certify,
            r.base_vertices,
            r.fallback_collapses,
            r.angle_distortion_mean,
            r.area_distortion,
            process.max(peak_memory_mb()),
            library,
        );
    }
}
