//! The simplified-to-input bound: every point of every new face, certified,
//! except where that would cost too much. The bound at a point is its distance to
//! an actual input vertex or triangle, found by a greedy walk on the input
//! mesh from a nearby vertex and the exact distance to the triangles around
//! where it ends. A new face is certified whole when the star of the kept
//! vertex fits in the ball of radius `max_distance - bound(K)` around it, or
//! when all its corners are within `max_distance` of one input triangle
//! (convexity); otherwise it is split 1-to-4 recursively, a piece being
//! certified by convexity on one input triangle or by `bound(centroid) + r <=
//! max_distance` (`r` the centroid-to-corner radius, Lipschitz). Pieces of
//! radius `max_distance / 8`, and past `CERTIFY_PIECES` = 64 pieces per face
//! pieces of radius `max_distance / 4`, are accepted on their centroid's bound
//! alone: only there is this direction a sampling (an approximation). Each
//! face keeps the bound it was certified with (0 for an input face, which is
//! part of the input; flagged when it used such samples). The reported value
//! is, per final face, the smaller of that bound and a rigorous
//! branch-and-bound re-measurement (exact nearest input triangles from a
//! bounding-volume hierarchy, to within 2% of `max_distance`, at most
//! `FINAL_PIECES` pieces per face), maximized over the faces: a true upper
//! bound, except on a face whose re-measurement ran out of pieces and whose
//! certificate used samples (then the certificate's value).

use super::*;

impl Input<'_> {
    /// The neighbours of input vertex `v`: the corner after `v` in each of
    /// its faces, in the order of `vt` (each neighbour once, as the mesh is
    /// a closed oriented manifold). Read from the triangles rather than
    /// kept: 4 bytes per face-corner fewer while the collapses run.
    #[inline]
    fn neighbours(&self, v: u32) -> impl Iterator<Item = u32> + '_ {
        self.vt
            .of(v)
            .iter()
            .map(move |&f| ProgressiveMesh::opposite_edge(self.itris[f as usize], v).0)
    }

    /// An upper bound of `dist(x, input)^2`, with the input vertex and the
    /// input triangle (or `NONE`) it was found from. Starts from `start`
    /// (the previous sample's vertex) or, without one, from the nearest of
    /// the candidate vertices; walks the input mesh to a local minimum of
    /// the vertex distance; when that is above `limit2`, takes the exact
    /// distance to the input triangles around the vertex reached. When the
    /// result is above `retry2`, retries from the candidates, also with the
    /// triangles around the neighbours of the vertex reached.
    pub(super) fn sample_bound2_retry(
        &self,
        x: DVec3,
        start: u32,
        lists: &[&[u32]],
        extra: &[u32],
        limit2: f64,
        retry2: f64,
    ) -> (f64, u32, u32) {
        let d2 = |p: u32| (self.input[p as usize] - x).length_squared();
        let mut from_start = start != NONE;
        let mut bp = start;
        let mut overall = (f64::INFINITY, NONE, NONE);
        loop {
            if !from_start {
                bp = NONE;
                let mut best = f64::INFINITY;
                for &p in lists.iter().flat_map(|l| l.iter()).chain(extra) {
                    let d = d2(p);
                    if d < best {
                        best = d;
                        bp = p;
                    }
                }
                if bp == NONE {
                    return overall;
                }
            }
            // Greedy walk on the input vertices.
            let mut best = d2(bp);
            let mut bt = NONE;
            loop {
                let cur = bp;
                for w in self.neighbours(cur) {
                    let d = d2(w);
                    if d < best {
                        best = d;
                        bp = w;
                    }
                }
                if bp == cur {
                    break;
                }
            }
            if best > limit2 {
                let (d, t) = self.ring_tri_dist2(x, bp, limit2);
                if d < best {
                    (best, bt) = (d, t);
                }
                if best > limit2 && !from_start {
                    for w in self.neighbours(bp) {
                        let (d, t) = self.ring_tri_dist2(x, w, limit2);
                        if d < best {
                            (best, bt) = (d, t);
                        }
                        if best <= limit2 {
                            break;
                        }
                    }
                }
            }
            if best < overall.0 {
                overall = (best, bp, bt);
            }
            if best <= retry2.max(limit2) || !from_start {
                return overall;
            }
            from_start = false;
        }
    }

    /// Smallest squared distance from `x` to the input triangles around `v`,
    /// and that triangle (stops once at most `limit2`).
    pub(super) fn ring_tri_dist2(&self, x: DVec3, v: u32, limit2: f64) -> (f64, u32) {
        let mut best = (f64::INFINITY, NONE);
        for &t in self.vt.of(v) {
            let d = self.tri_dist2(x, t);
            if d < best.0 {
                best = (d, t);
                if d <= limit2 {
                    break;
                }
            }
        }
        best
    }

    #[inline]
    pub(super) fn tri_dist2(&self, x: DVec3, t: u32) -> f64 {
        let [a, b, c] = self.itris[t as usize].map(|w| self.input[w as usize]);
        dist2_point_tri(x, a, b, c)
    }

    /// Certifies that every point of the triangle is within `max_distance`
    /// of the input, by adaptive subdivision, and returns the bound reached
    /// (the largest certificate of a piece; negated when some pieces were
    /// accepted on their sample alone). A (sub)triangle is certified when (a)
    /// its corners are all within `max_distance` of one input triangle (the
    /// distance to a triangle is convex), trying the one found for its parent
    /// first; or (b) the bound `d` at its centroid plus the largest distance
    /// `r` from the centroid to a corner is at most `max_distance` (the
    /// distance to the input is 1-Lipschitz). Otherwise it is split into 4.
    /// Pieces of radius `max_distance / 8`, and past `CERTIFY_PIECES` pieces
    /// those of radius `APPROX_LEAF * max_distance`, are accepted when their
    /// centroid's bound is within `max_distance`. A centroid farther than
    /// `max_distance` fails (`None`).
    pub(super) fn certify_triangle(
        &self,
        tri: [DVec3; 3],
        near: &mut u32,
        lists: &[&[u32]],
        extra: &[u32],
        stack: &mut Vec<([DVec3; 3], u8, u32)>,
        max_d: f64,
    ) -> Option<f64> {
        let r0 = corner_radius(tri).1;
        let max_depth = depth_for(r0, max_d / 8.0);
        stack.clear();
        stack.push((tri, 0, NONE));
        let max2 = max_d * max_d;
        // The convexity certificate on input triangle `it`, squared.
        let conv = |t: &[DVec3; 3], it: u32| {
            if it == NONE {
                return f64::INFINITY;
            }
            let mut m = 0.0f64;
            for &c in t {
                m = m.max(self.tri_dist2(c, it));
                if m > max2 {
                    break;
                }
            }
            m
        };
        let mut reached = 0.0f64;
        let mut pieces = 0u32;
        let mut approx = false;
        let r_leaf_cheap = max_d * APPROX_LEAF;
        while let Some((t, depth, parent_tri)) = stack.pop() {
            pieces += 1;
            let c = conv(&t, parent_tri);
            if c <= max2 {
                reached = reached.max(c.sqrt());
                continue;
            }
            let (x, r) = corner_radius(t);
            let mut found = parent_tri;
            if r < 4.0 * max_d {
                let slack = (max_d - r).max(0.0);
                let (d2, p, it) =
                    self.sample_bound2_retry(x, *near, lists, extra, slack * slack, max2);
                if p != NONE {
                    *near = p;
                }
                if d2 > max2 {
                    return None;
                }
                if d2 <= slack * slack {
                    reached = reached.max(d2.sqrt() + r);
                    continue;
                }
                // Past the budget, small pieces are accepted on their sample
                // alone (the approximate part of this bound).
                if pieces > CERTIFY_PIECES && r <= r_leaf_cheap {
                    reached = reached.max(d2.sqrt());
                    approx = true;
                    continue;
                }
                if it != NONE && it != parent_tri {
                    let c = conv(&t, it);
                    if c <= max2 {
                        reached = reached.max(c.sqrt());
                        continue;
                    }
                    found = it;
                }
            }
            if depth >= max_depth {
                // The smallest pieces: accepted on their sample alone.
                approx = true;
                continue;
            }
            push_children(stack, t, depth, found);
        }
        // An approximate certificate is recorded negated.
        let b = reached.min(max_d);
        Some(if approx { -b } else { b })
    }
}

/// Certifies every new face (closed triangle) within `max_distance` of
/// the input; see [`Input::certify_triangle`].
pub(super) fn check_samples(
    inp: &Input,
    clusters: &Clusters,
    filing: &Filing,
    scratch: &mut Scratch,
    max_d: f64,
    kept: u32,
    removed: u32,
) -> bool {
    let max_d2 = max_d * max_d;
    let nr = scratch.rfaces.len();
    // Candidate start vertices per new face: the reassigned vertices it
    // receives, and the first ones of its list when it keeps it.
    scratch.bucket_off.clear();
    scratch.bucket_off.resize(nr + 1, 0);
    for &f in &scratch.tface {
        let s = filing.fd[f as usize].fslot;
        if s & OUTER_BIT == 0 {
            scratch.bucket_off[s as usize + 1] += 1;
        }
    }
    for s in 0..nr {
        let mut extra = 0;
        if !scratch.refresh[s] {
            let mut p = filing.fd[scratch.rfaces[s] as usize].head;
            while p != NONE && extra < LIST_CANDIDATES {
                extra += 1;
                p = filing.next[p as usize];
            }
        }
        scratch.bucket_off[s + 1] += scratch.bucket_off[s] + extra;
    }
    scratch.bucket.clear();
    scratch.bucket.resize(scratch.bucket_off[nr] as usize, 0);
    scratch.nbr.clear();
    scratch.nbr.extend_from_slice(&scratch.bucket_off[..nr]);
    for i in 0..scratch.aff.len() {
        let s = filing.fd[scratch.tface[i] as usize].fslot;
        if s & OUTER_BIT == 0 {
            let k = &mut scratch.nbr[s as usize];
            scratch.bucket[*k as usize] = scratch.aff_rep[i];
            *k += 1;
        }
    }
    for s in 0..nr {
        if !scratch.refresh[s] {
            let mut p = filing.fd[scratch.rfaces[s] as usize].head;
            while p != NONE && scratch.nbr[s] < scratch.bucket_off[s + 1] {
                scratch.bucket[scratch.nbr[s] as usize] = clusters.crep[p as usize];
                scratch.nbr[s] += 1;
                p = filing.next[p as usize];
            }
        }
    }
    // The whole star at once: every new face has the new vertex K and two
    // rim vertices as corners, so it lies in the ball around K through
    // the farthest rim vertex, and it is certified when K's bound plus
    // that radius is at most `max_distance` (or, by convexity, when every
    // corner is within `max_distance` of the input triangle found for K).
    let Some(k_pos) = scratch.rgeom.first().map(|g| g.a) else {
        return true;
    };
    let star_r = scratch
        .rgeom
        .iter()
        .map(|g| (g.b - k_pos).length_squared())
        .fold(0.0, f64::max)
        .sqrt();
    let slack = (max_d - star_r).max(0.0);
    // The kept vertex's input position is an input point: often enough.
    let direct = (k_pos - inp.input[kept as usize]).length();
    if direct <= slack {
        scratch.rbound.clear();
        scratch.rbound.resize(nr, direct + star_r);
        return true;
    }
    let (d2, mut near, it) = inp.sample_bound2_retry(
        k_pos,
        kept,
        &[&scratch.aff_rep, &scratch.bucket],
        &[kept, removed],
        slack * slack,
        max_d2,
    );
    if d2 > max_d2 {
        return false;
    }
    scratch.rbound.clear();
    let mut star = f64::INFINITY;
    if d2 <= slack * slack {
        star = d2.sqrt() + star_r;
    }
    if it != NONE {
        let conv = scratch
            .rgeom
            .iter()
            .map(|g| inp.tri_dist2(g.b, it))
            .fold(inp.tri_dist2(k_pos, it), f64::max);
        if conv <= max_d2 {
            star = star.min(conv.sqrt());
        }
    }
    if star <= max_d {
        scratch.rbound.resize(nr, star);
        return true;
    }
    let mut stack = std::mem::take(&mut scratch.stack);
    let mut ok = true;
    for s in 0..nr {
        let g = scratch.rgeom[s];
        let [_, a_id, b_id] = scratch.rtri[s];
        let own =
            &scratch.bucket[scratch.bucket_off[s] as usize..scratch.bucket_off[s + 1] as usize];
        let lists: [&[u32]; 2] = [
            own,
            if own.is_empty() {
                &scratch.aff_rep
            } else {
                &[]
            },
        ];
        match inp.certify_triangle(
            [g.a, g.b, g.c],
            &mut near,
            &lists,
            &[kept, removed, a_id, b_id],
            &mut stack,
            max_d,
        ) {
            Some(b) => scratch.rbound.push(b),
            None => {
                ok = false;
                break;
            }
        }
    }
    scratch.stack = stack;
    ok
}
