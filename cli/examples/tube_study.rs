//! Maps the generated tubes (spherize::shapes::small_tubes, and with
//! `--large` large_tubes; with `--hard`, the generated hard shapes instead
//! of the small tubes) with several area weights and prints the status,
//! the time (total and of the slow stages) and the distortion figures.
//! For a tube it also prints how far its most crushed tenth is from its
//! share: the least ratio of a slice's share of the sphere to its share of
//! the input area (`Tube::slice_shares`, the criterion of tests/tubes.rs),
//! and that ratio at both ends. A reinsertion time includes a failed first
//! attempt of steps 2 to 5 when the pipeline retried them (see
//! `pipeline::curvature_method`).
//!
//!     cargo run --release -p spherize-cli --example tube_study -- [--hard] [--large] [--weight W ...] [--iterations N] [--newton] [--only NAME] [--slices]
//!
//! `--iterations N` sets the final phase's iterations (default 4; with an
//! energy's name, the sweeps: `Options::relax_sweeps`),
//! `--weight balanced|conformal|authalic` maps with that energy as the
//! library runs it (the authalic one with its steep iterations,
//! `options::AUTHALIC_STEEP_ITERATIONS_PER_SWEEP`, which a number never
//! gets), `--newton` makes it take projected Newton steps and `--only NAME` maps
//! only the shapes whose name contains NAME (with `--large`, the large
//! tubes of that name too). `--slices` prints every slice's ratio, end to end.

use std::time::Instant;

use spherize::{Energy, Options, Progress, metrics, shapes, spherize};
use spherize_cli::args::energy_or_weight;

const SLICES: usize = 10;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut weights: Vec<(Energy, Option<f64>)> = args
        .windows(2)
        .filter(|w| w[0] == "--weight")
        .map(|w| energy_or_weight(&w[1]).expect("--weight W (a number or an energy's name)"))
        .collect();
    if weights.is_empty() {
        weights = [0.0, 0.77, 0.99]
            .map(|w| (Energy::Balanced, Some(w)))
            .to_vec();
    }
    let iterations: Option<u32> = args
        .windows(2)
        .find(|w| w[0] == "--iterations")
        .map(|w| w[1].parse().expect("--iterations N"));
    let newton = args.iter().any(|a| a == "--newton");
    let all_slices = args.iter().any(|a| a == "--slices");
    let mut list: Vec<(shapes::Shape, Option<shapes::Tube>)> = if args.iter().any(|a| a == "--hard")
    {
        shapes::hard_shapes()
            .into_iter()
            .map(|s| (s, None))
            .collect()
    } else {
        shapes::small_tubes()
            .into_iter()
            .map(|t| (t.shape.clone(), Some(t)))
            .collect()
    };
    if args.iter().any(|a| a == "--large") {
        list.extend(
            shapes::large_tubes()
                .into_iter()
                .map(|t| (t.shape.clone(), Some(t))),
        );
    }
    if let Some(only) = args.windows(2).find(|w| w[0] == "--only") {
        list.retain(|(s, _)| s.name.contains(only[1].as_str()));
    }
    for (s, tube) in &list {
        for &(energy, weight) in &weights {
            let w = weight.map_or(energy.name().to_string(), |w| w.to_string());
            let mut opts = Options {
                energy,
                area_weight: weight,
                newton,
                ..Options::default()
            };
            if let Some(n) = iterations {
                opts.relax_sweeps = n;
            }
            let t = Instant::now();
            match spherize(&s.positions, &s.triangles, &opts, &mut Progress::none()) {
                Ok(out) => {
                    let d = metrics::measure(&s.positions, &out.sphere, &s.triangles);
                    let r = &out.report;
                    let slices = tube.as_ref().map_or(String::new(), |tube| {
                        let (input, image) = tube.slice_shares::<SLICES>(&out.sphere);
                        let ratio: Vec<f64> = (0..SLICES).map(|i| image[i] / input[i]).collect();
                        let least = ratio.iter().cloned().fold(f64::INFINITY, f64::min);
                        let mut line = format!(
                            " slices: least ratio {least:.3e}, ends {:.3e} / {:.3e}",
                            ratio[0],
                            ratio[SLICES - 1]
                        );
                        if all_slices {
                            let each: Vec<String> =
                                ratio.iter().map(|r| format!("{r:.3}")).collect();
                            line += &format!(" (each: {})", each.join(" "));
                        }
                        line
                    });
                    println!(
                        "{:<22} V {:>6} w {w:<5} ok {:.2}s log-area std {:.3} D_A {:.3e}{slices} \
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
