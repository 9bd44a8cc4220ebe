//! `spherize batch INPUTS... -o OUTDIR [-j N]`: maps every mesh of a
//! collection, each in its own process (this same program, run on one file),
//! N at a time, and writes one summary.
//!
//! - INPUTS are files or folders (searched recursively for .obj, .off, .ply
//!   and .stl, in sorted order).
//! - Each mesh's sphere goes to OUTDIR/<stem>.sphere.obj (.ply for PLY input)
//!   and its report to OUTDIR/<stem>.report.json, both written under
//!   temporary names and renamed when complete.
//! - Failures are isolated: an unreadable or invalid mesh, a map that fails,
//!   even a child process that crashes, is a row of the summary, and the
//!   batch goes on.
//! - Resume: an input whose sphere and report are already in OUTDIR, with
//!   the same options and the same input contents (a hash kept in the
//!   report), the report saying ok, and the sphere file read back and
//!   certified one-to-one on the input's faces, is not mapped again (its row
//!   says `resumed`). `--force` maps everything again.
//! - OUTDIR/summary.csv and OUTDIR/summary.json: one row per input (file,
//!   status, message, vertices, faces, time, distortion figures, output).
//!   `time` is the wall time of the process that mapped it (reading, map,
//!   certificate, writing); a resumed row keeps the time of its first run.
//! - One progress bar for the whole batch (on a terminal).
//! - Exit 0 when the batch ran, whatever failed in it; with
//!   `--fail-on-error`, exit 8 when any input failed.

use std::collections::{HashMap, VecDeque};
use std::ffi::OsString;
use std::fs;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use clap::Parser;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use serde_json::{Value, json};

use spherize::{Mesh, Options, ValidateOptions};
use spherize_cli::args::MapArgs;
use spherize_cli::io::{self, Format, ReadOptions};
use spherize_cli::json as sj;

const AFTER_HELP: &str = "\
Statuses in the summary:
  ok          mapped and certified (resumed: true when the outputs were already complete)
  unreadable  the file cannot be read or parsed (exit code 3 of the single-file command)
  invalid     not a closed, manifold, genus-0 triangle mesh (4); the message names the element
  failed      valid but not mapped (5), an output not written (6), or a name clash
  crashed     the process mapping it died (a signal) or exited unexpectedly

Exit codes: 0 the batch ran (whatever failed in it); 2 usage error or no mesh file in INPUTS;
6 OUTDIR or the summary cannot be written; 8 with --fail-on-error, when any input failed.";

/// Maps every mesh of a collection in parallel processes and writes one summary.
#[derive(Parser, Debug)]
#[command(name = "spherize batch", version, after_help = AFTER_HELP)]
struct BatchCli {
    /// Mesh files (.obj, .off, .ply, .stl) or folders (searched recursively)
    #[arg(required = true, value_name = "INPUTS")]
    inputs: Vec<PathBuf>,

    /// Folder of the spheres, the reports and summary.csv / summary.json (created if missing)
    #[arg(short, long, value_name = "OUTDIR")]
    output: PathBuf,

    /// Meshes mapped at the same time, each in its own process [default: one per core]
    #[arg(short, long, value_name = "N")]
    jobs: Option<usize>,

    /// Exit with code 8 when any input failed (by default a failed input is only a row)
    #[arg(long)]
    fail_on_error: bool,

    /// Map every input again, even those whose outputs are complete
    #[arg(long)]
    force: bool,

    /// Print each row as one line of JSON on stdout and write no summary files
    /// (used by spherize.batch in Python, which gathers the rows itself)
    #[arg(long, hide = true)]
    rows_only: bool,

    #[command(flatten)]
    map: MapArgs,

    /// Threads of each map's optimizer [default: the cores divided by the jobs, at least 1]
    #[arg(long, value_name = "N")]
    threads: Option<u32>,

    /// Print nothing but errors (no progress bar, no closing line)
    #[arg(short, long)]
    quiet: bool,
}

/// The columns of the summary, in order (CSV header, JSON keys).
pub const COLUMNS: [&str; 13] = [
    "file",
    "status",
    "message",
    "vertices",
    "faces",
    "time",
    "angle_distortion_mean",
    "area_distortion",
    "stretch_efficiency",
    "log_area_std",
    "area_ratio_std",
    "output",
    "resumed",
];

/// One input and where its results go.
#[derive(Clone, Debug)]
struct Job {
    input: PathBuf,
    sphere: PathBuf,
    report: PathBuf,
    /// Another input already has this output name.
    clash: Option<PathBuf>,
}

/// Runs `spherize batch` with `args` (the words after `batch`).
pub fn main(args: Vec<OsString>) -> ExitCode {
    let mut argv = vec![OsString::from("spherize batch")];
    argv.extend(args);
    let cli = match BatchCli::try_parse_from(argv) {
        Ok(c) => c,
        Err(e) => {
            let _ = e.print();
            return ExitCode::from(if e.use_stderr() { 2 } else { 0 });
        }
    };
    match run(&cli) {
        Ok(code) => ExitCode::from(code),
        Err((code, message)) => {
            eprintln!("spherize batch: error: {message}");
            ExitCode::from(code)
        }
    }
}

fn options(cli: &BatchCli, threads: u32) -> Result<Options, String> {
    let mut o = Options {
        threads,
        ..Options::default()
    };
    cli.map.apply(&mut o);
    o.validate()
        .map_err(|e| format!("invalid option: {}", e.message))?;
    Ok(o)
}

/// The arguments of the single-file command that reproduce these options.
fn child_args(cli: &BatchCli, threads: u32) -> Vec<String> {
    let mut a = cli.map.to_args();
    a.extend([
        "--threads".to_string(),
        threads.to_string(),
        "--quiet".to_string(),
    ]);
    a
}

/// The mesh files of INPUTS: files as given (even of unknown type: they
/// become rows), folders searched recursively for the readable extensions.
fn collect(inputs: &[PathBuf]) -> Result<Vec<PathBuf>, String> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) -> Result<(), String> {
        let mut entries: Vec<PathBuf> = fs::read_dir(dir)
            .map_err(|e| format!("{}: cannot read the folder: {e}", dir.display()))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .collect();
        entries.sort();
        for p in entries {
            if p.is_dir() {
                walk(&p, out)?;
            } else if Format::from_path(&p).is_some() {
                out.push(p);
            }
        }
        Ok(())
    }
    let mut out = Vec::new();
    for p in inputs {
        if p.is_dir() {
            walk(p, &mut out)?;
        } else {
            out.push(p.clone());
        }
    }
    Ok(out)
}

fn jobs_for(files: Vec<PathBuf>, outdir: &Path) -> Vec<Job> {
    let mut seen: HashMap<PathBuf, PathBuf> = HashMap::new();
    files
        .into_iter()
        .map(|input| {
            let stem = input.file_stem().unwrap_or_default().to_string_lossy();
            let ext = if Format::from_path(&input) == Some(Format::Ply) {
                "ply"
            } else {
                "obj"
            };
            let sphere = outdir.join(format!("{stem}.sphere.{ext}"));
            let report = outdir.join(format!("{stem}.report.json"));
            let clash = match seen.get(&report) {
                Some(first) => Some(first.clone()),
                None => {
                    seen.insert(report.clone(), input.clone());
                    None
                }
            };
            Job {
                input,
                sphere,
                report,
                clash,
            }
        })
        .collect()
}

fn row(job: &Job, status: &str, message: &str) -> Value {
    json!({
        "file": job.input.display().to_string(),
        "status": status,
        "message": message,
        "vertices": null,
        "faces": null,
        "time": null,
        "angle_distortion_mean": null,
        "area_distortion": null,
        "stretch_efficiency": null,
        "log_area_std": null,
        "area_ratio_std": null,
        "output": null,
        "resumed": false,
    })
}

/// The row of a successful report (written by the single-file command).
fn ok_row(job: &Job, report: &Value, time: f64, resumed: bool) -> Value {
    let r = &report["report"];
    let mut v = row(job, "ok", "");
    v["vertices"] = report["input"]["vertices"].clone();
    v["faces"] = report["input"]["faces"].clone();
    v["time"] = json!(time);
    for k in [
        "angle_distortion_mean",
        "area_distortion",
        "stretch_efficiency",
        "log_area_std",
        "area_ratio_std",
    ] {
        v[k] = r[k].clone();
    }
    v["output"] = json!(job.sphere.display().to_string());
    v["resumed"] = json!(resumed);
    v
}

/// Options of a report without the thread count (which does not change the map).
fn comparable_options(v: &Value) -> Value {
    let mut v = v.clone();
    if let Some(m) = v.as_object_mut() {
        m.remove("threads");
    }
    v
}

/// Whether the outputs of `job` are complete and valid: the report says ok
/// with these options, and the sphere file reads back with the input's faces
/// and is certified one-to-one. Returns the report when so.
fn completed(job: &Job, opts: &Options, weld: bool) -> Option<Value> {
    let text = fs::read_to_string(&job.report).ok()?;
    let report: Value = serde_json::from_str(&text).ok()?;
    if report["ok"] != json!(true)
        || comparable_options(&report["options"]) != comparable_options(&sj::options_json(opts))
        || report["batch_input_fnv1a64"].as_str() != fingerprint(&job.input).as_deref()
    {
        return None;
    }
    let input = io::read_mesh(&job.input, &ReadOptions { weld }).ok()?;
    let sphere = io::read_mesh(&job.sphere, &ReadOptions { weld: false }).ok()?;
    if sphere.triangles != input.triangles
        || sphere.positions.len() != input.positions.len()
        || report["input"]["vertices"] != json!(input.positions.len())
    {
        return None;
    }
    let mesh = Mesh::new(
        input.positions,
        input.triangles,
        &ValidateOptions {
            ignore_unreferenced: opts.ignore_unreferenced,
        },
    )
    .ok()?;
    spherize::certify::check(&sphere.positions, &mesh.outward_triangles())
        .is_valid()
        .then_some(report)
}

/// FNV-1a (64 bits) of a file's bytes, as 16 hex digits: resume maps an
/// input again when its contents changed since its outputs were written.
fn fingerprint(path: &Path) -> Option<String> {
    let bytes = fs::read(path).ok()?;
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    Some(format!("{h:016x}"))
}

/// A temporary name beside `path`, unique to this process.
fn temp_name(path: &Path) -> PathBuf {
    let name = path.file_name().unwrap_or_default().to_string_lossy();
    let ext = path.extension().unwrap_or_default().to_string_lossy();
    path.with_file_name(format!(".{name}.{}.tmp.{ext}", std::process::id()))
}

/// The message of a failed child: its stderr without the "spherize: error: " prefix.
fn child_message(stderr: &[u8]) -> String {
    let text = String::from_utf8_lossy(stderr);
    let lines: Vec<&str> = text
        .lines()
        .map(|l| l.strip_prefix("spherize: error: ").unwrap_or(l).trim())
        .filter(|l| !l.is_empty())
        .collect();
    lines.join("; ")
}

/// Maps one input in a child process and returns its row.
fn map_one(exe: &Path, job: &Job, args: &[String]) -> Value {
    if let Some(first) = &job.clash {
        return row(
            job,
            "failed",
            &format!(
                "its outputs {} would overwrite those of {} (same file name stem in one OUTDIR)",
                job.report.display(),
                first.display()
            ),
        );
    }
    let tmp_sphere = temp_name(&job.sphere);
    let tmp_report = temp_name(&job.report);
    // Taken before the map: a file changed during it is mapped again next time.
    let input_fingerprint = fingerprint(&job.input);
    let start = Instant::now();
    let out = Command::new(exe)
        .arg(&job.input)
        .arg("-o")
        .arg(&tmp_sphere)
        .arg("--report")
        .arg(&tmp_report)
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .output();
    let time = start.elapsed().as_secs_f64();
    let out = match out {
        Ok(o) => o,
        Err(e) => {
            return row(
                job,
                "crashed",
                &format!("cannot run {}: {e}", exe.display()),
            );
        }
    };
    let cleanup = || {
        let _ = fs::remove_file(&tmp_sphere);
        let _ = fs::remove_file(&tmp_report);
    };
    // The single-file command starts its messages with the input's path,
    // which the row's `file` already is.
    let message = child_message(&out.stderr);
    let prefix = format!("{}: ", job.input.display());
    let message = message
        .strip_prefix(&prefix)
        .map(str::to_string)
        .unwrap_or(message);
    let status = match out.status.code() {
        Some(0) => None,
        Some(3) => Some("unreadable"),
        Some(4) => Some("invalid"),
        Some(5) | Some(6) => Some("failed"),
        // The single-file command's "out of memory" (cli/README.md).
        Some(7) => Some("out of memory"),
        _ => Some("crashed"),
    };
    if let Some(s) = status {
        cleanup();
        let message = if s == "crashed" {
            use std::os::unix::process::ExitStatusExt;
            let how = match (out.status.code(), out.status.signal()) {
                (_, Some(sig)) => format!("killed by signal {sig}"),
                (Some(c), _) => format!("exit code {c}"),
                _ => "ended".to_string(),
            };
            format!("the process mapping it {how}: {message}")
        } else {
            message
        };
        return row(job, s, &message);
    }
    let report: Option<Value> = fs::read_to_string(&tmp_report)
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok());
    let Some(mut report) = report else {
        cleanup();
        return row(
            job,
            "crashed",
            "the map finished but its report cannot be read",
        );
    };
    // Final names: the sphere first, then the report (resume trusts a report
    // only with its sphere beside it).
    report["outputs"]["mesh"] = json!(job.sphere.display().to_string());
    // The time of the whole process (read, map, write), kept for a resumed row.
    report["batch_time"] = json!(time);
    report["batch_input_fnv1a64"] = json!(input_fingerprint);
    let text = serde_json::to_string_pretty(&report).expect("a JSON value serializes") + "\n";
    let moved = fs::rename(&tmp_sphere, &job.sphere)
        .and_then(|_| fs::write(&tmp_report, text))
        .and_then(|_| fs::rename(&tmp_report, &job.report));
    if let Err(e) = moved {
        cleanup();
        return row(
            job,
            "failed",
            &format!("cannot write {}: {e}", job.sphere.display()),
        );
    }
    ok_row(job, &report, time, false)
}

fn csv_field(v: &Value) -> String {
    let s = match v {
        Value::Null => String::new(),
        Value::String(s) => s.clone(),
        other => other.to_string(),
    };
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s
    }
}

fn write_summary(outdir: &Path, rows: &[Value], opts: &Options) -> Result<(), String> {
    let mut csv = COLUMNS.join(",") + "\n";
    for r in rows {
        let fields: Vec<String> = COLUMNS.iter().map(|c| csv_field(&r[*c])).collect();
        csv += &(fields.join(",") + "\n");
    }
    let mut counts = serde_json::Map::new();
    for s in [
        "ok",
        "unreadable",
        "invalid",
        "failed",
        "out of memory",
        "crashed",
    ] {
        let n = rows.iter().filter(|r| r["status"] == json!(s)).count();
        counts.insert(s.into(), json!(n));
    }
    let resumed = rows.iter().filter(|r| r["resumed"] == json!(true)).count();
    counts.insert("resumed".into(), json!(resumed));
    let summary = json!({
        "spherize_version": env!("CARGO_PKG_VERSION"),
        "options": sj::options_json(opts),
        "columns": COLUMNS,
        "counts": counts,
        "files": rows,
    });
    let write = |name: &str, text: String| {
        let path = outdir.join(name);
        let tmp = temp_name(&path);
        fs::write(&tmp, text)
            .and_then(|_| fs::rename(&tmp, &path))
            .map_err(|e| format!("{}: cannot write: {e}", path.display()))
    };
    write("summary.csv", csv)?;
    write(
        "summary.json",
        serde_json::to_string_pretty(&summary).expect("a JSON value serializes") + "\n",
    )
}

fn run(cli: &BatchCli) -> Result<u8, (u8, String)> {
    let cores = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1);
    let jobs_n = cli.jobs.unwrap_or(cores);
    if jobs_n == 0 {
        return Err((2, "-j must be at least 1".into()));
    }
    let threads = cli
        .threads
        .unwrap_or_else(|| (cores / jobs_n).max(1) as u32);
    let opts = options(cli, threads).map_err(|m| (2, m))?;
    let files = collect(&cli.inputs).map_err(|m| (2, m))?;
    if files.is_empty() {
        return Err((2, "no mesh file (.obj, .off, .ply, .stl) in INPUTS".into()));
    }
    fs::create_dir_all(&cli.output)
        .map_err(|e| (6, format!("{}: cannot create: {e}", cli.output.display())))?;
    let exe = std::env::current_exe()
        .map_err(|e| (6, format!("cannot find this program's path: {e}")))?;
    let args = child_args(cli, threads);
    let jobs = jobs_for(files, &cli.output);
    let total = jobs.len();

    let bar = if cli.quiet || cli.rows_only || !std::io::stderr().is_terminal() {
        ProgressBar::with_draw_target(Some(total as u64), ProgressDrawTarget::hidden())
    } else {
        let b = ProgressBar::new(total as u64);
        b.set_style(
            ProgressStyle::with_template(
                "{spinner} [{bar:40}] {pos}/{len} meshes {elapsed} (eta {eta}) {wide_msg}",
            )
            .expect("a valid template")
            .progress_chars("=> "),
        );
        b.enable_steady_tick(Duration::from_millis(200));
        b
    };

    let queue: Arc<Mutex<VecDeque<usize>>> = Arc::new(Mutex::new((0..total).collect()));
    let rows: Arc<Mutex<Vec<Option<Value>>>> = Arc::new(Mutex::new(vec![None; total]));
    std::thread::scope(|s| {
        for _ in 0..jobs_n.min(total) {
            let (queue, rows, jobs, bar, args, exe, opts) =
                (&queue, &rows, &jobs, &bar, &args, &exe, &opts);
            s.spawn(move || {
                loop {
                    let Some(i) = queue.lock().expect("queue").pop_front() else {
                        break;
                    };
                    let job = &jobs[i];
                    let t = Instant::now();
                    let r = match (!cli.force && job.clash.is_none())
                        .then(|| completed(job, opts, cli.map.weld))
                        .flatten()
                    {
                        Some(report) => {
                            let time = report["batch_time"]
                                .as_f64()
                                .unwrap_or_else(|| t.elapsed().as_secs_f64());
                            ok_row(job, &report, time, true)
                        }
                        None => map_one(exe, job, args),
                    };
                    if cli.rows_only {
                        println!("{}", serde_json::to_string(&r).expect("serializes"));
                    }
                    if r["status"] != json!("ok") && !cli.quiet && !cli.rows_only {
                        bar.println(format!(
                            "{}: {}: {}",
                            job.input.display(),
                            r["status"].as_str().unwrap_or(""),
                            r["message"].as_str().unwrap_or("")
                        ));
                    }
                    bar.set_message(
                        job.input
                            .file_name()
                            .unwrap_or_default()
                            .to_string_lossy()
                            .to_string(),
                    );
                    bar.inc(1);
                    rows.lock().expect("rows")[i] = Some(r);
                }
            });
        }
    });
    bar.finish_and_clear();
    let rows: Vec<Value> = Arc::try_unwrap(rows)
        .expect("workers done")
        .into_inner()
        .expect("rows")
        .into_iter()
        .map(|r| r.expect("every job has a row"))
        .collect();
    let failed = rows.iter().filter(|r| r["status"] != json!("ok")).count();
    if !cli.rows_only {
        write_summary(&cli.output, &rows, &opts).map_err(|m| (6, m))?;
        if !cli.quiet {
            let resumed = rows.iter().filter(|r| r["resumed"] == json!(true)).count();
            println!(
                "{total} meshes: {} ok ({resumed} already done), {failed} failed; summary: {}, {}",
                total - failed,
                cli.output.join("summary.csv").display(),
                cli.output.join("summary.json").display()
            );
        }
    }
    Ok(if cli.fail_on_error && failed > 0 {
        8
    } else {
        0
    })
}
