//! The file readers under byte-level mutations: every shared mesh (and a
//! small generated one, so that the test runs without the shared meshes too)
//! written in every supported encoding (OBJ, OFF, PLY ASCII, PLY binary of
//! both endiannesses, STL ASCII, STL binary), then bits flipped, bytes
//! inserted, deleted and overwritten, the file cut, lines duplicated, deleted
//! and swapped, numbers replaced by random digits, NaN, infinities, huge and
//! negative values. Each mutated file must be refused with a one-line message
//! that names the line (or, in binary data, the byte offset), or read into a
//! mesh that validation then accepts or refuses with a status (no panic, no
//! hang); a mutated small mesh that is still valid must map, certified.
//!
//! In-process (fast) for the many mutations, and a sample through the real
//! binary for the exit codes (3 or 4, or 0 with a certified map).
//!
//! `SPHERIZE_FUZZ_CASES=N` sets the mutations per (mesh, encoding) of the
//! in-process test (default 4), `SPHERIZE_FUZZ_SEED=S` its seed,
//! `SPHERIZE_FUZZ_ONLY="valid/spot.obj as off"` keeps one source (to rerun a
//! failure: the cases are numbered per source).

mod common;

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::Mutex;
use std::sync::mpsc;
use std::time::{Duration, Instant};

use common::*;
use glam::DVec3;
use spherize::random::Rng;
use spherize_cli::io::{Format, ReadOptions, parse_mesh_bytes, read_mesh};

/// One source file: a mesh in one encoding.
struct Source {
    name: String,
    format: Format,
    binary: bool,
    bytes: Vec<u8>,
    /// Small enough to map in-process after each mutation.
    small: bool,
}

const ENCODINGS: [&str; 7] = [
    "obj",
    "off",
    "ascii.ply",
    "le.ply",
    "be.ply",
    "ascii.stl",
    "bin.stl",
];

fn encode(p: &[DVec3], t: &[[u32; 3]], encoding: &str) -> (Format, bool, Vec<u8>) {
    match encoding {
        "obj" => (Format::Obj, false, obj_with_vt(p, t).into_bytes()),
        "off" => (Format::Off, false, coff(p, t).into_bytes()),
        "ascii.ply" => (Format::Ply, false, ply_ascii(p, t)),
        "le.ply" => (Format::Ply, true, ply_binary(p, t, true, false)),
        "be.ply" => (Format::Ply, true, ply_binary(p, t, false, true)),
        "ascii.stl" => (Format::Stl, false, stl_ascii(p, t).into_bytes()),
        "bin.stl" => (Format::Stl, true, stl_binary(p, t)),
        _ => unreachable!(),
    }
}

/// The meshes to mutate: the small generated one, and every shared mesh
/// (valid and invalid) when present.
fn meshes() -> Vec<(String, Vec<DVec3>, Vec<[u32; 3]>, bool)> {
    let (p, t) = small_mesh();
    let mut out = vec![("small".to_string(), p, t, true)];
    if let Some(dir) = shared_meshes() {
        for sub in ["valid", "invalid"] {
            let mut files: Vec<_> = std::fs::read_dir(dir.join(sub))
                .unwrap()
                .map(|e| e.unwrap().path())
                .filter(|p| Format::from_path(p).is_some())
                .collect();
            files.sort();
            for f in files {
                let m = read_mesh(&f, &ReadOptions::default()).unwrap();
                let name = format!("{sub}/{}", f.file_name().unwrap().to_string_lossy());
                out.push((name, m.positions, m.triangles, false));
            }
        }
    }
    out
}

fn sources() -> Vec<Source> {
    let mut out = Vec::new();
    for (name, p, t, small) in meshes() {
        for e in ENCODINGS {
            let (format, binary, bytes) = encode(&p, &t, e);
            out.push(Source {
                name: format!("{name} as {e}"),
                format,
                binary,
                bytes,
                small,
            });
        }
    }
    out
}

const NUMBERS: [&str; 22] = [
    "nan",
    "NaN",
    "inf",
    "-inf",
    "1e308",
    "1e309",
    "-1e308",
    "1e-320",
    "-1",
    "0",
    "-0",
    "4294967295",
    "4294967296",
    "18446744073709551616",
    "1000000000000",
    "-9223372036854775808",
    "0x10",
    "1.5",
    "",
    "1e",
    "--1",
    "3 4",
];

/// A position in `b`: one time in three in the first 600 bytes (headers),
/// otherwise anywhere.
fn spot(rng: &mut Rng, len: usize) -> usize {
    if len == 0 {
        0
    } else if rng.chance(1.0 / 3.0) {
        rng.below(len.min(600))
    } else {
        rng.below(len)
    }
}

/// The byte ranges of the lines of `b` (without their newline).
fn line_spans(b: &[u8]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut start = 0;
    for (i, &c) in b.iter().enumerate() {
        if c == b'\n' {
            out.push((start, i));
            start = i + 1;
        }
    }
    if start < b.len() {
        out.push((start, b.len()));
    }
    out
}

/// Picks a line: one time in three among the first 20.
fn pick_line(rng: &mut Rng, lines: &[(usize, usize)]) -> (usize, usize) {
    let n = if rng.chance(1.0 / 3.0) {
        lines.len().min(20)
    } else {
        lines.len()
    };
    lines[rng.below(n)]
}

/// One random mutation of `b`, and what it did.
fn mutate(rng: &mut Rng, b: &[u8], binary: bool) -> (Vec<u8>, String) {
    let mut m = b.to_vec();
    let kinds = if binary { 7 } else { 11 };
    let what = match rng.below(kinds) {
        0 => {
            let i = spot(rng, m.len());
            let bit = rng.below(8);
            if i < m.len() {
                m[i] ^= 1 << bit;
            }
            format!("flip bit {bit} of byte {i}")
        }
        1 => {
            let i = spot(rng, m.len());
            let n = 1 + rng.below(8);
            let bytes: Vec<u8> = (0..n).map(|_| rng.next_u64() as u8).collect();
            m.splice(i..i, bytes.iter().copied());
            format!("insert {bytes:?} at byte {i}")
        }
        2 => {
            let i = spot(rng, m.len());
            let n = (1 + rng.below(16)).min(m.len() - i);
            m.drain(i..i + n);
            format!("delete {n} bytes at byte {i}")
        }
        3 => {
            let i = if rng.chance(0.5) {
                spot(rng, m.len())
            } else {
                rng.below(m.len())
            };
            m.truncate(i);
            format!("truncate to {i} bytes")
        }
        4 => {
            // Overwrite 1, 2, 4 or 8 bytes with an extreme value.
            let i = spot(rng, m.len());
            let values: [&[u8]; 8] = [
                &[0xFF; 8],
                &[0; 8],
                &f64::NAN.to_le_bytes(),
                &f64::INFINITY.to_be_bytes(),
                &f32::NAN.to_le_bytes(),
                &i32::MAX.to_le_bytes(),
                &u32::MAX.to_be_bytes(),
                &(-1i32).to_le_bytes(),
            ];
            let v = values[rng.below(values.len())];
            let n = [1, 2, 4, 8][rng.below(4)].min(v.len()).min(m.len() - i);
            m[i..i + n].copy_from_slice(&v[..n]);
            format!("overwrite {n} bytes at byte {i} with {:?}", &v[..n])
        }
        5 => {
            let i = spot(rng, m.len());
            let v = rng.next_u64() as u8;
            if i < m.len() {
                m[i] = v;
            }
            format!("set byte {i} to {v}")
        }
        6 => {
            // Swap two random byte ranges' contents (same length).
            let n = 1 + rng.below(12);
            if m.len() > 2 * n {
                let i = rng.below(m.len() - n);
                let j = rng.below(m.len() - n);
                let a: Vec<u8> = m[i..i + n].to_vec();
                let c: Vec<u8> = m[j..j + n].to_vec();
                m[j..j + n].copy_from_slice(&a);
                m[i..i + n].copy_from_slice(&c);
                format!("swap {n} bytes at {i} and {j}")
            } else {
                "nothing (file too short to swap)".into()
            }
        }
        k => {
            // Text only: line and number mutations.
            let lines = line_spans(&m);
            if lines.is_empty() {
                return (m, "nothing (no line)".into());
            }
            let (s, e) = pick_line(rng, &lines);
            let line_no = lines.iter().position(|&l| l == (s, e)).unwrap() + 1;
            match k {
                7 => {
                    let copy: Vec<u8> = m[s..e].iter().copied().chain([b'\n']).collect();
                    m.splice(s..s, copy);
                    format!("duplicate line {line_no}")
                }
                8 => {
                    let end = (e + 1).min(m.len());
                    m.drain(s..end);
                    format!("delete line {line_no}")
                }
                9 => {
                    let (s2, e2) = pick_line(rng, &lines);
                    let (a, c) = (m[s..e].to_vec(), m[s2..e2].to_vec());
                    if (s, e) < (s2, e2) {
                        m.splice(s2..e2, a);
                        m.splice(s..e, c);
                    } else if (s, e) > (s2, e2) {
                        m.splice(s..e, c);
                        m.splice(s2..e2, a);
                    }
                    format!("swap line {line_no} with the line at byte {s2}")
                }
                _ => {
                    // Replace one token of the line by a number (or digits).
                    let tokens: Vec<(usize, usize)> = {
                        let mut v = Vec::new();
                        let mut i = s;
                        while i < e {
                            while i < e && m[i].is_ascii_whitespace() {
                                i += 1;
                            }
                            let st = i;
                            while i < e && !m[i].is_ascii_whitespace() {
                                i += 1;
                            }
                            if st < i {
                                v.push((st, i));
                            }
                        }
                        v
                    };
                    if tokens.is_empty() {
                        return (m, format!("nothing (line {line_no} is blank)"));
                    }
                    let (ts, te) = tokens[rng.below(tokens.len())];
                    let new = if rng.chance(0.4) {
                        let n = 1 + rng.below(25);
                        (0..n)
                            .map(|_| char::from(b'0' + rng.below(10) as u8))
                            .collect()
                    } else {
                        NUMBERS[rng.below(NUMBERS.len())].to_string()
                    };
                    let old = String::from_utf8_lossy(&m[ts..te]).into_owned();
                    m.splice(ts..te, new.bytes());
                    format!("line {line_no}: replace {old:?} by {new:?}")
                }
            }
        }
    };
    (m, what)
}

/// What a mutated file gave.
#[derive(Default)]
struct Tally {
    cases: usize,
    refused: usize,
    read: usize,
    valid: usize,
    mapped: usize,
}

/// Checks one mutated file; Err names what is wrong.
fn check_case(src: &Source, bytes: Vec<u8>, tally: &mut Tally) -> Result<(), String> {
    let format = src.format;
    let result = catch_unwind(AssertUnwindSafe(|| {
        parse_mesh_bytes(format, bytes, &ReadOptions::default())
    }))
    .map_err(|_| "the reader panicked".to_string())?;
    tally.cases += 1;
    let mesh = match result {
        Err((line, message)) => {
            tally.refused += 1;
            if message.contains('\n') || message.is_empty() {
                return Err(format!("message not one line: {message:?}"));
            }
            let located = line.is_some()
                || message.starts_with("byte ")
                || message == "the file is empty"
                || message.starts_with("not an STL file");
            if !located {
                return Err(format!("message names no line or byte: {message:?}"));
            }
            if line == Some(0) {
                return Err(format!("line 0 (lines start at 1): {message:?}"));
            }
            return Ok(());
        }
        Ok(m) => m,
    };
    tally.read += 1;
    let positions = mesh.positions.clone();
    let triangles = mesh.triangles.clone();
    let validated = catch_unwind(AssertUnwindSafe(|| {
        spherize::Mesh::new(positions, triangles, &Default::default())
    }))
    .map_err(|_| "validation panicked".to_string())?;
    let Ok(valid) = validated else {
        let e = validated.unwrap_err();
        if e.message.is_empty() {
            return Err(format!("{}: no message", e.status.name()));
        }
        return Ok(());
    };
    tally.valid += 1;
    if src.small {
        let out = catch_unwind(AssertUnwindSafe(|| {
            spherize::spherize(
                &mesh.positions,
                &mesh.triangles,
                &Default::default(),
                &mut spherize::Progress::none(),
            )
        }))
        .map_err(|_| "the map panicked".to_string())?
        .map_err(|e| format!("a valid mesh did not map: {e}"))?;
        let c = spherize::certify::check(&out.sphere, &valid.outward_triangles());
        if !c.is_valid() {
            return Err(format!("the map is not certified: {c:?}"));
        }
        tally.mapped += 1;
    }
    Ok(())
}

/// Runs `cases` mutations of every source on two threads; a case that takes
/// longer than `limit` counts as a hang.
fn campaign(cases: usize, seed: u64, limit: Duration) -> Tally {
    let sources = sources();
    // SPHERIZE_FUZZ_ONLY="valid/spot.obj as off": only that source (to rerun
    // a failure; the case numbers and mutations stay the same).
    let only = std::env::var("SPHERIZE_FUZZ_ONLY").ok();
    let keep: Vec<bool> = sources
        .iter()
        .map(|s| only.as_ref().is_none_or(|o| &s.name == o))
        .collect();
    let jobs: Vec<(usize, u64)> = (0..sources.len())
        .filter(|&s| keep[s])
        .flat_map(|s| (0..cases as u64).map(move |k| (s, k)))
        .collect();
    let next = Mutex::new(0usize);
    let current: Vec<Mutex<Option<(String, Instant)>>> = (0..2).map(|_| Mutex::new(None)).collect();
    let (tx, rx) = mpsc::channel::<Result<Tally, String>>();
    let t0 = Instant::now();
    let mut total = Tally::default();
    std::thread::scope(|scope| {
        for w in 0..2 {
            let (tx, next, current, jobs, sources) = (tx.clone(), &next, &current, &jobs, &sources);
            scope.spawn(move || {
                loop {
                    let j = {
                        let mut n = next.lock().unwrap();
                        *n += 1;
                        *n - 1
                    };
                    let Some(&(s, k)) = jobs.get(j) else { break };
                    let src = &sources[s];
                    let mut rng = Rng::for_case(seed, s as u64, k);
                    let (bytes, what) = mutate(&mut rng, &src.bytes, src.binary);
                    let id = format!("{} (seed {seed}, case {k}): {what}", src.name);
                    *current[w].lock().unwrap() = Some((id.clone(), Instant::now()));
                    let mut tally = Tally::default();
                    let r = check_case(src, bytes, &mut tally).map_err(|e| format!("{id}: {e}"));
                    *current[w].lock().unwrap() = None;
                    let stop = r.is_err();
                    tx.send(r.map(|_| tally)).unwrap();
                    if stop {
                        break;
                    }
                }
            });
        }
        drop(tx);
        let mut failures = Vec::new();
        loop {
            match rx.recv_timeout(Duration::from_millis(200)) {
                Ok(Ok(t)) => {
                    total.cases += t.cases;
                    total.refused += t.refused;
                    total.read += t.read;
                    total.valid += t.valid;
                    total.mapped += t.mapped;
                }
                Ok(Err(e)) => failures.push(e),
                Err(mpsc::RecvTimeoutError::Disconnected) => break,
                Err(mpsc::RecvTimeoutError::Timeout) => {}
            }
            for c in &current {
                if let Some((id, start)) = &*c.lock().unwrap() {
                    if start.elapsed() > limit {
                        // The scope cannot end while the case runs: exit.
                        eprintln!("HANG: {id} runs for more than {limit:?}");
                        std::process::exit(1);
                    }
                }
            }
        }
        assert!(
            failures.is_empty(),
            "{} failures:\n{}",
            failures.len(),
            failures.join("\n")
        );
    });
    eprintln!(
        "{} sources x {cases} mutations (seed {seed}) in {:.1} s: {} refused with a located message, {} read ({} valid, {} of them mapped and certified)",
        keep.iter().filter(|&&k| k).count(),
        t0.elapsed().as_secs_f64(),
        total.refused,
        total.read,
        total.valid,
        total.mapped
    );
    total
}

#[test]
fn mutated_files_are_refused_with_a_location_or_read() {
    let cases = std::env::var("SPHERIZE_FUZZ_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(4);
    let seed = std::env::var("SPHERIZE_FUZZ_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(11);
    let t = campaign(cases, seed, Duration::from_secs(30));
    assert_eq!(t.cases, t.refused + t.read);
    // The mutations reach both sides (else the test would prove nothing).
    assert!(
        t.refused > 0 && t.read > 0,
        "refused {}, read {}",
        t.refused,
        t.read
    );
}

/// The small mesh, mutated many times: most mutations of a small file
/// leave it readable, so this exercises validation and the map too.
#[test]
fn mutated_small_mesh_maps_or_is_refused() {
    let (p, t) = small_mesh();
    let mut tally = Tally::default();
    for e in ENCODINGS {
        let (format, binary, bytes) = encode(&p, &t, e);
        let src = Source {
            name: format!("small as {e}"),
            format,
            binary,
            bytes,
            small: true,
        };
        for k in 0..40 {
            let mut rng = Rng::for_case(0x5EED, 0, k);
            let (m, what) = mutate(&mut rng, &src.bytes, src.binary);
            if let Err(e) = check_case(&src, m, &mut tally) {
                panic!("{} (case {k}): {what}: {e}", src.name);
            }
        }
    }
    eprintln!(
        "{} cases: {} refused, {} read, {} valid and mapped",
        tally.cases, tally.refused, tally.read, tally.mapped
    );
    assert!(tally.mapped > 0 && tally.refused > 0);
}

// ------------------------------------------------------------ huge headers

fn parse(format: Format, bytes: &[u8]) -> Result<usize, (Option<usize>, String)> {
    parse_mesh_bytes(format, bytes.to_vec(), &ReadOptions::default()).map(|m| m.positions.len())
}

/// Headers that announce 10^12 entries, and a binary STL claiming more
/// triangles than it holds: refused at once (no allocation for them; the
/// binary check below runs them under a small address-space limit).
fn huge_headers() -> Vec<(&'static str, Vec<u8>, &'static str)> {
    let (p, t) = small_mesh();
    let mut off = format!("OFF\n1000000000000 {} 0\n", t.len()).into_bytes();
    off.extend_from_slice(&coff(&p, &t).into_bytes()[30..]);
    let faces_off = b"OFF\n1 1000000000000 0\n0 0 0\n3 0 0 0\n".to_vec();
    let ply = |format: &str, vertices: &str, faces: &str| {
        let mut b = format!(
            "ply\nformat {format} 1.0\nelement vertex {vertices}\nproperty float x\nproperty float y\nproperty float z\nelement face {faces}\nproperty list uchar int vertex_indices\nend_header\n"
        )
        .into_bytes();
        b.extend_from_slice(&[b'0'; 4096]);
        b.push(b'\n');
        b
    };
    let mut stl = stl_binary(&p, &t);
    stl[80..84].copy_from_slice(&4_000_000_000u32.to_le_bytes());
    let mut stl_plain = stl.clone();
    stl_plain[..5].copy_from_slice(b"xxxxx");
    vec![
        ("vertices.off", off, "announces 1000000000000 vertices"),
        ("faces.off", faces_off, "announces 1000000000000 faces"),
        (
            "ascii.ply",
            ply("ascii", "1000000000000", "1"),
            "announces 1000000000000 \"vertex\" entries",
        ),
        (
            "le.ply",
            ply("binary_little_endian", "1000000000000", "4"),
            "announces 1000000000000 \"vertex\" entries",
        ),
        (
            "be.ply",
            ply("binary_big_endian", "8", "1000000000000"),
            "announces 1000000000000 \"face\" entries",
        ),
        ("solid.stl", stl, "announces 4000000000 triangles"),
        ("plain.stl", stl_plain, "announces 4000000000 triangles"),
    ]
}

#[test]
fn huge_headers_are_refused_at_once() {
    for (name, bytes, expected) in huge_headers() {
        let format = Format::from_path(std::path::Path::new(name)).unwrap();
        let t = Instant::now();
        let r = parse(format, &bytes);
        let took = t.elapsed();
        let (line, message) = r.expect_err(name);
        assert!(message.contains(expected), "{name}: {message}");
        assert!(
            line.is_some() || message.starts_with("byte "),
            "{name}: {message}"
        );
        assert!(took < Duration::from_millis(200), "{name}: took {took:?}");
    }
}

/// The same through the binary under `ulimit -v` (an address-space limit of
/// 512 MiB, far below what 10^12 vertices would need): exit 3, at once.
#[test]
fn huge_headers_under_a_memory_limit_exit_3() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let limited = |file: &str| {
        std::process::Command::new("sh")
            .arg("-c")
            .arg(format!(
                "ulimit -v 524288 && exec \"{}\" \"{file}\" -o out.obj --quiet",
                bin().display()
            ))
            .current_dir(d)
            .stdin(std::process::Stdio::null())
            .output()
            .unwrap()
    };
    // The limit leaves room for an ordinary run.
    let (p, t) = small_mesh();
    std::fs::write(d.join("small.off"), off(&p, &t)).unwrap();
    assert_code(&limited("small.off"), 0, "small mesh under the limit");
    for (name, bytes, expected) in huge_headers() {
        std::fs::write(d.join(name), bytes).unwrap();
        let t = Instant::now();
        let o = limited(name);
        assert_code(&o, 3, name);
        let e = stderr(&o);
        assert!(
            e.contains(expected) && e.contains(&format!("{name}:")),
            "{name}: {e}"
        );
        assert!(
            t.elapsed() < Duration::from_secs(5),
            "{name}: {:?}",
            t.elapsed()
        );
    }
}

// ------------------------------------------------------------ the binary

/// A sample of mutated files through the real command: exit 3 with
/// `FILE:LINE:` (or `FILE: byte N:`), exit 4 with the status, or exit 0 with
/// a certified map; never a panic (exit 5 "internal error"), a signal or
/// another code.
#[test]
fn mutated_files_through_the_binary_exit_0_3_or_4() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mut picked: Vec<(String, Source)> = Vec::new();
    let all = sources();
    let mut rng = Rng::new(2026);
    for (i, e) in ENCODINGS.iter().enumerate() {
        // The small mesh, 4 mutations per encoding; one shared mesh each.
        for k in 0..4 {
            let s = &all[i];
            picked.push((
                format!("small{k}.{e}"),
                Source {
                    name: s.name.clone(),
                    format: s.format,
                    binary: s.binary,
                    bytes: s.bytes.clone(),
                    small: true,
                },
            ));
        }
        let meshes = all.len() / ENCODINGS.len();
        if meshes > 1 {
            let m = 1 + rng.below(meshes - 1);
            let s = &all[m * ENCODINGS.len() + i];
            picked.push((
                format!("shared.{e}"),
                Source {
                    name: s.name.clone(),
                    format: s.format,
                    binary: s.binary,
                    bytes: s.bytes.clone(),
                    small: false,
                },
            ));
        }
    }
    let mut codes = [0usize; 5];
    for (k, (file, src)) in picked.iter().enumerate() {
        let (bytes, what) = mutate(&mut Rng::for_case(77, 0, k as u64), &src.bytes, src.binary);
        std::fs::write(d.join(file), bytes).unwrap();
        let o = run(d, &[file, "-o", "out.obj", "--report", "r.json", "--quiet"]);
        let id = format!("{} as {file}: {what}", src.name);
        let e = stderr(&o);
        match o.status.code() {
            Some(0) => {
                let r: serde_json::Value =
                    serde_json::from_slice(&std::fs::read(d.join("r.json")).unwrap()).unwrap();
                assert_eq!(r["certificate"]["valid"], true, "{id}: {r}");
            }
            Some(3) => {
                let rest = e
                    .strip_prefix(&format!("spherize: error: {file}:"))
                    .unwrap_or_else(|| panic!("{id}: {e}"));
                let located = rest.starts_with(" byte ")
                    || rest.split(':').next().unwrap().parse::<usize>().is_ok()
                    || rest.starts_with(" the file is empty")
                    || rest.starts_with(" not an STL file");
                assert!(located, "{id}: {e}");
            }
            Some(4) => assert!(e.contains("SPHERIZE_"), "{id}: {e}"),
            _ => panic!("{id}: exit {:?}\n{e}", o.status),
        }
        assert_eq!(
            e.lines().count(),
            (o.status.code() != Some(0)) as usize,
            "{id}: {e}"
        );
        codes[o.status.code().unwrap() as usize] += 1;
        let _ = std::fs::remove_file(d.join("r.json"));
    }
    eprintln!(
        "{} files: {} mapped, {} refused by the reader, {} by validation",
        picked.len(),
        codes[0],
        codes[3],
        codes[4]
    );
}

/// Inputs the fuzzer found, each refused with a located message now.
#[test]
fn regressions_found_by_the_fuzzer() {
    let (p, t) = small_mesh();
    let ascii = ply_ascii(&p, &t);
    let mut no_format = ascii.clone();
    // delete line 2 ("format ascii 1.0")
    no_format.drain(4..21);
    let mut not_utf8 = ascii.clone();
    not_utf8.splice(74..74, [66, 208, 19, 33, 203]);
    let mut data_not_utf8 = ascii.clone();
    let at = ascii.len() / 2;
    data_not_utf8[at] ^= 0x80;
    let mut le = ply_binary(&p, &t, true, false);
    let end = le.windows(11).position(|w| w == b"end_header\n").unwrap() + 10;
    le.splice(end..end, [72, 243, 213, 29, 106]);
    let mut stl = stl_binary(&p, &t);
    stl.pop();
    for (name, bytes, expected) in [
        ("no-format.ply", no_format, ":"),
        ("header.ply", not_utf8, "not UTF-8"),
        ("data.ply", data_not_utf8, "not UTF-8"),
        ("le.ply", le, "not UTF-8"),
        (
            "cut.stl",
            stl,
            "byte 80: the file starts with \"solid\" but has NUL bytes",
        ),
    ] {
        let format = Format::from_path(std::path::Path::new(name)).unwrap();
        let (line, message) = parse(format, &bytes).expect_err(name);
        assert!(
            message.contains(expected) || expected == ":",
            "{name}: {message}"
        );
        assert!(
            line.is_some_and(|l| l > 0) || message.starts_with("byte "),
            "{name}: {line:?} {message}"
        );
    }
}
