//! The input-to-simplified bound, over the whole input surface. Input
//! vertices are grouped into clusters (cells of a grid of side
//! `max_distance / 8`, one or two vertices each on meshes about as coarse as that).
//! Each cluster is filed under one coarse face with the exact distance of its
//! centre to it; a member's bound adds its distance to the centre. A collapse
//! moves one corner of each face around the kept vertex by a known amount,
//! and every point of such a face moves by at most that much, so the bounds
//! filed under it stay valid when increased by the accumulated movement
//! (`acc`): a face is recomputed only when its largest bound plus `acc` would
//! exceed `max_distance` ("lazy drift"); its clusters, and those of the two
//! vanishing faces, are then filed under the nearest new face (or one just
//! outside). Whole input triangles: the distance to one coarse triangle is
//! convex, so a triangle is within `max_i dist(T_i, g)` of the surface for
//! any face `g`; and the distance to the surface is 1-Lipschitz, so it is
//! within `max_i bound(T_i) + rho(T)` (`rho` the largest distance of a point
//! of `T` to its nearest corner). A triangle whose clusters all keep the
//! Lipschitz slack needs nothing more; the others are certified by convexity
//! on one face (their own, their corners', then every new or nearby face) and
//! filed under it with the same lazy drift. The reported value is recomputed
//! exactly on the final mesh: max over input triangles of
//! `min(Lipschitz, convexity)` with exact corner distances.

use super::*;

impl<'a> State<'a> {
    /// Faces just outside the region: across the rim edge of each new face.
    pub(super) fn prepare_outer(&mut self) {
        if self.scratch.outer_ready {
            return;
        }
        self.scratch.outer_ready = true;
        for s in 0..self.scratch.rfaces.len() {
            let [_, x, y] = self.scratch.rtri[s];
            // The face across the rim edge x -> y runs y -> x.
            if let Some([_, other]) = self.pm.edge_faces(x, y) {
                if self.filing.fd[other as usize].fstamp != self.scratch.stamp {
                    self.filing.fd[other as usize].fstamp = self.scratch.stamp;
                    self.filing.fd[other as usize].fslot =
                        OUTER_BIT | self.scratch.outer.len() as u32;
                    self.scratch.outer.push(other);
                    let geom = self.current_geom(other);
                    self.scratch.ogeom.push(geom);
                }
            }
        }
    }

    /// Reassigns the input vertices of the dead faces and of the changed
    /// faces whose drifted bounds no longer hold, each to the nearest new
    /// face (then to the faces just outside). False when one ends farther
    /// than `max_distance`.
    pub(super) fn reassign(&mut self) -> bool {
        let stamp = self.scratch.stamp;
        self.stats.evaluations += 1;
        self.scratch.aff.clear();
        self.scratch.aff_rep.clear();
        self.scratch.tface.clear();
        self.scratch.tdist.clear();
        self.scratch.tgood.clear();
        for k in 0..self.scratch.rfaces.len() + 2 {
            let f = if k < 2 {
                self.scratch.dead[k]
            } else if self.scratch.refresh[k - 2] {
                self.scratch.rfaces[k - 2]
            } else {
                continue;
            };
            if k >= 2 {
                self.stats.refreshed_faces += 1;
            }
            let mut p = self.filing.fd[f as usize].head;
            while p != NONE {
                self.stats.reassigned += 1;
                self.scratch.vstamp[p as usize] = stamp;
                self.scratch.vslot[p as usize] = self.scratch.aff.len() as u32;
                self.scratch.aff.push(p);
                self.scratch.aff_rep.push(self.clusters.crep[p as usize]);
                p = self.filing.next[p as usize];
            }
        }
        for i in 0..self.scratch.aff.len() {
            let p = self.scratch.aff[i];
            let x = self.clusters.ccenter[p as usize];
            let own = self.filing.assign[p as usize];
            let mut best = f64::INFINITY;
            let mut bf = NONE;
            let os = self.filing.fd[own as usize].fslot;
            if os != DEAD_SLOT {
                best = self.scratch.rgeom[os as usize].dist2(x);
                bf = own;
            }
            for s in 0..self.scratch.rfaces.len() {
                let f = self.scratch.rfaces[s];
                if f == own {
                    continue;
                }
                let g = &self.scratch.rgeom[s];
                // Pruned when a lower bound of the distance (to the plane,
                // to the bounding sphere) already reaches the best; the
                // plane first: it needs no square root.
                let plane = g.n.dot(x - g.a).abs();
                if plane > 0.0 && plane * plane >= best {
                    continue;
                }
                let sphere = (x - g.center).length() - g.radius;
                if sphere > 0.0 && sphere * sphere >= best {
                    continue;
                }
                let d = g.dist2(x);
                if d < best {
                    best = d;
                    bf = f;
                }
            }
            // Every member must stay within `max_d`: centre + radius.
            let room = (self.max_d - self.clusters.crad[p as usize]).max(0.0);
            if best > room * room {
                self.prepare_outer();
                for s in 0..self.scratch.outer.len() {
                    let d = self.scratch.ogeom[s].dist2(x);
                    if d < best {
                        best = d;
                        bf = self.scratch.outer[s];
                    }
                }
                if best.sqrt() + self.clusters.crad[p as usize] > self.max_d {
                    return false;
                }
            }
            let d = best.sqrt();
            self.scratch.tface.push(bf);
            self.scratch.tdist.push(d);
            self.scratch
                .tgood
                .push(d + self.clusters.csig[p as usize] <= self.max_d);
        }
        true
    }

    /// Face, distance bound and L-goodness of input vertex `q` after the
    /// evaluated collapse.
    #[inline]
    pub(super) fn after(&self, v: u32) -> (u32, f64, bool) {
        let q = self.clusters.cl[v as usize];
        let off = self.clusters.voff[v as usize];
        if self.scratch.vstamp[q as usize] == self.scratch.stamp {
            let i = self.scratch.vslot[q as usize] as usize;
            (
                self.scratch.tface[i],
                self.scratch.tdist[i] + off,
                self.scratch.tgood[i],
            )
        } else {
            let f = self.filing.assign[q as usize];
            let s = self.filing.fd[f as usize].fslot;
            let acc =
                if self.filing.fd[f as usize].fstamp == self.scratch.stamp && s & OUTER_BIT == 0 {
                    // A changed face that keeps its bases (not refreshed).
                    self.scratch.racc[s as usize]
                } else {
                    self.filing.fd[f as usize].acc
                };
            (
                f,
                self.filing.ebase[q as usize] + acc + off,
                self.filing.lgood[q as usize],
            )
        }
    }

    /// Certifies the input triangles that need it after the evaluated
    /// collapse: those certified on a dead or refreshed face, and those
    /// around a reassigned vertex that is no longer L-good. A triangle whose
    /// corners are all L-good needs nothing; the others are certified by
    /// convexity on one face `g`: `max_i dist(T_i, g) <= max_d`, `g` among
    /// its face (if it survives) and its corners' faces, then all new and
    /// outer faces.
    pub(super) fn reassign_triangles(&mut self) -> bool {
        let stamp = self.scratch.stamp;
        self.scratch.taff.clear();
        self.scratch.ttface.clear();
        self.scratch.ttval.clear();
        for k in 0..self.scratch.rfaces.len() + 2 {
            let f = if k < 2 {
                self.scratch.dead[k]
            } else if self.scratch.refresh[k - 2] {
                self.scratch.rfaces[k - 2]
            } else {
                continue;
            };
            let mut t = self.filing.fd[f as usize].thead;
            while t != NONE {
                self.filing.tstamp[t as usize] = stamp;
                self.scratch.taff.push(t);
                t = self.filing.tnext[t as usize];
            }
        }
        for i in 0..self.scratch.aff.len() {
            if self.scratch.tgood[i] {
                continue;
            }
            let c = self.scratch.aff[i] as usize;
            for m in self.clusters.cmem_off[c]..self.clusters.cmem_off[c + 1] {
                let p = self.clusters.cmem[m as usize] as usize;
                for &t in self.inp.vt.of(p as u32) {
                    if self.filing.tstamp[t as usize] != stamp
                        && self.filing.tassign[t as usize] == NONE
                    {
                        self.filing.tstamp[t as usize] = stamp;
                        self.scratch.taff.push(t);
                    }
                }
            }
        }
        for i in 0..self.scratch.taff.len() {
            let t = self.scratch.taff[i];
            let tri = self.inp.itris[t as usize];
            let c3 = tri.map(|q| self.after(q));
            if c3.iter().all(|x| x.2) {
                self.scratch.ttface.push(NONE);
                self.scratch.ttval.push(0.0);
                continue;
            }
            let c = c3.map(|x| (x.0, x.1));
            let own = self.filing.tassign[t as usize];
            let own = if own == NONE
                || self.filing.fd[own as usize].fstamp == stamp
                    && self.filing.fd[own as usize].fslot == DEAD_SLOT
            {
                NONE
            } else {
                own
            };
            let (cands, mut best, mut bf) = self.triangle_candidates(tri, c, own, self.max_d);
            if best > self.max_d {
                self.prepare_outer();
                for k in 0..self.scratch.rfaces.len() + self.scratch.outer.len() {
                    let g = if k < self.scratch.rfaces.len() {
                        self.scratch.rfaces[k]
                    } else {
                        self.scratch.outer[k - self.scratch.rfaces.len()]
                    };
                    if cands.contains(&g) {
                        continue;
                    }
                    let v = self.bound_on(tri, c, g, best);
                    if v < best {
                        best = v;
                        bf = g;
                    }
                }
                if best > self.max_d {
                    return false;
                }
            }
            self.scratch.ttface.push(bf);
            self.scratch.ttval.push(best);
        }
        true
    }

    /// The best of the candidate faces for input triangle `tri` (corners'
    /// faces and distances `c`): `own` (its previous face, or `NONE`) and
    /// its corners' faces, tried cheapest first (fewest corners whose
    /// distance must be computed); stops at the first bound `<= accept`.
    /// Returns the candidates, the bound and the face.
    pub(super) fn triangle_candidates(
        &self,
        tri: [u32; 3],
        c: [(u32, f64); 3],
        own: u32,
        accept: f64,
    ) -> ([u32; 4], f64, u32) {
        let cands = [c[0].0, c[1].0, c[2].0, own];
        if c[0].0 == c[1].0 && c[1].0 == c[2].0 {
            return (cands, c[0].1.max(c[1].1).max(c[2].1), c[0].0);
        }
        let mut order: [(u32, usize); 4] = [(0, 0); 4];
        let mut n = 0;
        for (j, &g) in cands.iter().enumerate() {
            if g == NONE || cands[..j].contains(&g) {
                continue;
            }
            let missing = c.iter().filter(|x| x.0 != g).count() as u32;
            order[n] = (missing, j);
            n += 1;
        }
        order[..n].sort_unstable();
        let (mut best, mut bf) = (f64::INFINITY, NONE);
        for &(_, j) in &order[..n] {
            let g = cands[j];
            let v = self.bound_on(tri, c, g, best);
            if v < best {
                best = v;
                bf = g;
                if best <= accept {
                    break;
                }
            }
        }
        (cands, best, bf)
    }

    /// `max_i dist(T_i, g)` for input triangle `tri` whose corners have
    /// (face, distance) `c`, with the geometry after the evaluated collapse;
    /// stops early (returning a value `>= stop`) once it reaches `stop`.
    pub(super) fn bound_on(&self, tri: [u32; 3], c: [(u32, f64); 3], g: u32, stop: f64) -> f64 {
        let mut val = 0.0f64;
        let mut geom = None;
        for k in 0..3 {
            let d = if c[k].0 == g {
                c[k].1
            } else {
                let gm = *geom.get_or_insert_with(|| self.geom_after(g));
                gm.dist2(self.inp.input[tri[k] as usize]).sqrt()
            };
            val = val.max(d);
            if val >= stop {
                return val;
            }
        }
        val
    }
}
