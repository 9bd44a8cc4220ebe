//! Memory exhaustion (issue 11): under an address-space limit the command
//! says "out of memory" and exits with code 7, never a signal.

mod common;

use common::*;
use glam::DVec3;

/// A latitude-longitude sphere with `rings - 1` rings of `seg` vertices.
fn uv_sphere(rings: u32, seg: u32) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    let mut p = vec![DVec3::Z, -DVec3::Z];
    for r in 1..rings {
        let th = std::f64::consts::PI * r as f64 / rings as f64;
        for s in 0..seg {
            let ph = 2.0 * std::f64::consts::PI * s as f64 / seg as f64;
            p.push(DVec3::new(
                th.sin() * ph.cos(),
                th.sin() * ph.sin(),
                th.cos(),
            ));
        }
    }
    let v = |r: u32, s: u32| 2 + (r - 1) * seg + s % seg;
    let mut t = Vec::new();
    for s in 0..seg {
        t.push([0, v(1, s), v(1, s + 1)]);
        t.push([1, v(rings - 1, s + 1), v(rings - 1, s)]);
    }
    for r in 1..rings - 1 {
        for s in 0..seg {
            t.push([v(r, s), v(r + 1, s), v(r + 1, s + 1)]);
            t.push([v(r, s), v(r + 1, s + 1), v(r, s + 1)]);
        }
    }
    (p, t)
}

#[test]
#[cfg(target_os = "linux")]
fn out_of_memory_is_exit_code_7_with_a_message() {
    let dir = tempfile::tempdir().unwrap();
    // 180 thousand faces: an 8 MB file, but a map estimated at 262 MiB.
    let (p, t) = uv_sphere(301, 300);
    std::fs::write(dir.path().join("big.off"), off(&p, &t)).unwrap();
    let limited = |kib: u32, file: &str| {
        std::process::Command::new("sh")
            .arg("-c")
            .arg(format!("ulimit -v {kib} && exec \"$0\" \"$@\""))
            .arg(bin())
            .args([file, "-q", "-o", "out.obj"])
            .current_dir(dir.path())
            .stdin(std::process::Stdio::null())
            .output()
            .unwrap()
    };
    let o = limited(160 << 10, "big.off");
    assert_code(&o, 7, "big mesh under a 160 MiB address-space limit");
    let e = stderr(&o);
    assert!(
        e.contains("big.off: SPHERIZE_OUT_OF_MEMORY: out of memory: mapping a mesh of 90002 vertices and 180000 faces needs about"),
        "{e}"
    );
    assert!(!dir.path().join("out.obj").exists(), "nothing written");
    // The same limit is plenty for a small mesh.
    let (p, t) = uv_sphere(12, 16);
    std::fs::write(dir.path().join("small.off"), off(&p, &t)).unwrap();
    let o = limited(160 << 10, "small.off");
    assert_code(&o, 0, "small mesh under the same limit");
}
