//! `--threads N`: the optimizer's thread count reaches the library and the JSON options, the
//! sphere written is the same, byte for byte, for any count, and counts above the C API's
//! bound (1024) or that are not numbers are usage errors that write nothing.

mod common;

use common::*;

fn report(dir: &std::path::Path, name: &str) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join(name)).unwrap()).unwrap()
}

#[test]
fn any_thread_count_writes_the_same_sphere() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // 5120 faces: more than the optimizer's chunk of 4096 terms per partial sum.
    let s = spherize::shapes::noisy_blob(4);
    assert!(s.triangles.len() > 4096);
    std::fs::write(d.join("m.off"), off(&s.positions, &s.triangles)).unwrap();
    let mut first: Option<(Vec<u8>, serde_json::Value)> = None;
    for threads in ["1", "2", "3", "0", ""] {
        let (obj, json) = (format!("s{threads}.obj"), format!("r{threads}.json"));
        let mut args = vec!["m.off", "-o", &obj, "--report", &json, "--quiet"];
        if !threads.is_empty() {
            args.extend_from_slice(&["--threads", threads]);
        }
        let what = format!("spherize {}", args.join(" "));
        let o = run(d, &args);
        assert_code(&o, 0, &what);
        let r = report(d, &json);
        assert_eq!(r["ok"], true, "{what}");
        let expected: u64 = if threads.is_empty() {
            0
        } else {
            threads.parse().unwrap()
        };
        assert_eq!(r["options"]["threads"], expected, "{what}");
        let rep = &r["report"];
        assert!(
            rep["optimize_iterations"].as_u64().unwrap() >= 1,
            "{what}: {rep}"
        );
        let bytes = std::fs::read(d.join(&obj)).unwrap();
        match &first {
            None => first = Some((bytes, rep.clone())),
            Some((bytes1, rep1)) => {
                assert!(bytes == *bytes1, "{what}: {obj} differs from s1.obj");
                for key in [
                    "relax_moves",
                    "splits",
                    "optimize_levels",
                    "optimize_iterations",
                    "stretch_efficiency",
                    "angle_distortion_sum",
                    "area_distortion",
                    "log_area_std",
                    "area_ratio_std",
                    "angle_distortion_mean",
                ] {
                    assert!(rep[key].is_number(), "{what}: {key} is missing");
                    assert_eq!(rep[key], rep1[key], "{what}: {key}");
                }
            }
        }
    }
}

#[test]
fn refused_thread_counts_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (p, t) = small_mesh();
    std::fs::write(d.join("m.off"), off(&p, &t)).unwrap();
    for (value, expected) in [
        (
            "5000",
            "invalid option: threads is 5000 but must be at most 1024 (0: one per core)",
        ),
        ("1025", "threads is 1025 but must be at most 1024"),
        ("4294967295", "threads is 4294967295"),
        ("4294967296", "--threads"),
        ("-1", "--threads"),
        ("many", "--threads"),
    ] {
        let args = [
            "m.off",
            "-o",
            "s.obj",
            "--report",
            "r.json",
            "--threads",
            value,
        ];
        let o = run(d, &args);
        assert_code(&o, 2, value);
        assert!(stderr(&o).contains(expected), "{value}: {}", stderr(&o));
        assert!(stdout(&o).is_empty(), "{value}: {}", stdout(&o));
        assert!(
            !d.join("s.obj").exists() && !d.join("r.json").exists(),
            "{value}"
        );
    }
    // more threads than cores are fine
    let o = run(d, &["m.off", "-o", "s.obj", "--threads", "16", "--quiet"]);
    assert_code(&o, 0, "--threads 16");
}
