//! The `spherize` command: a mesh file in; its one-to-one map onto the unit
//! sphere, a JSON report and a distortion picture out. Without an input it
//! runs a built-in demo. See `spherize --help` and cli/README.md.

use std::fs;
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::{Duration, Instant};

use clap::{Parser, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};
use serde_json::{Value, json};

use spherize::ffi::SPHERIZE_MAX_THREADS as MAX_THREADS;
use spherize::{Curvature, Mesh, Method, Options, Progress, Stage, Status, ValidateOptions};
use spherize_cli::args::MapArgs;
use spherize_cli::io::{self, Format, MeshFile, ReadError, ReadOptions};
use spherize_cli::{json, render, uv};

mod batch;

const EXIT_CODES: &str = "\
Exit codes:
  0  success: the map is certified one-to-one
  2  usage error (unknown flag, bad value, unsupported output extension)
  3  the input cannot be read or parsed (the message names the file and line)
  4  the input is not a closed, manifold, genus-0 triangle mesh (the message names the element)
  5  the mesh is valid but could not be mapped (e.g. the radial method on a non-star-shaped mesh)
  6  an output file cannot be written

Without INPUT, spherize maps a built-in twisted starfish and writes input.obj, sphere.obj,
report.json and render.png into ./spherize-demo/.

A whole collection, in parallel processes, with one summary: spherize batch INPUTS... -o OUTDIR
(see spherize batch --help).";

/// Maps a closed, genus-0 triangle mesh one-to-one onto the unit sphere.
///
/// Reads OBJ, OFF (and COFF, NOFF, 4OFF, ...), PLY (ASCII and binary) and STL
/// (ASCII and binary; identical positions are welded). Writes the sphere
/// mesh with the input's vertex order and faces, as OBJ or PLY by the
/// output's extension, every coordinate with 17 significant digits.
#[derive(Parser, Debug)]
#[command(name = "spherize", version, after_help = EXIT_CODES)]
struct Cli {
    /// Input mesh: .obj, .off, .ply or .stl. Without it: the built-in demo.
    input: Option<PathBuf>,

    /// Output mesh, .obj or .ply [default: INPUT's name with .sphere.obj (.sphere.ply for PLY
    /// input) in the current directory; with --uv, .uv.obj]
    #[arg(short, long, value_name = "OUTPUT")]
    output: Option<PathBuf>,

    #[command(flatten)]
    map: MapArgs,

    /// Step 3: flattening iterations per round
    #[arg(long, value_name = "N", default_value_t = Options::default().iterations)]
    iterations: u32,

    /// Step 3: a vertex moves only when its barycenter is farther than this (normalized units)
    #[arg(long, value_name = "F", default_value_t = Options::default().dist)]
    dist: f64,

    /// Step 3: curvature that picks the vertices to move: k (eq. 1) or ks (eq. 3)
    #[arg(long, value_enum, default_value_t = CurvatureArg::Ks)]
    curvature: CurvatureArg,

    /// Threads of the optimizer (step 5 and after), at most 1024; 0: one per core. The map is
    /// the same, bit for bit, for any number
    #[arg(
        long,
        value_name = "N",
        default_value_t = Options::default().threads,
        allow_negative_numbers = true
    )]
    threads: u32,

    /// Write the run's report (counts, distortion, time per stage) as JSON
    #[arg(long, value_name = "REPORT.json")]
    report: Option<PathBuf>,

    /// Draw the input and its spherical map side by side, faces coloured by area distortion
    #[arg(long, value_name = "PICTURE.png")]
    render: Option<PathBuf>,

    /// Write the ORIGINAL mesh with spherical texture coordinates (longitude, latitude of
    /// each sphere point, in [0, 1]; copies with u + 1 across the seam) instead of the sphere
    #[arg(long)]
    uv: bool,

    /// Print nothing on success (errors still go to stderr)
    #[arg(short, long)]
    quiet: bool,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
enum CurvatureArg {
    K,
    Ks,
}

/// A failure, with its exit code.
enum Failure {
    Usage(String),
    Input(String),
    InvalidMesh(String),
    Map(String),
    Output(String),
    /// The memory the run needs cannot be allocated (`SPHERIZE_OUT_OF_MEMORY`).
    OutOfMemory(String),
}

impl Failure {
    fn code(&self) -> u8 {
        match self {
            Failure::Usage(_) => 2,
            Failure::Input(_) => 3,
            Failure::InvalidMesh(_) => 4,
            Failure::Map(_) => 5,
            Failure::Output(_) => 6,
            Failure::OutOfMemory(_) => 7,
        }
    }
    fn message(&self) -> &str {
        match self {
            Failure::Usage(m)
            | Failure::Input(m)
            | Failure::InvalidMesh(m)
            | Failure::Map(m)
            | Failure::Output(m)
            | Failure::OutOfMemory(m) => m,
        }
    }
}

/// Where a panic inside the library happened (its message comes with the
/// error of [`spherize::error::catch_panic`]); the hook only records it, so
/// that the command prints one line instead of Rust's panic report.
static PANIC_LOCATION: std::sync::Mutex<Option<String>> = std::sync::Mutex::new(None);

fn main() -> ExitCode {
    let mut args = std::env::args_os();
    if args.nth(1).is_some_and(|a| a == "batch") {
        return batch::main(args.collect());
    }
    let cli = Cli::parse();
    std::panic::set_hook(Box::new(|info| {
        let at = info
            .location()
            .map(|l| format!(" at {}:{}", l.file(), l.line()))
            .unwrap_or_default();
        if let Ok(mut m) = PANIC_LOCATION.lock() {
            *m = Some(at);
        }
    }));
    match run(&cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            let _ = std::io::stdout().flush();
            eprintln!("spherize: error: {}", f.message());
            ExitCode::from(f.code())
        }
    }
}

fn stage_name(s: Stage) -> &'static str {
    match s {
        Stage::Validate => "validate",
        Stage::Normalize => "normalize",
        Stage::Simplify => "simplify",
        Stage::Flatten => "flatten",
        Stage::Project => "project",
        Stage::Reinsert => "reinsert",
        Stage::Relax => "relax",
        Stage::Certify => "certify",
        Stage::Baseline => "baseline",
    }
}

fn options(cli: &Cli) -> Result<Options, Failure> {
    let mut opts = Options {
        iterations: cli.iterations,
        dist: cli.dist,
        curvature: match cli.curvature {
            CurvatureArg::K => Curvature::K,
            CurvatureArg::Ks => Curvature::Ks,
        },
        threads: cli.threads,
        ..Options::default()
    };
    cli.map.apply(&mut opts);
    opts.validate()
        .map_err(|e| Failure::Usage(format!("invalid option: {}", e.message)))?;
    // The C API's bound (spherize_options.threads), with its message.
    if opts.threads > MAX_THREADS {
        return Err(Failure::Usage(format!(
            "invalid option: threads is {} but must be at most {MAX_THREADS} (0: one per core)",
            opts.threads
        )));
    }
    Ok(opts)
}

/// Where each result goes.
struct Outputs {
    mesh: PathBuf,
    report: Option<PathBuf>,
    render: Option<PathBuf>,
}

fn check_extension(path: &Path, flag: &str, allowed: &[&str]) -> Result<(), Failure> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase());
    if ext.as_deref().is_some_and(|e| allowed.contains(&e)) {
        Ok(())
    } else {
        Err(Failure::Usage(format!(
            "{flag} {}: the extension must be {}",
            path.display(),
            allowed
                .iter()
                .map(|e| format!(".{e}"))
                .collect::<Vec<_>>()
                .join(" or ")
        )))
    }
}

fn secs(d: f64) -> String {
    if d < 0.001 {
        format!("{:.0} us", d * 1e6)
    } else if d < 1.0 {
        format!("{:.1} ms", d * 1e3)
    } else {
        format!("{d:.2} s")
    }
}

fn write_json(path: &Path, value: &Value) -> Result<(), Failure> {
    let text = serde_json::to_string_pretty(value).expect("a JSON value serializes");
    fs::write(path, text + "\n")
        .map_err(|e| Failure::Output(format!("{}: cannot write: {e}", path.display())))
}

/// On failure, the report (when asked for) still says what happened.
fn fail_with_report(
    report: Option<&Path>,
    mut base: Value,
    failure: Failure,
    status: Option<Status>,
) -> Failure {
    if let Some(path) = report {
        base["ok"] = json!(false);
        base["error"] = match status {
            Some(s) => json::error_json(s, failure.message()),
            None => json!({ "message": failure.message() }),
        };
        if let Err(f) = write_json(path, &base) {
            return f;
        }
    }
    failure
}

/// The command on one mesh: resolve the input and the outputs, validate,
/// map with progress, write the outputs and the report, print the summary.
fn run(cli: &Cli) -> Result<(), Failure> {
    let opts = options(cli)?;
    let input = resolve_input(cli)?;
    let base = json!({
        "spherize_version": env!("CARGO_PKG_VERSION"),
        "input": {
            "file": input.name,
            "kind": input.file.kind,
            "vertices": input.file.positions.len(),
            "faces": input.file.triangles.len(),
            "welded_vertices": input.file.welded,
            "polygons_triangulated": input.file.polygons,
        },
        "options": json::options_json(&opts),
    });
    let report = input.outputs.report.as_deref();
    let (mesh, time_validate) =
        validate(&input, &opts).map_err(|(f, s)| fail_with_report(report, base.clone(), f, s))?;
    let mut out = match map_with_progress(cli, &mesh, &opts) {
        Ok(o) => o,
        Err(e) => {
            let f = if e.status == Status::InvalidOption {
                Failure::Usage(format!("invalid option: {e}"))
            } else if e.status == Status::OutOfMemory {
                Failure::OutOfMemory(format!("{}: {e}", input.name))
            } else {
                Failure::Map(format!("{}: could not map: {e}", input.name))
            };
            return Err(fail_with_report(report, base, f, Some(e.status)));
        }
    };
    out.report.time_validate = time_validate;
    out.report.time_total += time_validate;
    let certificate = spherize::certify::check(&out.sphere, &mesh.outward_triangles());
    let mut written = write_outputs(cli, &input, &opts, &mesh, &out)?;
    if let Some(path) = report {
        write_report(cli, &input, base, &out, &certificate, &written, path)?;
        written.files.push(path.display().to_string());
    }
    if !cli.quiet {
        print_summary(&input, &opts, &mesh, &out, &certificate, &written);
    }
    Ok(())
}

/// The input mesh of a run, where it came from and where the results go.
struct Input {
    /// The file's name as given (or the demo's input file).
    name: String,
    file: MeshFile,
    outputs: Outputs,
    demo: bool,
    time_read: f64,
}

/// Reads the input (a file, or the demo shape, written to ./spherize-demo/)
/// and decides the outputs, checking their extensions first.
fn resolve_input(cli: &Cli) -> Result<Input, Failure> {
    let t_read = Instant::now();
    // The input: a file, or the demo shape.
    let (name, file, outputs, demo_dir) = match &cli.input {
        Some(path) => {
            if Format::from_path(path).is_none() {
                return Err(Failure::Input(
                    ReadError::UnknownFormat { path: path.clone() }.to_string(),
                ));
            }
            let mesh = match &cli.output {
                Some(o) => o.clone(),
                None => {
                    let stem = path.file_stem().unwrap_or_default().to_string_lossy();
                    let ext = if Format::from_path(path) == Some(Format::Ply) {
                        "ply"
                    } else {
                        "obj"
                    };
                    let kind = if cli.uv { "uv" } else { "sphere" };
                    PathBuf::from(format!("{stem}.{kind}.{ext}"))
                }
            };
            let outputs = Outputs {
                mesh,
                report: cli.report.clone(),
                render: cli.render.clone(),
            };
            check_outputs(&outputs)?;
            let read = io::read_mesh(path, &ReadOptions { weld: cli.map.weld })
                .map_err(|e| Failure::Input(e.to_string()))?;
            (path.display().to_string(), read, outputs, None)
        }
        None => {
            let dir = PathBuf::from("spherize-demo");
            let outputs = Outputs {
                mesh: cli
                    .output
                    .clone()
                    .unwrap_or_else(|| dir.join(if cli.uv { "uv.obj" } else { "sphere.obj" })),
                report: Some(
                    cli.report
                        .clone()
                        .unwrap_or_else(|| dir.join("report.json")),
                ),
                render: Some(cli.render.clone().unwrap_or_else(|| dir.join("render.png"))),
            };
            check_outputs(&outputs)?;
            let shape = spherize::shapes::twisted_starfish(4);
            let mut read = MeshFile {
                positions: shape.positions,
                triangles: shape.triangles,
                kind: format!("built-in {}", shape.name),
                welded: 0,
                polygons: 0,
            };
            if cli.map.weld {
                io::weld(&mut read);
            }
            fs::create_dir_all(&dir)
                .map_err(|e| Failure::Output(format!("{}: cannot create: {e}", dir.display())))?;
            let input_path = dir.join("input.obj");
            io::write_mesh(
                &input_path,
                &read.positions,
                &read.triangles,
                None,
                "spherize demo: the input, a twisted starfish (spherize::shapes::twisted_starfish(4))",
            )
            .map_err(|e| Failure::Output(e.to_string()))?;
            (input_path.display().to_string(), read, outputs, Some(dir))
        }
    };
    Ok(Input {
        name,
        file,
        outputs,
        demo: demo_dir.is_some(),
        time_read: t_read.elapsed().as_secs_f64(),
    })
}

/// The memory probe and the validation; a failure comes with its status
/// for the report.
fn validate(input: &Input, opts: &Options) -> Result<(Mesh, f64), (Failure, Option<Status>)> {
    let name = &input.name;
    // Memory first: the copies below, validation and the map, estimated and
    // reserved before any of them allocates (a failed allocation would abort).
    if let Err(e) = spherize::error::probe_memory(
        spherize::error::MemoryEstimate::MAP,
        input.file.positions.len(),
        input.file.triangles.len(),
        "mapping",
    ) {
        return Err((Failure::OutOfMemory(format!("{name}: {e}")), Some(e.status)));
    }
    let t = Instant::now();
    match Mesh::new(
        input.file.positions.clone(),
        input.file.triangles.clone(),
        &ValidateOptions {
            ignore_unreferenced: opts.ignore_unreferenced,
        },
    ) {
        Ok(m) => Ok((m, t.elapsed().as_secs_f64())),
        Err(e) => {
            let f = if e.status == Status::OutOfMemory {
                Failure::OutOfMemory(format!("{name}: {e}"))
            } else {
                Failure::InvalidMesh(format!("{name}: invalid mesh: {e}"))
            };
            Err((f, Some(e.status)))
        }
    }
}

/// The map, with a progress bar on a terminal for runs longer than a moment.
fn map_with_progress(
    cli: &Cli,
    mesh: &Mesh,
    opts: &Options,
) -> Result<spherize::Output, spherize::Error> {
    let show_bar = !cli.quiet && std::io::stderr().is_terminal();
    let start = Instant::now();
    let mut bar: Option<ProgressBar> = None;
    let mut on_progress = |fraction: f64, stage: Stage| -> bool {
        if show_bar && start.elapsed() > Duration::from_millis(300) {
            let b = bar.get_or_insert_with(|| {
                let b = ProgressBar::new(1000);
                b.set_style(
                    ProgressStyle::with_template(
                        "{spinner} {msg:>9} [{bar:40}] {percent:>3}% {elapsed}",
                    )
                    .expect("a valid template")
                    .progress_chars("=> "),
                );
                b.enable_steady_tick(Duration::from_millis(100));
                b
            });
            b.set_message(stage_name(stage));
            b.set_position((fraction * 1000.0) as u64);
        }
        false
    };
    let result = {
        let mut progress = Progress::new(&mut on_progress);
        // A panic is a bug in the library: report it as one line and exit 5
        // (the same boundary as the C ABI's), with where it happened.
        spherize::error::catch_panic(|| spherize::spherize_mesh(mesh, opts, &mut progress)).map_err(
            |mut e| {
                if e.status == Status::Panic {
                    if let Some(at) = PANIC_LOCATION.lock().ok().and_then(|m| m.clone()) {
                        e.message.push_str(&at);
                    }
                }
                e
            },
        )
    };
    if let Some(b) = bar.take() {
        b.finish_and_clear();
    }
    result
}

/// What [`write_outputs`] wrote, and how long it took.
struct Written {
    files: Vec<String>,
    uv: Option<uv::Uv>,
    render: Option<render::RenderInfo>,
    time_write: f64,
    time_render: f64,
}

/// The sphere (or the input with texture coordinates) and the render.
fn write_outputs(
    cli: &Cli,
    input: &Input,
    opts: &Options,
    mesh: &Mesh,
    out: &spherize::Output,
) -> Result<Written, Failure> {
    let (name, outputs) = (&input.name, &input.outputs);
    let t_write = Instant::now();
    let mut written: Vec<String> = Vec::new();
    let comment_method = json::method_name(opts.method);
    let uv_info = if cli.uv {
        let uv = uv::spherical_uv(&out.sphere, mesh.triangles());
        io::write_mesh(
            &outputs.mesh,
            mesh.positions(),
            mesh.triangles(),
            Some(&uv.corners),
            &format!(
                "spherize {}: {name} with spherical texture coordinates ({comment_method} method)",
                env!("CARGO_PKG_VERSION")
            ),
        )
        .map_err(|e| Failure::Output(e.to_string()))?;
        Some(uv)
    } else {
        io::write_mesh(
            &outputs.mesh,
            &out.sphere,
            mesh.triangles(),
            None,
            &format!(
                "spherize {}: sphere map of {name} ({comment_method} method); same vertices and faces as the input",
                env!("CARGO_PKG_VERSION")
            ),
        )
        .map_err(|e| Failure::Output(e.to_string()))?;
        None
    };
    written.push(outputs.mesh.display().to_string());
    let time_write = t_write.elapsed().as_secs_f64();

    let t_render = Instant::now();
    let render_info = match &outputs.render {
        Some(path) => {
            let info =
                render::render_png(path, mesh.positions(), &out.sphere, mesh.triangles(), 600)
                    .map_err(|e| Failure::Output(e.to_string()))?;
            written.push(path.display().to_string());
            Some(info)
        }
        None => None,
    };
    let time_render = t_render.elapsed().as_secs_f64();

    Ok(Written {
        files: written,
        uv: uv_info,
        render: render_info,
        time_write,
        time_render,
    })
}

/// The JSON report of a successful run.
fn write_report(
    cli: &Cli,
    input: &Input,
    base: Value,
    out: &spherize::Output,
    certificate: &spherize::certify::Certificate,
    written: &Written,
    path: &Path,
) -> Result<(), Failure> {
    let outputs = &input.outputs;
    let mut value = base;
    value["ok"] = json!(true);
    value["report"] = json::report_json(&out.report);
    value["certificate"] = json::certificate_json(certificate);
    value["outputs"] = json!({
        "mesh": outputs.mesh.display().to_string(),
        "mesh_content": if cli.uv { "input with texture coordinates" } else { "sphere" },
        "render": outputs.render.as_ref().map(|p| p.display().to_string()),
    });
    if let Some(uv) = &written.uv {
        value["uv"] = json!({
            "texture_coordinates": uv.corners.coords.len(),
            "seam_faces": uv.seam_faces,
            "pole_vertices": uv.pole_vertices,
            "faces_around_pole": uv.faces_around_pole,
        });
    }
    if let Some(info) = &written.render {
        value["render"] = json!({
            "width": info.width,
            "height": info.height,
            "ratio_range": info.ratio_range,
        });
    }
    value["time_read"] = json!(input.time_read);
    value["time_write"] = json!(written.time_write);
    value["time_render"] = json!(written.time_render);
    write_json(path, &value)
}

/// The lines printed after a successful run.
fn print_summary(
    input: &Input,
    opts: &Options,
    mesh: &Mesh,
    out: &spherize::Output,
    certificate: &spherize::certify::Certificate,
    written: &Written,
) {
    let name = &input.name;
    let comment_method = json::method_name(opts.method);
    let r = &out.report;
    let mut notes = String::new();
    if input.file.polygons > 0 {
        notes += &format!(", {} polygons split into triangles", input.file.polygons);
    }
    if input.file.welded > 0 {
        notes += &format!(", {} identical vertices welded", input.file.welded);
    }
    if input.demo {
        notes += ", demo";
    }
    println!(
        "input       {name}: {}, {} vertices, {} faces{notes}",
        input.file.kind,
        input.file.positions.len(),
        input.file.triangles.len()
    );
    let validity = if certificate.is_valid() {
        "valid one-to-one map (every face positively oriented, covers the sphere once)".to_string()
    } else {
        format!(
            "NOT VALID: {} flipped, {} degenerate faces, covering degree {}",
            certificate.flipped.len(),
            certificate.degenerate.len(),
            certificate.degree
        )
    };
    let (energy, path) = if opts.method == Method::Curvature {
        (
            format!(
                ", {} energy (area weight {})",
                opts.energy.name(),
                r.area_weight
            ),
            format!(
                "; path {}, {} collapses + {} fallback, {} splits",
                json::path_name(r.path),
                r.collapses,
                r.fallback_collapses,
                r.splits
            ),
        )
    } else {
        (String::new(), String::new())
    };
    println!("map         {comment_method} method{energy}: {validity}{path}");
    println!(
        "distortion  D_A {:.6e} (sum), {:.6e} (mean per angle); D_S {:.6e}; \
         stretch efficiency {:.4}, area ratio std {:.4}, log-area std {:.4}",
        r.angle_distortion_sum,
        r.angle_distortion_mean,
        r.area_distortion,
        r.stretch_efficiency,
        r.area_ratio_std,
        r.log_area_std
    );
    let stages = [
        ("validate", r.time_validate),
        ("normalize", r.time_normalize),
        ("simplify", r.time_simplify),
        ("flatten", r.time_flatten),
        ("project", r.time_project),
        ("reinsert", r.time_reinsert),
        ("relax", r.time_relax),
        ("certify", r.time_certify),
    ];
    let stages: Vec<String> = stages
        .iter()
        .filter(|(n, t)| *t > 0.0 || *n == "validate" || *n == "certify")
        .map(|(n, t)| format!("{n} {}", secs(*t)))
        .collect();
    println!(
        "time        {}; total {} (read {}, write {}{})",
        stages.join(", "),
        secs(r.time_total),
        secs(input.time_read),
        secs(written.time_write),
        if written.render.is_some() {
            format!(", render {}", secs(written.time_render))
        } else {
            String::new()
        }
    );
    if let Some(uv) = &written.uv {
        println!(
            "uv          {} texture coordinates for {} vertices: {} faces across the seam, {} pole vertices, {} faces around a pole",
            uv.corners.coords.len(),
            mesh.vertex_count(),
            uv.seam_faces,
            uv.pole_vertices,
            uv.faces_around_pole
        );
    }
    println!("wrote       {}", written.files.join(", "));
}

fn check_outputs(o: &Outputs) -> Result<(), Failure> {
    check_extension(&o.mesh, "-o", &["obj", "ply"])?;
    if let Some(r) = &o.render {
        check_extension(r, "--render", &["png"])?;
    }
    Ok(())
}
