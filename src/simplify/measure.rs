//! The final measurement of both one-sided distances on the final mesh
//! (see the last sentences of the two bounds' documentation), with a
//! bounding-volume hierarchy over the input triangles.

use super::*;

/// Max over the input triangles of the whole-triangle bound, recomputed
/// exactly on the final geometry: `min(Lipschitz, convexity)` with the
/// exact distances of the corners to their faces.
pub(super) fn final_input_to_simplified(
    inp: &Input,
    clusters: &Clusters,
    filing: &mut Filing,
    scratch: &mut Scratch,
    mesh: &CoarseMesh,
    threads: &Threads,
) -> f64 {
    // Nothing is being evaluated: make every stamp stale.
    scratch.next_stamp(filing);
    let filing = &*filing;
    let scratch = &*scratch;
    let face_of = |p: usize| {
        let c = clusters.cl[p];
        if c == NONE {
            NONE
        } else {
            filing.assign[c as usize]
        }
    };
    // In parallel: the largest of the faces' bounds is the same in any
    // order (f64::max is exact, and skips NaN in any order).
    // (`exact` is allocated on the calling thread: see
    // collapse::first_entries.)
    let mut exact = vec![0.0f64; inp.input.len()];
    threads.run(|| {
        exact.par_iter_mut().enumerate().for_each(|(p, e)| {
            let f = face_of(p);
            if f != NONE {
                *e = mesh.geom(f).dist2(inp.input[p]).sqrt();
            }
        });
        let exact = &exact;
        inp.itris
            .par_iter()
            .enumerate()
            .map(|(t, tri)| {
                let c = tri.map(|q| (face_of(q as usize), exact[q as usize]));
                let lip = c[0].1.max(c[1].1).max(c[2].1) + inp.rho[t];
                let faces = FacesAfter {
                    mesh,
                    fd: &filing.fd,
                    scratch,
                };
                let (_, conv, _) =
                    faces.triangle_candidates(inp.input, *tri, c, filing.tassign[t], 0.0);
                lip.min(conv)
            })
            .reduce(|| 0.0, f64::max)
    })
}

/// An upper bound of `sup dist(y, input)` over the final coarse surface:
/// per face, the same subdivision as the check, refined until each piece
/// is within 1% of `max_distance` above the largest sample bound seen
/// (branch and bound), or small; the bound of a piece is `d + r`.
pub(super) fn final_simplified_to_input(
    inp: &Input,
    mesh: &CoarseMesh,
    fd: &[FaceData],
    max_d: f64,
    threads: &Threads,
) -> f64 {
    // Exact nearest input triangles from a bounding-volume hierarchy.
    let bvh = TriBvh::new(inp.input, inp.itris, threads);
    let mut scratch = Vec::new();
    let mut stack = Vec::new();
    let tol = 0.02 * max_d;
    let alive: Vec<u32> = (0..mesh.pm.face_count() as u32)
        .filter(|&f| mesh.pm.is_face_alive(f))
        .collect();
    let conv = |piece: &[DVec3; 3], it: u32| {
        if it == NONE {
            return f64::INFINITY;
        }
        piece
            .iter()
            .map(|&c| inp.tri_dist2(c, it))
            .fold(0.0, f64::max)
            .sqrt()
    };
    // A first lower estimate for the pruning: the centroids.
    let mut lb = 0.0f64;
    for &f in &alive {
        let tri = mesh.pm.tri(f).map(|v| mesh.pos[v as usize]);
        let (d2, _) = bvh.nearest(corner_radius(tri).0, &mut scratch);
        lb = lb.max(d2.sqrt());
    }
    let mut ub = lb;
    for &f in &alive {
        let tri = mesh.pm.tri(f).map(|v| mesh.pos[v as usize]);
        let max_depth = depth_for(corner_radius(tri).1, tol);
        stack.clear();
        stack.push((tri, 0u8, NONE));
        let mut face_ub = 0.0f64;
        let mut budget = FINAL_PIECES;
        while let Some((piece, depth, parent_tri)) = stack.pop() {
            if budget == 0 {
                face_ub = f64::INFINITY;
                break;
            }
            budget -= 1;
            let c = conv(&piece, parent_tri);
            if c <= lb + tol {
                face_ub = face_ub.max(c);
                continue;
            }
            let (x, r) = corner_radius(piece);
            let (d2, it) = bvh.nearest(x, &mut scratch);
            let d = d2.sqrt();
            lb = lb.max(d);
            let piece_ub = c.min(d + r).min(conv(&piece, it));
            if piece_ub <= lb + tol || depth >= max_depth {
                face_ub = face_ub.max(piece_ub);
                continue;
            }
            push_children(&mut stack, piece, depth, it);
        }
        // Two bounds: this one (rigorous) and the one certified when the
        // face was made (rigorous unless flagged).
        let fb = fd[f as usize].fbound;
        ub = ub.max(if fb >= 0.0 {
            face_ub.min(fb)
        } else if face_ub.is_finite() {
            face_ub
        } else {
            -fb
        });
    }
    ub
}

/// A bounding-volume hierarchy over the input triangles, for exact
/// nearest-triangle queries in the final measurement.
pub(super) struct TriBvh<'a> {
    pub(super) p: &'a [DVec3],
    pub(super) t: &'a [[u32; 3]],
    pub(super) order: Vec<u32>,
    /// (min, max, first or left child, count; 0 for an inner node, whose
    /// right child is `first + 1`... stored explicitly in `right`).
    pub(super) nodes: Vec<BvhNode>,
}

pub(super) struct BvhNode {
    pub(super) lo: DVec3,
    pub(super) hi: DVec3,
    pub(super) first: u32,
    pub(super) count: u32,
    pub(super) right: u32,
}

impl<'a> TriBvh<'a> {
    /// Built over the triangles sorted by the Morton code of their centroid
    /// (a linear BVH: one sort of 64-bit keys, then halving the sorted
    /// range; the boxes come bottom-up from the leaves). Its shape only
    /// affects the speed of the exact queries, not their distances. The
    /// keys are computed and sorted on `threads` (unique keys: the same
    /// order for any number of threads).
    pub(super) fn new(p: &'a [DVec3], t: &'a [[u32; 3]], threads: &Threads) -> Self {
        let cent = |f: &[u32; 3]| (p[f[0] as usize] + p[f[1] as usize] + p[f[2] as usize]) / 3.0;
        let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
        for f in t {
            let c = cent(f);
            lo = lo.min(c);
            hi = hi.max(c);
        }
        let scale = ((1u64 << 21) - 1) as f64 / (hi - lo).max_element().max(f64::MIN_POSITIVE);
        // Spreads the low 21 bits of `x` to every third bit.
        let spread = |x: u64| {
            let mut x = x & 0x1f_ffff;
            x = (x | x << 32) & 0x1f00000000ffff;
            x = (x | x << 16) & 0x1f0000ff0000ff;
            x = (x | x << 8) & 0x100f00f00f00f00f;
            x = (x | x << 4) & 0x10c30c30c30c30c3;
            (x | x << 2) & 0x1249249249249249
        };
        // (Allocated on the calling thread: see collapse::first_entries.)
        let mut keyed: Vec<(u64, u32)> = vec![(0, 0); t.len()];
        threads.run(|| {
            keyed
                .par_iter_mut()
                .zip(t)
                .enumerate()
                .for_each(|(i, (k, f))| {
                    let q = ((cent(f) - lo) * scale).max(DVec3::ZERO);
                    let code =
                        spread(q.x as u64) | spread(q.y as u64) << 1 | spread(q.z as u64) << 2;
                    *k = (code, i as u32);
                });
            keyed.par_sort_unstable();
        });
        let mut b = TriBvh {
            p,
            t,
            order: keyed.into_iter().map(|(_, i)| i).collect(),
            nodes: Vec::with_capacity(t.len() / 2 + 1),
        };
        if !t.is_empty() {
            b.build(0, t.len());
        }
        b
    }

    pub(super) fn build(&mut self, first: usize, end: usize) -> u32 {
        let id = self.nodes.len() as u32;
        self.nodes.push(BvhNode {
            lo: DVec3::splat(f64::INFINITY),
            hi: DVec3::splat(f64::NEG_INFINITY),
            first: first as u32,
            count: (end - first) as u32,
            right: 0,
        });
        let (lo, hi) = if end - first <= 4 {
            let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
            for &f in &self.order[first..end] {
                for &v in &self.t[f as usize] {
                    lo = lo.min(self.p[v as usize]);
                    hi = hi.max(self.p[v as usize]);
                }
            }
            (lo, hi)
        } else {
            let mid = (first + end) / 2;
            let l = self.build(first, mid);
            let r = self.build(mid, end);
            let (nl, nr) = (&self.nodes[l as usize], &self.nodes[r as usize]);
            let bounds = (nl.lo.min(nr.lo), nl.hi.max(nr.hi));
            let n = &mut self.nodes[id as usize];
            n.first = l;
            n.count = 0;
            n.right = r;
            bounds
        };
        let n = &mut self.nodes[id as usize];
        n.lo = lo;
        n.hi = hi;
        id
    }

    /// Squared distance from `x` to the nearest input triangle, and that triangle.
    pub(super) fn nearest(&self, x: DVec3, stack: &mut Vec<u32>) -> (f64, u32) {
        let mut best = (f64::INFINITY, NONE);
        if self.nodes.is_empty() {
            return best;
        }
        stack.clear();
        stack.push(0);
        while let Some(i) = stack.pop() {
            let n = &self.nodes[i as usize];
            if (x.clamp(n.lo, n.hi) - x).length_squared() >= best.0 {
                continue;
            }
            if n.count > 0 {
                for &f in &self.order[n.first as usize..(n.first + n.count) as usize] {
                    let [a, b, c] = self.t[f as usize].map(|v| self.p[v as usize]);
                    let d = dist2_point_tri(x, a, b, c);
                    if d < best.0 || (d == best.0 && f < best.1) {
                        best = (d, f);
                    }
                }
            } else {
                // Nearer child last, so it is searched first.
                let (l, r) = (n.first, n.right);
                let dl = {
                    let m = &self.nodes[l as usize];
                    (x.clamp(m.lo, m.hi) - x).length_squared()
                };
                let dr = {
                    let m = &self.nodes[r as usize];
                    (x.clamp(m.lo, m.hi) - x).length_squared()
                };
                if dl <= dr {
                    stack.push(r);
                    stack.push(l);
                } else {
                    stack.push(l);
                    stack.push(r);
                }
            }
        }
        best
    }
}
