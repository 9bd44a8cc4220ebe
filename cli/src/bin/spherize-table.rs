//! Table I, ours: runs every method (curvature, alexa, radial) on every mesh
//! of `../shared/meshes/valid` and on the generated hard shapes; then the
//! curvature method with each energy (balanced, conformal, authalic) on the
//! real meshes, beside quoted reference figures (Praun and Hoppe's
//! SphereParam as we measured it, Choi et al.'s spherical conformal map), and
//! the pass/fail lines of the targets; then the balanced (default) and
//! authalic energies again on each real mesh turned by 1 to [`TURNS`]
//! millionths of a radian (the same
//! map up to rounding, [`spherize_cli::turn`]), whose spread and medians
//! say which targets are met with a margin larger than that of chance; and
//! writes `docs/results.md`.
//!
//! ```text
//! cargo run --release -p spherize-cli --bin spherize-table [-- --meshes DIR] [--out FILE] [--no-shapes] [--note TEXT]
//! ```
//!
//! `DIR` defaults to `../shared/meshes/valid` next to the repository root
//! (skipped, with a printed message, when it is absent); `FILE` to
//! `docs/results.md` in the repository; `TEXT` is printed at the top (what
//! the run is, for instance which pipeline stages were in place). Every number in the output comes
//! from this run: the library's own pipeline (which certifies every map it
//! returns) and `spherize::metrics::measure` on the result, except the
//! reference figures of [`spherize_cli::targets::REFERENCES`], which are quoted constants and are
//! labelled as such in the output.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use spherize::metrics::{Distortion, measure};
use spherize::{Energy, Error, Mesh, Method, Options, Progress, Status, ValidateOptions, shapes};
use spherize_cli::targets::{
    AUTHALIC_LOG_AREA_STD, CONFORMAL_OVER_SCM, REFERENCES, Reference, authalic, reference_of,
};
use spherize_cli::turn::{least_median_largest, turned};

const METHODS: [(Method, &str); 3] = [
    (Method::Curvature, "curvature"),
    (Method::Alexa, "alexa"),
    (Method::Radial, "radial"),
];

const ENERGIES: [Energy; 3] = Energy::ALL;
/// The default energy and the authalic one ([`TURNED`]) also run on each
/// real mesh turned by 1 to this many millionths of a radian
/// ([`spherize_cli::turn::turned`]).
const TURNS: u32 = 4;
/// The energies of the turned maps: the two whose targets were met with
/// small margins (the conformal one's are met by a factor of 1.5 or more).
const TURNED: [Energy; 2] = [Energy::Balanced, Energy::Authalic];
/// The final phase with Newton steps (`Options::newton`), and its iterations
/// (`relax_sweeps` is this over the energy's iterations per sweep: 2 for
/// the authalic energy, whose steep iterations then number 4).
const NEWTON_ITERATIONS: u32 = 12;

struct Run {
    result: Result<Distortion, Error>,
    seconds: f64,
}

struct Row {
    name: String,
    vertices: usize,
    faces: usize,
    /// One per entry of METHODS, default options.
    runs: Vec<Run>,
    /// Real meshes only: the curvature method with each of ENERGIES (empty
    /// for the generated shapes). The default energy's run is the curvature
    /// run of `runs`, not repeated.
    energies: Vec<Option<Run>>,
    /// Real meshes only: each of ENERGIES with Newton steps in the final
    /// phase and NEWTON_ITERATIONS iterations.
    newton: Vec<Run>,
    /// Real meshes only: per energy of TURNED, its maps of the mesh turned
    /// by 1 to TURNS millionths of a radian.
    turned: Vec<Vec<Run>>,
}

impl Row {
    fn energy(&self, e: Energy) -> Option<&Run> {
        let i = ENERGIES.iter().position(|&x| x == e)?;
        match self.energies.get(i)? {
            Some(r) => Some(r),
            None => Some(&self.runs[0]),
        }
    }

    fn newton(&self, e: Energy) -> Option<&Run> {
        self.newton.get(ENERGIES.iter().position(|&x| x == e)?)
    }
}

fn main() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut meshes_dir = root.join("../shared/meshes/valid");
    let mut meshes_label = "../shared/meshes/valid".to_string();
    let mut out = root.join("docs/results.md");
    let mut with_shapes = true;
    let mut note: Option<String> = None;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--meshes" => {
                let d = args.next().expect("--meshes needs a directory");
                meshes_label = d.clone();
                meshes_dir = PathBuf::from(d);
            }
            "--out" => out = PathBuf::from(args.next().expect("--out needs a file")),
            "--no-shapes" => with_shapes = false,
            "--note" => note = Some(args.next().expect("--note needs a text")),
            _ => {
                eprintln!(
                    "usage: spherize-table [--meshes DIR] [--out FILE] [--no-shapes] [--note TEXT]"
                );
                std::process::exit(2);
            }
        }
    }

    // (name, mesh, whether it is a real mesh: the energies run on those)
    let mut inputs: Vec<(String, spherize::Result<Mesh>, bool)> = Vec::new();
    let mut notes: Vec<String> = Vec::new();
    match real_meshes(&meshes_dir) {
        Ok(list) => {
            for (name, r) in list {
                match r {
                    Ok(mesh) => inputs.push((name, mesh, true)),
                    Err(msg) => {
                        eprintln!("spherize-table: {name}: {msg}");
                        notes.push(format!("{name}: {msg}"));
                    }
                }
            }
        }
        Err(msg) => {
            eprintln!("spherize-table: {msg}");
            notes.push(msg);
        }
    }
    if with_shapes {
        for s in shapes::hard_shapes() {
            let mesh = Mesh::new(s.positions, s.triangles, &ValidateOptions::default());
            inputs.push((format!("{} (generated)", s.name), mesh, false));
        }
    }

    let opts = Options::default();
    let mut rows = Vec::new();
    for (name, mesh, real) in inputs {
        let mesh = match mesh {
            Ok(m) => m,
            Err(e) => {
                eprintln!("{name}: refused by validation: {e}");
                notes.push(format!("{name}: refused by validation: {e}"));
                continue;
            }
        };
        let mut runs = Vec::new();
        for (method, label) in METHODS {
            let o = Options { method, ..opts };
            let Run { result, seconds } = timed(&mesh, &o);
            match &result {
                Ok(d) => eprintln!(
                    "{name} {label}: valid, D_S {:.3e}, D_A {:.4}, {seconds:.2} s",
                    d.area, d.angle_mean
                ),
                Err(e) => eprintln!("{name} {label}: {e} ({seconds:.2} s)"),
            }
            runs.push(Run { result, seconds });
        }
        let mut energies = Vec::new();
        if real {
            for energy in ENERGIES {
                if energy == opts.energy {
                    energies.push(None); // the curvature run above
                    continue;
                }
                let o = Options { energy, ..opts };
                let run = timed(&mesh, &o);
                match &run.result {
                    Ok(d) => eprintln!(
                        "{name} curvature {}: valid, log-area std {:.3}, D_A {:.4}, {:.2} s",
                        energy.name(),
                        d.log_area_std,
                        d.angle_mean,
                        run.seconds
                    ),
                    Err(e) => eprintln!(
                        "{name} curvature {}: {e} ({:.2} s)",
                        energy.name(),
                        run.seconds
                    ),
                }
                energies.push(Some(run));
            }
        }
        let mut newton = Vec::new();
        if real {
            for energy in ENERGIES {
                let o = Options {
                    energy,
                    newton: true,
                    relax_sweeps: NEWTON_ITERATIONS / energy.iterations_per_sweep(),
                    ..opts
                };
                let run = timed(&mesh, &o);
                eprintln!(
                    "{name} curvature {} newton: {} ({:.2} s)",
                    energy.name(),
                    status_cell(&run.result),
                    run.seconds
                );
                newton.push(run);
            }
        }
        let mut turns = Vec::new();
        for energy in TURNED.into_iter().filter(|_| real) {
            let mut runs = Vec::new();
            for k in 1..=TURNS {
                let run = match Mesh::new(
                    turned(mesh.positions(), k),
                    mesh.triangles().to_vec(),
                    &ValidateOptions::default(),
                ) {
                    Ok(m) => timed(&m, &Options { energy, ..opts }),
                    Err(e) => Run {
                        result: Err(e),
                        seconds: 0.0,
                    },
                };
                eprintln!(
                    "{name} {} turned {k}e-6: {} ({:.2} s)",
                    energy.name(),
                    status_cell(&run.result),
                    run.seconds
                );
                runs.push(run);
            }
            turns.push(runs);
        }
        rows.push(Row {
            name,
            vertices: mesh.vertex_count(),
            faces: mesh.face_count(),
            runs,
            energies,
            newton,
            turned: turns,
        });
    }

    let md = render(&rows, &notes, &meshes_label, note.as_deref());
    for line in target_lines(&rows, &ENERGIES, &|r, e| certified_figures(r.energy(e)), "") {
        println!("{line}");
    }
    for line in target_lines(
        &rows,
        &ENERGIES,
        &|r, e| certified_figures(r.newton(e)),
        NEWTON_LABEL,
    ) {
        println!("{line}");
    }
    for line in target_lines(&rows, &TURNED, &turned_medians, &turned_label()) {
        println!("{line}");
    }
    if let Some(dir) = out.parent() {
        std::fs::create_dir_all(dir).expect("create the output directory");
    }
    std::fs::write(&out, md).expect("write the results file");
    eprintln!("wrote {}", out.display());
}

/// One run of the library on `mesh`, timed, and the distortion of its map.
fn timed(mesh: &Mesh, o: &Options) -> Run {
    let t = Instant::now();
    let r = spherize::spherize_mesh(mesh, o, &mut Progress::none());
    let seconds = t.elapsed().as_secs_f64();
    let result = r.map(|out| measure(mesh.positions(), &out.sphere, mesh.triangles()));
    Run { result, seconds }
}

type Loaded = Result<spherize::Result<Mesh>, String>;

/// The meshes of `dir`, sorted by file name; each read (and validated), or why not.
fn real_meshes(dir: &Path) -> Result<Vec<(String, Loaded)>, String> {
    let entries = std::fs::read_dir(dir).map_err(|e| {
        format!(
            "no real meshes: {} cannot be read ({e}); only the generated shapes are measured",
            dir.file_name()
                .map(|f| f.to_string_lossy().into_owned())
                .unwrap_or_default()
        )
    })?;
    let mut files: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| matches!(p.extension().and_then(|x| x.to_str()), Some("obj" | "off")))
        .collect();
    files.sort();
    let mut list = Vec::new();
    for f in files {
        let name = f.file_name().unwrap().to_string_lossy().into_owned();
        list.push((name, read_mesh(&f)));
    }
    Ok(list)
}

/// Reads and validates one mesh file; Err only when the file cannot be read or parsed.
fn read_mesh(path: &Path) -> Loaded {
    let file = spherize_cli::io::read_mesh(path, &spherize_cli::io::ReadOptions::default())
        .map_err(|e| e.to_string())?;
    Ok(Mesh::new(
        file.positions,
        file.triangles,
        &ValidateOptions::default(),
    ))
}

/// `git describe --always --dirty` of the repository, when git is there.
fn git_revision() -> Option<String> {
    // refresh the index first, or files merely touched count as changes
    let _ = std::process::Command::new("git")
        .args(["update-index", "-q", "--refresh"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output();
    let out = std::process::Command::new("git")
        .args(["describe", "--always", "--dirty"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .ok()?;
    let rev = String::from_utf8(out.stdout).ok()?.trim().to_string();
    (out.status.success() && !rev.is_empty()).then_some(rev)
}

/// Number of flipped faces named in a failure message ("N faces flipped" or "N of T faces").
fn flips_in(message: &str) -> Option<u64> {
    for key in [" faces flipped", " of "] {
        if let Some(i) = message.find(key) {
            if let Some(n) = message[..i]
                .split_whitespace()
                .last()
                .and_then(|w| w.parse().ok())
            {
                return Some(n);
            }
        }
    }
    None
}

fn status_cell(r: &Result<Distortion, Error>) -> String {
    match r {
        Ok(_) => "valid".into(),
        Err(e) => match e.status {
            Status::DidNotConverge => match flips_in(&e.message) {
                Some(n) => format!("{n} flipped"),
                None => "did not converge".into(),
            },
            Status::NotStarShaped => match flips_in(&e.message) {
                Some(n) => format!("refused ({n} face{})", if n == 1 { "" } else { "s" }),
                None => "refused".into(),
            },
            s => s.name().trim_start_matches("SPHERIZE_").to_lowercase(),
        },
    }
}

fn render(rows: &[Row], notes: &[String], meshes_dir: &str, note: Option<&str>) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# Results: Table I on our meshes\n");
    let _ = writeln!(
        s,
        "Generated by `cargo run --release -p spherize-cli --bin spherize-table` \
         (file `cli/src/bin/spherize-table.rs`); do not edit by hand. Default options \
         (`Options::default()`: Err 5%, It 1000, dist 1e-4, K_S, Alexa at most {} sweeps).\n",
        Options::default().alexa_iterations
    );
    if let Some(rev) = git_revision() {
        let _ = writeln!(s, "Source revision: `{rev}`.\n");
    }
    if let Some(n) = note {
        let _ = writeln!(s, "**Note.** {n}\n");
    }
    let _ = writeln!(
        s,
        "D_S is eq. (6) (sum over faces). D_A is eq. (5) divided by 3T (the mean per angle; \
         the sum is 3T times it), with the planar angles of the sphere mesh. \"valid\" means the \
         library certified the map (every face positive by the exact predicate, covering degree 1); \
         otherwise the cell gives the flipped-face count of a relaxation that did not reach a valid \
         map, or the refusal (radial: faces that would flip). Times are wall-clock seconds of the \
         whole run (normalization, method, certificate, metrics), release build, on the machine \
         that generated the file.\n"
    );

    let _ = writeln!(
        s,
        "| mesh | V | curvature D_S | D_A | status | s | alexa D_S | D_A | status | s | radial D_S | D_A | status | s |"
    );
    let _ = writeln!(
        s,
        "|---|---:|---:|---:|---|---:|---:|---:|---|---:|---:|---:|---|---:|"
    );
    for r in rows {
        let _ = write!(s, "| {} | {} |", r.name, r.vertices);
        for run in &r.runs {
            match &run.result {
                Ok(d) => {
                    let _ = write!(
                        s,
                        " {:.3e} | {:.4} | valid | {:.2} |",
                        d.area, d.angle_mean, run.seconds
                    );
                }
                Err(_) => {
                    let _ = write!(
                        s,
                        " – | – | {} | {:.2} |",
                        status_cell(&run.result),
                        run.seconds
                    );
                }
            }
        }
        let _ = writeln!(s);
    }

    // Gains of curvature over alexa, as the paper computes them.
    let mut gains_a = Vec::new();
    let mut gains_s = Vec::new();
    let mut worse = Vec::new();
    for r in rows {
        if let (Ok(c), Ok(a)) = (&r.runs[0].result, &r.runs[1].result) {
            let ga = 1.0 - c.angle_mean / a.angle_mean;
            let gs = 1.0 - c.area / a.area;
            if ga.is_finite() && gs.is_finite() {
                gains_a.push(ga);
                gains_s.push(gs);
                if ga < 0.78 || gs < 0.40 {
                    worse.push(format!(
                        "{} (angle gain {:.0}%, area gain {:.0}%)",
                        r.name,
                        100.0 * ga,
                        100.0 * gs
                    ));
                }
            }
        }
    }
    let _ = writeln!(s, "\n## Average gains of the curvature method over Alexa\n");
    if gains_a.is_empty() {
        let _ = writeln!(
            s,
            "No mesh has valid maps from both methods: no gain can be computed."
        );
    } else {
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        let _ = writeln!(
            s,
            "Mean over the {} meshes where both maps are valid of 1 - ours/alexa: \
             angle distortion (D_A) {:.1}%, area distortion (D_S) {:.1}% \
             (the paper reports 78% and 40%).\n",
            gains_a.len(),
            100.0 * mean(&gains_a),
            100.0 * mean(&gains_s)
        );
        let median = |v: &[f64]| {
            let mut w = v.to_vec();
            w.sort_by(f64::total_cmp);
            let k = w.len();
            if k % 2 == 1 {
                w[k / 2]
            } else {
                (w[k / 2 - 1] + w[k / 2]) / 2.0
            }
        };
        let _ = writeln!(
            s,
            "The mean of ratios is dominated by outliers; the medians are {:.1}% (D_A) and {:.1}% (D_S).\n",
            100.0 * median(&gains_a),
            100.0 * median(&gains_s)
        );
        if worse.is_empty() {
            let _ = writeln!(
                s,
                "The curvature method reaches the paper's margins on every such mesh."
            );
        } else {
            let _ = writeln!(
                s,
                "Meshes below the paper's margins (78% angle, 40% area):\n"
            );
            for w in &worse {
                let _ = writeln!(s, "- {w}");
            }
        }
    }
    let only_one: Vec<&str> = rows
        .iter()
        .filter(|r| r.runs[0].result.is_ok() != r.runs[1].result.is_ok())
        .map(|r| r.name.as_str())
        .collect();
    if !only_one.is_empty() {
        let _ = writeln!(
            s,
            "\nOnly one of curvature and alexa is valid on: {} (left out of the gains).",
            only_one.join(", ")
        );
    }

    // Extended metrics of every valid map.
    let _ = writeln!(s, "\n## Further metrics of the valid maps\n");
    let _ = writeln!(
        s,
        "Conformal distortion sigma_max/sigma_min of each face's linear map (area-weighted mean, \
         max); standard deviation of log(normalized area ratio); mean absolute angle error \
         (degrees). See `src/metrics.rs` for the formulas.\n"
    );
    let _ = writeln!(
        s,
        "| mesh | method | conformal mean | conformal max | log-area std | angle error (deg) |"
    );
    let _ = writeln!(s, "|---|---|---:|---:|---:|---:|");
    for r in rows {
        for (run, (_, label)) in r.runs.iter().zip(METHODS) {
            if let Ok(d) = &run.result {
                let _ = writeln!(
                    s,
                    "| {} | {label} | {:.3} | {:.2} | {:.3} | {:.2} |",
                    r.name,
                    d.conformal_mean,
                    d.conformal_max,
                    d.log_area_std,
                    d.angle_error_mean_deg
                );
            }
        }
    }

    // The energies, side by side, beside the quoted references.
    let real: Vec<&Row> = rows.iter().filter(|r| !r.energies.is_empty()).collect();
    let _ = writeln!(
        s,
        "\n## Energies of the curvature method, and reference figures\n"
    );
    if real.is_empty() {
        let _ = writeln!(s, "No real mesh was read: the energies were not run.");
    } else {
        let _ = writeln!(
            s,
            "The curvature method with each energy (`Options::energy`; the area weight is \
             the energy's: balanced {}, conformal {}, authalic {}; the balanced energy goes on \
             with Newton steps at {} where its final phase leaves a log-area std above {}, and \
             maps a crushed one (above {}) again with spread levels, `pipeline::rebalance`; the \
             conformal and authalic energies' final phases take Newton steps, \
             `Options::final_newton`, the authalic one six iterations per sweep and then two \
             whose area term is cubed and whose angle barrier weighs a tenth, \
             `options::AUTHALIC_STEEP_ITERATIONS_PER_SWEEP`), every \
             other option default, \
             on the real meshes. Columns marked † are **quoted reference figures, not measured by \
             this command**: Praun and Hoppe's own SphereParam program as measured by us \
             (log-area std / D_A mean), and the D_A mean of the spherical conformal map of \
             Choi et al. (SCM) on the meshes where it is valid.\n",
            Energy::Balanced.area_weight(),
            Energy::Conformal.area_weight(),
            Energy::Authalic.area_weight(),
            spherize::options::REBALANCE_AREA_WEIGHT,
            spherize::options::REBALANCE_ABOVE,
            spherize::options::RESPREAD_ABOVE
        );
        let _ = writeln!(
            s,
            "| mesh | V | log-area std balanced | conformal | authalic | Praun-Hoppe † | \
             D_A balanced | conformal | authalic | Praun-Hoppe † | SCM † |"
        );
        let _ = writeln!(s, "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
        for r in &real {
            let rf = reference_of(&r.name);
            let _ = write!(s, "| {} | {} |", r.name, r.vertices);
            for e in ENERGIES {
                let _ = write!(
                    s,
                    " {} |",
                    metric(r.energy(e), |d| format!("{:.3}", d.log_area_std))
                );
            }
            let _ = write!(
                s,
                " {} |",
                rf.map_or("–".into(), |x| format!(
                    "{:.3}",
                    x.praun_hoppe_log_area_std
                ))
            );
            for e in ENERGIES {
                let _ = write!(
                    s,
                    " {} |",
                    metric(r.energy(e), |d| format!("{:.4}", d.angle_mean))
                );
            }
            let _ = writeln!(
                s,
                " {} | {} |",
                rf.map_or("–".into(), |x| format!("{}", x.praun_hoppe_angle_mean)),
                rf.and_then(|x| x.scm_angle_mean)
                    .map_or("–".into(), |v| format!("{v}"))
            );
        }
        let _ = writeln!(
            s,
            "\nEvery metric of each energy's map (a cell \"–\" when the map was not returned; \
             its status is in the certified column). Stretch efficiency is 1 / L2^2 (Sander's L2 \
             stretch, as Praun and Hoppe print it; 1 for an isometry up to scale), area-ratio std \
             the standard deviation of the normalized area ratio; see `src/metrics.rs`.\n"
        );
        metrics_table(&mut s, &real, &Row::energy);
        let _ = writeln!(s, "\n## Targets\n");
        let _ = writeln!(
            s,
            "Balanced at or below Praun-Hoppe on both log-area std and D_A mean, per mesh; \
             authalic log-area std at most {AUTHALIC_LOG_AREA_STD} per mesh; conformal D_A mean \
             within {CONFORMAL_OVER_SCM}x of SCM on the meshes with an SCM figure. A map that is \
             not returned fails its targets.\n"
        );
        let _ = writeln!(s, "```");
        for line in target_lines(rows, &ENERGIES, &|r, e| certified_figures(r.energy(e)), "") {
            let _ = writeln!(s, "{line}");
        }
        let _ = writeln!(s, "```");
        let _ = writeln!(
            s,
            "\n## The final phase with Newton steps\n\nThe same runs with `Options::newton` \
             (`SPHERIZE_FLAG_NEWTON`, `--newton`): the final phase takes projected Newton steps \
             of all vertices instead of preconditioned gradient steps, here with \
             {NEWTON_ITERATIONS} iterations (`relax_sweeps` {NEWTON_ITERATIONS}, and {} for the \
             authalic energy, which takes {} iterations per sweep and then {} steep ones, \
             `options::AUTHALIC_STEEP_ITERATIONS_PER_SWEEP`; the default is 4 sweeps). \
             Same columns as above.\n",
            NEWTON_ITERATIONS / Energy::Authalic.iterations_per_sweep(),
            Energy::Authalic.iterations_per_sweep(),
            Energy::Authalic.steep_iterations_per_sweep()
        );
        metrics_table(&mut s, &real, &Row::newton);
        let _ = writeln!(s, "\nThe targets, with these runs:\n\n```");
        for line in target_lines(
            rows,
            &ENERGIES,
            &|r, e| certified_figures(r.newton(e)),
            NEWTON_LABEL,
        ) {
            let _ = writeln!(s, "{line}");
        }
        let _ = writeln!(s, "```");
        turned_section(&mut s, &real);
    }

    let _ = writeln!(s, "\n## Inputs and failures\n");
    let _ = writeln!(s, "Real meshes from `{meshes_dir}`.");
    for n in notes {
        let _ = writeln!(s, "- {n}");
    }
    for r in rows {
        for (run, (_, label)) in r.runs.iter().zip(METHODS) {
            if let Err(e) = &run.result {
                let _ = writeln!(s, "- {} ({} faces), {label}: {e}", r.name, r.faces);
            }
        }
        for (run, energy) in r.energies.iter().zip(ENERGIES) {
            if let Some(Run { result: Err(e), .. }) = run {
                let _ = writeln!(
                    s,
                    "- {} ({} faces), curvature {}: {e}",
                    r.name,
                    r.faces,
                    energy.name()
                );
            }
        }
    }
    s
}

/// The figures of a real mesh's map with energy `e` (one of TURNED) and
/// of its turned maps, in that order: `(log-area std, D_A mean)` of each
/// certified one, and how many maps there were.
fn turned_figures(r: &Row, e: Energy) -> (Vec<(f64, f64)>, usize) {
    let i = TURNED
        .iter()
        .position(|&x| x == e)
        .expect("an energy of TURNED");
    let first = r.energy(e).expect("every energy runs on a real mesh");
    let runs: Vec<&Run> = std::iter::once(first).chain(&r.turned[i]).collect();
    let figures = runs
        .iter()
        .filter(|run| certified(run))
        .map(|run| {
            let d = run.result.as_ref().unwrap();
            (d.log_area_std, d.angle_mean)
        })
        .collect();
    (figures, runs.len())
}

/// The section of the turned maps: per real mesh, the least, median and
/// largest figures of the default map and its TURNS turned maps.
fn turned_section(s: &mut String, real: &[&Row]) {
    let _ = writeln!(
        s,
        "\n## The same input, turned\n\nThe balanced (default) and authalic energies, every \
         other option default, on each real mesh turned by 1 to \
         {TURNS} millionths of a radian about a fixed axis (`spherize_cli::turn`): the PCA \
         normalization turns it back, so these maps differ from the first only by the rounding \
         of the input, through near-ties in step 2's collapse order and in the optimizer's line \
         searches that go the other way. Least, median and largest of the {} maps (the first \
         table's and these), a figure's spread on a change that is nothing but rounding; a \
         target met with a smaller margin is met by chance.\n",
        TURNS + 1
    );
    let _ = writeln!(
        s,
        "| mesh | certified | log-area std least | median | largest | Praun-Hoppe † | \
         D_A least | median | largest | Praun-Hoppe † | authalic certified | log-area std \
         least | median | largest |"
    );
    let _ = writeln!(
        s,
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
    );
    for r in real {
        let (figures, maps) = turned_figures(r, Energy::Balanced);
        let (authalic, authalic_maps) = turned_figures(r, Energy::Authalic);
        let spread = least_median_largest(authalic.iter().map(|f| f.0).collect());
        let area = least_median_largest(figures.iter().map(|f| f.0).collect());
        let angle = least_median_largest(figures.iter().map(|f| f.1).collect());
        let rf = reference_of(&r.name);
        let _ = writeln!(
            s,
            "| {} | {} of {maps} | {:.3} | {:.3} | {:.3} | {} | {:.4} | {:.4} | {:.4} | {} \
             | {} of {authalic_maps} | {:.3} | {:.3} | {:.3} |",
            r.name,
            figures.len(),
            area.0,
            area.1,
            area.2,
            rf.map_or("–".into(), |x| format!(
                "{:.3}",
                x.praun_hoppe_log_area_std
            )),
            angle.0,
            angle.1,
            angle.2,
            rf.map_or("–".into(), |x| format!("{}", x.praun_hoppe_angle_mean)),
            authalic.len(),
            spread.0,
            spread.1,
            spread.2,
        );
    }
    let _ = writeln!(
        s,
        "\nThe balanced and authalic targets by the medians (every one of the maps must be \
         certified):\n\n```"
    );
    for line in target_lines_of(real, &TURNED, &turned_medians, &turned_label()) {
        let _ = writeln!(s, "{line}");
    }
    let _ = writeln!(s, "```");
}

/// The figures a target is judged on, `(log-area std, D_A mean)`, of
/// a returned, certified map, or why there is none.
fn certified_figures(run: Option<&Run>) -> Result<(f64, f64), String> {
    match run {
        Some(run) if certified(run) => {
            let d = run.result.as_ref().unwrap();
            Ok((d.log_area_std, d.angle_mean))
        }
        Some(run) => Err(format!("not certified ({})", status_cell(&run.result))),
        None => Err("not run".into()),
    }
}

/// The medians of the figures of a real mesh's map with energy `e` (one
/// of TURNED) and its turned maps, when every one of them is certified.
fn turned_medians(r: &Row, e: Energy) -> Result<(f64, f64), String> {
    let (figures, maps) = turned_figures(r, e);
    if figures.len() < maps {
        return Err(format!("{} of {maps} maps certified", figures.len()));
    }
    let median =
        |f: fn(&(f64, f64)) -> f64| least_median_largest(figures.iter().map(f).collect()).1;
    Ok((median(|f| f.0), median(|f| f.1)))
}

/// The label of the targets judged by the medians of the turned maps.
fn turned_label() -> String {
    format!(" median of {} turned maps", TURNS + 1)
}

/// The label of the targets of the Newton runs.
const NEWTON_LABEL: &str = " (newton)";

/// The table of every metric of the runs that `pick` chooses, per real mesh and energy.
fn metrics_table(s: &mut String, real: &[&Row], pick: &dyn Fn(&Row, Energy) -> Option<&Run>) {
    let _ = writeln!(
        s,
        "| mesh | energy | certified | log-area std | D_A mean | D_S | stretch eff. | area-ratio std | s |"
    );
    let _ = writeln!(s, "|---|---|---|---:|---:|---:|---:|---:|---:|");
    for r in real {
        for e in ENERGIES {
            let Some(run) = pick(r, e) else { continue };
            let _ = writeln!(s, "{}", metrics_row(&r.name, e, run));
        }
    }
}

/// One line of the table of every metric of a run.
fn metrics_row(name: &str, e: Energy, run: &Run) -> String {
    format!(
        "| {} | {} | {} | {} | {} | {} | {} | {} | {:.2} |",
        name,
        e.name(),
        if certified(run) {
            "yes".to_string()
        } else {
            format!("no ({})", status_cell(&run.result))
        },
        metric(Some(run), |d| format!("{:.3}", d.log_area_std)),
        metric(Some(run), |d| format!("{:.4}", d.angle_mean)),
        metric(Some(run), |d| format!("{:.3e}", d.area)),
        metric(Some(run), |d| small(d.stretch_efficiency)),
        metric(Some(run), |d| format!("{:.3}", d.area_ratio_std)),
        run.seconds
    )
}

/// Whether the run returned a map with no flipped or degenerate face (the
/// pipeline certifies what it returns; this re-reads the measured counts).
fn certified(run: &Run) -> bool {
    matches!(&run.result, Ok(d) if d.flipped == 0 && d.degenerate == 0)
}

/// Three decimals, or three significant digits below 0.01 (stretch
/// efficiencies of crushed maps are 1e-5 and less).
fn small(x: f64) -> String {
    if x.abs() < 0.01 && x != 0.0 {
        format!("{x:.2e}")
    } else {
        format!("{x:.3}")
    }
}

/// A metric of a returned map, or "–".
fn metric(run: Option<&Run>, f: impl Fn(&Distortion) -> String) -> String {
    match run.map(|r| &r.result) {
        Some(Ok(d)) => f(d),
        _ => "–".into(),
    }
}

/// What a target is judged on: the figures of an energy's map (or maps)
/// of a real mesh, or why there are none.
type Judge<'a> = &'a dyn Fn(&Row, Energy) -> Result<(f64, f64), String>;

/// The pass/fail line of every target of the `energies` on every mesh it
/// applies to, then a summary; `judge` gives the figures of an energy's
/// map (`label` after its name).
fn target_lines(rows: &[Row], energies: &[Energy], judge: Judge, label: &str) -> Vec<String> {
    let real: Vec<&Row> = rows.iter().filter(|r| !r.energies.is_empty()).collect();
    target_lines_of(&real, energies, judge, label)
}

/// [`target_lines`] of the real meshes' rows.
fn target_lines_of(real: &[&Row], energies: &[Energy], judge: Judge, label: &str) -> Vec<String> {
    let (mut lines, mut passed, mut failed) = (Vec::new(), 0, 0);
    let mut verdict = |ok: bool, text: String| {
        if ok {
            passed += 1;
        } else {
            failed += 1;
        }
        lines.push(format!("{} {text}", if ok { "PASS" } else { "FAIL" }));
    };
    // The row of the mesh a reference figure is for.
    let row_of = |rf: &Reference| {
        real.iter()
            .find(|r| reference_of(&r.name).is_some_and(|x| x.mesh == rf.mesh))
    };
    let judged = |e: Energy| energies.contains(&e);
    for rf in REFERENCES.iter().filter(|_| judged(Energy::Balanced)) {
        let target = format!("balanced{label} <= Praun-Hoppe");
        match row_of(rf) {
            None => verdict(
                false,
                format!("{target}, {}: mesh not among the inputs", rf.mesh),
            ),
            Some(r) => match judge(r, Energy::Balanced) {
                Err(why) => verdict(false, format!("{target}, {}: {why}", r.name)),
                Ok((log_area_std, angle_mean)) => {
                    let (a, b) = rf.balanced(log_area_std, angle_mean);
                    verdict(
                        a && b,
                        format!(
                            "{target}, {}: log-area std {:.3} {} {}, D_A mean {:.4} {} {}",
                            r.name,
                            log_area_std,
                            if a { "<=" } else { ">" },
                            rf.praun_hoppe_log_area_std,
                            angle_mean,
                            if b { "<=" } else { ">" },
                            rf.praun_hoppe_angle_mean
                        ),
                    );
                }
            },
        }
    }
    for r in real.iter().filter(|_| judged(Energy::Authalic)) {
        let target = format!("authalic{label} log-area std <= {AUTHALIC_LOG_AREA_STD}");
        match judge(r, Energy::Authalic) {
            Err(why) => verdict(false, format!("{target}, {}: {why}", r.name)),
            Ok((log_area_std, _)) => verdict(
                authalic(log_area_std),
                format!("{target}, {}: {log_area_std:.3}", r.name),
            ),
        }
    }
    let with_scm = |x: &&Reference| x.conformal_bound().is_some() && judged(Energy::Conformal);
    for rf in REFERENCES.iter().filter(with_scm) {
        let (scm, bound) = (rf.scm_angle_mean.unwrap(), rf.conformal_bound().unwrap());
        let target = format!("conformal{label} D_A mean <= {CONFORMAL_OVER_SCM} x SCM");
        match row_of(rf) {
            None => verdict(
                false,
                format!("{target}, {}: mesh not among the inputs", rf.mesh),
            ),
            Some(r) => match judge(r, Energy::Conformal) {
                Err(why) => verdict(false, format!("{target}, {}: {why}", r.name)),
                Ok((_, angle_mean)) => {
                    let ok = angle_mean <= bound;
                    verdict(
                        ok,
                        format!(
                            "{target}, {}: {:.4} {} {:.4} (SCM {scm})",
                            r.name,
                            angle_mean,
                            if ok { "<=" } else { ">" },
                            bound
                        ),
                    );
                }
            },
        }
    }
    lines.push(format!("targets{label}: {passed} passed, {failed} failed"));
    lines
}
