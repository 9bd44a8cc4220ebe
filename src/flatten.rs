//! Step 3: curvature-driven iterative flattening (eqs. 1-3 of the paper).
//!
//! Each vertex `p` has a discrete Gaussian curvature computed from its 1-ring
//! (the ring order comes from the triangles: face `(p, a, b)` links `a -> b`):
//! the angle defect `2 pi - sum alpha_i` (alpha_i the angle at `p` in the
//! i-th face of the ring) and the ring area `sum A_i`.
//!
//! * eq. (1), [`Curvature::K`]: `K = 3 (2 pi - sum alpha_i) / sum A_i`;
//! * eq. (3), [`Curvature::Ks`] (default): `K_S = (2 pi - sum alpha_i) / (chi_s + sum A_i / 3)`,
//!   `chi_s` the mean triangle area over the whole mesh.
//!
//! One call runs one round: repeatedly take the vertex of largest `|K|`,
//! compute the barycenter of its neighbours (eq. 2), move it there when the
//! displacement exceeds `dist`, otherwise take the next candidate; after a
//! move only the moved vertex and its neighbours get a new curvature. The
//! pipeline re-applies the PCA normalization after each call and checks
//! visibility.
//!
//! Choices where the paper is vague (documented here and relied upon by the tests):
//!
//! * **What "It iterations" counts.** The paper repeats "determine the vertex
//!   with maximum curvature, compute the barycenter, displace the vertex"; a
//!   rejected candidate is not an iteration but part of the search for one.
//!   So `It` counts vertex *moves*; [`FlattenStats::iterations`] also counts
//!   the rejected candidates examined. A round ends early when no vertex is
//!   eligible any more (every vertex within `dist` of its barycenter, or
//!   refused by the guard): [`FlattenStats::exhausted`].
//! * **Rejected candidates.** A rejected vertex leaves the priority
//!   structure ("parked"). Its barycenter displacement and its curvature only
//!   depend on its own position and its neighbours', so it re-enters exactly
//!   when it or one of its neighbours moves: every move recomputes and
//!   (re)inserts the moved vertex and its neighbours. Invariant (tested): a
//!   vertex outside the structure would be rejected again if examined now.
//! * **chi_s is fixed per call**: the mean triangle area of the mesh as the
//!   call receives it. It enters every vertex's `K_S`, so updating it after
//!   each move would change every key and force a full rescan; the pipeline
//!   re-normalizes (PCA) between calls, so each round starts from a fresh
//!   value in the new scale. Within a round the barycentric moves shrink the
//!   mesh a little, so the fixed `chi_s` is at most slightly larger than the
//!   current mean, which only slightly favours the angle-defect term (the very
//!   purpose of `chi_s`).
//! * **Degenerate rings.** With eq. (1) a 1-ring of zero area gives `K = x / 0`
//!   (infinite, or NaN for `0 / 0`); so does eq. (3) when the whole mesh has
//!   zero area. Such a vertex gets the key `+inf`: a collapsed ring is the
//!   most urgent thing to flatten, and moving the vertex to the barycenter is
//!   the cure. Keys are never NaN, so the order is total; ties (including
//!   several `+inf`) go to the smallest vertex id. Angles are computed as
//!   `atan2(|e1 x e2|, e1 . e2)`, which is defined (0) even for a zero-length
//!   edge, so the defect is always finite.
//! * **Priority structure.** An indexed binary max-heap over (|K|, then
//!   smallest id), with in-place increase/decrease-key: O(log n) per update,
//!   no rescans.
//! * **Deterministic**: no hashing, no randomness; the result depends only on
//!   the input arrays and the options.
//!
//! Beyond the paper, all off by default (the paper's method stays the
//! default and is what the defaults run):
//!
//! * [`FlattenOptions::focus`]: vertices with a face of their 1-ring
//!   invisible from the origin come first, by |K| among them. Same moves,
//!   same local updates (a face's visibility changes only when one of its
//!   corners moves). Measured by `cli/examples/flatten_study.rs`: a small gain
//!   (K_S, 30 rounds, 18 meshes with the stand-in coarsening: visible 11 vs
//!   9 at 300 coarse vertices, 10 vs 10 at 100, 13 vs 12 at 50; fewer
//!   fallback collapses), not a decisive one.
//! * [`Guard::Visible`], [`Guard::Fold`]: refuse moves that hide a face from
//!   the centre, or fold a face of the ring. Measured worse than no guard
//!   (the guarded rounds stall at a local optimum); kept only so that the
//!   study can be rerun.

use glam::DVec3;

use crate::adjacency::VertexFaces;
use crate::mesh::NONE;
use crate::options::Curvature;
use crate::predicates::orient_origin;

/// A check applied to a barycentric move before it is made. A refused move
/// counts as a rejected candidate (the vertex is parked like one that moves
/// less than `dist`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Guard {
    /// The paper's method: every move farther than `dist` is made.
    #[default]
    None,
    /// Refuse a move that would turn a face of the vertex's 1-ring that is
    /// strictly visible from the origin (the centre: the PCA of the previous
    /// round put the centroid there) into one that is not (`orient_origin <= 0`,
    /// exact). Faces already invisible may stay so: such moves are allowed,
    /// since they can only help.
    Visible,
    /// Refuse a move that would fold a face of the 1-ring over: a face whose
    /// normal agrees with the vector area of the ring polygon (independent
    /// of the moving vertex) and would disagree after the move.
    Fold,
}

#[derive(Clone, Copy, Debug)]
pub struct FlattenOptions {
    /// `It`: vertex moves per call. Default 1000.
    pub iterations: u32,
    /// A move happens only when the barycenter is farther than this. Default 1e-4.
    pub dist: f64,
    /// Default `Curvature::Ks` (eq. 3).
    pub curvature: Curvature,
    /// Beyond the paper; default `Guard::None` (the paper's method).
    pub guard: Guard,
    /// Beyond the paper: vertices with a face of their 1-ring invisible
    /// from the origin come first (by |K| among them), then the others by |K|.
    /// Default false.
    pub focus: bool,
}

impl Default for FlattenOptions {
    fn default() -> Self {
        FlattenOptions {
            iterations: 1000,
            dist: 1e-4,
            curvature: Curvature::Ks,
            guard: Guard::None,
            focus: false,
        }
    }
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FlattenStats {
    /// Vertices moved (the paper's iterations; at most `It`).
    pub moves: u64,
    /// Candidates examined: the moves plus the candidates rejected for moving
    /// no more than `dist` (or refused by the guard).
    pub iterations: u64,
    /// Of the rejected candidates, those refused by the guard.
    pub guarded: u64,
    /// The round ended before `It` moves because no vertex was eligible.
    pub exhausted: bool,
}

/// One round of `It` iterations on the mesh `(positions, tris)` (local ids, outward wound).
pub fn flatten(positions: &mut [DVec3], tris: &[[u32; 3]], opts: &FlattenOptions) -> FlattenStats {
    let mut f = Flattener::new(positions, tris, opts);
    while f.stats.moves < opts.iterations as u64 {
        if let Step::Exhausted = f.step() {
            f.stats.exhausted = true;
            break;
        }
    }
    f.stats
}

/// What one [`Flattener::step`] did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Step {
    Moved(u32),
    Rejected(u32),
    Exhausted,
}

/// The state of a round: 1-rings, curvatures and the priority structure.
pub(crate) struct Flattener<'a> {
    pos: &'a mut [DVec3],
    /// 1-ring of `v`: `link[start[v]..start[v + 1]]`, the pairs `(a, b)` of its
    /// faces `(v, a, b)` in ring order (`b` of one pair is `a` of the next);
    /// the neighbours are the first elements.
    start: Vec<u32>,
    link: Vec<[u32; 2]>,
    chi: f64,
    key: Vec<Key>,
    heap: IndexedHeap,
    opts: FlattenOptions,
    pub(crate) stats: FlattenStats,
}

impl<'a> Flattener<'a> {
    pub(crate) fn new(pos: &'a mut [DVec3], tris: &[[u32; 3]], opts: &FlattenOptions) -> Self {
        let n = pos.len();
        let (start, link) = rings(n, tris);
        let total: f64 = tris
            .iter()
            .map(|t| tri_area(pos[t[0] as usize], pos[t[1] as usize], pos[t[2] as usize]))
            .sum();
        let chi = if tris.is_empty() {
            0.0
        } else {
            total / tris.len() as f64
        };
        let mut f = Flattener {
            pos,
            start,
            link,
            chi,
            key: vec![Key::default(); n],
            heap: IndexedHeap::new(n),
            opts: *opts,
            stats: FlattenStats::default(),
        };
        for v in 0..n as u32 {
            if f.ring(v).is_empty() {
                continue;
            }
            f.key[v as usize] = f.curvature_key(v);
            f.heap.set(v, &f.key);
        }
        f
    }

    fn ring(&self, v: u32) -> &[[u32; 2]] {
        &self.link[self.start[v as usize] as usize..self.start[v as usize + 1] as usize]
    }

    /// (angle defect, 1-ring area) of `v`.
    pub(crate) fn defect_area(&self, v: u32) -> (f64, f64) {
        let p = self.pos[v as usize];
        let (mut angles, mut area) = (0.0, 0.0);
        for &[a, b] in self.ring(v) {
            let e1 = self.pos[a as usize] - p;
            let e2 = self.pos[b as usize] - p;
            let c = e1.cross(e2).length();
            angles += c.atan2(e1.dot(e2));
            area += 0.5 * c;
        }
        (2.0 * std::f64::consts::PI - angles, area)
    }

    /// Signed curvature of `v` by the chosen formula (may be infinite or NaN
    /// on a degenerate ring).
    pub(crate) fn curvature(&self, v: u32) -> f64 {
        let (defect, area) = self.defect_area(v);
        match self.opts.curvature {
            Curvature::K => 3.0 * defect / area,
            Curvature::Ks => defect / (self.chi + area / 3.0),
        }
    }

    /// The priority of `v`: `|K|`, `+inf` when that is not finite; with
    /// `focus`, first whether a face of its ring is invisible from the origin.
    pub(crate) fn curvature_key(&self, v: u32) -> Key {
        let k = self.curvature(v).abs();
        let k = if k.is_finite() { k } else { f64::INFINITY };
        let tier = (self.opts.focus && self.ring_has_invisible(v)) as u8;
        Key { tier, k }
    }

    fn ring_has_invisible(&self, v: u32) -> bool {
        let p = self.pos[v as usize];
        self.ring(v)
            .iter()
            .any(|&[a, b]| orient_origin(p, self.pos[a as usize], self.pos[b as usize]) <= 0)
    }

    fn barycenter(&self, v: u32) -> DVec3 {
        let ring = self.ring(v);
        let sum: DVec3 = ring.iter().map(|&[a, _]| self.pos[a as usize]).sum();
        sum / ring.len() as f64
    }

    /// Whether moving `v` to `q` is eligible: farther than `dist`, and allowed by the guard.
    /// `Err(true)` when only the guard refuses.
    fn eligible(&self, v: u32, q: DVec3) -> Result<(), bool> {
        if (q - self.pos[v as usize]).length() <= self.opts.dist {
            return Err(false);
        }
        match self.opts.guard {
            Guard::None => Ok(()),
            Guard::Visible => {
                let p = self.pos[v as usize];
                for &[a, b] in self.ring(v) {
                    let (pa, pb) = (self.pos[a as usize], self.pos[b as usize]);
                    if orient_origin(p, pa, pb) > 0 && orient_origin(q, pa, pb) <= 0 {
                        return Err(true);
                    }
                }
                Ok(())
            }
            Guard::Fold => {
                let p = self.pos[v as usize];
                // The vector area of the ring polygon: independent of p.
                let ring_normal: DVec3 = self
                    .ring(v)
                    .iter()
                    .map(|&[a, b]| self.pos[a as usize].cross(self.pos[b as usize]))
                    .sum();
                for &[a, b] in self.ring(v) {
                    let (pa, pb) = (self.pos[a as usize], self.pos[b as usize]);
                    let n0 = (pa - p).cross(pb - p);
                    let n1 = (pa - q).cross(pb - q);
                    if n1.dot(ring_normal) <= 0.0 && n0.dot(ring_normal) > 0.0 {
                        return Err(true);
                    }
                }
                Ok(())
            }
        }
    }

    /// Examines the best candidate: moves it, or parks it.
    pub(crate) fn step(&mut self) -> Step {
        let Some(v) = self.heap.pop(&self.key) else {
            return Step::Exhausted;
        };
        self.stats.iterations += 1;
        let q = self.barycenter(v);
        if let Err(guarded) = self.eligible(v, q) {
            self.stats.guarded += guarded as u64;
            return Step::Rejected(v);
        }
        self.pos[v as usize] = q;
        self.stats.moves += 1;
        self.key[v as usize] = self.curvature_key(v);
        self.heap.set(v, &self.key);
        for i in self.start[v as usize]..self.start[v as usize + 1] {
            let u = self.link[i as usize][0];
            self.key[u as usize] = self.curvature_key(u);
            self.heap.set(u, &self.key);
        }
        Step::Moved(v)
    }

    /// For tests: whether `v` is in the priority structure, its key, the top.
    #[cfg(test)]
    fn queued(&self, v: u32) -> bool {
        self.heap.pos[v as usize] != NONE
    }
    #[cfg(test)]
    fn would_move(&self, v: u32) -> bool {
        !self.ring(v).is_empty() && self.eligible(v, self.barycenter(v)).is_ok()
    }
}

fn tri_area(a: DVec3, b: DVec3, c: DVec3) -> f64 {
    0.5 * (b - a).cross(c - a).length()
}

/// The 1-rings in CSR form, each in ring order when the link is a cycle (it
/// is on a closed manifold); otherwise in face order, which still gives the
/// right angle and area sums.
fn rings(n: usize, tris: &[[u32; 3]]) -> (Vec<u32>, Vec<[u32; 2]>) {
    let faces = VertexFaces::new(n, tris);
    let mut link = faces.links(tris);
    let start = faces.offsets().to_vec();
    // Order each ring by following a -> b (selection: valences are small).
    for v in 0..n {
        let r = &mut link[start[v] as usize..start[v + 1] as usize];
        for i in 1..r.len() {
            let want = r[i - 1][1];
            match r[i..].iter().position(|e| e[0] == want) {
                Some(j) => r.swap(i, i + j),
                None => break,
            }
        }
    }
    (start, link)
}

/// A priority: `tier` first (0 unless `focus`), then `k` = |K| (never NaN).
#[derive(Clone, Copy, Debug, Default, PartialEq, PartialOrd)]
pub(crate) struct Key {
    tier: u8,
    k: f64,
}

/// An indexed binary max-heap of vertex ids, ordered by `key` (never NaN)
/// and then by the smallest id.
struct IndexedHeap {
    heap: Vec<u32>,
    /// Position of each vertex in `heap`, `NONE` when absent.
    pos: Vec<u32>,
}

impl IndexedHeap {
    fn new(n: usize) -> Self {
        IndexedHeap {
            heap: Vec::with_capacity(n),
            pos: vec![NONE; n],
        }
    }

    /// Whether `a` comes before `b`.
    fn before(key: &[Key], a: u32, b: u32) -> bool {
        let (ka, kb) = (key[a as usize], key[b as usize]);
        ka > kb || (ka == kb && a < b)
    }

    /// Inserts `v`, or restores the heap order after its key changed.
    fn set(&mut self, v: u32, key: &[Key]) {
        debug_assert!(!key[v as usize].k.is_nan());
        let i = match self.pos[v as usize] {
            NONE => {
                self.heap.push(v);
                let i = self.heap.len() - 1;
                self.pos[v as usize] = i as u32;
                i
            }
            i => i as usize,
        };
        let i = self.sift_up(i, key);
        self.sift_down(i, key);
    }

    fn pop(&mut self, key: &[Key]) -> Option<u32> {
        let top = *self.heap.first()?;
        let last = self.heap.pop().expect("non-empty");
        self.pos[top as usize] = NONE;
        if last != top {
            self.heap[0] = last;
            self.pos[last as usize] = 0;
            self.sift_down(0, key);
        }
        Some(top)
    }

    fn sift_up(&mut self, mut i: usize, key: &[Key]) -> usize {
        while i > 0 {
            let parent = (i - 1) / 2;
            if !Self::before(key, self.heap[i], self.heap[parent]) {
                break;
            }
            self.swap(i, parent);
            i = parent;
        }
        i
    }

    fn sift_down(&mut self, mut i: usize, key: &[Key]) {
        loop {
            let (l, r) = (2 * i + 1, 2 * i + 2);
            let mut best = i;
            if l < self.heap.len() && Self::before(key, self.heap[l], self.heap[best]) {
                best = l;
            }
            if r < self.heap.len() && Self::before(key, self.heap[r], self.heap[best]) {
                best = r;
            }
            if best == i {
                return;
            }
            self.swap(i, best);
            i = best;
        }
    }

    fn swap(&mut self, i: usize, j: usize) {
        self.heap.swap(i, j);
        self.pos[self.heap[i] as usize] = i as u32;
        self.pos[self.heap[j] as usize] = j as u32;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shapes;
    use std::f64::consts::PI;

    fn opts(curvature: Curvature) -> FlattenOptions {
        FlattenOptions {
            curvature,
            ..FlattenOptions::default()
        }
    }

    #[test]
    fn rings_are_ordered_cycles() {
        let s = shapes::twisted_starfish(2);
        let (start, link) = rings(s.positions.len(), &s.triangles);
        for v in 0..s.positions.len() {
            let r = &link[start[v] as usize..start[v + 1] as usize];
            assert!(r.len() >= 3);
            for i in 0..r.len() {
                assert_eq!(r[i][1], r[(i + 1) % r.len()][0], "vertex {v}");
            }
        }
    }

    #[test]
    fn icosahedron_curvature_matches_closed_form() {
        let (mut p, t) = shapes::icosphere(0);
        // Unit circumradius: edge a = 4 / sqrt(10 + 2 sqrt 5); 5 equilateral faces per vertex.
        let a = 4.0 / (10.0 + 2.0 * 5f64.sqrt()).sqrt();
        let face = 3f64.sqrt() / 4.0 * a * a;
        let defect = 2.0 * PI - 5.0 * PI / 3.0;
        for (c, expect) in [
            (Curvature::K, 3.0 * defect / (5.0 * face)),
            (Curvature::Ks, defect / (face + 5.0 * face / 3.0)),
        ] {
            let f = Flattener::new(&mut p, &t, &opts(c));
            for v in 0..12 {
                let (d, area) = f.defect_area(v);
                assert!((d - defect).abs() < 1e-12);
                assert!((area - 5.0 * face).abs() < 1e-12);
                assert!((f.curvature(v) - expect).abs() < 1e-12, "{c:?} {v}");
            }
        }
    }

    #[test]
    fn cube_curvature_matches_closed_form() {
        let s = shapes::cube();
        let mut p = s.positions.clone();
        // Every corner: angle sum 3 pi / 2 whatever the diagonals; each face has area 2.
        let mut faces_at = [0usize; 8];
        for t in &s.triangles {
            for &v in t {
                faces_at[v as usize] += 1;
            }
        }
        let chi = 24.0 / 12.0;
        for c in [Curvature::K, Curvature::Ks] {
            let f = Flattener::new(&mut p, &s.triangles, &opts(c));
            assert_eq!(f.chi, chi);
            for v in 0..8u32 {
                let area = 2.0 * faces_at[v as usize] as f64;
                let expect = match c {
                    Curvature::K => 3.0 * (PI / 2.0) / area,
                    Curvature::Ks => (PI / 2.0) / (chi + area / 3.0),
                };
                assert!((f.curvature(v) - expect).abs() < 1e-12, "{c:?} {v}");
            }
        }
    }

    #[test]
    fn defects_add_up_to_four_pi() {
        // Gauss-Bonnet for a genus-0 surface, on a non-convex shape.
        let s = shapes::bent_dumbbell(2);
        let mut p = s.positions.clone();
        let f = Flattener::new(&mut p, &s.triangles, &FlattenOptions::default());
        let total: f64 = (0..s.positions.len() as u32)
            .map(|v| f.defect_area(v).0)
            .sum();
        assert!((total - 4.0 * PI).abs() < 1e-9, "{total}");
    }

    /// Brute force, from scratch: the eligible vertex of largest key (smallest id on ties).
    fn brute_best(f: &Flattener) -> Option<u32> {
        let mut best: Option<(Key, u32)> = None;
        for v in 0..f.pos.len() as u32 {
            if !f.would_move(v) {
                continue;
            }
            let k = f.curvature_key(v);
            if best.is_none_or(|(bk, _)| k > bk) {
                best = Some((k, v));
            }
        }
        best.map(|b| b.1)
    }

    fn check_against_brute_force(shape: shapes::Shape, o: FlattenOptions, moves: u64) {
        let mut p = shape.positions.clone();
        crate::normalize::pca_normalize(&mut p, None);
        let mut f = Flattener::new(&mut p, &shape.triangles, &o);
        let n = f.pos.len() as u32;
        let mut rejected = 0;
        while f.stats.moves < moves {
            let expect = brute_best(&f);
            let top = f.heap.heap.first().copied();
            match f.step() {
                Step::Moved(v) => {
                    assert_eq!(Some(v), expect, "{} move {}", shape.name, f.stats.moves)
                }
                Step::Rejected(v) => {
                    assert_eq!(Some(v), top);
                    assert!(!f.would_move(v));
                    rejected += 1;
                }
                Step::Exhausted => {
                    assert_eq!(expect, None);
                    break;
                }
            }
            for v in 0..n {
                // Stored keys are the fresh ones; parked vertices are still ineligible.
                if f.queued(v) {
                    assert_eq!(f.key[v as usize], f.curvature_key(v));
                } else {
                    assert!(
                        !f.would_move(v),
                        "{}: parked vertex {v} is eligible",
                        shape.name
                    );
                }
            }
        }
        assert!(f.stats.moves >= moves.min(100), "{}", shape.name);
        assert_eq!(f.stats.iterations, f.stats.moves + rejected);
    }

    #[test]
    fn priority_structure_returns_the_max_after_local_updates() {
        for c in [Curvature::Ks, Curvature::K] {
            let o = FlattenOptions {
                dist: 1e-3,
                ..opts(c)
            };
            check_against_brute_force(shapes::twisted_starfish(2), o, 400);
            check_against_brute_force(shapes::noisy_blob(2), o, 300);
        }
        let o = FlattenOptions {
            guard: Guard::Visible,
            dist: 1e-3,
            ..FlattenOptions::default()
        };
        check_against_brute_force(shapes::bent_dumbbell(2), o, 300);
        let o = FlattenOptions {
            guard: Guard::Fold,
            focus: true,
            dist: 1e-3,
            ..FlattenOptions::default()
        };
        check_against_brute_force(shapes::twisted_starfish(2), o, 300);
    }

    #[test]
    fn focus_moves_vertices_of_invisible_faces_first() {
        let s = shapes::twisted_starfish(2);
        let mut p = s.positions.clone();
        crate::normalize::pca_normalize(&mut p, None);
        assert!(!crate::visibility::invisible_faces(&p, &s.triangles).is_empty());
        let o = FlattenOptions {
            focus: true,
            ..FlattenOptions::default()
        };
        let mut f = Flattener::new(&mut p, &s.triangles, &o);
        let mut focused = 0;
        for _ in 0..200 {
            let n = f.pos.len() as u32;
            let hidden: Vec<bool> = (0..n).map(|u| f.ring_has_invisible(u)).collect();
            let want = (0..n).any(|u| hidden[u as usize] && f.would_move(u));
            if let Step::Moved(v) = f.step() {
                assert_eq!(hidden[v as usize], want, "move {}", f.stats.moves);
                focused += want as u32;
            }
        }
        assert!(focused > 0);
    }

    #[test]
    fn dist_threshold_is_respected() {
        let s = shapes::twisted_starfish(2);
        let mut p = s.positions.clone();
        crate::normalize::pca_normalize(&mut p, None);
        // Far beyond every displacement: nothing moves, the round is exhausted.
        let mut q = p.clone();
        let st = flatten(
            &mut q,
            &s.triangles,
            &FlattenOptions {
                dist: 10.0,
                ..FlattenOptions::default()
            },
        );
        assert_eq!(st.moves, 0);
        assert!(st.exhausted);
        assert_eq!(st.iterations, p.len() as u64);
        assert_eq!(p, q);
        // A threshold in the middle: every move is longer, every rejection not.
        let dist = 0.02;
        let o = FlattenOptions {
            dist,
            ..FlattenOptions::default()
        };
        let mut f = Flattener::new(&mut p, &s.triangles, &o);
        let (mut moved, mut rejected) = (0, 0);
        for _ in 0..2000 {
            let before = f.pos.to_vec();
            match f.step() {
                Step::Moved(v) => {
                    assert!((f.pos[v as usize] - before[v as usize]).length() > dist);
                    moved += 1;
                }
                Step::Rejected(v) => {
                    assert!((f.barycenter(v) - before[v as usize]).length() <= dist);
                    assert_eq!(f.pos, &before[..]);
                    rejected += 1;
                }
                Step::Exhausted => break,
            }
        }
        assert!(moved > 10 && rejected > 10, "{moved} {rejected}");
    }

    #[test]
    fn iteration_count_is_respected() {
        let s = shapes::bent_dumbbell(2);
        for it in [0u32, 1, 37, 500] {
            let mut p = s.positions.clone();
            let st = flatten(
                &mut p,
                &s.triangles,
                &FlattenOptions {
                    iterations: it,
                    ..FlattenOptions::default()
                },
            );
            assert_eq!(st.moves, it as u64);
            assert!(!st.exhausted);
            assert!(st.iterations >= st.moves);
            let changed = p.iter().zip(&s.positions).filter(|(a, b)| a != b).count();
            assert!(changed <= it as usize && (it == 0) == (changed == 0));
        }
    }

    #[test]
    fn deterministic() {
        for c in [Curvature::Ks, Curvature::K] {
            for g in [Guard::None, Guard::Visible, Guard::Fold] {
                let s = shapes::twisted_starfish(3);
                let o = FlattenOptions {
                    curvature: c,
                    guard: g,
                    ..FlattenOptions::default()
                };
                let run = || {
                    let mut p = s.positions.clone();
                    crate::normalize::pca_normalize(&mut p, None);
                    let st = flatten(&mut p, &s.triangles, &o);
                    (
                        p.iter()
                            .map(|q| q.to_array().map(f64::to_bits))
                            .collect::<Vec<_>>(),
                        st,
                    )
                };
                assert_eq!(run(), run());
            }
        }
    }

    #[test]
    fn degenerate_rings_do_not_poison_the_heap() {
        // An octahedron whose top vertex and its four neighbours lie on one
        // line: the top's 1-ring has zero area (K = x / 0).
        let mut p = vec![
            DVec3::new(0.5, 0.0, 0.0),  // 0: top, on the line
            DVec3::new(1.0, 0.0, 0.0),  // 1
            DVec3::new(2.0, 0.0, 0.0),  // 2
            DVec3::new(-1.0, 0.0, 0.0), // 3
            DVec3::new(-2.0, 0.0, 0.0), // 4
            DVec3::new(0.0, 0.0, -1.0), // 5: bottom
        ];
        let t = vec![
            [0, 1, 2],
            [0, 2, 3],
            [0, 3, 4],
            [0, 4, 1],
            [5, 2, 1],
            [5, 3, 2],
            [5, 4, 3],
            [5, 1, 4],
        ];
        let f = Flattener::new(&mut p, &t, &opts(Curvature::K));
        assert_eq!(f.defect_area(0).1, 0.0);
        assert_eq!(f.curvature_key(0).k, f64::INFINITY);
        let mut f = f;
        assert_eq!(f.step(), Step::Moved(0));
        assert!(f.key.iter().all(|k| !k.k.is_nan()));
        // Everything collapsed to one point: every key is 0 / 0, for both formulas.
        for c in [Curvature::K, Curvature::Ks] {
            let mut z = vec![DVec3::ZERO; 6];
            let st = flatten(&mut z, &t, &opts(c));
            assert_eq!((st.moves, st.iterations, st.exhausted), (0, 6, true));
            assert!(z.iter().all(|q| *q == DVec3::ZERO));
        }
    }

    #[test]
    fn visible_guard_never_hides_a_face() {
        let s = shapes::twisted_starfish(3);
        let mut p = s.positions.clone();
        crate::normalize::pca_normalize(&mut p, None);
        let before = crate::visibility::invisible_faces(&p, &s.triangles);
        let st = flatten(
            &mut p,
            &s.triangles,
            &FlattenOptions {
                guard: Guard::Visible,
                ..FlattenOptions::default()
            },
        );
        assert!(st.moves > 0);
        let after = crate::visibility::invisible_faces(&p, &s.triangles);
        assert!(
            after.iter().all(|f| before.contains(f)),
            "{before:?} {after:?}"
        );
    }
}
