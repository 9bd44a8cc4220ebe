//! The mesh model: positions, triangles and half-edge connectivity, built and
//! validated once, at the boundary. Every later stage may assume a closed,
//! connected, consistently oriented, edge- and vertex-manifold genus-0
//! surface without zero-area faces.
//!
//! Half-edge `h = 3 f + i` runs from `triangles[f][i]` to
//! `triangles[f][(i + 1) % 3]`; `twin(h)` is the opposite half-edge.
//! Validation sorts edge keys, so it is O(F log F).

use std::borrow::Cow;

use glam::DVec3;
use rayon::prelude::*;

use crate::error::{Result, Status, err};

pub const NONE: u32 = u32::MAX;

/// Options of validation. Repairs are explicit and opt-in.
#[derive(Clone, Copy, Debug, Default)]
pub struct ValidateOptions {
    /// Accept vertices that no face uses instead of refusing the mesh.
    pub ignore_unreferenced: bool,
}

#[derive(Clone, Debug)]
pub struct Mesh {
    positions: Vec<DVec3>,
    triangles: Vec<[u32; 3]>,
    twin: Vec<u32>,
    vertex_he: Vec<u32>,
    unreferenced: Vec<u32>,
    edge_count: usize,
    /// +1 when the faces wind outward (positive enclosed volume), -1 inward.
    orientation: i32,
    /// The power of two `k` such that the largest coordinate of a referenced
    /// vertex, times 2^k, lies in [0.5, 1): see [`Mesh::unit_positions`].
    unit_exponent: i32,
}

impl Mesh {
    /// Validates `positions` and `triangles` and builds the connectivity.
    /// Returns a typed error naming the first offending element. Called on
    /// a worker of a rayon pool of several threads (as the pipeline does,
    /// on its call's pool), its checks and sorts run on that pool;
    /// elsewhere on the calling thread alone. The mesh and the error are
    /// the same either way.
    pub fn new(
        positions: Vec<DVec3>,
        triangles: Vec<[u32; 3]>,
        opts: &ValidateOptions,
    ) -> Result<Mesh> {
        let n = positions.len();
        let m = triangles.len();
        crate::error::probe_memory(crate::error::MemoryEstimate::VALIDATE, n, m, "validating")?;
        if n < 4 {
            return err(
                Status::TooFewVertices,
                format!(
                    "the mesh has {n} vertices; a closed triangulated surface needs at least 4"
                ),
            );
        }
        if m < 4 {
            return err(
                Status::TooFewVertices,
                format!("the mesh has {m} faces; a closed triangulated surface needs at least 4"),
            );
        }
        if n >= NONE as usize || 3 * m >= NONE as usize {
            return err(
                Status::InvalidOption,
                format!(
                    "the mesh is too large: {n} vertices and {m} faces (at most {} half-edges)",
                    NONE - 1
                ),
            );
        }
        // The checks of single elements run in parallel; each reports the
        // first offending element in index order, as a serial loop would.
        if let Some(f) = first(&triangles, |t| t.iter().any(|&v| v as usize >= n)) {
            let t = triangles[f];
            let v = t.into_iter().find(|&v| v as usize >= n).unwrap_or(t[0]);
            return err(
                Status::IndexOutOfRange,
                format!("face {f} uses vertex {v} but there are {n} vertices"),
            );
        }
        if let Some(v) = first(&positions, |p| !p.is_finite()) {
            let p = positions[v];
            for (axis, c) in ["x", "y", "z"].iter().zip(p.to_array()) {
                if !c.is_finite() {
                    return err(
                        Status::NonFiniteCoordinate,
                        format!("vertex {v} has a non-finite coordinate ({axis} = {c})"),
                    );
                }
            }
        }
        if let Some(f) = first(&triangles, |t| t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) {
            let t = triangles[f];
            let r = if t[0] == t[1] || t[0] == t[2] {
                t[0]
            } else {
                t[1]
            };
            return err(
                Status::DegenerateFace,
                format!(
                    "face {f} uses vertex {r} twice ({}, {}, {})",
                    t[0], t[1], t[2]
                ),
            );
        }
        // When every half-edge pairs (`pair_twins`), no two faces have the
        // same corners in the same order (they would share their three
        // half-edges), so the check of repeated faces is left for when
        // some edge does not: then it runs first, and the sorted
        // half-edges name the edge, as they always did.
        let (twin, edge_count) = match pair_twins(n, &triangles) {
            Some(paired) => paired,
            None => {
                check_duplicate_faces(&triangles)?;
                build_twins(&triangles)?
            }
        };

        // One outgoing half-edge per vertex; unreferenced vertices.
        let mut vertex_he = vec![NONE; n];
        for (h, &v) in triangles.iter().flatten().enumerate() {
            if vertex_he[v as usize] == NONE {
                vertex_he[v as usize] = h as u32;
            }
        }
        let unreferenced: Vec<u32> = (0..n as u32)
            .filter(|&v| vertex_he[v as usize] == NONE)
            .collect();
        if !unreferenced.is_empty() && !opts.ignore_unreferenced {
            return err(
                Status::UnreferencedVertex,
                format!(
                    "vertex {} is used by no face ({} such vertices; set the ignore-unreferenced option to accept them)",
                    unreferenced[0],
                    unreferenced.len()
                ),
            );
        }
        let mut mesh = Mesh {
            positions,
            triangles,
            twin,
            vertex_he,
            unreferenced,
            edge_count,
            orientation: 1,
            unit_exponent: 0,
        };
        mesh.unit_exponent = crate::predicates::unit_exponent(mesh.referenced_max_coordinate());
        mesh.check_vertex_manifold()?;
        mesh.check_connected()?;
        let v_count = (n - mesh.unreferenced.len()) as i64;
        let euler = v_count - edge_count as i64 + m as i64;
        if euler != 2 {
            let genus = (2 - euler) as f64 / 2.0;
            let g = if genus.fract() == 0.0 {
                format!("{}", genus as i64)
            } else {
                format!("{genus}")
            };
            return err(
                Status::GenusNotZero,
                format!(
                    "genus is {g} (V - E + F = {v_count} - {edge_count} + {m} = {euler}), only genus 0 can be mapped to the sphere"
                ),
            );
        }
        mesh.check_zero_area()?;
        mesh.orientation = mesh.compute_orientation()?;
        Ok(mesh)
    }

    pub fn positions(&self) -> &[DVec3] {
        &self.positions
    }
    /// The power of two `k` of [`Mesh::unit_positions`].
    pub fn unit_exponent(&self) -> i32 {
        self.unit_exponent
    }
    /// The positions times 2^k ([`Mesh::unit_exponent`]): the largest
    /// coordinate of a referenced vertex in [0.5, 1). Exact (a power of two)
    /// unless a coordinate falls below the normal range, so a mesh and the
    /// same mesh scaled by any power of two have the same unit positions, bit
    /// for bit; every floating-point step after validation works on these,
    /// and never overflows or underflows because of the input's units. An
    /// unreferenced vertex whose scaled position would overflow keeps its
    /// direction at the largest finite scale.
    pub fn unit_positions(&self) -> Vec<DVec3> {
        let k = self.unit_exponent;
        self.positions
            .iter()
            .map(|&p| {
                let q = p.map(|x| crate::predicates::scale_pow2(x, k));
                if q.is_finite() {
                    q
                } else {
                    // only an unreferenced vertex can be that far out
                    let own = crate::predicates::unit_exponent(p.abs().max_element());
                    p.map(|x| crate::predicates::scale_pow2(x, own)) * f64::MAX.sqrt()
                }
            })
            .collect()
    }

    fn referenced_max_coordinate(&self) -> f64 {
        let mut max = 0.0f64;
        for (v, p) in self.positions.iter().enumerate() {
            if self.vertex_he[v] != NONE {
                max = max.max(p.abs().max_element());
            }
        }
        max
    }
    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.triangles
    }
    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }
    pub fn face_count(&self) -> usize {
        self.triangles.len()
    }
    pub fn edge_count(&self) -> usize {
        self.edge_count
    }
    /// Vertices that no face uses (empty unless `ignore_unreferenced`).
    pub fn unreferenced(&self) -> &[u32] {
        &self.unreferenced
    }
    pub fn is_referenced(&self, v: u32) -> bool {
        self.vertex_he[v as usize] != NONE
    }
    /// +1 when the faces wind counter-clockwise seen from outside (positive
    /// enclosed volume), -1 when the input is wound inward.
    pub fn orientation(&self) -> i32 {
        self.orientation
    }
    /// Triangles wound outward: the input's when `orientation() == 1`,
    /// reversed otherwise. The pipeline works on these, and every face of
    /// the result is then positively oriented seen from the centre. Borrowed
    /// when the input is already outward (no copy: 12 bytes per face, 19 MB
    /// at 1.6M faces, for as long as the map runs), a reversed copy otherwise.
    pub fn outward_triangles(&self) -> Cow<'_, [[u32; 3]]> {
        if self.orientation > 0 {
            Cow::Borrowed(&self.triangles)
        } else {
            Cow::Owned(self.triangles.iter().map(|t| [t[0], t[2], t[1]]).collect())
        }
    }

    /// Frees the twins of the half-edges (12 bytes per face) of a mesh that
    /// is not walked from now on: the pipeline's own copy of the input, once
    /// validated. After it, [`twin`](Self::twin), [`rotate`](Self::rotate),
    /// [`ring`](Self::ring) and [`valence`](Self::valence) must not be
    /// called (they would index an empty array); everything else, the
    /// outgoing half-edge of each vertex included, is as before.
    pub(crate) fn forget_twins(&mut self) {
        self.twin = Vec::new();
    }

    pub fn twin(&self, h: u32) -> u32 {
        self.twin[h as usize]
    }
    pub fn origin(&self, h: u32) -> u32 {
        self.triangles[(h / 3) as usize][(h % 3) as usize]
    }
    pub fn dest(&self, h: u32) -> u32 {
        self.triangles[(h / 3) as usize][((h % 3 + 1) % 3) as usize]
    }
    /// The next outgoing half-edge around the origin of `h`, counter-clockwise
    /// for the input's winding.
    pub fn rotate(&self, h: u32) -> u32 {
        let prev = h - h % 3 + (h % 3 + 2) % 3;
        self.twin[prev as usize]
    }
    /// Neighbours of `v` in rotational order (counter-clockwise for the input's winding).
    pub fn ring(&self, v: u32) -> impl Iterator<Item = u32> + '_ {
        let start = self.vertex_he[v as usize];
        let mut h = start;
        let mut done = start == NONE;
        std::iter::from_fn(move || {
            if done {
                return None;
            }
            let d = self.dest(h);
            h = self.rotate(h);
            if h == start {
                done = true;
            }
            Some(d)
        })
    }
    pub fn valence(&self, v: u32) -> usize {
        self.ring(v).count()
    }

    fn check_vertex_manifold(&self) -> Result<()> {
        let n = self.positions.len();
        let mut degree = vec![0u32; n];
        for &v in self.triangles.iter().flatten() {
            degree[v as usize] += 1;
        }
        // The fan around each vertex from its outgoing half-edge, in
        // parallel; the first vertex whose fan misses some of its faces
        // is pinched.
        let pinched = first_index(n, |v| self.ring(v as u32).count() != degree[v] as usize);
        let Some(v) = pinched else {
            return Ok(());
        };
        // Count the fans (link components) exactly: the cycles of the
        // rotation among v's outgoing half-edges.
        let v = v as u32;
        let mut seen = vec![false; 3 * self.triangles.len()];
        self.around(self.vertex_he[v as usize], |h| seen[h as usize] = true);
        let mut fans = 1;
        for s in (0..3 * self.triangles.len() as u32).filter(|&h| self.origin(h) == v) {
            if !seen[s as usize] {
                fans += 1;
                self.around(s, |h| seen[h as usize] = true);
            }
        }
        err(
            Status::NonManifoldVertex,
            format!(
                "vertex {v} is pinched: its link has {fans} components ({} faces meet there)",
                degree[v as usize]
            ),
        )
    }

    /// Visits the outgoing half-edges of one fan around the origin of
    /// `start`, from `start`, until the rotation comes back to it.
    fn around(&self, start: u32, mut visit: impl FnMut(u32)) {
        let mut h = start;
        loop {
            visit(h);
            h = self.rotate(h);
            if h == start {
                break;
            }
        }
    }

    fn check_connected(&self) -> Result<()> {
        let m = self.triangles.len();
        let mut comp = vec![NONE; m];
        let mut count = 0u32;
        let mut first_other = None;
        let mut stack = Vec::new();
        for f0 in 0..m {
            if comp[f0] != NONE {
                continue;
            }
            if count == 1 && first_other.is_none() {
                first_other = Some(f0);
            }
            comp[f0] = count;
            stack.push(f0 as u32);
            while let Some(f) = stack.pop() {
                for i in 0..3 {
                    let g = self.twin[(3 * f + i) as usize] / 3;
                    if comp[g as usize] == NONE {
                        comp[g as usize] = count;
                        stack.push(g);
                    }
                }
            }
            count += 1;
        }
        if count > 1 {
            return err(
                Status::MultipleComponents,
                format!(
                    "the faces form {count} connected components (face 0 and face {} are in different ones)",
                    first_other.unwrap_or(0)
                ),
            );
        }
        Ok(())
    }

    fn check_zero_area(&self) -> Result<()> {
        let zero = first(&self.triangles, |t| {
            let [a, b, c] = t.map(|v| self.positions[v as usize]);
            crate::predicates::collinear(a, b, c)
        });
        match zero {
            Some(f) => {
                let t = self.triangles[f];
                err(
                    Status::DegenerateFace,
                    format!(
                        "face {f} has zero area: its corners (vertices {}, {}, {}) are collinear",
                        t[0], t[1], t[2]
                    ),
                )
            }
            None => Ok(()),
        }
    }

    fn compute_orientation(&self) -> Result<i32> {
        // The exact sign of the enclosed volume, at any scale (see
        // `predicates::volume_sign`); only an exactly zero volume is refused.
        match crate::predicates::volume_sign(&self.positions, &self.triangles) {
            0 => {
                let (mut lo, mut hi) =
                    (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
                for p in self.unit_positions() {
                    lo = lo.min(p);
                    hi = hi.max(p);
                }
                let k = self.unit_exponent;
                let unit_diag = (hi - lo).length();
                let diag = crate::predicates::scale_pow2(unit_diag, -k);
                let diag = if diag.is_finite() && (diag > 0.0) == (unit_diag > 0.0) {
                    format!("{diag:e}")
                } else {
                    format!("{unit_diag:e} x 2^{}", -k)
                };
                err(
                    Status::ZeroVolume,
                    format!(
                        "the enclosed volume is 0e0 (bounding-box diagonal {diag}): the surface is flat, so its orientation is undefined"
                    ),
                )
            }
            s => Ok(s),
        }
    }
}

/// Two faces with the same corners in the same cyclic order are a repeated
/// face. Two with the same corners in opposite orders are a fold (the
/// surface doubles back on itself); those fall through to the edge check,
/// where their edges are shared by more than two faces, and are named there.
fn check_duplicate_faces(triangles: &[[u32; 3]]) -> Result<()> {
    let mut keys: Vec<([u32; 3], u32)> =
        map_indices(triangles.len(), |f| (sorted(triangles[f]), f as u32));
    // The keys are distinct (each holds its face): the same order either way.
    sort_distinct(&mut keys);
    for w in keys.windows(2) {
        if w[0].0 == w[1].0 && same_cycle(triangles[w[0].1 as usize], triangles[w[1].1 as usize]) {
            let s = w[0].0;
            return err(
                Status::DuplicateFace,
                format!(
                    "faces {} and {} both use vertices ({}, {}, {}), in the same order",
                    w[0].1, w[1].1, s[0], s[1], s[2]
                ),
            );
        }
    }
    Ok(())
}

/// Whether validation runs in parallel: on a worker of a pool of several
/// threads (the pipeline validates on its call's pool). Called from
/// elsewhere it stays on the calling thread and does not start rayon's
/// global pool, whose workers' first allocations reserve address space of
/// their own (see `optimize::Threads`): under an address-space limit, the
/// command's memory probe after validation then refused a small mesh.
/// Either way the same checks report the same element.
pub(crate) fn parallel() -> bool {
    rayon::current_thread_index().is_some() && rayon::current_num_threads() > 1
}

/// The first of `items` that is `bad`, in index order.
fn first<T: Sync>(items: &[T], bad: impl Fn(&T) -> bool + Sync + Send) -> Option<usize> {
    first_index(items.len(), |i| bad(&items[i]))
}

/// The first index below `n` that is `bad`.
fn first_index(n: usize, bad: impl Fn(usize) -> bool + Sync + Send) -> Option<usize> {
    if parallel() {
        (0..n).into_par_iter().position_first(bad)
    } else {
        (0..n).position(bad)
    }
}

/// `f(0), ..., f(n - 1)` in order, computed in parallel when validation is
/// ([`parallel`]), into a vector allocated on the calling thread.
pub(crate) fn map_indices<T: Send>(n: usize, f: impl Fn(usize) -> T + Sync + Send) -> Vec<T> {
    if parallel() {
        let mut out = Vec::new();
        (0..n).into_par_iter().map(f).collect_into_vec(&mut out);
        out
    } else {
        (0..n).map(f).collect()
    }
}

/// Sorts keys that are all distinct (so any sort gives the same order),
/// in parallel when validation is ([`parallel`]; rayon's parallel sort on
/// a one-thread pool was slower than the standard library's: measured
/// with bench_validate at 799,506 vertices, 1.35-1.42 s against 1.11-1.16).
fn sort_distinct<T: Ord + Send>(keys: &mut [T]) {
    if parallel() {
        keys.par_sort_unstable();
    } else {
        keys.sort_unstable();
    }
}

fn sorted(mut t: [u32; 3]) -> [u32; 3] {
    t.sort_unstable();
    t
}

fn same_cycle(a: [u32; 3], b: [u32; 3]) -> bool {
    (0..3).any(|r| a == [b[r], b[(r + 1) % 3], b[(r + 2) % 3]])
}

/// Pairs every half-edge with its opposite when the mesh is closed,
/// manifold at its edges and consistently oriented (every half-edge `a ->
/// b` has exactly one `b -> a` and is the only `a -> b`), with the edge
/// count; `None` otherwise, and [`build_twins`] then names the offending
/// edge. The same pairs as [`build_twins`] (a half-edge's twin is unique),
/// found by scanning the half-edges out of each vertex instead of sorting
/// all of them: linear, parallel for every half-edge when validation is
/// ([`parallel`]), and with 8 bytes per half-edge besides the result
/// instead of the sort's 16 and its groups' 8. Measured with `bench_validate --subdivide 2`
/// (799,506 vertices; see the commit).
fn pair_twins(n: usize, triangles: &[[u32; 3]]) -> Option<(Vec<u32>, usize)> {
    let halves = 3 * triangles.len();
    let origin = |h: usize| triangles[h / 3][h % 3];
    let head = |h: usize| triangles[h / 3][(h % 3 + 1) % 3];
    // The half-edges out of each vertex, in compressed rows.
    let mut start = vec![0u32; n + 1];
    for t in triangles {
        for &v in t {
            start[v as usize + 1] += 1;
        }
    }
    for v in 0..n {
        start[v + 1] += start[v];
    }
    // Each row holds its half-edges and, beside them, their heads (the
    // scans below read one row each, contiguously).
    let mut fill = start.clone();
    let mut out = vec![0u32; halves];
    let mut to = vec![0u32; halves];
    for h in 0..halves {
        let a = origin(h) as usize;
        out[fill[a] as usize] = h as u32;
        to[fill[a] as usize] = head(h);
        fill[a] += 1;
    }
    drop(fill);
    let row = |v: u32| start[v as usize] as usize..start[v as usize + 1] as usize;
    let twin = map_indices(halves, |h| {
        let (a, b) = (origin(h), head(h));
        let mut twin = NONE;
        for k in row(b) {
            if to[k] == a {
                if twin != NONE {
                    return NONE;
                }
                twin = out[k];
            }
        }
        let alone = row(a).filter(|&k| to[k] == b).count() == 1;
        if alone { twin } else { NONE }
    });
    let paired = if parallel() {
        !twin.par_iter().any(|&t| t == NONE)
    } else {
        !twin.contains(&NONE)
    };
    paired.then_some((twin, halves / 2))
}

/// Pairs every half-edge with its opposite. Reports, in this order, edges
/// shared by more than two faces, boundary edges, and inconsistently
/// oriented pairs, each with counts and the first offending edge.
fn build_twins(triangles: &[[u32; 3]]) -> Result<(Vec<u32>, usize)> {
    let mut keyed: Vec<(u64, u32)> = map_indices(3 * triangles.len(), |h| {
        let (t, i) = (triangles[h / 3], h % 3);
        let (a, b) = (t[i], t[(i + 1) % 3]);
        ((((a.min(b) as u64) << 32) | a.max(b) as u64), h as u32)
    });
    // The keys are distinct (each holds its half-edge): the same order either way.
    sort_distinct(&mut keyed);
    let origin = |h: u32| triangles[(h / 3) as usize][(h % 3) as usize];
    let mut twin = vec![NONE; keyed.len()];
    let mut groups: Vec<(usize, usize)> = Vec::with_capacity(keyed.len() / 2);
    let mut i = 0;
    while i < keyed.len() {
        let mut j = i + 1;
        while j < keyed.len() && keyed[j].0 == keyed[i].0 {
            j += 1;
        }
        groups.push((i, j));
        i = j;
    }
    let edge_of = |k: u64| ((k >> 32) as u32, k as u32);
    let faces_of = |i: usize, j: usize| {
        keyed[i..j]
            .iter()
            .map(|x| (x.1 / 3).to_string())
            .collect::<Vec<_>>()
            .join(", ")
    };
    let non_manifold: Vec<&(usize, usize)> = groups.iter().filter(|(i, j)| j - i > 2).collect();
    if let Some(&&(i, j)) = non_manifold.first() {
        let (a, b) = edge_of(keyed[i].0);
        let fs: Vec<u32> = keyed[i..j].iter().map(|x| x.1 / 3).collect();
        let mut fold = String::new();
        'pairs: for (k, &f) in fs.iter().enumerate() {
            for &g in &fs[k + 1..] {
                if sorted(triangles[f as usize]) == sorted(triangles[g as usize]) {
                    fold = format!(
                        "; faces {f} and {g} use the same three vertices in opposite orders (the surface folds back on itself)"
                    );
                    break 'pairs;
                }
            }
        }
        return err(
            Status::NonManifoldEdge,
            format!(
                "edge ({a}, {b}) is shared by {} faces (faces {}); {} such edges in all{fold}",
                j - i,
                faces_of(i, j),
                non_manifold.len()
            ),
        );
    }
    let boundary: Vec<&(usize, usize)> = groups.iter().filter(|(i, j)| j - i == 1).collect();
    if let Some(&&(i, _)) = boundary.first() {
        let (a, b) = edge_of(keyed[i].0);
        return err(
            Status::OpenBoundary,
            format!(
                "the surface is open: {} boundary edges, the first is edge ({a}, {b}) of face {}, used by no other face",
                boundary.len(),
                keyed[i].1 / 3
            ),
        );
    }
    for &(i, _) in &groups {
        let (h1, h2) = (keyed[i].1, keyed[i + 1].1);
        if origin(h1) == origin(h2) {
            let (a, b) = (
                origin(h1),
                triangles[(h1 / 3) as usize][((h1 % 3 + 1) % 3) as usize],
            );
            return err(
                Status::InconsistentOrientation,
                format!(
                    "faces {} and {} both traverse edge ({a}, {b}) from vertex {a} to vertex {b}: their orientations disagree",
                    h1 / 3,
                    h2 / 3
                ),
            );
        }
        twin[h1 as usize] = h2;
        twin[h2 as usize] = h1;
    }
    Ok((twin, groups.len()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shapes;

    /// `f` on the calling thread and on a pool of two threads (where
    /// validation runs in parallel).
    fn both_ways<R: Send + PartialEq + std::fmt::Debug>(f: impl Fn() -> R + Sync) -> R {
        let serial = f();
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        let parallel = pool.install(&f);
        assert_eq!(serial, parallel);
        serial
    }

    #[test]
    fn pairing_by_rows_gives_the_twins_of_the_sort() {
        let mut meshes: Vec<(Vec<DVec3>, Vec<[u32; 3]>)> = vec![
            shapes::icosphere(3),
            (shapes::cube().positions, shapes::cube().triangles),
        ];
        for s in shapes::hard_shapes() {
            meshes.push((s.positions, s.triangles));
        }
        for (positions, tris) in meshes {
            let n = positions.len();
            let rows = both_ways(|| pair_twins(n, &tris));
            let sorted = build_twins(&tris).expect("a closed manifold shape");
            assert_eq!(rows, Some(sorted));
        }
    }

    #[test]
    fn pairing_by_rows_leaves_every_defect_to_the_sort() {
        let (positions, tris) = shapes::icosphere(2);
        let n = positions.len();
        let mut open = tris.clone();
        open.pop();
        let mut flipped = tris.clone();
        flipped[7] = [flipped[7][0], flipped[7][2], flipped[7][1]];
        let mut folded = tris.clone();
        folded.push([tris[3][0], tris[3][2], tris[3][1]]);
        let mut doubled = tris.clone();
        doubled.push(tris[3]);
        // two more faces on the edge of face 3's first two corners, in
        // both directions: four faces at one edge
        let [a, b, _] = tris[3];
        let mut fan = tris.clone();
        fan.push([a, b, (n - 1) as u32]);
        fan.push([b, a, (n - 2) as u32]);
        for (what, t, status) in [
            ("open", open, Status::OpenBoundary),
            ("flipped", flipped, Status::InconsistentOrientation),
            ("folded", folded, Status::NonManifoldEdge),
            ("doubled", doubled, Status::NonManifoldEdge),
            ("fan", fan, Status::NonManifoldEdge),
        ] {
            assert_eq!(both_ways(|| pair_twins(n, &t)), None, "{what}");
            assert_eq!(build_twins(&t).unwrap_err().status, status, "{what}");
        }
    }
}
