//! Benchmark of validation (`Mesh::new`: the checks, the half-edges, the
//! orientation) on 1 and more threads.
//!
//! ```text
//! cargo run --release -p spherize-cli --example bench_validate -- [MESH] [--subdivide K] [--repeat R] [--threads N]...
//! ```
//! MESH defaults to `../shared/meshes/valid/nefertiti.obj` beside the
//! repository; `--subdivide K` refines it K times 1-to-4 first (twice:
//! 799,506 vertices); each `--threads N` (default 1 and 2) times R runs
//! (default 3) in a pool of N threads and prints the fastest.

use std::time::Instant;

use spherize::mesh::{Mesh, ValidateOptions};
use spherize::optimize::Threads;
use spherize::shapes;
use spherize_cli::io::{ReadOptions, read_mesh};

fn main() {
    let mut path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../shared/meshes/valid/nefertiti.obj"
    )
    .to_string();
    let (mut subdivide, mut repeat, mut threads) = (0, 3, Vec::new());
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut num = |what: &str| -> u32 {
            args.next()
                .and_then(|s| s.parse().ok())
                .unwrap_or_else(|| panic!("{what} needs a number"))
        };
        match a.as_str() {
            "--subdivide" => subdivide = num("--subdivide"),
            "--repeat" => repeat = num("--repeat").max(1),
            "--threads" => threads.push(num("--threads")),
            _ => path = a,
        }
    }
    if threads.is_empty() {
        threads = vec![1, 2];
    }
    let mesh = read_mesh(std::path::Path::new(&path), &ReadOptions::default())
        .unwrap_or_else(|e| panic!("{path}: {e}"));
    let (mut p, mut t) = (mesh.positions, mesh.triangles);
    for _ in 0..subdivide {
        t = shapes::subdivide(&mut p, &t);
    }
    println!("{path}: {} vertices, {} faces", p.len(), t.len());
    for n in threads {
        let pool = Threads::new(n).expect("thread pool");
        let mut best = f64::INFINITY;
        for _ in 0..repeat {
            let (p, t) = (p.clone(), t.clone());
            let start = Instant::now();
            let mesh = pool.run(|| Mesh::new(p, t, &ValidateOptions::default()));
            best = best.min(start.elapsed().as_secs_f64());
            mesh.expect("a valid mesh");
        }
        println!("threads {n}: {best:.3} s (fastest of {repeat})");
    }
}
