//! Splits placed in parallel, with the result of placing them one by one.
//!
//! The placement of a split and the local moves after it ([`super::split_task`])
//! read the positions of the 2-ring of `kept` (and `removed`) and write
//! those of its 1-ring: the vertices that move are `kept`, `removed`, the
//! ring neighbours of the rescue and of the local moves, all in the 1-ring
//! of `kept` before the split (or `removed`); what they read is their own
//! rings and cluster centroids. They read of the mesh only the faces around
//! those vertices. A split changes the mesh only around `kept`: its face
//! list, `removed`'s, the two revived faces' corners', and the corners of
//! the faces it relinks, all in the 1-ring of `kept`.
//!
//! So consecutive splits of the history whose `kept` vertices are at least
//! 4 edges apart (no vertex of one's closed 1-ring in or next to the
//! other's) do not see each other: none writes what another reads (nor
//! what another writes), and the mesh each one reads is the same whether
//! the others are split or not. A batch takes the next splits of
//! the history while that holds (and
//! stops at the split that completes a level, where the optimizer runs),
//! splits them all, then places each on an [`Overlay`] of the positions
//! the batch started from, in parallel, and applies the overlays in the
//! history's order: the positions come out as if each split had been
//! placed right after it was made, bit for bit, for any number of threads.
//!
//! A placement that needs more than its neighbourhood (the Möbius
//! magnification of the whole layout, the re-embedding of the level) does
//! not run in the batch: the splits after it are undone
//! ([`ProgressiveMesh::unsplit`], exact), their overlays dropped, and it
//! is finished on its own, as one split of a batch of one.

use std::ops::Index;

use glam::DVec3;
use smallvec::SmallVec;

use super::ReinsertStats;
use crate::progressive::{Collapse, ProgressiveMesh};

/// Positions that a placement reads and writes: the sphere itself, or a
/// split's [`Overlay`] on it.
pub(super) trait Positions: Index<usize, Output = DVec3> {
    fn set(&mut self, v: usize, p: DVec3);
}

impl Positions for [DVec3] {
    #[inline]
    fn set(&mut self, v: usize, p: DVec3) {
        self[v] = p;
    }
}

/// The positions of the batch's start, with one split's own writes on top.
pub(super) struct Overlay<'a> {
    base: &'a [DVec3],
    pub(super) writes: SmallVec<[(u32, DVec3); 8]>,
}

impl<'a> Overlay<'a> {
    pub(super) fn new(base: &'a [DVec3]) -> Self {
        Overlay {
            base,
            writes: SmallVec::new(),
        }
    }
}

impl Index<usize> for Overlay<'_> {
    type Output = DVec3;
    #[inline]
    fn index(&self, v: usize) -> &DVec3 {
        for (w, p) in &self.writes {
            if *w as usize == v {
                return p;
            }
        }
        &self.base[v]
    }
}

impl Positions for Overlay<'_> {
    #[inline]
    fn set(&mut self, v: usize, p: DVec3) {
        for (w, q) in self.writes.iter_mut() {
            if *w as usize == v {
                *q = p;
                return;
            }
        }
        self.writes.push((v as u32, p));
    }
}

/// What the reinsertion's bookkeeping of a split overwrote (to undo it).
#[derive(Clone, Copy, Debug)]
pub(super) struct Saved {
    pub slot: u32,
    pub cluster: f64,
    pub sum: DVec3,
    pub rep: DVec3,
}

/// One split of a batch (made, to be placed).
pub(super) struct Task {
    pub c: Collapse,
    /// `kept`'s face list before the split ([`ProgressiveMesh::unsplit`]).
    pub kept_faces: SmallVec<[u32; 8]>,
    pub saved: Saved,
    /// Whether the placement succeeded within the split's neighbourhood.
    pub placed: bool,
    /// The positions the placement and the local moves wrote (parallel runs).
    pub writes: SmallVec<[(u32, DVec3); 8]>,
    pub stats: ReinsertStats,
}

/// The admission of the splits of a batch: the marks of the vertices
/// that the splits admitted so far write.
pub(super) struct Admission {
    /// Per vertex, the last batch that writes it (`kept`'s closed 1-ring
    /// and `removed`).
    writes: Vec<u32>,
    epoch: u32,
    ring: Vec<u32>,
    /// Splits admitted since [`begin`](Self::begin).
    admitted: usize,
}

impl Admission {
    pub fn new(n: usize) -> Self {
        Admission {
            admitted: 0,
            writes: vec![0; n],
            epoch: 0,
            ring: Vec::new(),
        }
    }

    /// Starts a new batch (no split, no mark).
    pub fn begin(&mut self) {
        self.admitted = 0;
        self.epoch = self.epoch.wrapping_add(1);
        if self.epoch == 0 {
            self.writes.fill(0);
            self.epoch = 1;
        }
    }

    /// Whether the split of the next collapse `c` (not yet made) may join
    /// the batch; if it may, the vertices it writes are marked. A split
    /// writes `W` = `kept`, `removed` and `kept`'s ring, and reads the
    /// closed neighbourhood of `W` (the rings of the vertices it moves).
    /// Two splits do not see each other when no vertex of one's `W` is in
    /// or next to the other's: the one condition covers both directions
    /// (it is symmetric), so it is checked against the marked `W` of the
    /// earlier splits alone. The first split of a batch always may.
    pub fn admits(&mut self, pm: &ProgressiveMesh, c: &Collapse) -> bool {
        let first = self.admitted == 0;
        let epoch = self.epoch;
        let writes = &mut self.writes;
        let ring = &mut self.ring;
        ring.clear();
        ring.push(c.kept);
        // Each face (kept, a, b) of a closed fan gives each ring vertex once as a.
        for &f in pm.faces_of(c.kept) {
            ring.push(ProgressiveMesh::opposite_edge(pm.tri(f), c.kept).0);
        }
        if !first {
            // removed has no faces yet: it is new to every other split.
            for &u in ring.iter() {
                if writes[u as usize] == epoch {
                    return false;
                }
                for &f in pm.faces_of(u) {
                    let (a, _) = ProgressiveMesh::opposite_edge(pm.tri(f), u);
                    if writes[a as usize] == epoch {
                        return false;
                    }
                }
            }
        }
        writes[c.removed as usize] = epoch;
        for &v in ring.iter() {
            writes[v as usize] = epoch;
        }
        self.admitted += 1;
        true
    }

    /// A new batch of the next splits of the history (not yet made), up to
    /// `limit`: how many [`admits`](Self::admits) takes, checked on the
    /// mesh as it is. For the splits it takes this is the mesh each will
    /// be made on: a split changes the mesh only around the vertices it
    /// writes, and no other split of the batch looks there.
    pub fn admit_next(&mut self, pm: &ProgressiveMesh, limit: usize) -> usize {
        self.begin();
        for c in pm.collapses().iter().rev().take(limit) {
            if !self.admits(pm, c) {
                break;
            }
        }
        self.admitted
    }
}

impl ReinsertStats {
    /// Stats of one split, to be [`merge`](Self::merge)d.
    pub(super) fn empty() -> Self {
        ReinsertStats {
            min_eps: f64::INFINITY,
            ..ReinsertStats::default()
        }
    }

    /// Adds the counts of `o` (a split's) and keeps the smaller `min_eps`.
    pub(super) fn merge(&mut self, o: &ReinsertStats) {
        self.splits += o.splits;
        self.pair += o.pair;
        self.direct += o.direct;
        self.eps += o.eps;
        self.rescued += o.rescued;
        self.zooms += o.zooms;
        self.reembeds += o.reembeds;
        self.reembedded += o.reembedded;
        self.centrings += o.centrings;
        self.moves += o.moves;
        self.levels += o.levels;
        self.min_eps = self.min_eps.min(o.min_eps);
    }
}
