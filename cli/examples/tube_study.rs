//! Maps the generated tubes (spherize::shapes::small_tubes, and with
//! `--large` large_tubes; with `--hard`, the generated hard shapes instead
//! of the small tubes) with several area weights and prints the status,
//! the time (total and of the slow stages) and the distortion figures.
//! A reinsertion time includes a failed first attempt of steps 2 to 5 when
//! the pipeline retried them (see `pipeline::curvature_method`).
//!
//!     cargo run --release -p spherize-cli --example tube_study -- [--hard] [--large] [--weight W ...]

use std::time::Instant;

use spherize::{Options, Progress, metrics, shapes, spherize};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut weights: Vec<f64> = args
        .windows(2)
        .filter(|w| w[0] == "--weight")
        .filter_map(|w| w[1].parse().ok())
        .collect();
    if weights.is_empty() {
        weights = vec![0.0, 0.75, 0.97];
    }
    let mut list: Vec<shapes::Shape> = if args.iter().any(|a| a == "--hard") {
        shapes::hard_shapes()
    } else {
        shapes::small_tubes().into_iter().map(|t| t.shape).collect()
    };
    if args.iter().any(|a| a == "--large") {
        list.extend(shapes::large_tubes().into_iter().map(|t| t.shape));
    }
    for s in &list {
        for &w in &weights {
            let opts = Options {
                area_weight: Some(w),
                ..Options::default()
            };
            let t = Instant::now();
            match spherize(&s.positions, &s.triangles, &opts, &mut Progress::none()) {
                Ok(out) => {
                    let d = metrics::measure(&s.positions, &out.sphere, &s.triangles);
                    let r = &out.report;
                    println!(
                        "{:<22} V {:>6} w {w:<5} ok {:.2}s log-area std {:.3} D_A {:.3e} \
                         (simplify {:.2}s, projection and fallback {:.2}s, reinsertion {:.2}s, \
                         final phase {:.2}s)",
                        s.name,
                        s.positions.len(),
                        t.elapsed().as_secs_f64(),
                        d.log_area_std,
                        d.angle_mean,
                        r.time_simplify,
                        r.time_project,
                        r.time_reinsert,
                        r.time_relax
                    );
                }
                Err(e) => println!(
                    "{:<22} V {:>6} w {w:<5} FAILED {:.2}s {}",
                    s.name,
                    s.positions.len(),
                    t.elapsed().as_secs_f64(),
                    e.message.chars().take(60).collect::<String>()
                ),
            }
        }
    }
}
