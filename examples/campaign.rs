//! The random-input campaign of the library (see `spherize::random`):
//! random valid genus-0 meshes must map, certified; random corruptions must
//! be refused with their exact status and a message naming the element.
//!
//!     cargo run --release --example campaign -- --cases 2000 --seed 1 [--threads 2] [--first K]
//!
//! Prints one line per failure (with the seed and case that reproduce it:
//! `--first K --cases 1`), the outcomes, the wall time, and exits 1 on any
//! failure or hang (a case running longer than 120 s). The cases map with
//! the default energy, or with the one `SPHERIZE_CAMPAIGN_ENERGY` names
//! (`balanced`, `conformal`, `authalic`: `spherize::random::campaign_energy`).

use std::time::{Duration, Instant};

fn main() {
    let mut cases = 200u64;
    let mut seed = 1u64;
    let mut threads = 2usize;
    let mut first = 0u64;
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut i = 0;
    while i < args.len() {
        let value = |i: usize| -> u64 {
            args.get(i + 1)
                .and_then(|v| v.parse().ok())
                .unwrap_or_else(|| panic!("{} needs a number", args[i]))
        };
        match args[i].as_str() {
            "--cases" => cases = value(i),
            "--seed" => seed = value(i),
            "--threads" => threads = value(i) as usize,
            "--first" => first = value(i),
            a => panic!("unknown argument {a:?} (--cases N --seed S --threads T --first K)"),
        }
        i += 2;
    }
    let t = Instant::now();
    let s = spherize::random::run_cases(
        seed,
        first..first + cases,
        threads.max(1),
        Duration::from_secs(120),
        &[],
    );
    for f in &s.failures {
        println!("FAILURE: {f}");
    }
    println!(
        "seed {seed}, cases {first}..{}, energy {}: {} run, {} failures, in {:.1} s wall on {threads} threads (slowest case {} took {:.2} s)",
        first + cases,
        spherize::random::campaign_energy().name(),
        s.run,
        s.failures.len(),
        t.elapsed().as_secs_f64(),
        s.slowest.1,
        s.slowest.0
    );
    for (outcome, n) in &s.outcomes {
        println!("  {n:6} {outcome}");
    }
    if s.hung.is_some() {
        // The hung case's thread cannot be stopped: leave now.
        std::process::exit(1);
    }
    std::process::exit(if s.failures.is_empty() { 0 } else { 1 });
}
