//! The queue. A binary heap of 16-byte entries ordered by (cost rounded to
//! `f32`, smaller id, larger id), with lazy invalidation: a clock counts
//! the collapses, each vertex records when it last changed (when it was
//! kept), an entry older than either end is stale. Stale entries are
//! dropped when popped, and all at once when they outnumber the live edges.
//! Deterministic: no hashing, no randomness, ties broken by ids.

use super::*;

use std::cmp::Ordering;

/// A queue entry (16 bytes: the queue is the largest structure of the run).
/// The cost is rounded to `f32` for the order only; ties go to the smaller ids.
#[derive(Clone, Copy, Debug)]
pub(super) struct Entry {
    pub(super) cost: f32,
    pub(super) a: u32,
    pub(super) b: u32,
    /// Clock of the push in the upper 30 bits, placement stage in the lower 2.
    pub(super) stamp_stage: u32,
}

impl Entry {
    pub(super) fn stamp(&self) -> u32 {
        self.stamp_stage >> 2
    }
    pub(super) fn stage(&self) -> usize {
        (self.stamp_stage & 3) as usize
    }
}

impl PartialEq for Entry {
    fn eq(&self, o: &Self) -> bool {
        self.cmp(o) == Ordering::Equal
    }
}
impl Eq for Entry {}
impl PartialOrd for Entry {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Entry {
    /// Max-heap order: the smallest cost is the greatest, then the smallest ids.
    fn cmp(&self, o: &Self) -> Ordering {
        // Costs are >= 0, so their bits order like the values.
        let k = |e: &Entry| ((e.cost.to_bits() as u64) << 32) | e.a as u64;
        let r = |e: &Entry| ((e.b as u64) << 32) | e.stamp_stage as u64;
        (k(o), r(o)).cmp(&(k(self), r(self)))
    }
}

/// The queue of candidate collapses, with what tells its stale entries.
pub(super) struct Queue {
    pub(super) heap: Heap,
    /// Clock (collapse count) at which each vertex last changed.
    pub(super) changed: Vec<u32>,
    pub(super) clock: u32,
}

/// A 4-ary max-heap of entries (in the order of [`Entry::cmp`]: the
/// cheapest first). Four 16-byte children fill one cache line, so a pop
/// costs about half the cache misses of a binary heap on large meshes.
#[derive(Default)]
pub(super) struct Heap(pub(super) Vec<Entry>);

impl Heap {
    pub(super) fn from_vec(v: Vec<Entry>) -> Heap {
        let mut h = Heap(v);
        let n = h.0.len();
        if n > 1 {
            for i in (0..=(n - 2) / 4).rev() {
                h.sift_down(i);
            }
        }
        h
    }
    pub(super) fn len(&self) -> usize {
        self.0.len()
    }
    pub(super) fn push(&mut self, e: Entry) {
        let mut i = self.0.len();
        self.0.push(e);
        while i > 0 {
            let parent = (i - 1) / 4;
            if self.0[parent] >= e {
                break;
            }
            self.0[i] = self.0[parent];
            i = parent;
        }
        self.0[i] = e;
    }
    pub(super) fn pop(&mut self) -> Option<Entry> {
        let last = self.0.pop()?;
        if self.0.is_empty() {
            return Some(last);
        }
        let top = std::mem::replace(&mut self.0[0], last);
        self.sift_down(0);
        Some(top)
    }
    pub(super) fn sift_down(&mut self, mut i: usize) {
        let n = self.0.len();
        let e = self.0[i];
        loop {
            let first = 4 * i + 1;
            if first >= n {
                break;
            }
            let mut best = first;
            for c in first + 1..(first + 4).min(n) {
                if self.0[c] > self.0[best] {
                    best = c;
                }
            }
            if self.0[best] <= e {
                break;
            }
            self.0[i] = self.0[best];
            i = best;
        }
        self.0[i] = e;
    }
}

/// Candidate positions of an edge, best first.
pub(super) struct Placements {
    pub(super) pos: [DVec3; 4],
    pub(super) cost: [f64; 4],
    pub(super) optimal: bool,
    pub(super) len: usize,
}
