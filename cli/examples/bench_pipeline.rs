//! Benchmark of the default method, end to end, with the time of every stage
//! and the peak memory of the process, so that the slow stage is plain.
//!
//!     cargo run --release -p spherize-cli --example bench_pipeline -- [MESH ...] [--subdivide N] [--repeat R] [--threads T]
//!
//! Without a mesh it runs ../shared/meshes/nefertiti.obj (49,971 vertices).
//! `--subdivide N` refines every mesh N times by 1-to-4 midpoint subdivision
//! before mapping (nefertiti twice: 799,506 vertices). Each mesh is mapped
//! `--repeat` times (default 3) and the fastest run is printed. `--threads T`
//! is `Options::threads` (default 0: one per core). Peak memory is
//! the process's high-water mark (VmHWM), which includes reading the file;
//! run one mesh per process to attribute it. "library MB" is the library's
//! own peak: the high-water mark of resident memory during the call
//! (reset before it through /proc/self/clear_refs) minus the resident
//! memory just before it (the caller's arrays, the file's data and the
//! program), the largest over the repeats. Resident, not reserved: the
//! memory estimate that a call probes before it starts is not touched.

use std::path::PathBuf;
use std::time::Instant;

use spherize::{Options, Progress, spherize};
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

fn main() {
    let mut meshes = Vec::new();
    let mut levels = 0;
    let mut repeat = 3;
    let mut threads = 0;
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
        let mut best: Option<(f64, spherize::Report)> = None;
        let mut library = f64::NEG_INFINITY;
        let mut process = 0f64;
        for _ in 0..repeat.max(1) {
            process = process.max(peak_memory_mb());
            let before = reset_peak_mb();
            let t = Instant::now();
            let out = match spherize(
                &positions,
                &triangles,
                &Options {
                    threads,
                    ..Options::default()
                },
                &mut Progress::none(),
            ) {
                Ok(o) => o,
                Err(e) => {
                    eprintln!("{}: {e}", path.display());
                    std::process::exit(5);
                }
            };
            let wall = t.elapsed().as_secs_f64();
            library = library.max(peak_memory_mb() - before);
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
