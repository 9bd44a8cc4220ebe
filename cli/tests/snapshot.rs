//! Outputs, bit for bit: a hash of every map of the generated hard shapes
//! (default options and Alexa's baseline) and of the shared meshes (default
//! options), compared with the hashes
//! committed in `tests/data/snapshots.txt`.
//!
//! A change of structure (moving code, splitting a file, renaming) must
//! keep every output identical, and this test says so. A change that is
//! meant to change the maps (a new default, a better optimizer) rewrites
//! the file with
//!
//!     SPHERIZE_BLESS=1 cargo test --release -p spherize-cli --test snapshot
//!
//! and the commit says why the maps changed. Each hash covers the exact
//! bits of every output coordinate (FNV-1a over the IEEE bit patterns, in
//! vertex order) and the vertex count; the shared meshes are skipped with a
//! message when ../shared is absent (their lines are then left as they are).

mod common;

use std::collections::BTreeMap;
use std::path::PathBuf;

use glam::DVec3;
use spherize::{Method, Options, Progress, shapes, spherize};
use spherize_cli::io::{ReadOptions, read_mesh};

fn fnv(sphere: &[DVec3]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |x: u64| {
        for b in x.to_le_bytes() {
            h ^= b as u64;
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    };
    eat(sphere.len() as u64);
    for p in sphere {
        eat(p.x.to_bits());
        eat(p.y.to_bits());
        eat(p.z.to_bits());
    }
    h
}

fn map_hash(name: &str, positions: &[DVec3], triangles: &[[u32; 3]], opts: &Options) -> String {
    match spherize(positions, triangles, opts, &mut Progress::none()) {
        Ok(out) => format!("{:016x}", fnv(&out.sphere)),
        // A refusal is an output too (Alexa's baseline fails on the hard
        // shapes): its status and a hash of its message.
        Err(e) if opts.method != Method::Curvature => {
            let bytes: Vec<DVec3> = e.message.bytes().map(|b| DVec3::splat(b as f64)).collect();
            format!("{}:{:016x}", e.status.name(), fnv(&bytes))
        }
        Err(e) => panic!("{name}: {e}"),
    }
}

fn snapshot_file() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/snapshots.txt")
}

fn read_snapshots() -> BTreeMap<String, String> {
    let text = std::fs::read_to_string(snapshot_file()).unwrap_or_default();
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .filter_map(|l| {
            let mut it = l.split_whitespace();
            Some((it.next()?.to_string(), it.next()?.to_string()))
        })
        .collect()
}

#[test]
fn every_output_is_bit_identical_to_its_snapshot() {
    let mut now = BTreeMap::new();
    let alexa = Options {
        method: Method::Alexa,
        ..Options::default()
    };
    for s in shapes::hard_shapes() {
        let (p, t) = (&s.positions, &s.triangles);
        let default = map_hash(s.name, p, t, &Options::default());
        now.insert(format!("shape/{}", s.name), default);
        // The baseline too (it has its own adjacency and sweeps).
        now.insert(
            format!("shape-alexa/{}", s.name),
            map_hash(s.name, p, t, &alexa),
        );
    }
    let shared = common::shared_meshes();
    if let Some(dir) = &shared {
        let mut files: Vec<PathBuf> = std::fs::read_dir(dir.join("valid"))
            .expect("../shared/meshes/valid is readable")
            .filter_map(|e| e.ok().map(|e| e.path()))
            .collect();
        files.sort();
        for f in files {
            let name = f.file_name().unwrap().to_string_lossy().into_owned();
            let m = read_mesh(&f, &ReadOptions::default()).unwrap_or_else(|e| panic!("{e}"));
            now.insert(
                format!("shared/{name}"),
                map_hash(&name, &m.positions, &m.triangles, &Options::default()),
            );
        }
    }
    let mut old = read_snapshots();
    if std::env::var_os("SPHERIZE_BLESS").is_some() {
        old.extend(now);
        let mut text = String::from(
            "# Hashes of the maps (default options), checked by cli/tests/snapshot.rs.\n\
             # Rewrite with: SPHERIZE_BLESS=1 cargo test --release -p spherize-cli --test snapshot\n",
        );
        for (k, v) in &old {
            text.push_str(&format!("{k} {v}\n"));
        }
        std::fs::write(snapshot_file(), text).expect("the snapshot file is writable");
        return;
    }
    assert!(
        !old.is_empty(),
        "{} is missing or empty",
        snapshot_file().display()
    );
    let mut differ = Vec::new();
    for (k, v) in &now {
        match old.get(k) {
            Some(o) if o == v => {}
            Some(o) => differ.push(format!("{k}: {v}, snapshot {o}")),
            None => differ.push(format!("{k}: {v}, not in the snapshot file")),
        }
    }
    assert!(
        differ.is_empty(),
        "outputs differ from the committed snapshots (a change of structure must keep them; \
         a change meant to alter the maps rewrites them, see the module's documentation):\n{}",
        differ.join("\n")
    );
    if shared.is_none() {
        eprintln!("snapshot: ../shared/meshes is absent: only the generated shapes were compared");
    }
}
