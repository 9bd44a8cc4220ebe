//! Maps the shapes that stress time, not validity
//! (`spherize::shapes::stress_shapes`: a hedgehog with hundreds of long thin
//! spikes, triangle areas spanning 10^12, a cylinder 10^4 times longer than
//! wide, a tight flat spiral) with the default options, and prints each
//! one's status, time and bound. Exits 1 if one is not certified or takes
//! longer than its bound.
//!
//!     cargo run --release -p spherize-cli --example stress_bench
//!
//! The bound is 2 us per vertex (at least 10 s), about 20 times the rate
//! of the shared meshes on the project's 2-core machine, so that it flags
//! a quadratic fallback rather than a slow machine.

use std::time::Instant;

use spherize::{Options, Progress, shapes, spherize};

fn main() {
    let mut bad = 0;
    for s in shapes::stress_shapes() {
        let bound = (2e-6 * s.positions.len() as f64).max(10.0);
        let t = Instant::now();
        let r = spherize(
            &s.positions,
            &s.triangles,
            &Options::default(),
            &mut Progress::none(),
        );
        let secs = t.elapsed().as_secs_f64();
        let within = secs <= bound;
        match r {
            Ok(out) => {
                let certified = out.report.flipped_faces == 0 && out.report.degenerate_faces == 0;
                bad += (!certified || !within) as u32;
                println!(
                    "{:<18} V {:>6}  certified {:<5}  {secs:>7.2} s  bound {bound:.0} s{}",
                    s.name,
                    s.positions.len(),
                    certified,
                    if within { "" } else { "  OVER THE BOUND" }
                );
            }
            Err(e) => {
                bad += 1;
                println!(
                    "{:<18} V {:>6}  FAILED after {secs:.2} s: {}",
                    s.name,
                    s.positions.len(),
                    e
                );
            }
        }
    }
    if bad > 0 {
        std::process::exit(1);
    }
}
