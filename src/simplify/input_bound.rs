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

impl Clusters {
    pub(super) fn new(inp: &Input, max_d: f64, threads: &Threads) -> Clusters {
        let (input, itris, vt, rho) = (inp.input, inp.itris, &inp.vt, &inp.rho);
        let n = input.len();
        let mut rho_v = vec![0.0f64; n];
        for (t, tri) in itris.iter().enumerate() {
            for &v in tri {
                rho_v[v as usize] = rho_v[v as usize].max(rho[t]);
            }
        }
        // Clusters: sort the used vertices by grid cell, then id.
        let cell = CLUSTER_CELL * max_d;
        let key = |p: DVec3| (p / cell).floor().as_i64vec3().to_array();
        // (The keys are computed once: `floor` inside the comparator was a
        // tenth of the whole setup.)
        let mut keyed: Vec<([i64; 3], u32)> = (0..n as u32)
            .filter(|&v| !vt.of(v).is_empty())
            .map(|v| (key(input[v as usize]), v))
            .collect();
        // (Unique keys, so any sort gives the same order.)
        threads.run(|| keyed.par_sort_unstable());
        let mut cl = vec![NONE; n];
        let mut cmem_off = vec![0u32];
        for (i, &(k, v)) in keyed.iter().enumerate() {
            if i > 0 && k != keyed[i - 1].0 {
                cmem_off.push(i as u32);
            }
            cl[v as usize] = (cmem_off.len() - 1) as u32;
        }
        let order: Vec<u32> = keyed.into_iter().map(|(_, v)| v).collect();
        cmem_off.push(order.len() as u32);
        let nc = cmem_off.len() - 1;
        let cmem = order;
        let mut ccenter = vec![DVec3::ZERO; nc];
        let mut crad = vec![0.0f64; nc];
        let mut csig = vec![0.0f64; nc];
        let mut crep = vec![NONE; nc];
        for c in 0..nc {
            let mem = &cmem[cmem_off[c] as usize..cmem_off[c + 1] as usize];
            let centre = if mem.len() == 1 {
                input[mem[0] as usize]
            } else {
                mem.iter().map(|&v| input[v as usize]).sum::<DVec3>() / mem.len() as f64
            };
            ccenter[c] = centre;
            let mut best = f64::INFINITY;
            for &v in mem {
                let o = (input[v as usize] - centre).length();
                crad[c] = crad[c].max(o);
                csig[c] = csig[c].max(o + rho_v[v as usize]);
                if o < best {
                    best = o;
                    crep[c] = v;
                }
            }
        }
        Clusters {
            cl,
            cmem_off,
            cmem,
            ccenter,
            crad,
            csig,
            crep,
        }
    }
}

impl Filing {
    pub(super) fn new(inp: &Input, clusters: &Clusters, max_d: f64) -> Filing {
        let (input, itris, vt) = (inp.input, inp.itris, &inp.vt);
        let Clusters {
            cl,
            ccenter,
            crad,
            csig,
            crep,
            ..
        } = clusters;
        let m = itris.len();
        let nc = ccenter.len();
        // Each cluster starts on the first face of its representative, at
        // the exact distance of its centre.
        let mut assign = vec![NONE; nc];
        let mut ebase = vec![0.0f64; nc];
        let mut lgood = vec![false; nc];
        let mut next = vec![NONE; nc];
        let mut head = vec![NONE; m];
        let mut top = vec![f64::NEG_INFINITY; m];
        for c in (0..nc).rev() {
            let r = crep[c] as usize;
            let f = vt.of(r as u32)[0];
            let [a, b, cc] = itris[f as usize].map(|w| input[w as usize]);
            let d = dist2_point_tri(ccenter[c], a, b, cc).sqrt();
            assign[c] = f;
            ebase[c] = d;
            lgood[c] = d + csig[c] <= max_d;
            next[c] = head[f as usize];
            head[f as usize] = c as u32;
            let t = &mut top[f as usize];
            *t = t.max(d + if lgood[c] { csig[c] } else { crad[c] });
        }
        // Each input triangle starts certified by the Lipschitz bound (its
        // corners are at distance 0) or, when a corner is not L-good, by
        // convexity on itself.
        let mut tassign = vec![NONE; m];
        let mut thead = vec![NONE; m];
        for (t, tri) in itris.iter().enumerate() {
            if tri.iter().any(|&v| !lgood[cl[v as usize] as usize]) {
                tassign[t] = t as u32;
                thead[t] = t as u32;
                top[t] = top[t].max(0.0);
            }
        }
        Filing {
            assign,
            ebase,
            lgood,
            next,
            fd: (0..m)
                .map(|f| FaceData {
                    acc: 0.0,
                    top: top[f],
                    fbound: 0.0,
                    head: head[f],
                    thead: thead[f],
                    fstamp: 0,
                    fslot: 0,
                })
                .collect(),
            tassign,
            tbase: vec![0.0; m],
            tnext: vec![NONE; m],
            tstamp: vec![0; m],
        }
    }

    /// Faces just outside the region: across the rim edge of each new face.
    pub(super) fn prepare_outer(&mut self, scratch: &mut Scratch, mesh: &CoarseMesh) {
        if scratch.outer_ready {
            return;
        }
        scratch.outer_ready = true;
        for s in 0..scratch.rfaces.len() {
            let [_, x, y] = scratch.rtri[s];
            // The face across the rim edge x -> y runs y -> x.
            if let Some([_, other]) = mesh.pm.edge_faces(x, y) {
                if self.fd[other as usize].fstamp != scratch.stamp {
                    self.fd[other as usize].fstamp = scratch.stamp;
                    self.fd[other as usize].fslot = OUTER_BIT | scratch.outer.len() as u32;
                    scratch.outer.push(other);
                    let geom = mesh.geom(other);
                    scratch.ogeom.push(geom);
                }
            }
        }
    }

    /// Reassigns the input vertices of the dead faces and of the changed
    /// faces whose drifted bounds no longer hold, each to the nearest new
    /// face (then to the faces just outside). False when one ends farther
    /// than `max_distance`.
    pub(super) fn reassign(
        &mut self,
        clusters: &Clusters,
        scratch: &mut Scratch,
        mesh: &CoarseMesh,
        max_d: f64,
        stats: &mut SimplifyStats,
    ) -> bool {
        let stamp = scratch.stamp;
        stats.evaluations += 1;
        scratch.aff.clear();
        scratch.aff_rep.clear();
        scratch.tface.clear();
        scratch.tdist.clear();
        scratch.tgood.clear();
        for k in 0..scratch.rfaces.len() + 2 {
            let f = if k < 2 {
                scratch.dead[k]
            } else if scratch.refresh[k - 2] {
                scratch.rfaces[k - 2]
            } else {
                continue;
            };
            if k >= 2 {
                stats.refreshed_faces += 1;
            }
            let mut p = self.fd[f as usize].head;
            while p != NONE {
                stats.reassigned += 1;
                scratch.vstamp[p as usize] = stamp;
                scratch.vslot[p as usize] = scratch.aff.len() as u32;
                scratch.aff.push(p);
                scratch.aff_rep.push(clusters.crep[p as usize]);
                p = self.next[p as usize];
            }
        }
        for i in 0..scratch.aff.len() {
            let p = scratch.aff[i];
            let x = clusters.ccenter[p as usize];
            let own = self.assign[p as usize];
            let mut best = f64::INFINITY;
            let mut bf = NONE;
            let os = self.fd[own as usize].fslot;
            if os != DEAD_SLOT {
                best = scratch.rgeom[os as usize].dist2(x);
                bf = own;
            }
            for s in 0..scratch.rfaces.len() {
                let f = scratch.rfaces[s];
                if f == own {
                    continue;
                }
                let g = &scratch.rgeom[s];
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
            let room = (max_d - clusters.crad[p as usize]).max(0.0);
            if best > room * room {
                self.prepare_outer(scratch, mesh);
                for s in 0..scratch.outer.len() {
                    let d = scratch.ogeom[s].dist2(x);
                    if d < best {
                        best = d;
                        bf = scratch.outer[s];
                    }
                }
                if best.sqrt() + clusters.crad[p as usize] > max_d {
                    return false;
                }
            }
            let d = best.sqrt();
            scratch.tface.push(bf);
            scratch.tdist.push(d);
            scratch.tgood.push(d + clusters.csig[p as usize] <= max_d);
        }
        true
    }

    /// Face, distance bound and L-goodness of input vertex `q` after the
    /// evaluated collapse.
    #[inline]
    pub(super) fn after(
        &self,
        input: &[DVec3],
        clusters: &Clusters,
        scratch: &Scratch,
        v: u32,
    ) -> (u32, f64, bool) {
        let q = clusters.cl[v as usize];
        // The member's distance to its cluster's centre, as the clusters
        // were built ([`Clusters::new`]): recomputed rather than stored (8
        // bytes per input vertex, 6.4 MB at 799,506 vertices).
        let off = (input[v as usize] - clusters.ccenter[q as usize]).length();
        if scratch.vstamp[q as usize] == scratch.stamp {
            let i = scratch.vslot[q as usize] as usize;
            (scratch.tface[i], scratch.tdist[i] + off, scratch.tgood[i])
        } else {
            let f = self.assign[q as usize];
            let s = self.fd[f as usize].fslot;
            let acc = if self.fd[f as usize].fstamp == scratch.stamp && s & OUTER_BIT == 0 {
                // A changed face that keeps its bases (not refreshed).
                scratch.racc[s as usize]
            } else {
                self.fd[f as usize].acc
            };
            (
                f,
                self.ebase[q as usize] + acc + off,
                self.lgood[q as usize],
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
    pub(super) fn reassign_triangles(
        &mut self,
        inp: &Input,
        clusters: &Clusters,
        scratch: &mut Scratch,
        mesh: &CoarseMesh,
        max_d: f64,
    ) -> bool {
        let stamp = scratch.stamp;
        scratch.taff.clear();
        scratch.ttface.clear();
        scratch.ttval.clear();
        for k in 0..scratch.rfaces.len() + 2 {
            let f = if k < 2 {
                scratch.dead[k]
            } else if scratch.refresh[k - 2] {
                scratch.rfaces[k - 2]
            } else {
                continue;
            };
            let mut t = self.fd[f as usize].thead;
            while t != NONE {
                self.tstamp[t as usize] = stamp;
                scratch.taff.push(t);
                t = self.tnext[t as usize];
            }
        }
        for i in 0..scratch.aff.len() {
            if scratch.tgood[i] {
                continue;
            }
            let c = scratch.aff[i] as usize;
            for m in clusters.cmem_off[c]..clusters.cmem_off[c + 1] {
                let p = clusters.cmem[m as usize] as usize;
                for &t in inp.vt.of(p as u32) {
                    if self.tstamp[t as usize] != stamp && self.tassign[t as usize] == NONE {
                        self.tstamp[t as usize] = stamp;
                        scratch.taff.push(t);
                    }
                }
            }
        }
        for i in 0..scratch.taff.len() {
            let t = scratch.taff[i];
            let tri = inp.itris[t as usize];
            let c3 = tri.map(|q| self.after(inp.input, clusters, scratch, q));
            if c3.iter().all(|x| x.2) {
                scratch.ttface.push(NONE);
                scratch.ttval.push(0.0);
                continue;
            }
            let c = c3.map(|x| (x.0, x.1));
            let own = self.tassign[t as usize];
            let own = if own == NONE
                || self.fd[own as usize].fstamp == stamp && self.fd[own as usize].fslot == DEAD_SLOT
            {
                NONE
            } else {
                own
            };
            let faces = FacesAfter {
                mesh,
                fd: &self.fd,
                scratch,
            };
            let (cands, mut best, mut bf) =
                faces.triangle_candidates(inp.input, tri, c, own, max_d);
            if best > max_d {
                self.prepare_outer(scratch, mesh);
                for k in 0..scratch.rfaces.len() + scratch.outer.len() {
                    let g = if k < scratch.rfaces.len() {
                        scratch.rfaces[k]
                    } else {
                        scratch.outer[k - scratch.rfaces.len()]
                    };
                    if cands.contains(&g) {
                        continue;
                    }
                    let faces = FacesAfter {
                        mesh,
                        fd: &self.fd,
                        scratch,
                    };
                    let v = faces.bound_on(inp.input, tri, c, g, best);
                    if v < best {
                        best = v;
                        bf = g;
                    }
                }
                if best > max_d {
                    return false;
                }
            }
            scratch.ttface.push(bf);
            scratch.ttval.push(best);
        }
        true
    }
}

impl FacesAfter<'_> {
    /// The best of the candidate faces for input triangle `tri` (corners'
    /// faces and distances `c`): `own` (its previous face, or `NONE`) and
    /// its corners' faces, tried cheapest first (fewest corners whose
    /// distance must be computed); stops at the first bound `<= accept`.
    /// Returns the candidates, the bound and the face.
    pub(super) fn triangle_candidates(
        &self,
        input: &[DVec3],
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
            let v = self.bound_on(input, tri, c, g, best);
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
    pub(super) fn bound_on(
        &self,
        input: &[DVec3],
        tri: [u32; 3],
        c: [(u32, f64); 3],
        g: u32,
        stop: f64,
    ) -> f64 {
        let mut val = 0.0f64;
        let mut geom = None;
        for k in 0..3 {
            let d = if c[k].0 == g {
                c[k].1
            } else {
                let gm = *geom.get_or_insert_with(|| self.geom(g));
                gm.dist2(input[tri[k] as usize]).sqrt()
            };
            val = val.max(d);
            if val >= stop {
                return val;
            }
        }
        val
    }
}

impl Filing {
    /// Files, once the evaluated collapse is committed, the reassigned
    /// clusters and input triangles under their new faces, with the drift
    /// of the changed faces and the new faces' simplified-to-input bounds.
    pub(super) fn file_reassigned(&mut self, clusters: &Clusters, scratch: &Scratch) {
        for k in 0..scratch.rfaces.len() + 2 {
            let (f, refresh) = if k < 2 {
                (scratch.dead[k], true)
            } else {
                (scratch.rfaces[k - 2], scratch.refresh[k - 2])
            };
            if refresh {
                let f = f as usize;
                self.fd[f].head = NONE;
                self.fd[f].thead = NONE;
                self.fd[f].acc = 0.0;
                self.fd[f].top = f64::NEG_INFINITY;
            } else {
                self.fd[f as usize].acc = scratch.racc[k - 2];
            }
        }
        for i in 0..scratch.aff.len() {
            let p = scratch.aff[i] as usize;
            let f = scratch.tface[i] as usize;
            let e = scratch.tdist[i] - self.fd[f].acc;
            self.assign[p] = f as u32;
            self.ebase[p] = e;
            self.lgood[p] = scratch.tgood[i];
            let extra = if scratch.tgood[i] {
                clusters.csig[p]
            } else {
                clusters.crad[p]
            };
            self.fd[f].top = self.fd[f].top.max(e + extra);
            self.next[p] = self.fd[f].head;
            self.fd[f].head = p as u32;
        }
        for s in 0..scratch.rfaces.len() {
            self.fd[scratch.rfaces[s] as usize].fbound = scratch.rbound[s];
        }
        for i in 0..scratch.taff.len() {
            let t = scratch.taff[i] as usize;
            let f = scratch.ttface[i];
            self.tassign[t] = f;
            if f != NONE {
                let f = f as usize;
                let e = scratch.ttval[i] - self.fd[f].acc;
                self.tbase[t] = e;
                self.fd[f].top = self.fd[f].top.max(e);
                self.tnext[t] = self.fd[f].thead;
                self.fd[f].thead = t as u32;
            }
        }
    }
}
