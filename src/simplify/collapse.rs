//! The Garland-Heckbert core: the state built from the input, the queue of
//! candidate collapses, the link condition and the checks of one collapse,
//! and its commit.
//!
//! Candidates. One per edge. The new position is the optimum of the
//! summed quadric (3x3 solve) when the matrix is well conditioned
//! (`det >= COND_MIN * trace^3`) and the optimum lies within one edge
//! length of the midpoint; otherwise, and as successive fallbacks when the
//! optimum is refused by the checks below, the two endpoints and the
//! midpoint in order of quadric error (each fallback is queued again with
//! its own cost, so the queue order stays exact). With free placement both
//! directions of the half-edge collapse give the same coarse surface and
//! the same link condition, so the direction only decides which id
//! survives: the endpoint nearer the new position (ties: smaller id); at an
//! endpoint placement it is a plain half-edge collapse. Every collapse is
//! recorded by [`ProgressiveMesh::collapse`]; the kept vertex's position is
//! updated.
//!
//! Refusals. A popped candidate is refused when it breaks the link
//! condition or would go below a tetrahedron (the condition of
//! [`ProgressiveMesh::can_collapse`], evaluated in linear time and checked
//! against it in debug builds); when a face around the new position turns
//! its normal by more than `MAX_NORMAL_TURN_DEG` = 60 degrees against the same
//! face before the collapse (every fold-over does); when a new face would be
//! a sliver worse than both `MIN_QUALITY` = 0.1 and the worst face it
//! replaces (`q = 4 sqrt(3) area / sum of squared edges`, 1 for equilateral,
//! 0.1 is about 20 : 1; a collapse that does not worsen an existing sliver
//! may pass); when a new face is degenerate (exact collinearity, so the
//! coarse mesh passes `Mesh::new`); or when one of the two Hausdorff bounds
//! ([`super::input_bound`], [`super::simplified_bound`]) would exceed `max_distance`. A refused edge is parked and queued
//! again when its neighbourhood changes (a later collapse keeps one of its
//! ends or a neighbour of one). Simplification stops when the queue is empty.

use super::*;

impl<'a> State<'a> {
    pub(super) fn new(
        input: &'a [DVec3],
        itris: &'a [[u32; 3]],
        pm: ProgressiveMesh,
        max_d: f64,
        threads: &Threads,
    ) -> State<'a> {
        let n = input.len();
        let quad = vertex_quadrics(input, itris);
        let inp = Input::new(input, itris, threads);
        let clusters = Clusters::new(&inp, max_d, threads);
        let filing = Filing::new(&inp, &clusters, max_d);
        let nc = clusters.ccenter.len();
        let changed = (0..n as u32)
            .map(|v| if pm.is_vertex_alive(v) { 0 } else { u32::MAX })
            .collect();
        let mut st = State {
            inp,
            mesh: CoarseMesh {
                pm,
                pos: input.to_vec(),
            },
            quad,
            queue: Queue {
                heap: Heap::default(),
                changed,
                clock: 0,
            },
            link: LinkMarks {
                nstamp: vec![0; n],
                nclock: 0,
            },
            parked: Parked {
                lists: HashMap::new(),
                has_parked: vec![false; n],
            },
            max_d,
            stats: SimplifyStats::default(),
            clusters,
            filing,
            scratch: Scratch {
                vstamp: vec![0; nc],
                vslot: vec![0; nc],
                dead: [NONE; 2],
                ..Scratch::default()
            },
        };
        // Room for the queue at its largest (the stale entries are dropped
        // past `4 * alive + 1024`, a few pushes later), so that it never
        // reallocates: doubling it was a tenth of the peak memory.
        let capacity = 4 * st.mesh.pm.alive_vertices() + HEAP_SLACK;
        let entries = first_entries(&st.queue, &st.quad, &st.mesh.pos, itris, capacity, threads);
        st.queue.heap = Heap::from_vec(entries);
        st
    }

    pub(super) fn run(&mut self, progress: &mut Progress) -> Result<()> {
        let n0 = self.mesh.pm.alive_vertices() as f64;
        while let Some(e) = self.queue.heap.pop() {
            self.stats.pops += 1;
            // Drop the stale entries once they outnumber the live edges.
            if self.queue.heap.len() > 4 * self.mesh.pm.alive_vertices() + 1024 {
                self.queue.drop_stale(&self.mesh.pm);
            }
            if self.stats.pops % PROGRESS_EVERY == 0 {
                let done = 1.0 - self.mesh.pm.alive_vertices() as f64 / n0;
                progress.report(Stage::Simplify, done)?;
            }
            // Two stages: the next entry's face lists were asked for at the
            // previous pop; now their faces' corners; and the lists of the
            // entry after it (the best child of the root).
            if let Some(next) = self.queue.heap.0.first() {
                prefetch_vertex(&self.mesh, &self.queue.changed, &self.quad, next.a);
                prefetch_vertex(&self.mesh, &self.queue.changed, &self.quad, next.b);
                prefetch_ring(&self.mesh, next.a);
                prefetch_ring(&self.mesh, next.b);
                let kids = &self.queue.heap.0
                    [1.min(self.queue.heap.0.len())..5.min(self.queue.heap.0.len())];
                if let Some(second) = kids.iter().max() {
                    prefetch_vertex(&self.mesh, &self.queue.changed, &self.quad, second.a);
                    prefetch_vertex(&self.mesh, &self.queue.changed, &self.quad, second.b);
                }
            }
            let (a, b) = (e.a, e.b);
            let stage = e.stage();
            if !self.queue.valid(&self.mesh.pm, &e) {
                self.stats.stale += 1;
                continue;
            }
            let fast = if stage == 0 {
                optimal_placement(&self.quad, &self.mesh.pos, a, b)
            } else {
                None
            };
            let pl = match fast {
                // Only the length and the optimal flag are used below.
                Some((x, c)) => Placements {
                    pos: [x; 4],
                    cost: [c; 4],
                    optimal: true,
                    len: 4,
                },
                None => placements(&self.quad, &self.mesh.pos, a, b),
            };
            let target = pl.pos[stage];
            let (pa, pb) = (self.mesh.pos[a as usize], self.mesh.pos[b as usize]);
            let da = (pa - target).length_squared();
            let db = (pb - target).length_squared();
            let (kept, removed) = if da < db || (da == db && a < b) {
                (a, b)
            } else {
                (b, a)
            };
            let link_ok = self.link.link_condition(&self.mesh.pm, removed, kept);
            debug_assert_eq!(link_ok, self.mesh.pm.can_collapse(removed, kept));
            if !link_ok {
                // The link condition only changes with the neighbourhood: park.
                self.stats.rejected_link += 1;
                self.parked.park(a, b);
                continue;
            }
            match self.evaluate(removed, kept, target) {
                Verdict::Ok => {
                    if pl.optimal && stage == 0 {
                        self.stats.optimal_placements += 1;
                    } else {
                        self.stats.fallback_placements += 1;
                    }
                    self.commit(removed, kept, target);
                }
                v => {
                    match v {
                        Verdict::Fold => self.stats.rejected_fold += 1,
                        Verdict::Quality => self.stats.rejected_quality += 1,
                        Verdict::InputTooFar => self.stats.rejected_input_to_simplified += 1,
                        Verdict::SimplifiedTooFar => self.stats.rejected_simplified_to_input += 1,
                        Verdict::Ok => {}
                    }
                    if stage + 1 < pl.len {
                        self.queue.push(&self.quad, &self.mesh.pos, a, b, stage + 1);
                    } else {
                        self.parked.park(a, b);
                    }
                }
            }
        }
        progress.report(Stage::Simplify, 1.0)?;
        Ok(())
    }

    pub(super) fn evaluate(&mut self, removed: u32, kept: u32, target: DVec3) -> Verdict {
        self.scratch.next_stamp(&mut self.filing);
        if let Err(v) = gather_new_faces(
            &self.mesh,
            &mut self.filing.fd,
            &mut self.scratch,
            removed,
            kept,
            target,
            self.max_d,
        ) {
            return v;
        }
        if !self.filing.reassign(
            &self.clusters,
            &mut self.scratch,
            &self.mesh,
            self.max_d,
            &mut self.stats,
        ) || !self.filing.reassign_triangles(
            &self.inp,
            &self.clusters,
            &mut self.scratch,
            &self.mesh,
            self.max_d,
        ) {
            return Verdict::InputTooFar;
        }
        if !simplified_bound::check_samples(
            &self.inp,
            &self.clusters,
            &self.filing,
            &mut self.scratch,
            self.max_d,
            kept,
            removed,
        ) {
            return Verdict::SimplifiedTooFar;
        }
        Verdict::Ok
    }

    pub(super) fn commit(&mut self, removed: u32, kept: u32, target: DVec3) {
        self.mesh.pm.collapse(removed, kept);
        self.stats.collapses += 1;
        self.mesh.pos[kept as usize] = target;
        self.quad[kept as usize] = self.quad[kept as usize].add(&self.quad[removed as usize]);
        self.queue.clock += 1;
        self.queue.changed[kept as usize] = self.queue.clock;
        self.queue.changed[removed as usize] = u32::MAX;
        self.filing.file_reassigned(&self.clusters, &self.scratch);
        // Neighbours of the kept vertex, sorted (deterministic push order).
        self.scratch.nbr.clear();
        for &f in self.mesh.pm.faces_of(kept) {
            for w in self.mesh.pm.tri(f) {
                if w != kept {
                    self.scratch.nbr.push(w);
                }
            }
        }
        self.scratch.nbr.sort_unstable();
        self.scratch.nbr.dedup();
        let nbr = std::mem::take(&mut self.scratch.nbr);
        for &w in &nbr {
            prefetch_quadric(&self.quad, w);
        }
        for &w in &nbr {
            self.queue.push(&self.quad, &self.mesh.pos, kept, w, 0);
        }
        // Parked edges of the changed neighbourhood get another chance.
        // (The kept vertex's own edges were all just queued.)
        self.unpark(removed, false, NONE);
        self.unpark(kept, false, NONE);
        for &w in &nbr {
            self.unpark(w, true, kept);
        }
        self.scratch.nbr = nbr;
    }

    /// Empties the parked list of `x` (and the partners' entries). With
    /// `requeue`, queues those edges again, except the one to `skip`.
    pub(super) fn unpark(&mut self, x: u32, requeue: bool, skip: u32) {
        let State {
            parked,
            mesh,
            stats,
            queue,
            quad,
            ..
        } = self;
        parked.unpark(x, |y| {
            if requeue && y != skip && mesh.pm.is_vertex_alive(y) {
                stats.retries += 1;
                queue.push(quad, &mesh.pos, x, y, 0);
            }
        });
    }

    // ------------------------------------------------------------ final measures

    /// Frees what only the collapse loop needs (the queue, the quadrics, the
    /// parked lists, the input adjacency of the walks), before the final
    /// measurement allocates its BVH: it lowers the peak memory.
    pub(super) fn release_loop_buffers(&mut self) {
        self.queue.heap = Heap::default();
        self.quad = Vec::new();
        self.parked.lists = HashMap::new();
        self.parked.has_parked = Vec::new();
        self.queue.changed = Vec::new();
        self.link.nstamp = Vec::new();
        self.inp.vt = VertexFaces::default();
        self.scratch.bucket = Vec::new();
        self.scratch.stack = Vec::new();
    }
}

/// The first candidate of every edge, in the order of a walk over the
/// faces (each edge `(a, b)` at the face where `a < b`), in a vector of
/// `capacity` or more. The chunks of faces are evaluated in parallel, each
/// into its own part of the vector, in place: no second copy of the
/// candidates. An edge without a candidate leaves a placeholder, dropped
/// afterwards without changing the order of the rest, so the vector is the
/// same for any number of threads. (The vector is allocated on the calling
/// thread, as is every buffer of step 2 filled in parallel: glibc serves
/// each thread from an arena of its own, and what a worker's arena frees
/// is not reused by the calling thread's later requests.)
fn first_entries(
    queue: &Queue,
    quad: &[Quadric],
    pos: &[DVec3],
    itris: &[[u32; 3]],
    capacity: usize,
    threads: &Threads,
) -> Vec<Entry> {
    let forward = |t: &[u32; 3], i: usize| t[i] < t[(i + 1) % 3];
    let counts: Vec<usize> = itris
        .chunks(ENTRY_CHUNK)
        .map(|ch| {
            ch.iter()
                .map(|t| (0..3).filter(|&i| forward(t, i)).count())
                .sum()
        })
        .collect();
    let total: usize = counts.iter().sum();
    // a == b marks an edge without a candidate (every candidate has a < b).
    let none = Entry {
        cost: 0.0,
        a: NONE,
        b: NONE,
        stamp_stage: 0,
    };
    let mut entries = Vec::with_capacity(capacity.max(total));
    entries.resize(total, none);
    let mut parts = Vec::with_capacity(counts.len());
    let mut rest = &mut entries[..];
    for &c in &counts {
        let (part, tail) = rest.split_at_mut(c);
        parts.push(part);
        rest = tail;
    }
    threads.run(|| {
        itris
            .par_chunks(ENTRY_CHUNK)
            .zip(parts)
            .for_each(|(ch, part)| {
                let mut k = 0;
                for t in ch {
                    for i in 0..3 {
                        if forward(t, i) {
                            if let Some(e) = queue.entry(quad, pos, t[i], t[(i + 1) % 3], 0) {
                                part[k] = e;
                            }
                            k += 1;
                        }
                    }
                }
            })
    });
    entries.retain(|e| e.a != e.b);
    entries
}

/// The plane quadrics of the input faces around each vertex (weighted by
/// area), with the regularizer.
fn vertex_quadrics(input: &[DVec3], itris: &[[u32; 3]]) -> Vec<Quadric> {
    let n = input.len();
    let mut quad = vec![Quadric::default(); n];
    for t in itris {
        let [a, b, c] = t.map(|v| input[v as usize]);
        let cr = (b - a).cross(c - a);
        let area = 0.5 * cr.length();
        let nrm = cr.normalize_or_zero();
        let q = Quadric::plane(nrm, a, area);
        for &v in t {
            quad[v as usize] = quad[v as usize].add(&q);
            // The isotropic regularizer: REGULARIZE * (area / 3) * |x - v|^2.
            let w = REGULARIZE * area / 3.0;
            let p = input[v as usize];
            quad[v as usize] = quad[v as usize].add(&Quadric {
                a: [w, 0.0, 0.0, w, 0.0, w],
                b: [-w * p.x, -w * p.y, -w * p.z],
                c: w * p.length_squared(),
            });
        }
    }
    quad
}

impl<'a> Input<'a> {
    pub(super) fn new(input: &'a [DVec3], itris: &'a [[u32; 3]], threads: &Threads) -> Input<'a> {
        let n = input.len();
        let vt = VertexFaces::new(n, itris);
        let mut rho = vec![0.0f64; itris.len()];
        threads.run(|| {
            rho.par_iter_mut().zip(itris).for_each(|(r, t)| {
                let [a, b, c] = t.map(|v| input[v as usize]);
                *r = covering_radius(a, b, c);
            })
        });
        Input {
            input,
            itris,
            vt,
            rho,
        }
    }
}

/// Fills the scratch with the faces around `kept` as they would be after
/// collapsing `removed` into it at `target` (marked in their face data, as
/// are the two faces that vanish) and with the drift of each; refuses the
/// collapse (`Err`) when one of them would fold or be a sliver.
pub(super) fn gather_new_faces(
    mesh: &CoarseMesh,
    fd: &mut [FaceData],
    scratch: &mut Scratch,
    removed: u32,
    kept: u32,
    target: DVec3,
    max_d: f64,
) -> std::result::Result<(), Verdict> {
    let stamp = scratch.stamp;
    let dead = mesh
        .pm
        .edge_faces(kept, removed)
        .expect("can_collapse checked the edge");
    scratch.dead = dead;
    scratch.rfaces.clear();
    scratch.rtri.clear();
    scratch.rgeom.clear();
    scratch.racc.clear();
    scratch.refresh.clear();
    scratch.outer.clear();
    scratch.ogeom.clear();
    scratch.outer_ready = false;
    for &d in &dead {
        fd[d as usize].fstamp = stamp;
        fd[d as usize].fslot = DEAD_SLOT;
    }
    let cos_max = MAX_NORMAL_TURN_DEG.to_radians().cos();
    let mut old_quality = f64::INFINITY;
    let mut new_quality = f64::INFINITY;
    for v in [kept, removed] {
        for i in 0..mesh.pm.faces_of(v).len() {
            let f = mesh.pm.faces_of(v)[i];
            if f == dead[0] || f == dead[1] {
                continue;
            }
            let old = mesh.pm.tri(f).map(|w| mesh.pos[w as usize]);
            let t = mesh.rotated(f, removed, kept);
            let new = [target, mesh.pos[t[1] as usize], mesh.pos[t[2] as usize]];
            let n_old = (old[1] - old[0]).cross(old[2] - old[0]);
            let n_new = (new[1] - new[0]).cross(new[2] - new[0]);
            let (lo, ln) = (n_old.length(), n_new.length());
            if !(n_old.dot(n_new) > cos_max * lo * ln) {
                return Err(Verdict::Fold);
            }
            old_quality = old_quality.min(quality(old, lo));
            new_quality = new_quality.min(quality(new, ln));
            fd[f as usize].fstamp = stamp;
            fd[f as usize].fslot = scratch.rfaces.len() as u32;
            scratch.rfaces.push(f);
            scratch.rtri.push(t);
            scratch.rgeom.push(Geom::new(new[0], new[1], new[2]));
            // One corner moves, from `old_corner` to `target`: every
            // point of the face moves by at most that much, and so does
            // the distance of every input element filed under it.
            let old_corner = mesh.pos[v as usize];
            let racc = fd[f as usize].acc + (target - old_corner).length();
            let top = fd[f as usize].top;
            let refresh = top + racc > max_d;
            scratch.racc.push(if refresh { 0.0 } else { racc });
            scratch.refresh.push(refresh);
        }
    }
    if new_quality < MIN_QUALITY && new_quality < old_quality {
        return Err(Verdict::Quality);
    }
    if new_quality < 1e-3
        && scratch
            .rgeom
            .iter()
            .any(|g| predicates::collinear(g.a, g.b, g.c))
    {
        return Err(Verdict::Quality);
    }
    Ok(())
}

/// The first placement alone when it is the quadric optimum (the
/// common case, without evaluating the fallbacks).
pub(super) fn optimal_placement(
    quad: &[Quadric],
    pos: &[DVec3],
    a: u32,
    b: u32,
) -> Option<(DVec3, f64)> {
    let q = quad[a as usize].add(&quad[b as usize]);
    let (pa, pb) = (pos[a as usize], pos[b as usize]);
    let x = q.optimum()?;
    ((x - 0.5 * (pa + pb)).length_squared() <= (pa - pb).length_squared()).then(|| (x, q.eval(x)))
}

pub(super) fn placements(quad: &[Quadric], pos: &[DVec3], a: u32, b: u32) -> Placements {
    let q = quad[a as usize].add(&quad[b as usize]);
    let (pa, pb) = (pos[a as usize], pos[b as usize]);
    let mid = 0.5 * (pa + pb);
    let mut p = Placements {
        pos: [DVec3::ZERO; 4],
        cost: [0.0; 4],
        optimal: false,
        len: 0,
    };
    if let Some(x) = q.optimum() {
        if (x - mid).length_squared() <= (pa - pb).length_squared() {
            p.pos[0] = x;
            p.cost[0] = q.eval(x);
            p.optimal = true;
            p.len = 1;
        }
    }
    let mut three = [
        (q.eval(pa), 0u8, pa),
        (q.eval(pb), 1, pb),
        (q.eval(mid), 2, mid),
    ];
    three.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
    for (c, _, x) in three {
        // Keep the order monotone even if rounding put the optimum above an endpoint.
        let c = if p.len > 0 {
            c.max(p.cost[p.len - 1])
        } else {
            c
        };
        p.pos[p.len] = x;
        p.cost[p.len] = c;
        p.len += 1;
    }
    p
}

impl Queue {
    pub(super) fn entry(
        &self,
        quad: &[Quadric],
        pos: &[DVec3],
        a: u32,
        b: u32,
        stage: usize,
    ) -> Option<Entry> {
        let (a, b) = (a.min(b), a.max(b));
        if stage == 0 {
            if let Some((_, c)) = optimal_placement(quad, pos, a, b) {
                return Some(Entry {
                    cost: (c as f32).max(0.0),
                    a,
                    b,
                    stamp_stage: self.clock << 2,
                });
            }
        }
        let p = placements(quad, pos, a, b);
        (stage < p.len).then(|| Entry {
            cost: (p.cost[stage] as f32).max(0.0),
            a,
            b,
            stamp_stage: (self.clock << 2) | stage as u32,
        })
    }

    pub(super) fn push(&mut self, quad: &[Quadric], pos: &[DVec3], a: u32, b: u32, stage: usize) {
        if let Some(e) = self.entry(quad, pos, a, b, stage) {
            self.heap.push(e);
        }
    }

    pub(super) fn drop_stale(&mut self, pm: &ProgressiveMesh) {
        let v = std::mem::take(&mut self.heap).0;
        let v: Vec<Entry> = v.into_iter().filter(|e| self.valid(pm, e)).collect();
        self.heap = Heap::from_vec(v);
    }

    /// Whether neither end of the entry's edge changed since it was queued.
    #[inline]
    /// (A dead vertex has `changed = u32::MAX`, so one array answers both.)
    pub(super) fn valid(&self, pm: &ProgressiveMesh, e: &Entry) -> bool {
        debug_assert!(
            pm.is_vertex_alive(e.a) && pm.is_vertex_alive(e.b)
                || self.changed[e.a as usize] == u32::MAX
                || self.changed[e.b as usize] == u32::MAX
        );
        self.changed[e.a as usize] <= e.stamp() && self.changed[e.b as usize] <= e.stamp()
    }
}

/// Asks the cache for what the next collapse (usually the next entry
/// of the queue) reads first about vertex `v`: on large meshes the loop
/// waits mostly on the first touch of a neighbourhood. Only a hint: no
/// effect on the results.
#[inline]
pub(super) fn prefetch_vertex(mesh: &CoarseMesh, changed: &[u32], quad: &[Quadric], v: u32) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
        let v = v as usize;
        let faces = mesh.pm.faces_of(v as u32);
        // SAFETY: prefetching is a hint; the addresses are of live
        // allocations (in bounds), and nothing is dereferenced.
        unsafe {
            _mm_prefetch(changed.as_ptr().add(v) as *const i8, _MM_HINT_T0);
            _mm_prefetch(mesh.pos.as_ptr().add(v) as *const i8, _MM_HINT_T0);
            let q = quad.as_ptr().add(v) as *const i8;
            _mm_prefetch(q, _MM_HINT_T0);
            _mm_prefetch(q.add(64), _MM_HINT_T0);
            _mm_prefetch(faces.as_ptr() as *const i8, _MM_HINT_T0);
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = v;
}

/// As [`prefetch_vertex`], for the positions
/// of the corners of the faces around `v` (reads its face list).
#[inline]
pub(super) fn prefetch_ring(mesh: &CoarseMesh, v: u32) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
        for &f in mesh.pm.faces_of(v) {
            for w in mesh.pm.tri(f) {
                // SAFETY: as in `prefetch_vertex`.
                unsafe {
                    _mm_prefetch(mesh.pos.as_ptr().add(w as usize) as *const i8, _MM_HINT_T0);
                }
            }
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = v;
}

/// As [`prefetch_vertex`], for the quadric of
/// `v` alone (the pushes of a commit read those of every neighbour).
#[inline]
pub(super) fn prefetch_quadric(quad: &[Quadric], v: u32) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
        // SAFETY: as in `prefetch_vertex`.
        unsafe {
            let q = quad.as_ptr().add(v as usize) as *const i8;
            _mm_prefetch(q, _MM_HINT_T0);
            _mm_prefetch(q.add(64), _MM_HINT_T0);
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = v;
}

impl LinkMarks {
    /// [`ProgressiveMesh::can_collapse`] in linear time (the same answer,
    /// checked in debug builds): more than 4 vertices, the edge exists with
    /// two distinct opposite corners, and the ends have no other common
    /// neighbour. Marks the neighbours of `kept` with the evaluation stamp
    /// array of the faces' scratch (`nstamp`).
    pub(super) fn link_condition(&mut self, pm: &ProgressiveMesh, removed: u32, kept: u32) -> bool {
        if pm.alive_vertices() <= 4 {
            return false;
        }
        let Some([f_ab, f_ba]) = pm.edge_faces(kept, removed) else {
            return false;
        };
        let third = |t: [u32; 3]| {
            t.into_iter()
                .find(|&w| w != kept && w != removed)
                .unwrap_or(NONE)
        };
        let (left, right) = (third(pm.tri(f_ab)), third(pm.tri(f_ba)));
        if left == right {
            return false;
        }
        self.nclock = self.nclock.wrapping_add(1);
        if self.nclock == 0 {
            self.nstamp.fill(0);
            self.nclock = 1;
        }
        let mark = self.nclock;
        for &f in pm.faces_of(kept) {
            for w in pm.tri(f) {
                self.nstamp[w as usize] = mark;
            }
        }
        for &f in pm.faces_of(removed) {
            for w in pm.tri(f) {
                if w != kept
                    && w != removed
                    && w != left
                    && w != right
                    && self.nstamp[w as usize] == mark
                {
                    return false;
                }
            }
        }
        true
    }
}

impl Parked {
    pub(super) fn park(&mut self, a: u32, b: u32) {
        self.lists.entry(a).or_default().push(b);
        self.lists.entry(b).or_default().push(a);
        self.has_parked[a as usize] = true;
        self.has_parked[b as usize] = true;
    }

    /// Empties the parked list of `x` (and the partners' entries), calling
    /// `each` with every partner.
    pub(super) fn unpark(&mut self, x: u32, mut each: impl FnMut(u32)) {
        // Most vertices have nothing parked: a byte per vertex says so
        // without a lookup. An emptied list leaves the map.
        if !self.has_parked[x as usize] {
            return;
        }
        self.has_parked[x as usize] = false;
        let list = self.lists.remove(&x).unwrap_or_default();
        for &y in &list {
            let mut left = false;
            if let Some(l) = self.lists.get_mut(&y) {
                if let Some(i) = l.iter().position(|&z| z == x) {
                    l.swap_remove(i);
                }
                left = !l.is_empty();
                if !left {
                    self.lists.remove(&y);
                }
            }
            self.has_parked[y as usize] = left;
            each(y);
        }
    }
}

impl Scratch {
    /// Starts a new evaluation: a stamp that no face, cluster or input
    /// triangle carries yet (all of them cleared when the stamps wrap around).
    pub(super) fn next_stamp(&mut self, filing: &mut Filing) -> u32 {
        self.stamp = self.stamp.wrapping_add(1);
        if self.stamp == 0 {
            filing.fd.iter_mut().for_each(|d| d.fstamp = 0);
            self.vstamp.fill(0);
            filing.tstamp.fill(0);
            self.stamp = 1;
        }
        self.stamp
    }
}

impl CoarseMesh {
    /// Corners of face `f` after collapsing `removed` into `kept`, rotated
    /// so that `kept` comes first.
    pub(super) fn rotated(&self, f: u32, removed: u32, kept: u32) -> [u32; 3] {
        let mut t = self.pm.tri(f);
        for w in &mut t {
            if *w == removed {
                *w = kept;
            }
        }
        if t[1] == kept {
            [t[1], t[2], t[0]]
        } else if t[2] == kept {
            [t[2], t[0], t[1]]
        } else {
            t
        }
    }

    pub(super) fn geom(&self, f: u32) -> Geom {
        let [a, b, c] = self.pm.tri(f).map(|v| self.pos[v as usize]);
        Geom::new(a, b, c)
    }
}

impl FacesAfter<'_> {
    /// Geometry of face `f` as it would be after the evaluated collapse.
    pub(super) fn geom(&self, f: u32) -> Geom {
        if self.fd[f as usize].fstamp == self.scratch.stamp {
            let s = self.fd[f as usize].fslot;
            if s & OUTER_BIT != 0 {
                return self.scratch.ogeom[(s & !OUTER_BIT) as usize];
            }
            if s != DEAD_SLOT {
                return self.scratch.rgeom[s as usize];
            }
        }
        self.mesh.geom(f)
    }
}
