//! Errors as a user meets them: one line on stderr naming the file (and the
//! line for a parse error), and a distinct exit code per kind of failure.

mod common;

use std::path::Path;

use common::*;

fn one_line(o: &std::process::Output) -> String {
    let e = stderr(o);
    assert_eq!(e.lines().count(), 1, "one line on stderr:\n{e}");
    assert!(e.starts_with("spherize: error: "), "{e}");
    e
}

fn write(dir: &Path, name: &str, text: &str) {
    std::fs::write(dir.join(name), text).unwrap();
}

#[test]
fn parse_errors_name_the_file_and_line_and_exit_3() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let cases = [
        (
            "bad.obj",
            "v 0 0 0\nv 1 0 0\nv 0 1 x\nv 0 0 1\nf 1 2 3\n",
            "bad.obj:3: vertex 3: the z coordinate \"x\" is not a number",
        ),
        (
            "range.obj",
            "v 0 0 0\nv 1 0 0\nv 0 1 0\n\nf 1 2 3\nf 1 2 9\n",
            "range.obj:6: the face uses vertex 9 but the file has 3 vertices",
        ),
        (
            "zero.obj",
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n",
            "zero.obj:4: vertex index 0 (OBJ indices start at 1)",
        ),
        (
            "bad.off",
            "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 7\n3 0 3 2\n3 1 2 3\n",
            "bad.off:8: face 1 uses vertex 7 but there are 4 vertices",
        ),
        (
            "short.off",
            "OFF\n# comment\n4 4 0\n0 0 0\n1 0 0\n",
            "short.off:5: the header announces 4 vertices but the file ends after 2",
        ),
        (
            "keyword.off",
            "XOFF\n4 4 0\n",
            "keyword.off:1: unknown OFF keyword",
        ),
        (
            "bad.ply",
            "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nelement face 0\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 x 0\n",
            "bad.ply:11: PLY element \"vertex\"",
        ),
        (
            "header.ply",
            "ply\nformat ascii 1.0\nelement vertex 2\nproperty floot x\nend_header\n",
            "header.ply:4: PLY header",
        ),
        (
            "bad.stl",
            "solid x\nfacet normal 0 0 0\nouter loop\nvertex 0 0 0\nvertex 1 0\n",
            "bad.stl:5: the vertex has no z coordinate",
        ),
        (
            "order.stl",
            "solid x\n  facet normal 0 0 0\n  vertex 0 0 0\n",
            "order.stl:3: unexpected \"vertex 0 0 0\", expected \"outer loop\"",
        ),
    ];
    for (file, text, expected) in cases {
        write(d, file, text);
        let o = run(d, &[file, "-o", "out.obj"]);
        assert_code(&o, 3, file);
        let e = one_line(&o);
        assert!(e.contains(expected), "{file}: {e}");
        assert!(!d.join("out.obj").exists(), "{file}: no output on failure");
    }
}

#[test]
fn unreadable_inputs_exit_3() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let o = run(d, &["missing.obj"]);
    assert_code(&o, 3, "missing file");
    assert!(one_line(&o).contains("missing.obj: cannot read"));
    write(d, "mesh.xyz", "whatever");
    let o = run(d, &["mesh.xyz"]);
    assert_code(&o, 3, "unknown extension");
    assert!(one_line(&o).contains("mesh.xyz: unknown mesh format"));
    std::fs::write(d.join("short.stl"), [1u8, 2, 3]).unwrap();
    let o = run(d, &["short.stl"]);
    assert_code(&o, 3, "3-byte STL");
    assert!(one_line(&o).contains("short.stl: not an STL file"));
    // a binary STL whose size disagrees with its triangle count
    let (p, t) = small_mesh();
    let mut b = stl_binary(&p, &t);
    b[..5].copy_from_slice(b"xxxxx");
    b.pop();
    std::fs::write(d.join("cut.stl"), b).unwrap();
    let o = run(d, &["cut.stl"]);
    assert_code(&o, 3, "truncated binary STL");
    assert!(one_line(&o).contains("announces 320 triangles"));
}

#[test]
fn usage_errors_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (p, t) = small_mesh();
    write(d, "m.off", &off(&p, &t));
    for (args, expected) in [
        (&["m.off", "--err", "2"][..], "err is 2"),
        (
            &["m.off", "-o", "out.txt"][..],
            "-o out.txt: the extension must be .obj or .ply",
        ),
        (&["m.off", "--render", "pic.jpg"][..], "--render pic.jpg"),
        (&["m.off", "--method", "foo"][..], "invalid value 'foo'"),
        (&["m.off", "--iterations", "lots"][..], "--iterations"),
        (
            &["m.off", "--energy", "harmonic"][..],
            "invalid value 'harmonic'",
        ),
        (
            &["m.off", "--area-weight", "1.5"][..],
            "invalid option: area_weight is 1.5 but must be in [0, 1]",
        ),
        (
            &["m.off", "--area-weight", "-0.5"][..],
            "area_weight is -0.5",
        ),
        (&["m.off", "--area-weight", "NaN"][..], "area_weight is NaN"),
        (&["m.off", "--area-weight", "inf"][..], "area_weight is inf"),
        (&["m.off", "--area-weight", "half"][..], "--area-weight"),
        (&["m.off", "--no-such-flag"][..], "--no-such-flag"),
    ] {
        let o = run(d, args);
        assert_code(&o, 2, &args.join(" "));
        assert!(stderr(&o).contains(expected), "{args:?}: {}", stderr(&o));
    }
    let o = run(d, &["--help"]);
    assert_code(&o, 0, "--help");
    assert!(
        stdout(&o).contains("Exit codes:"),
        "--help documents the exit codes"
    );
}

#[test]
fn unwritable_outputs_exit_6() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (p, t) = small_mesh();
    write(d, "m.off", &off(&p, &t));
    for args in [
        &["m.off", "-o", "no/such/dir/out.obj"][..],
        &["m.off", "-o", "out.obj", "--render", "no/such/dir/pic.png"][..],
        &["m.off", "-o", "out.obj", "--report", "no/such/dir/r.json"][..],
    ] {
        let o = run(d, args);
        assert_code(&o, 6, &args.join(" "));
        assert!(one_line(&o).contains("no/such/dir/"), "{}", stderr(&o));
    }
}

#[test]
fn generated_invalid_meshes_exit_4_naming_the_problem() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (p, t) = small_mesh();
    // a hole: one face removed
    write(d, "open.off", &off(&p, &t[1..]));
    // two disjoint copies
    let mut p2 = p.clone();
    p2.extend(p.iter().map(|q| *q + glam::DVec3::new(10.0, 0.0, 0.0)));
    let n = p.len() as u32;
    let mut t2 = t.clone();
    t2.extend(t.iter().map(|f| f.map(|v| v + n)));
    write(d, "two.off", &off(&p2, &t2));
    // a vertex used by no face
    let mut p3 = p.clone();
    p3.push(glam::DVec3::ZERO);
    write(d, "stray.off", &off(&p3, &t));
    for (file, status, detail) in [
        ("open.off", "SPHERIZE_OPEN_BOUNDARY", "3 boundary edges"),
        (
            "two.off",
            "SPHERIZE_MULTIPLE_COMPONENTS",
            "2 connected components",
        ),
        ("stray.off", "SPHERIZE_UNREFERENCED_VERTEX", "vertex 162"),
    ] {
        let o = run(d, &[file, "-o", "out.obj", "--report", "r.json"]);
        assert_code(&o, 4, file);
        let e = one_line(&o);
        assert!(
            e.contains(file) && e.contains(status) && e.contains(detail),
            "{e}"
        );
        let r: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(d.join("r.json")).unwrap()).unwrap();
        assert_eq!(r["ok"], false);
        assert_eq!(r["error"]["status"], status);
    }
    // the stray vertex is accepted on request, and lands on the sphere
    let o = run(
        d,
        &["stray.off", "-o", "out.obj", "--ignore-unreferenced", "-q"],
    );
    assert_code(&o, 0, "--ignore-unreferenced");
}

#[test]
fn shared_invalid_meshes_exit_4_naming_the_problem() {
    let Some(shared) = shared_meshes() else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    for (file, status) in [
        ("cow-pinched-vertex.obj", "SPHERIZE_NON_MANIFOLD_VERTEX"),
        ("rocker-arm-genus1.obj", "SPHERIZE_GENUS_NOT_ZERO"),
        ("stanford-bunny-holes.obj", "SPHERIZE_OPEN_BOUNDARY"),
        // see shared_meshes.rs: the fans of two folded quads make edge 71-139 non-manifold
        ("suzanne-open-nonmanifold.obj", "SPHERIZE_NON_MANIFOLD_EDGE"),
        ("teapot-open-4-parts.obj", "SPHERIZE_OPEN_BOUNDARY"),
    ] {
        let path = shared.join("invalid").join(file);
        let o = run(dir.path(), &[path.to_str().unwrap(), "-o", "out.obj"]);
        assert_code(&o, 4, file);
        let e = one_line(&o);
        assert!(e.contains(file) && e.contains(status), "{e}");
        assert!(!dir.path().join("out.obj").exists());
    }
}

#[test]
fn a_failed_map_exits_5() {
    // Radial projection of the (non-star-shaped) starfish must be refused.
    let s = spherize::shapes::twisted_starfish(2);
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "star.off", &off(&s.positions, &s.triangles));
    let o = run(
        dir.path(),
        &[
            "star.off", "--method", "radial", "-o", "out.obj", "--report", "r.json",
        ],
    );
    assert_code(&o, 5, "radial on a starfish");
    let e = one_line(&o);
    assert!(
        e.contains("star.off") && e.contains("SPHERIZE_NOT_STAR_SHAPED"),
        "{e}"
    );
    assert!(!dir.path().join("out.obj").exists());
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("r.json")).unwrap()).unwrap();
    assert_eq!(r["ok"], false);
    assert_eq!(r["error"]["status"], "SPHERIZE_NOT_STAR_SHAPED");
}
