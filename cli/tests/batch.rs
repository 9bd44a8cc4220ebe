//! `spherize batch`: one row per input, failures isolated, resume, exit codes.

mod common;

use std::fs;
use std::path::Path;

use serde_json::Value;

fn summary(dir: &Path) -> Value {
    let text = fs::read_to_string(dir.join("summary.json")).expect("summary.json is written");
    serde_json::from_str(&text).expect("summary.json is JSON")
}

fn rows(s: &Value) -> Vec<Value> {
    s["files"].as_array().expect("files").clone()
}

fn by_name<'a>(rows: &'a [Value], name: &str) -> &'a Value {
    rows.iter()
        .find(|r| r["file"].as_str().unwrap().ends_with(name))
        .unwrap_or_else(|| panic!("no row for {name}"))
}

/// Small generated inputs: two valid meshes in two formats, a file that
/// cannot be parsed, an open mesh, a file of unknown type, a missing file.
#[test]
fn failures_are_rows_and_the_batch_goes_on() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let inputs = dir.join("in");
    fs::create_dir_all(inputs.join("sub")).unwrap();
    let (p, t) = common::small_mesh();
    fs::write(inputs.join("a.off"), common::off(&p, &t)).unwrap();
    fs::write(inputs.join("sub/b.ply"), common::ply_ascii(&p, &t)).unwrap();
    fs::write(inputs.join("garbage.obj"), "v 0 0 0\nf 1 2 zebra\n").unwrap();
    fs::write(inputs.join("open.off"), common::off(&p, &t[1..])).unwrap();
    fs::write(inputs.join("notes.txt"), "not a mesh, skipped in a folder").unwrap();
    let out = dir.join("out");
    let o = common::run(
        dir,
        &[
            "batch",
            "in",
            "in/notes.txt",
            "missing.obj",
            "-o",
            "out",
            "-j",
            "2",
        ],
    );
    common::assert_code(&o, 0, "a batch with failures exits 0 by default");
    let s = summary(&out);
    let rows = rows(&s);
    // in/ gives a.off, garbage.obj, open.off, sub/b.ply (notes.txt is not a mesh
    // type: skipped in the folder, a row when named).
    assert_eq!(rows.len(), 6, "{rows:#?}");
    for (name, status, needle) in [
        ("a.off", "ok", ""),
        ("b.ply", "ok", ""),
        ("garbage.obj", "unreadable", "garbage.obj:2: face corner"),
        ("open.off", "invalid", "SPHERIZE_OPEN_BOUNDARY"),
        ("notes.txt", "unreadable", "unknown mesh format"),
        ("missing.obj", "unreadable", "cannot read: No such file"),
    ] {
        let r = by_name(&rows, name);
        assert_eq!(r["status"], status, "{name}: {r:#}");
        assert!(
            r["message"].as_str().unwrap().contains(needle),
            "{name}: message {:?} lacks {needle:?}",
            r["message"]
        );
    }
    let a = by_name(&rows, "a.off");
    assert_eq!(a["vertices"], p.len());
    assert_eq!(a["faces"], t.len());
    assert!(a["time"].as_f64().unwrap() > 0.0);
    assert!(a["angle_distortion_mean"].as_f64().unwrap().is_finite());
    assert!(out.join("a.sphere.obj").is_file());
    assert!(out.join("b.sphere.ply").is_file());
    assert!(out.join("a.report.json").is_file());
    assert!(
        !out.join("open.sphere.obj").exists(),
        "nothing written for a failure"
    );
    // No temporary file is left behind.
    for e in fs::read_dir(&out).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().to_string();
        assert!(!name.contains(".tmp."), "left over: {name}");
    }
    assert_eq!(s["counts"]["ok"], 2);
    assert_eq!(s["counts"]["unreadable"], 3);
    assert_eq!(s["counts"]["invalid"], 1);
    // The CSV: a header and one line per row.
    let csv = fs::read_to_string(out.join("summary.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 7);
    assert!(lines[0].starts_with("file,status,message,vertices,faces,time,"));

    // --fail-on-error: the same batch exits 8.
    let o = common::run(dir, &["batch", "in", "-o", "out", "--fail-on-error"]);
    common::assert_code(&o, 8, "--fail-on-error with failed inputs");
    // Only the valid inputs: exit 0 even with --fail-on-error.
    let o = common::run(
        dir,
        &[
            "batch",
            "in/a.off",
            "in/sub",
            "-o",
            "out",
            "--fail-on-error",
        ],
    );
    common::assert_code(&o, 0, "--fail-on-error, nothing failed");
}

#[test]
fn resume_skips_complete_outputs_and_redoes_broken_ones() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let (p, t) = common::small_mesh();
    for name in ["a", "b", "c"] {
        fs::write(dir.join(format!("{name}.off")), common::off(&p, &t)).unwrap();
    }
    let o = common::run(dir, &["batch", "a.off", "b.off", "c.off", "-o", "out"]);
    common::assert_code(&o, 0, "first run");
    let first = rows(&summary(&dir.join("out")));
    assert!(
        first
            .iter()
            .all(|r| r["status"] == "ok" && r["resumed"] == false)
    );
    let sphere_a = fs::read(dir.join("out/a.sphere.obj")).unwrap();

    // b's sphere truncated, c's report removed: both are mapped again; a is kept.
    let b = dir.join("out/b.sphere.obj");
    let text = fs::read_to_string(&b).unwrap();
    fs::write(&b, &text[..text.len() / 2]).unwrap();
    fs::remove_file(dir.join("out/c.report.json")).unwrap();
    let o = common::run(dir, &["batch", "a.off", "b.off", "c.off", "-o", "out"]);
    common::assert_code(&o, 0, "second run");
    let second = rows(&summary(&dir.join("out")));
    assert_eq!(by_name(&second, "a.off")["resumed"], true);
    assert_eq!(
        by_name(&second, "a.off")["time"],
        by_name(&first, "a.off")["time"],
        "a resumed row keeps the time of its first run"
    );
    assert_eq!(by_name(&second, "b.off")["resumed"], false);
    assert_eq!(by_name(&second, "c.off")["resumed"], false);
    assert!(second.iter().all(|r| r["status"] == "ok"));
    assert_eq!(fs::read(dir.join("out/a.sphere.obj")).unwrap(), sphere_a);
    assert_eq!(
        fs::read_to_string(&b).unwrap(),
        text,
        "b's sphere rewritten whole"
    );

    // A sphere whose vertices were moved so that a face flips is not trusted.
    let s = fs::read_to_string(dir.join("out/a.sphere.obj")).unwrap();
    let mut lines: Vec<String> = s.lines().map(str::to_string).collect();
    let v = lines.iter().position(|l| l.starts_with("v ")).unwrap();
    let w = lines[v + 1..]
        .iter()
        .position(|l| l.starts_with("v "))
        .unwrap()
        + v
        + 1;
    lines.swap(v, w);
    fs::write(dir.join("out/a.sphere.obj"), lines.join("\n") + "\n").unwrap();
    // Other options: nothing resumed either (b, c); a because of its sphere.
    let o = common::run(
        dir,
        &[
            "batch",
            "a.off",
            "b.off",
            "c.off",
            "-o",
            "out",
            "--energy",
            "conformal",
        ],
    );
    common::assert_code(&o, 0, "third run");
    let third = rows(&summary(&dir.join("out")));
    assert!(
        third
            .iter()
            .all(|r| r["status"] == "ok" && r["resumed"] == false),
        "{third:#?}"
    );
    // The same options again: everything resumed.
    let o = common::run(
        dir,
        &[
            "batch",
            "a.off",
            "b.off",
            "c.off",
            "-o",
            "out",
            "--energy",
            "conformal",
        ],
    );
    common::assert_code(&o, 0, "fourth run");
    let fourth = rows(&summary(&dir.join("out")));
    assert!(fourth.iter().all(|r| r["resumed"] == true), "{fourth:#?}");
    // An input whose contents changed (same faces, moved vertices) is mapped again.
    let (p2, t2) = common::small_mesh();
    let moved: Vec<_> = p2.iter().map(|v| *v * 2.0 + glam::DVec3::X).collect();
    fs::write(dir.join("b.off"), common::off(&moved, &t2)).unwrap();
    let o = common::run(
        dir,
        &[
            "batch",
            "a.off",
            "b.off",
            "c.off",
            "-o",
            "out",
            "--energy",
            "conformal",
        ],
    );
    common::assert_code(&o, 0, "changed input");
    let fifth = rows(&summary(&dir.join("out")));
    assert_eq!(by_name(&fifth, "a.off")["resumed"], true);
    assert_eq!(by_name(&fifth, "b.off")["resumed"], false, "b.off changed");
    // --force maps again.
    let o = common::run(
        dir,
        &[
            "batch",
            "a.off",
            "-o",
            "out",
            "--energy",
            "conformal",
            "--force",
        ],
    );
    common::assert_code(&o, 0, "--force");
    assert_eq!(rows(&summary(&dir.join("out")))[0]["resumed"], false);
}

#[test]
fn same_stem_twice_is_a_row_not_an_overwrite() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let (p, t) = common::small_mesh();
    fs::write(dir.join("m.off"), common::off(&p, &t)).unwrap();
    fs::write(dir.join("m.stl"), common::stl_ascii(&p, &t)).unwrap();
    let o = common::run(dir, &["batch", "m.off", "m.stl", "-o", "out"]);
    common::assert_code(&o, 0, "clash");
    let r = rows(&summary(&dir.join("out")));
    assert_eq!(by_name(&r, "m.off")["status"], "ok");
    let second = by_name(&r, "m.stl");
    assert_eq!(second["status"], "failed");
    assert!(second["message"].as_str().unwrap().contains("m.off"));
}

#[test]
fn usage_errors() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    fs::create_dir_all(dir.join("empty")).unwrap();
    let o = common::run(dir, &["batch", "empty", "-o", "out"]);
    common::assert_code(&o, 2, "a folder without meshes");
    assert!(common::stderr(&o).contains("no mesh file"));
    let o = common::run(dir, &["batch", "empty"]);
    common::assert_code(&o, 2, "no -o");
    let o = common::run(dir, &["batch", "x.obj", "-o", "out", "-j", "0"]);
    common::assert_code(&o, 2, "-j 0");
}

/// Every shared mesh, valid and invalid: one row each, every valid one
/// mapped, every invalid one refused with its reason; a second run resumes all.
#[test]
fn shared_meshes_batch() {
    let Some(meshes) = common::shared_meshes() else {
        return;
    };
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let m = meshes.display().to_string();
    let o = common::run(tmp.path(), &["batch", &m, "-o", "out", "-j", "2"]);
    common::assert_code(&o, 0, "shared meshes batch");
    let rows = rows(&summary(&out));
    let count = |sub: &str| {
        fs::read_dir(meshes.join(sub))
            .unwrap()
            .filter(|e| spherize_cli::io::Format::from_path(&e.as_ref().unwrap().path()).is_some())
            .count()
    };
    let (valid, invalid) = (count("valid"), count("invalid"));
    assert_eq!(rows.len(), valid + invalid);
    // The reason each invalid mesh must be refused for (shared/meshes/README.md).
    let reasons = [
        ("cow-pinched-vertex.obj", "SPHERIZE_NON_MANIFOLD_VERTEX"),
        ("rocker-arm-genus1.obj", "SPHERIZE_GENUS_NOT_ZERO"),
        ("stanford-bunny-holes.obj", "SPHERIZE_OPEN_BOUNDARY"),
        ("suzanne-open-nonmanifold.obj", "SPHERIZE_NON_MANIFOLD_EDGE"),
        ("teapot-open-4-parts.obj", "SPHERIZE_OPEN_BOUNDARY"),
    ];
    for r in &rows {
        let file = r["file"].as_str().unwrap();
        if file.contains("/valid/") {
            assert_eq!(r["status"], "ok", "{r:#}");
            assert!(tmp.path().join(r["output"].as_str().unwrap()).is_file());
        } else {
            assert_eq!(r["status"], "invalid", "{r:#}");
            if let Some((_, status)) = reasons.iter().find(|(n, _)| file.ends_with(n)) {
                assert!(
                    r["message"].as_str().unwrap().contains(status),
                    "{file}: {}",
                    r["message"]
                );
            }
        }
    }
    let o = common::run(tmp.path(), &["batch", &m, "-o", "out", "-j", "2"]);
    common::assert_code(&o, 0, "resumed batch");
    let again = self::rows(&summary(&out));
    for r in &again {
        if r["status"] == "ok" {
            assert_eq!(r["resumed"], true, "{r:#}");
        }
    }
}
