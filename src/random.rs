//! Random inputs for the campaigns (`tests/campaign.rs`, the `campaign`
//! example, `cli/tests/reader_fuzz.rs`): a small seeded generator, random
//! valid genus-0 meshes, and random corruptions with the status validation
//! must give them.
//!
//! The generator is SplitMix64: ten lines, no dependency, and its sequence
//! is fixed forever, so a seed printed by a failing case reproduces it on any
//! machine and any later version (a crate's generator may change its stream
//! between versions).

/// SplitMix64 (Steele, Lea, Flood 2014): a 64-bit seeded generator.
#[derive(Clone, Debug)]
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Rng {
        Rng(seed)
    }

    /// The generator of case `case` of stream `stream` of a campaign with
    /// seed `seed`: every (seed, stream, case) gets its own, unrelated
    /// sequence (a plain `seed ^ case` would only permute the cases of
    /// nearby seeds).
    pub fn for_case(seed: u64, stream: u64, case: u64) -> Rng {
        let a = Rng::new(seed).next_u64();
        let b = Rng::new(a ^ stream.wrapping_mul(0xD1B5_4A32_D192_ED03)).next_u64();
        Rng::new(b ^ case.wrapping_mul(0xA24B_AED4_963E_E407))
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, n); n > 0.
    pub fn below(&mut self, n: usize) -> usize {
        ((self.next_u64() as u128 * n as u128) >> 64) as usize
    }

    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in [lo, hi).
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }

    /// True with probability p.
    pub fn chance(&mut self, p: f64) -> bool {
        self.unit() < p
    }
}

use std::collections::{HashMap, HashSet};

use glam::DVec3;

use crate::error::Status;
use crate::predicates::{collinear, orient};

/// A random closed mesh, and how it was made (for the messages of a failing
/// case).
#[derive(Clone, Debug)]
pub struct RandomMesh {
    pub positions: Vec<DVec3>,
    pub triangles: Vec<[u32; 3]>,
    /// What the generator did, in order: "hull of 57 points (ellipsoid)",
    /// "12 flips", ...
    pub recipe: Vec<String>,
}

/// Random points of one of several distributions (on a sphere, in a ball,
/// on a flat or a needle-like ellipsoid, in clusters, on a cube's surface,
/// on a coarse grid, which makes many coplanar and collinear points).
pub fn random_points(rng: &mut Rng, n: usize) -> (Vec<DVec3>, &'static str) {
    let kind = rng.below(7);
    let on_sphere = |rng: &mut Rng| loop {
        let p = DVec3::new(
            rng.range(-1.0, 1.0),
            rng.range(-1.0, 1.0),
            rng.range(-1.0, 1.0),
        );
        let l = p.length();
        if l > 1e-3 && l <= 1.0 {
            break p / l;
        }
    };
    let axes = DVec3::new(
        10f64.powf(rng.range(-2.0, 1.0)),
        10f64.powf(rng.range(-2.0, 1.0)),
        10f64.powf(rng.range(-2.0, 1.0)),
    );
    let centres: Vec<DVec3> = (0..1 + rng.below(4)).map(|_| on_sphere(rng)).collect();
    let points = (0..n)
        .map(|_| match kind {
            0 => on_sphere(rng),
            1 => on_sphere(rng) * rng.unit().cbrt(),
            2 | 3 => on_sphere(rng) * axes,
            4 => {
                let c = centres[rng.below(centres.len())];
                c + on_sphere(rng) * 10f64.powf(rng.range(-4.0, -0.5))
            }
            5 => {
                let mut p = DVec3::new(
                    rng.range(-1.0, 1.0),
                    rng.range(-1.0, 1.0),
                    rng.range(-1.0, 1.0),
                );
                let axis = rng.below(3);
                p[axis] = if rng.chance(0.5) { 1.0 } else { -1.0 };
                p
            }
            _ => DVec3::new(
                rng.below(5) as f64,
                rng.below(5) as f64,
                rng.below(5) as f64,
            ),
        })
        .collect();
    let name = [
        "sphere",
        "ball",
        "ellipsoid",
        "ellipsoid",
        "clusters",
        "cube surface",
        "grid",
    ][kind];
    (points, name)
}

/// The convex hull of `points` (incremental, every decision by the exact
/// orientation predicate), wound outward, with only the hull's vertices
/// (renumbered in order of `points`). Points coplanar with a face, or that
/// would make a zero-area face, are left out. None when all points are
/// coplanar.
pub fn convex_hull(points: &[DVec3]) -> Option<(Vec<DVec3>, Vec<[u32; 3]>)> {
    let n = points.len();
    let p = |i: u32| points[i as usize];
    let i0 = 0u32;
    let i1 = (1..n as u32).find(|&i| p(i) != p(i0))?;
    let i2 = (1..n as u32).find(|&i| !collinear(p(i0), p(i1), p(i)))?;
    let i3 = (1..n as u32).find(|&i| orient(p(i), p(i0), p(i1), p(i2)) != 0)?;
    let (i1, i2) = if orient(p(i3), p(i0), p(i1), p(i2)) > 0 {
        (i1, i2)
    } else {
        (i2, i1)
    };
    let mut faces: Vec<Option<[u32; 3]>> = vec![
        Some([i0, i1, i2]),
        Some([i0, i3, i1]),
        Some([i1, i3, i2]),
        Some([i0, i2, i3]),
    ];
    let mut edge: HashMap<(u32, u32), usize> = HashMap::new();
    for (f, t) in faces.iter().enumerate() {
        let t = t.unwrap();
        for k in 0..3 {
            edge.insert((t[k], t[(k + 1) % 3]), f);
        }
    }
    for q in 0..n as u32 {
        if [i0, i1, i2, i3].contains(&q) {
            continue;
        }
        let visible: Vec<usize> = (0..faces.len())
            .filter(|&f| faces[f].is_some_and(|[a, b, c]| orient(p(q), p(a), p(b), p(c)) < 0))
            .collect();
        if visible.is_empty() {
            continue;
        }
        let is_visible: HashSet<usize> = visible.iter().copied().collect();
        let mut horizon = Vec::new();
        for &f in &visible {
            let t = faces[f].unwrap();
            for k in 0..3 {
                let (u, v) = (t[k], t[(k + 1) % 3]);
                if !is_visible.contains(&edge[&(v, u)]) {
                    horizon.push((u, v));
                }
            }
        }
        // A new face must have area: else leave the point out.
        if horizon.iter().any(|&(u, v)| collinear(p(u), p(v), p(q))) {
            continue;
        }
        for &f in &visible {
            let t = faces[f].take().unwrap();
            for k in 0..3 {
                edge.remove(&(t[k], t[(k + 1) % 3]));
            }
        }
        for (u, v) in horizon {
            let f = faces.len();
            faces.push(Some([u, v, q]));
            for (a, b) in [(u, v), (v, q), (q, u)] {
                edge.insert((a, b), f);
            }
        }
    }
    let triangles: Vec<[u32; 3]> = faces.into_iter().flatten().collect();
    compact(points, &triangles)
}

/// Keeps only the vertices that `triangles` uses, in their order.
fn compact(points: &[DVec3], triangles: &[[u32; 3]]) -> Option<(Vec<DVec3>, Vec<[u32; 3]>)> {
    let mut id = vec![u32::MAX; points.len()];
    for t in triangles {
        for &v in t {
            id[v as usize] = 0;
        }
    }
    let mut positions = Vec::new();
    for (v, i) in id.iter_mut().enumerate() {
        if *i == 0 {
            *i = positions.len() as u32;
            positions.push(points[v]);
        }
    }
    let triangles = triangles
        .iter()
        .map(|t| t.map(|v| id[v as usize]))
        .collect();
    Some((positions, triangles))
}

/// Connectivity helpers over a plain face list (rebuilt per operation: the
/// meshes of the campaign are small).
struct Topo {
    /// Directed edge -> (face, corner of its origin).
    edge: HashMap<(u32, u32), (usize, usize)>,
}

impl Topo {
    fn new(t: &[[u32; 3]]) -> Topo {
        let mut edge = HashMap::with_capacity(3 * t.len());
        for (f, tri) in t.iter().enumerate() {
            for k in 0..3 {
                edge.insert((tri[k], tri[(k + 1) % 3]), (f, k));
            }
        }
        Topo { edge }
    }
    fn has_edge(&self, a: u32, b: u32) -> bool {
        self.edge.contains_key(&(a, b)) || self.edge.contains_key(&(b, a))
    }
}

/// The neighbours of `v` in order around it (each face (v, r_m, r_m+1)).
fn ring(t: &[[u32; 3]], v: u32) -> Vec<u32> {
    let mut next = HashMap::new();
    for tri in t {
        for k in 0..3 {
            if tri[k] == v {
                next.insert(tri[(k + 1) % 3], tri[(k + 2) % 3]);
            }
        }
    }
    let Some(&start) = next.keys().min() else {
        return Vec::new();
    };
    let mut out = vec![start];
    let mut x = next[&start];
    while x != start && out.len() <= next.len() {
        out.push(x);
        x = next[&x];
    }
    out
}

fn valence(t: &[[u32; 3]], v: u32) -> usize {
    t.iter().filter(|tri| tri.contains(&v)).count()
}

/// Whether every face that uses one of `vs` has area.
fn areas_ok(p: &[DVec3], t: &[[u32; 3]], vs: &[u32]) -> bool {
    t.iter()
        .filter(|tri| tri.iter().any(|v| vs.contains(v)))
        .all(|&[a, b, c]| !collinear(p[a as usize], p[b as usize], p[c as usize]))
}

/// Flips the edge of face `f` at corner `k`; false (nothing changed) when
/// the flip would break the mesh.
fn flip(p: &[DVec3], t: &mut [[u32; 3]], f: usize, k: usize) -> bool {
    let topo = Topo::new(t);
    let (a, b, c) = (t[f][k], t[f][(k + 1) % 3], t[f][(k + 2) % 3]);
    let (g, gk) = topo.edge[&(b, a)];
    let d = t[g][(gk + 2) % 3];
    if c == d || topo.has_edge(c, d) || valence(t, a) <= 3 || valence(t, b) <= 3 {
        return false;
    }
    let (old_f, old_g) = (t[f], t[g]);
    t[f] = [c, a, d];
    t[g] = [d, b, c];
    if areas_ok(p, t, &[a, b]) {
        true
    } else {
        t[f] = old_f;
        t[g] = old_g;
        false
    }
}

/// Collapses the edge of face `f` at corner `k` (b into a, a moved to
/// `to`); false when the collapse would break the mesh.
fn collapse(p: &mut Vec<DVec3>, t: &mut Vec<[u32; 3]>, f: usize, k: usize, to: DVec3) -> bool {
    if p.len() <= 5 {
        return false;
    }
    let topo = Topo::new(t);
    let (a, b, c) = (t[f][k], t[f][(k + 1) % 3], t[f][(k + 2) % 3]);
    let (g, gk) = topo.edge[&(b, a)];
    let d = t[g][(gk + 2) % 3];
    let na: HashSet<u32> = ring(t, a).into_iter().collect();
    let nb: HashSet<u32> = ring(t, b).into_iter().collect();
    let common: HashSet<u32> = na.intersection(&nb).copied().collect();
    if common != HashSet::from([c, d]) || valence(t, c) <= 3 || valence(t, d) <= 3 {
        return false;
    }
    let mut nt: Vec<[u32; 3]> = t
        .iter()
        .enumerate()
        .filter(|&(h, _)| h != f && h != g)
        .map(|(_, tri)| tri.map(|v| if v == b { a } else { v }))
        .collect();
    let mut np = p.clone();
    np[a as usize] = to;
    if !areas_ok(&np, &nt, &[a]) {
        return false;
    }
    // Remove vertex b: the last vertex takes its number.
    let last = (np.len() - 1) as u32;
    np.swap_remove(b as usize);
    for tri in &mut nt {
        for v in tri.iter_mut() {
            if *v == last {
                *v = b;
            }
        }
    }
    *p = np;
    *t = nt;
    true
}

/// Splits vertex `v` along two of its neighbours (ring positions i and j);
/// the new vertex is at `at`.
fn split(p: &mut Vec<DVec3>, t: &mut Vec<[u32; 3]>, v: u32, i: usize, j: usize, at: DVec3) -> bool {
    let r = ring(t, v);
    let k = r.len();
    if k < 3 || i % k == j % k {
        return false;
    }
    let (i, j) = (i % k, j % k);
    let w = p.len() as u32;
    let mut arc = HashSet::new();
    let mut m = i;
    while m != j {
        arc.insert((r[m], r[(m + 1) % k]));
        m = (m + 1) % k;
    }
    let old = t.clone();
    for tri in t.iter_mut() {
        for s in 0..3 {
            if tri[s] == v && arc.contains(&(tri[(s + 1) % 3], tri[(s + 2) % 3])) {
                tri[s] = w;
            }
        }
    }
    t.push([v, r[i], w]);
    t.push([w, r[j], v]);
    p.push(at);
    if areas_ok(p, t, &[v, w]) {
        true
    } else {
        p.pop();
        *t = old;
        false
    }
}

/// Signed volume over the cube of the bounding-box diagonal.
fn relative_volume(p: &[DVec3], t: &[[u32; 3]]) -> f64 {
    let c = p.iter().copied().sum::<DVec3>() / p.len() as f64;
    let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
    for q in p {
        lo = lo.min(*q);
        hi = hi.max(*q);
    }
    let vol: f64 = t
        .iter()
        .map(|&[a, b, d]| (p[a as usize] - c).dot((p[b as usize] - c).cross(p[d as usize] - c)))
        .sum();
    vol / (hi - lo).length().powi(3)
}

/// A random valid genus-0 mesh: the convex hull of random points, then
/// random edge flips, vertex displacements (noise, slivers, large moves that
/// make the surface intersect itself), edge collapses and vertex splits
/// (some to near-coincident positions), perhaps wound inward, scaled and
/// translated. Every face has area (exactly) and the connectivity is a
/// closed, manifold genus-0 surface; the signed volume is kept well away
/// from zero, so that validation can tell the orientation.
pub fn random_valid_mesh(rng: &mut Rng) -> RandomMesh {
    loop {
        if let Some(m) = try_random_valid_mesh(rng) {
            return m;
        }
    }
}

fn try_random_valid_mesh(rng: &mut Rng) -> Option<RandomMesh> {
    let most = match rng.below(20) {
        0 => 1500,
        1..=4 => 250,
        _ => 60,
    };
    let n = 6 + rng.below(most);
    let (points, kind) = random_points(rng, n);
    let (mut p, mut t) = convex_hull(&points)?;
    let mut recipe = vec![format!(
        "hull of {n} points ({kind}): {} vertices, {} faces",
        p.len(),
        t.len()
    )];
    let scale = (p.iter().map(|q| q.length()).fold(0.0, f64::max)).max(1e-300);
    let ops = rng.below(3 * p.len() + 1);
    let mut done = [0usize; 6];
    for _ in 0..ops {
        let f = rng.below(t.len());
        let k = rng.below(3);
        match rng.below(6) {
            0 | 1 => done[0] += flip(&p, &mut t, f, k) as usize,
            2 => {
                // Noise of any size, or a sliver: next to an edge of a neighbour.
                let v = t[f][k];
                let old = p[v as usize];
                p[v as usize] = match rng.below(4) {
                    0 => {
                        old + (DVec3::new(rng.unit(), rng.unit(), rng.unit()) - 0.5) * scale * 1e-6
                    }
                    1 => old + (DVec3::new(rng.unit(), rng.unit(), rng.unit()) - 0.5) * scale * 0.1,
                    2 => old + (DVec3::new(rng.unit(), rng.unit(), rng.unit()) - 0.5) * scale * 0.8,
                    _ => {
                        let (b, c) = (p[t[f][(k + 1) % 3] as usize], p[t[f][(k + 2) % 3] as usize]);
                        let s = rng.unit();
                        b + (c - b) * s + (old - b) * 10f64.powf(rng.range(-9.0, -3.0))
                    }
                };
                if areas_ok(&p, &t, &[v]) {
                    done[1] += 1;
                } else {
                    p[v as usize] = old;
                }
            }
            3 => {
                let (a, b) = (p[t[f][k] as usize], p[t[f][(k + 1) % 3] as usize]);
                let to = [a, b, (a + b) * 0.5][rng.below(3)];
                done[2] += collapse(&mut p, &mut t, f, k, to) as usize;
            }
            _ => {
                let v = t[f][k];
                let r = ring(&t, v);
                let (i, j) = (rng.below(r.len()), rng.below(r.len()));
                let q = p[v as usize];
                let towards = p[r[i] as usize];
                let at = match rng.below(3) {
                    // near-coincident: a relative offset of 1e-12 to 1e-6
                    0 => q + (towards - q) * 10f64.powf(rng.range(-12.0, -6.0)),
                    1 => q + (towards - q) * rng.range(0.05, 0.5),
                    _ => {
                        q + (DVec3::new(rng.unit(), rng.unit(), rng.unit()) - 0.5)
                            * (towards - q).length()
                    }
                };
                if split(&mut p, &mut t, v, i, j, at) {
                    done[if at.distance(q) < 1e-5 * scale { 4 } else { 3 }] += 1;
                }
            }
        }
    }
    recipe.push(format!(
        "{} flips, {} moves, {} collapses, {} splits, {} near-coincident splits",
        done[0], done[1], done[2], done[3], done[4]
    ));
    if rng.chance(0.25) {
        for tri in &mut t {
            tri.swap(1, 2);
        }
        recipe.push("wound inward".into());
    }
    if rng.chance(0.3) {
        let e = rng.below(41) as i32 - 20;
        let s = 2f64.powi(e);
        let shift = DVec3::new(
            rng.range(-1.0, 1.0),
            rng.range(-1.0, 1.0),
            rng.range(-1.0, 1.0),
        ) * s
            * 10f64.powf(rng.range(0.0, 3.0));
        for q in &mut p {
            *q = *q * s + shift;
        }
        recipe.push(format!("scaled by 2^{e}, translated by {shift:?}"));
        // Rounding after the move may have made a face collinear.
        if !areas_ok(&p, &t, &(0..p.len() as u32).collect::<Vec<_>>()) {
            return None;
        }
    }
    // Validation refuses a (relative) volume below 1e-12 as flat; keep the
    // valid cases clear of that threshold.
    if relative_volume(&p, &t).abs() < 1e-6 {
        return None;
    }
    Some(RandomMesh {
        positions: p,
        triangles: t,
        recipe,
    })
}

/// A corruption of a valid mesh, and what validation must answer.
#[derive(Clone, Debug)]
pub struct Corruption {
    pub what: String,
    pub status: Status,
    /// A text the message must contain (the element it names).
    pub names: String,
}

/// Corrupts `m` in one of ten ways (a hole, a non-manifold edge, a pinched
/// vertex, a handle, an index out of range, a repeated face, a zero-area
/// face, a NaN or infinite coordinate, a reversed face, a second component,
/// an unreferenced vertex); None when the mesh offers no place for the kind
/// drawn (the caller draws again).
pub fn corrupt(rng: &mut Rng, m: &mut RandomMesh) -> Option<Corruption> {
    let (p, t) = (&mut m.positions, &mut m.triangles);
    let n = p.len() as u32;
    let f = rng.below(t.len());
    let c = |what: String, status: Status, names: String| {
        Some(Corruption {
            what,
            status,
            names,
        })
    };
    match rng.below(11) {
        0 => {
            if t.len() <= 4 {
                return None;
            }
            t.remove(f);
            c(
                format!("hole: face {f} removed"),
                Status::OpenBoundary,
                "boundary edges, the first is edge (".into(),
            )
        }
        1 => {
            let [a, b, _] = t[f];
            let x = p.len() as u32;
            p.push((p[a as usize] + p[b as usize]) * 0.5 + DVec3::splat(0.125));
            t.push([a, b, x]);
            t.push([b, a, x]);
            c(
                format!("non-manifold edge: a fin on edge ({a}, {b}) of face {f}"),
                Status::NonManifoldEdge,
                format!("edge ({}, {}) is shared by 4 faces", a.min(b), a.max(b)),
            )
        }
        2 => {
            // Merge two vertices whose neighbourhoods are disjoint.
            let u = t[f][0];
            let nu: HashSet<u32> = ring(t, u).into_iter().chain([u]).collect();
            let far: Vec<u32> = (0..n)
                .filter(|&v| !nu.contains(&v) && ring(t, v).iter().all(|w| !nu.contains(w)))
                .collect();
            if far.is_empty() {
                return None;
            }
            let v = far[rng.below(far.len())];
            for tri in t.iter_mut() {
                for x in tri.iter_mut() {
                    if *x == v {
                        *x = u;
                    }
                }
            }
            let last = n - 1;
            p.swap_remove(v as usize);
            for tri in t.iter_mut() {
                for x in tri.iter_mut() {
                    if *x == last {
                        *x = v;
                    }
                }
            }
            let pinched = if u == last { v } else { u };
            c(
                format!("pinched vertex: vertex {v} merged into {u}"),
                Status::NonManifoldVertex,
                format!("vertex {pinched} is pinched"),
            )
        }
        3 => {
            // A handle: two faces far apart replaced by a tube between them.
            let [a, b, cc] = t[f];
            let near: HashSet<u32> = [a, b, cc]
                .iter()
                .flat_map(|&v| ring(t, v).into_iter().chain([v]))
                .collect();
            let far: Vec<usize> = (0..t.len())
                .filter(|&g| t[g].iter().all(|v| !near.contains(v)))
                .collect();
            if far.is_empty() {
                return None;
            }
            let g = far[rng.below(far.len())];
            let [d, e, h] = t[g];
            let (hi, lo) = (f.max(g), f.min(g));
            t.remove(hi);
            t.remove(lo);
            // ring 1 (a, b, c) against ring 2 reversed (d, h, e)
            t.extend([
                [a, b, h],
                [a, h, d],
                [b, cc, e],
                [b, e, h],
                [cc, a, d],
                [cc, d, e],
            ]);
            c(
                format!("handle: faces {f} and {g} joined by a tube"),
                Status::GenusNotZero,
                "genus is 1".into(),
            )
        }
        4 => {
            let k = rng.below(3);
            let v = n + rng.below(1000) as u32;
            let v = if rng.chance(0.2) {
                u32::MAX - rng.below(2) as u32
            } else {
                v
            };
            t[f][k] = v;
            c(
                format!("index out of range: corner {k} of face {f} set to {v}"),
                Status::IndexOutOfRange,
                format!("face {f} uses vertex {v}"),
            )
        }
        5 => {
            let r = rng.below(3);
            let tri = t[f];
            let copy = [tri[r], tri[(r + 1) % 3], tri[(r + 2) % 3]];
            let at = rng.below(t.len() + 1);
            t.insert(at, copy);
            let (f0, f1) = if at <= f { (at, f + 1) } else { (f, at) };
            c(
                format!("repeated face: face {f} copied to {at}"),
                Status::DuplicateFace,
                format!("faces {f0} and {f1} both use vertices"),
            )
        }
        6 => {
            // A zero-area face: a vertex moved onto a neighbour.
            let k = rng.below(3);
            let (a, b) = (t[f][k], t[f][(k + 1) % 3]);
            p[a as usize] = p[b as usize];
            let first = (0..t.len())
                .find(|&g| {
                    let [x, y, z] = t[g].map(|v| p[v as usize]);
                    collinear(x, y, z)
                })
                .unwrap();
            c(
                format!("zero-area face: vertex {a} moved onto vertex {b}"),
                Status::DegenerateFace,
                format!("face {first} has zero area"),
            )
        }
        7 => {
            let v = rng.below(p.len());
            let axis = rng.below(3);
            let x = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY][rng.below(3)];
            p[v][axis] = x;
            c(
                format!("coordinate {axis} of vertex {v} set to {x}"),
                Status::NonFiniteCoordinate,
                format!("vertex {v} has a non-finite coordinate"),
            )
        }
        8 => {
            t[f].swap(0, 1);
            c(
                format!("face {f} reversed"),
                Status::InconsistentOrientation,
                "both traverse edge (".into(),
            )
        }
        9 => {
            let o = p
                .iter()
                .copied()
                .fold(DVec3::splat(f64::NEG_INFINITY), DVec3::max)
                + 1.0;
            p.extend([o, o + DVec3::X, o + DVec3::Y, o + DVec3::Z]);
            t.extend([
                [n, n + 2, n + 1],
                [n, n + 1, n + 3],
                [n, n + 3, n + 2],
                [n + 1, n + 2, n + 3],
            ]);
            c(
                "a second component (a tetrahedron)".into(),
                Status::MultipleComponents,
                "connected components".into(),
            )
        }
        _ => {
            let at = rng.below(p.len() + 1) as u32;
            p.insert(at as usize, DVec3::splat(0.5));
            for tri in t.iter_mut() {
                for v in tri.iter_mut() {
                    if *v >= at {
                        *v += 1;
                    }
                }
            }
            c(
                format!("vertex {at} used by no face"),
                Status::UnreferencedVertex,
                format!("vertex {at} is used by no face"),
            )
        }
    }
}

// ------------------------------------------------------------ the campaign

/// What one case of the campaign did.
#[derive(Clone, Debug)]
pub struct CaseResult {
    pub case: u64,
    /// "valid" (mapped and certified) or the status a corruption got.
    pub outcome: String,
    pub vertices: usize,
    pub seconds: f64,
    /// How the mesh was made (and corrupted).
    pub recipe: String,
}

/// The faces of `t` wound outward, told by the sign of the signed volume
/// (computed here, not by the library).
pub fn outward(p: &[DVec3], t: &[[u32; 3]]) -> Vec<[u32; 3]> {
    if relative_volume(p, t) > 0.0 {
        t.to_vec()
    } else {
        t.iter().map(|&[a, b, c]| [a, c, b]).collect()
    }
}

/// Runs case `case` of the campaign with seed `seed`: one time in two a
/// random valid mesh, which must map with every spherical face positively
/// oriented (exact predicate, faces wound outward by the generator's own
/// volume sign) and the certificate valid; otherwise the same with one
/// corruption, which validation must refuse with the exact status and a
/// message naming the element. Err describes a failure, with what is needed
/// to reproduce it.
pub fn run_case(seed: u64, case: u64) -> Result<CaseResult, String> {
    let t0 = std::time::Instant::now();
    let mut rng = Rng::for_case(seed, 0, case);
    let mut mesh = random_valid_mesh(&mut rng);
    let id = |m: &RandomMesh| {
        format!(
            "seed {seed}, case {case} ({} vertices, {} faces; {})",
            m.positions.len(),
            m.triangles.len(),
            m.recipe.join("; ")
        )
    };
    let corruption = if rng.chance(0.5) {
        loop {
            let mut m = mesh.clone();
            if let Some(c) = corrupt(&mut rng, &mut m) {
                m.recipe.push(c.what.clone());
                mesh = m;
                break Some(c);
            }
        }
    } else {
        None
    };
    let opts = crate::Options {
        energy: campaign_energy(),
        ..crate::Options::default()
    };
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        crate::spherize(
            &mesh.positions,
            &mesh.triangles,
            &opts,
            &mut crate::Progress::none(),
        )
    }))
    .map_err(|e| {
        let what = e
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| e.downcast_ref::<String>().cloned())
            .unwrap_or_default();
        format!("{}: panic: {what}", id(&mesh))
    })?;
    let outcome = match (corruption, result) {
        (None, Ok(out)) => {
            let tris = outward(&mesh.positions, &mesh.triangles);
            if out.sphere.len() != mesh.positions.len() {
                return Err(format!("{}: {} sphere points", id(&mesh), out.sphere.len()));
            }
            let s = |v: u32| out.sphere[v as usize];
            if let Some(f) = tris
                .iter()
                .position(|&[a, b, c]| crate::predicates::orient_origin(s(a), s(b), s(c)) != 1)
            {
                return Err(format!(
                    "{}: success, but spherical face {f} is not positively oriented",
                    id(&mesh)
                ));
            }
            let cert = crate::certify::check(&out.sphere, &tris);
            if !cert.is_valid() {
                return Err(format!("{}: success, but {cert:?}", id(&mesh)));
            }
            "valid".to_string()
        }
        (None, Err(e)) => return Err(format!("{}: a valid mesh was refused: {e}", id(&mesh))),
        (Some(c), Ok(_)) => {
            return Err(format!(
                "{}: mapped, but must be refused as {}",
                id(&mesh),
                c.status.name()
            ));
        }
        (Some(c), Err(e)) => {
            if e.status != c.status || !e.message.contains(&c.names) {
                return Err(format!(
                    "{}: expected {} naming {:?}, got {e}",
                    id(&mesh),
                    c.status.name(),
                    c.names
                ));
            }
            c.status.name().to_string()
        }
    };
    Ok(CaseResult {
        case,
        outcome,
        vertices: mesh.positions.len(),
        seconds: t0.elapsed().as_secs_f64(),
        recipe: mesh.recipe.join("; "),
    })
}

/// What [`run_cases`] found.
#[derive(Clone, Debug, Default)]
pub struct Summary {
    pub run: usize,
    pub failures: Vec<String>,
    /// Cases per outcome ("valid", "SPHERIZE_OPEN_BOUNDARY", ...).
    pub outcomes: std::collections::BTreeMap<String, usize>,
    /// The slowest case: (seconds, case).
    pub slowest: (f64, u64),
    /// A case still running after the time limit (its thread is abandoned).
    pub hung: Option<u64>,
}

/// The energy the cases map with: the one named by the environment
/// variable `SPHERIZE_CAMPAIGN_ENERGY` (`balanced`, `conformal` or
/// `authalic`), the default energy otherwise.
///
/// # Panics
/// On any other value, naming it.
pub fn campaign_energy() -> crate::Energy {
    use crate::Energy;
    match std::env::var("SPHERIZE_CAMPAIGN_ENERGY") {
        Err(_) => crate::Options::default().energy,
        Ok(name) => Energy::ALL
            .into_iter()
            .find(|e| e.name() == name)
            .unwrap_or_else(|| {
                panic!(
                    "SPHERIZE_CAMPAIGN_ENERGY is {name:?}: it must be balanced, conformal or authalic"
                )
            }),
    }
}

/// Runs cases `cases` of seed `seed` on `threads` threads; a case that runs
/// longer than `limit` is reported as hung and the campaign stops. Cases in
/// `skip` (known failures, reported elsewhere) are not run. With the
/// environment variable `SPHERIZE_CAMPAIGN_VERBOSE` set, prints a line per
/// case (its outcome and how its mesh was made).
pub fn run_cases(
    seed: u64,
    cases: std::ops::Range<u64>,
    threads: usize,
    limit: std::time::Duration,
    skip: &[u64],
) -> Summary {
    use std::sync::atomic::{AtomicU64, Ordering};
    use std::sync::{Arc, Mutex, mpsc};
    use std::time::Instant;

    let next = Arc::new(AtomicU64::new(cases.start));
    let running: Arc<Vec<Mutex<Option<(u64, Instant)>>>> =
        Arc::new((0..threads).map(|_| Mutex::new(None)).collect());
    let skip: Arc<Vec<u64>> = Arc::new(skip.to_vec());
    let (tx, rx) = mpsc::channel();
    let end = cases.end;
    for w in 0..threads {
        let (next, running, tx, skip) = (next.clone(), running.clone(), tx.clone(), skip.clone());
        std::thread::spawn(move || {
            loop {
                let k = next.fetch_add(1, Ordering::SeqCst);
                if k >= end {
                    break;
                }
                if skip.contains(&k) {
                    continue;
                }
                *running[w].lock().unwrap() = Some((k, Instant::now()));
                let r = run_case(seed, k);
                *running[w].lock().unwrap() = None;
                if tx.send(r).is_err() {
                    break;
                }
            }
        });
    }
    drop(tx);
    let mut s = Summary::default();
    let verbose = std::env::var_os("SPHERIZE_CAMPAIGN_VERBOSE").is_some();
    loop {
        match rx.recv_timeout(std::time::Duration::from_millis(200)) {
            Ok(Ok(r)) => {
                if verbose {
                    println!(
                        "case {}: {} in {:.3} s: {} vertices; {}",
                        r.case, r.outcome, r.seconds, r.vertices, r.recipe
                    );
                }
                s.run += 1;
                *s.outcomes.entry(r.outcome).or_default() += 1;
                if r.seconds > s.slowest.0 {
                    s.slowest = (r.seconds, r.case);
                }
            }
            Ok(Err(e)) => {
                s.run += 1;
                s.failures.push(e);
            }
            Err(mpsc::RecvTimeoutError::Disconnected) => break,
            Err(mpsc::RecvTimeoutError::Timeout) => {}
        }
        for r in running.iter() {
            if let Some((k, t)) = *r.lock().unwrap() {
                if t.elapsed() > limit {
                    s.hung = Some(k);
                    s.failures.push(format!(
                        "seed {seed}, case {k}: still running after {limit:?} (hang)"
                    ));
                    return s;
                }
            }
        }
    }
    s
}
