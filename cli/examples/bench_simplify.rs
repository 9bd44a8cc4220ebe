//! Benchmark of step 2 (quadric simplification bounded by Hausdorff `err`).
//!
//! ```text
//! cargo run --release -p spherize-cli --example bench_simplify -- [MESH.obj|MESH.off|shape:NAME:LEVEL]... [--subdivide K] [--err E]...
//! ```
//! With no mesh argument it runs every mesh of `../shared/meshes/valid`
//! (beside the repository, or beside the worktree's parent).
//! For each mesh and each `err` (default 0.01, 0.02, 0.05) it validates the
//! mesh, applies the PCA normalization of step 1 and times `simplify` alone,
//! then prints the vertex counts, the wall and CPU time of the call (CPU:
//! this thread's run time, `/proc/thread-self/schedstat`; the machine is
//! shared) and the achieved distances as a fraction of the bounding-box
//! diagonal (as the pipeline reports them); the counters go to stderr.
//! `--subdivide K` refines each mesh K times 1-to-4 (midpoints) first, to
//! make large inputs (nefertiti twice: 799,506 vertices).
//! `--threads N` runs the setup and the final measurement on N threads
//! (default 0: one per core; they run on the pool, so the CPU column counts
//! the collapses alone).
//! `--check` also measures both distances independently of the library: the
//! largest exact distance (a BVH over the other mesh) from the points of a
//! barycentric grid on every face, level 6 on the input, level 12 on the
//! simplified mesh (slow on large meshes).

use std::time::Instant;

use glam::DVec3;
use spherize::mesh::{Mesh, ValidateOptions};
use spherize::normalize::pca_normalize;
use spherize::optimize::Threads;
use spherize::progress::Progress;
use spherize::shapes;
use spherize::simplify::{SimplifyOptions, simplify_with_stats};
use spherize_cli::io::{ReadOptions, read_mesh};

/// CPU time of this thread so far (Linux `/proc/thread-self/schedstat`), in
/// seconds; the machine is shared, so wall time alone overstates the cost.
fn cpu_seconds() -> f64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse::<f64>().ok())
        .map_or(f64::NAN, |ns| ns * 1e-9)
}

fn load(arg: &str) -> (String, Vec<DVec3>, Vec<[u32; 3]>) {
    if let Some(rest) = arg.strip_prefix("shape:") {
        let mut it = rest.split(':');
        let name = it.next().unwrap_or("");
        let level: u32 = it.next().and_then(|s| s.parse().ok()).unwrap_or(4);
        let s = match name {
            "icosphere" => {
                let (p, t) = shapes::icosphere(level);
                (p, t)
            }
            "starfish" => {
                let s = shapes::twisted_starfish(level);
                (s.positions, s.triangles)
            }
            "dumbbell" => {
                let s = shapes::bent_dumbbell(level);
                (s.positions, s.triangles)
            }
            "blob" => {
                let s = shapes::noisy_blob(level);
                (s.positions, s.triangles)
            }
            "ellipsoid" => {
                let s = shapes::irregular_ellipsoid(level);
                (s.positions, s.triangles)
            }
            _ => panic!("unknown shape {name}"),
        };
        return (arg.to_string(), s.0, s.1);
    }
    let m = read_mesh(std::path::Path::new(arg), &ReadOptions::default())
        .unwrap_or_else(|e| panic!("{e}"));
    let (p, t) = (m.positions, m.triangles);
    let name = std::path::Path::new(arg)
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    (name, p, t)
}

fn main() {
    let mut files = Vec::new();
    let mut errs = Vec::new();
    let mut subdiv = 0;
    let mut check = false;
    let mut threads = 0;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--subdivide" => subdiv = args.next().and_then(|s| s.parse().ok()).unwrap_or(1),
            "--err" => errs.push(args.next().and_then(|s| s.parse().ok()).unwrap_or(0.05)),
            "--check" => check = true,
            "--threads" => {
                threads = args
                    .next()
                    .and_then(|s| s.parse().ok())
                    .expect("--threads N")
            }
            _ => files.push(a),
        }
    }
    if errs.is_empty() {
        errs = vec![0.01, 0.02, 0.05];
    }
    let pool = Threads::new(threads).expect("threads");
    if files.is_empty() {
        // `../shared` beside the repository (a worktree sits one level deeper).
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let dir = ["../shared/meshes/valid", "../../shared/meshes/valid"]
            .iter()
            .map(|d| root.join(d))
            .find(|d| d.is_dir());
        let Some(rd) = dir.and_then(|d| std::fs::read_dir(d).ok()) else {
            eprintln!("no mesh given and ../shared/meshes/valid is absent: nothing to do");
            return;
        };
        let mut v: Vec<String> = rd
            .filter_map(|e| e.ok())
            .map(|e| e.path().to_string_lossy().into_owned())
            .collect();
        v.sort();
        files = v;
    }
    println!(
        "{:<22} {:>9} {:>6} {:>8} {:>9} {:>9} {:>9} {:>9} {:>9}{}",
        "mesh",
        "vertices",
        "err",
        "coarse",
        "wall_s",
        "cpu_s",
        "in->simp",
        "simp->in",
        "collapses",
        if check {
            "  check_in->simp check_simp->in"
        } else {
            ""
        }
    );
    for f in &files {
        let (name, mut p, mut t) = load(f);
        for _ in 0..subdiv {
            t = shapes::subdivide(&mut p, &t);
        }
        let mesh = match Mesh::new(p, t, &ValidateOptions::default()) {
            Ok(m) => m,
            Err(e) => {
                println!("{name}: invalid: {e}");
                continue;
            }
        };
        let tris = mesh.outward_triangles();
        let mut norm = mesh.positions().to_vec();
        let pose = pca_normalize(&mut norm, None);
        let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
        for q in mesh.positions() {
            lo = lo.min(*q);
            hi = hi.max(*q);
        }
        let diag = (hi - lo).length() * pose.scale;
        for &err in &errs {
            let t0 = Instant::now();
            let c0 = cpu_seconds();
            let (s, stats) = simplify_with_stats(
                &norm,
                &tris,
                &SimplifyOptions {
                    max_distance: err * diag,
                },
                &pool,
                &mut Progress::none(),
            )
            .expect("simplify");
            let dt = t0.elapsed().as_secs_f64();
            let cpu = cpu_seconds() - c0;
            let mut line = format!(
                "{:<22} {:>9} {:>6} {:>8} {:>9.4} {:>9.4} {:>9.5} {:>9.5} {:>9}",
                name,
                mesh.vertex_count(),
                err,
                s.pm.alive_vertices(),
                dt,
                cpu,
                s.distance_input_to_simplified / diag,
                s.distance_simplified_to_input / diag,
                stats.collapses
            );
            if check {
                let sub = s.pm.extract();
                let cpos: Vec<DVec3> = sub
                    .vertices
                    .iter()
                    .map(|&v| s.positions[v as usize])
                    .collect();
                let d1 = check::one_sided(&norm, &tris, &cpos, &sub.tris, 6);
                let d2 = check::one_sided(&cpos, &sub.tris, &norm, &tris, 12);
                line += &format!("  {:>14.5} {:>14.5}", d1 / diag, d2 / diag);
            }
            println!("{line}");
            eprintln!("    {stats:?}");
        }
    }
}

/// Independent dense-sampling measurement: a BVH over the target triangles.
mod check {
    use glam::DVec3;

    struct Node {
        lo: DVec3,
        hi: DVec3,
        /// Leaf: first and count of `order`; inner: left child and 0.
        first: u32,
        count: u32,
        right: u32,
    }

    pub struct Bvh<'a> {
        p: &'a [DVec3],
        t: &'a [[u32; 3]],
        order: Vec<u32>,
        nodes: Vec<Node>,
    }

    impl<'a> Bvh<'a> {
        pub fn new(p: &'a [DVec3], t: &'a [[u32; 3]]) -> Self {
            let mut b = Bvh {
                p,
                t,
                order: (0..t.len() as u32).collect(),
                nodes: Vec::new(),
            };
            let cent: Vec<DVec3> = t
                .iter()
                .map(|f| (p[f[0] as usize] + p[f[1] as usize] + p[f[2] as usize]) / 3.0)
                .collect();
            b.build(0, t.len(), &cent);
            b
        }
        fn build(&mut self, first: usize, end: usize, cent: &[DVec3]) -> u32 {
            let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
            for &f in &self.order[first..end] {
                for &v in &self.t[f as usize] {
                    lo = lo.min(self.p[v as usize]);
                    hi = hi.max(self.p[v as usize]);
                }
            }
            let id = self.nodes.len() as u32;
            self.nodes.push(Node {
                lo,
                hi,
                first: first as u32,
                count: (end - first) as u32,
                right: 0,
            });
            if end - first <= 4 {
                return id;
            }
            let e = hi - lo;
            let axis = if e.x >= e.y && e.x >= e.z {
                0
            } else if e.y >= e.z {
                1
            } else {
                2
            };
            let mid = (first + end) / 2;
            self.order[first..end].select_nth_unstable_by(mid - first, |&a, &b| {
                cent[a as usize][axis].total_cmp(&cent[b as usize][axis])
            });
            let l = self.build(first, mid, cent);
            let r = self.build(mid, end, cent);
            let n = &mut self.nodes[id as usize];
            n.first = l;
            n.count = 0;
            n.right = r;
            id
        }
        pub fn dist2(&self, x: DVec3) -> f64 {
            let mut best = f64::INFINITY;
            let mut stack = vec![0u32];
            while let Some(i) = stack.pop() {
                let n = &self.nodes[i as usize];
                let d = (x.max(n.lo).min(n.hi) - x).length_squared();
                if d >= best {
                    continue;
                }
                if n.count > 0 {
                    for &f in &self.order[n.first as usize..(n.first + n.count) as usize] {
                        let [a, b, c] = self.t[f as usize].map(|v| self.p[v as usize]);
                        best = best.min(super::point_tri(x, a, b, c));
                    }
                } else {
                    stack.push(n.first);
                    stack.push(n.right);
                }
            }
            best
        }
    }

    /// Max over a barycentric grid of level `level` on every source face of
    /// the exact distance to the target mesh.
    pub fn one_sided(
        sp: &[DVec3],
        st: &[[u32; 3]],
        tp: &[DVec3],
        tt: &[[u32; 3]],
        level: usize,
    ) -> f64 {
        let bvh = Bvh::new(tp, tt);
        let mut worst = 0.0f64;
        let inv = 1.0 / level as f64;
        for f in st {
            let [a, b, c] = f.map(|v| sp[v as usize]);
            for i in 0..=level {
                for j in 0..=level - i {
                    let k = level - i - j;
                    let x = (a * i as f64 + b * j as f64 + c * k as f64) * inv;
                    worst = worst.max(bvh.dist2(x));
                }
            }
        }
        worst.sqrt()
    }
}

/// Squared point-triangle distance (independent of the library's).
fn point_tri(p: DVec3, a: DVec3, b: DVec3, c: DVec3) -> f64 {
    let n = (b - a).cross(c - a);
    let nn = n.length_squared();
    if nn > 0.0 {
        // Inside the prism over the triangle: the plane distance.
        let inside = [(a, b), (b, c), (c, a)]
            .iter()
            .all(|&(u, v)| (v - u).cross(p - u).dot(n) >= 0.0);
        if inside {
            let d = (p - a).dot(n);
            return d * d / nn;
        }
    }
    let seg = |u: DVec3, v: DVec3| {
        let e = v - u;
        let l = e.length_squared();
        let t = if l > 0.0 {
            ((p - u).dot(e) / l).clamp(0.0, 1.0)
        } else {
            0.0
        };
        (p - (u + e * t)).length_squared()
    };
    seg(a, b).min(seg(b, c)).min(seg(c, a))
}
