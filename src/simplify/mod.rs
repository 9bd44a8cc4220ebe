//! Step 2: quadric-error simplification (Garland & Heckbert 1997), bounded by
//! the Hausdorff distance to the input.
//!
//! | part | file |
//! |---|---|
//! | the entry points and how the parts are chained | this file |
//! | plane quadrics with their regularizer | [`quadric`] |
//! | the queue of candidate collapses | [`queue`] |
//! | what one run holds, in groups (input, coarse mesh, queue, clusters, filing, scratch) | [`state`] |
//! | the Garland-Heckbert loop: candidates, link condition, refusals, commit | [`collapse`] |
//! | the input-to-simplified bound (clusters filed under coarse faces, lazy drift) | [`input_bound`] |
//! | the simplified-to-input bound (each new face certified) | [`simplified_bound`] |
//! | the final measurement of both distances | [`measure`] |
//! | distances and qualities of triangles | [`geometry`] |
//!
//! `max_distance <= 0` performs no collapse (the `err = 0` of the options
//! disables simplification).

mod collapse;
mod geometry;
mod input_bound;
mod measure;
mod quadric;
mod queue;
mod simplified_bound;
mod state;
#[cfg(test)]
mod tests;

use std::collections::HashMap;

use geometry::*;
use glam::DVec3;
use quadric::*;
use queue::*;
use rayon::prelude::*;
use state::*;

use crate::adjacency::VertexFaces;
use crate::error::Result;
use crate::mesh::NONE;
use crate::optimize::Threads;
use crate::predicates;
use crate::progress::{Progress, Stage};
use crate::progressive::ProgressiveMesh;

#[derive(Clone, Copy, Debug)]
pub struct SimplifyOptions {
    /// Largest allowed Hausdorff distance between input and result, in the
    /// units of the positions (the pipeline passes `err * bounding-box diagonal`).
    pub max_distance: f64,
}

#[derive(Clone, Debug)]
pub struct Simplified {
    /// The progressive mesh at its coarsest level, with every collapse recorded.
    pub pm: ProgressiveMesh,
    /// Positions indexed by original vertex id: the coarse positions for the
    /// vertices alive at the coarse level (optimal placement may have moved
    /// them), the input positions for the others.
    pub positions: Vec<DVec3>,
    /// Achieved one-sided distances, in the units of the positions (upper bounds).
    pub distance_input_to_simplified: f64,
    pub distance_simplified_to_input: f64,
}

/// Counters of one run, for benchmarks and diagnostics.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SimplifyStats {
    /// Seconds spent in the collapse loop and in the final measurement.
    pub time_loop: f64,
    pub time_measure: f64,
    /// Queue entries popped, and those of them that were stale.
    pub pops: u64,
    pub stale: u64,
    pub collapses: u64,
    /// Collapses at the quadric optimum, and at an endpoint or the midpoint.
    pub optimal_placements: u64,
    pub fallback_placements: u64,
    /// Rejections (one per position tried) by reason.
    pub rejected_link: u64,
    pub rejected_fold: u64,
    pub rejected_quality: u64,
    pub rejected_input_to_simplified: u64,
    pub rejected_simplified_to_input: u64,
    /// Parked edges queued again after their neighbourhood changed.
    pub retries: u64,
    /// Evaluations, vertex clusters reassigned over all of them, and changed
    /// faces whose drifted bounds had to be recomputed.
    pub evaluations: u64,
    pub reassigned: u64,
    pub refreshed_faces: u64,
}

/// Weight of an isotropic term added to each vertex quadric,
/// `REGULARIZE * (area around it / 3) * |x - v|^2` (v its input position):
/// on flat and creased regions, where the plane quadrics are singular, it
/// makes the optimum well defined (pulled toward the merged vertices'
/// centroid) and makes a collapse of a shorter edge cost less. At 1e-3 it is
/// negligible against any curvature the plane quadrics see.
const REGULARIZE: f64 = 1e-3;
/// Side of the grid cells that group input vertices into clusters, as a
/// fraction of `max_distance`: the bounds of a cluster's members are its
/// centre's plus their distance to it (at most `sqrt(3)/2` of the side), so
/// a cluster costs that much of the budget and saves the work of its
/// members in every reassignment (most of the loop's time on meshes of
/// 10^4..10^5 vertices). At 1/8 (was 1/12) nefertiti at 5% runs ~15%
/// faster with the same coarse count; a few meshes change by one vertex.
const CLUSTER_CELL: f64 = 1.0 / 8.0;
/// Largest rotation of a face normal by one collapse.
const MAX_NORMAL_TURN_DEG: f64 = 60.0;
/// Quality under which a new face counts as a sliver (about 20 : 1).
const MIN_QUALITY: f64 = 0.1;
/// Conditioning threshold of the quadric's 3x3 matrix: `det / trace^3`
/// (at most 1/27; small when an eigenvalue is small against the largest).
const COND_MIN: f64 = 1e-7;
/// The simplified-to-input check of one new face certifies it rigorously
/// with up to `CERTIFY_PIECES` pieces; past that, pieces of radius at most
/// `APPROX_LEAF * max_distance` are accepted on their centroid's bound alone,
/// as are the smallest pieces (radius `max_distance / 8`) at any time.
const CERTIFY_PIECES: u32 = 64;
const APPROX_LEAF: f64 = 0.25;
/// Largest number of pieces the final measurement refines per face before
/// it falls back on the bound certified when the face was made.
const FINAL_PIECES: u32 = 4096;
/// Vertices of a face's list used as start candidates of the nearest-input searches.
const LIST_CANDIDATES: u32 = 16;
/// Spare room of the queue beyond the length at which its stale entries are
/// dropped (the pushes of a few collapses).
const HEAP_SLACK: usize = 1 << 16;
/// Faces per chunk of the first candidates (a chunk is one task).
const ENTRY_CHUNK: usize = 4096;
/// How often (in queue pops) the progress callback is called.
const PROGRESS_EVERY: u64 = 4096;

/// Simplifies the outward-wound, validated mesh `(positions, tris)`. The
/// setup (the input's adjacency and covering radii, the clusters' order,
/// the first candidates) and the final measurement run on `threads`; the
/// collapses one after another. The result does not depend on the number
/// of threads.
pub fn simplify(
    positions: &[DVec3],
    tris: &[[u32; 3]],
    opts: &SimplifyOptions,
    threads: &Threads,
    progress: &mut Progress,
) -> Result<Simplified> {
    simplify_with_stats(positions, tris, opts, threads, progress).map(|(s, _)| s)
}

/// As [`simplify`], with the counters of the run.
pub fn simplify_with_stats(
    positions: &[DVec3],
    tris: &[[u32; 3]],
    opts: &SimplifyOptions,
    threads: &Threads,
    progress: &mut Progress,
) -> Result<(Simplified, SimplifyStats)> {
    let pm = ProgressiveMesh::new(positions.len(), tris);
    if !(opts.max_distance > 0.0) || pm.alive_vertices() <= 4 {
        return Ok((
            Simplified {
                pm,
                positions: positions.to_vec(),
                distance_input_to_simplified: 0.0,
                distance_simplified_to_input: 0.0,
            },
            SimplifyStats::default(),
        ));
    }
    let mut st = State::new(positions, tris, pm, opts.max_distance, threads);
    progress.report(Stage::Simplify, 0.0)?;
    let t = std::time::Instant::now();
    st.run(progress)?;
    st.stats.time_loop = t.elapsed().as_secs_f64();
    st.release_loop_buffers();
    let t = std::time::Instant::now();
    let d1 = measure::final_input_to_simplified(
        &st.inp,
        &st.clusters,
        &mut st.filing,
        &mut st.scratch,
        &st.mesh,
        threads,
    );
    let d2 =
        measure::final_simplified_to_input(&st.inp, &st.mesh, &st.filing.fd, st.max_d, threads);
    st.stats.time_measure = t.elapsed().as_secs_f64();
    let State {
        mesh: CoarseMesh { mut pm, mut pos },
        stats,
        ..
    } = st;
    pm.shrink_history();
    for v in 0..pos.len() {
        if !pm.is_vertex_alive(v as u32) {
            pos[v] = positions[v];
        }
    }
    Ok((
        Simplified {
            pm,
            positions: pos,
            distance_input_to_simplified: d1,
            distance_simplified_to_input: d2,
        },
        stats,
    ))
}
