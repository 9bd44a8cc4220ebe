//! Step 5: reinsertion of the removed vertices on the sphere by replaying
//! the collapses in reverse as vertex splits (the progressive-mesh
//! reinsertion of Praun & Hoppe that the paper refers to).
//!
//! # What guarantees validity
//! Before a split of `kept` into `kept` + `removed`, every alive face is
//! positive (`orient_origin == 1`, exact) and the map is bijective. The split
//! gives `removed` the faces `(removed, kept, right)`, `(removed, left, kept)`
//! and the faces between `right` and `left` that `kept` had on `removed`'s
//! side. New positions are accepted only when the exact predicate, evaluated
//! on the rounded unit vectors themselves, accepts every face around the
//! vertices that move; all other faces are untouched, so every face is
//! positive again. The 1-ring of a moving vertex bounds the embedded rest of
//! the mesh (a simple closed curve), so a positive fan winds once and the map
//! stays bijective. Every later move is either a single-vertex move under
//! the same exact check or a move of every vertex of the level by
//! [`crate::optimize`], which checks every face the same way, and a Möbius
//! transformation of the whole layout is applied only when every face
//! passes the check afterwards. [`crate::certify`] checks the result
//! again at the end of the pipeline.
//!
//! # How a split is placed (first success wins)
//! 1. Both ends at once ([`pair_place`]): `kept` and `removed` as the
//!    solution of the 2-vertex Tutte system (each the average of its
//!    neighbours, the other end included), normalized. Valid whenever the
//!    old ring is convex enough; it keeps the two ends apart.
//! 2. `removed` at its shape-aware target (3D mean-value weights of the
//!    cluster centroids, [`target`]).
//! 3. `removed` at `kept + eps d`, normalized, with `d` the bisector, in the
//!    tangent plane at `kept`, of the angular sector from `right` to `left`
//!    that holds `removed`'s side of the ring (and, as a second direction,
//!    toward the centroid of that side). In exact arithmetic every small
//!    enough `eps` is valid, because `kept` is strictly inside the kernel of
//!    its ring and the sector is narrower than a full turn; `eps` starts at
//!    half the kernel's depth along `d` and halves until the check passes.
//! 4. At the floating-point floor (the kernel near `kept` thinner than the
//!    rounding of a unit vector), a rescue: `kept` (still coincident with
//!    `removed`, i.e. the coarse level) moves deeper into its kernel, then
//!    its ring neighbours toward their centroids, then the whole layout is
//!    magnified around `kept` by a Möbius transformation (20x, 200x, 2000x;
//!    angle-preserving), and 1 to 3 are retried after each.
//! 5. Last resort ([`reembed`]): the split is undone, the whole level is
//!    laid out afresh (its own shortest-edge hierarchy down to a
//!    tetrahedron, then this reinsertion), and the split retried. If that
//!    also fails the call returns `DidNotConverge` rather than a map with an
//!    invalid face.
//! 6. The pipeline then runs steps 2 to 5 again, first with the options of
//!    the earlier releases ([`ReinsertOptions::previous`]), then with more
//!    area and more iterations at the levels below 2000 vertices
//!    ([`ReinsertOptions::retry`]), and only a third failure reaches the
//!    caller. Long thin parts need them: the coarse levels crush them unless
//!    area dominates there and is given the iterations to spread, and the
//!    square of the angle term of the first attempt (see
//!    [`crate::optimize::energy`]) resists the stretch that spreading a tube
//!    needs.
//!
//! # Splits in parallel
//! On more than one thread, consecutive splits of the history whose
//! `kept` vertices are at least 4 edges apart (none writes a position
//! that another reads) are made together and placed in parallel, each on
//! an overlay of the positions the batch started from, and the overlays
//! applied in the history's order (module `batch`): the map is the one the
//! splits give one by one, bit for bit, for any number of threads. The
//! next batch is admitted while one is placed; a split that needs the
//! whole layout (the Möbius magnification, the re-embedding) is finished
//! on its own, after the later splits of its batch are undone.
//!
//! # Optimization
//! After each split, `kept` and `removed` move toward their mean-value
//! targets (guarded line searches; `neighbours` of `removed`'s ring can
//! move too, off by default). Each time the level has grown by
//! `coarse_ratio` (1.25) below `coarse_below` = 8000 vertices, and above
//! at `n / level_ratio^k` vertices (`level_ratio` 2, `n` the full mesh's:
//! [`fine_level_after`]), after a Möbius centring (see [`mobius_center`]), the
//! optimizer ([`crate::optimize::optimize_embedding`]) runs on the whole
//! level: `level_sweeps` iterations of a global step and a local sweep,
//! and more on small levels (up to 10, for at most 20000 vertex visits),
//! where area spread while the mesh is coarse moves whole regions. Below
//! `coarse_below` the optimizer weighs area more ([`coarse_area_weight`]:
//! 0.95 for the balanced 0.77): the layout of the whole is decided there,
//! and the finer levels and the final phase restore the angles. The
//! work is O(n) (the levels grow geometrically). Its references
//! ([`level_refs`]): each face is compared with the triangle of its
//! corners' cluster centroids and should get the share of the sphere that
//! its corners' clusters hold of the input's area.
//!
//! The references see each vertex at the centroid of the input vertices it
//! stands for (its cluster) rather than at its own input position: coarse
//! levels with kept vertices at their input positions are folded wherever
//! many collapses met; the centroids make them a fair approximation of the
//! surface, and at full resolution they are the input positions.
//!
//! Measured with `cli/examples/energy_study.rs` (the shared meshes) and
//! `cli/examples/bench_reinsert.rs` (hierarchies built without step 2): a
//! level ratio of 2 instead of Praun and Hoppe's 1.25 costs little quality
//! on the large levels and halves their time; the small levels keep 1.25.
//! The needle-based re-embedding of a level (`max_reembeds`, from before the
//! optimizer) is off by default: the energy's barrier keeps needles away,
//! and re-embedding took most of the time on homer.

use std::ops::Index;

use glam::DVec3;
use rayon::prelude::*;

use crate::error::{Result, Status, err};
use crate::optimize::guard::{Move, fan_ok, line_search, unit, valid_face};
use crate::optimize::{
    self, FaceRef, Threads, Weights,
    energy::{angle_square, reference_cots, term_weights},
};
use crate::options::BALANCED_AREA_WEIGHT;
use crate::predicates::orient_origin;
use crate::progress::{Progress, Stage};
use crate::progressive::{Collapse, ProgressiveMesh, SubMesh};

mod batch;
use batch::{Admission, Overlay, Positions, Saved, Task};

/// Options of [`reinsert_with`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReinsertOptions {
    /// Rounds of guarded moves of `kept` and `removed` after each split (0: none).
    pub local_rounds: u32,
    /// At most this many ring neighbours of `removed` also move after each split.
    pub neighbours: u32,
    /// Weight in [0, 1] of the area-equalizing target blended into the
    /// mean-value target (the area-equalizing target of [`AreaFit`]).
    pub area_blend: f64,
    /// Halvings of the step in each guarded move.
    pub halvings: u32,
    /// Halvings of `eps` in the placement construction.
    pub eps_halvings: u32,
    /// Whether to try both ends at once ([`pair_place`]) first.
    pub pair: bool,
    /// Whether to try the shape-aware target before the `eps` construction.
    pub target_first: bool,
    /// Whether `kept` moves once right after the split (also when
    /// `local_rounds` is 0: without it, repeated splits of one vertex crowd
    /// its descendants into a cluster that shrinks geometrically).
    pub move_kept: bool,
    /// Sweeps of the optimizer ([`crate::optimize::sweep_classes`]: a Newton step
    /// of the energy per vertex) over every alive vertex at the levels of
    /// `n / level_ratio^k` vertices (`n` the full mesh's, `k >= 1`; see
    /// [`fine_level_after`]) from `coarse_below` on (0: none).
    pub level_sweeps: u32,
    pub level_ratio: f64,
    /// Levels below `coarse_below` vertices are optimized each time they
    /// have grown by `coarse_ratio` instead.
    pub coarse_ratio: f64,
    pub coarse_below: usize,
    /// The optimizer's weight of area against angles ([`crate::optimize::energy`]).
    pub area_weight: f64,
    /// Whether the levels' energy has the angle term's square
    /// ([`crate::optimize::energy::angle_square`]; the final phase always has it).
    pub angle_square: bool,
    /// The least area weight of the levels below `coarse_below` vertices
    /// (0: `area_weight` there too).
    pub coarse_area_weight: f64,
    /// A level runs extra iterations for up to `coarse_work` vertex visits
    /// (so only levels of fewer than `coarse_work` vertices get any), at
    /// most `coarse_iterations` in all ([`optimize_level`]).
    pub coarse_work: usize,
    pub coarse_iterations: u32,
    /// Levels of fewer than `newton_below` vertices take projected Newton
    /// steps ([`crate::optimize::newton`]), up to `newton_iterations` (the
    /// optimizer stops earlier once it gains little), instead of the
    /// gradient steps and the coarse work above (0: no level does).
    /// [`ReinsertOptions::for_area_weight`] sets them for the area-spreading
    /// weights ([`newton_levels`]).
    pub newton_below: usize,
    pub newton_iterations: u32,
    /// Reference angles below this (degrees) are regularized at the levels.
    pub level_min_angle_deg: f64,
    /// Whether the levels weight the terms of their faces as the final
    /// phase does ([`term_weights`]: the angle term per face, the area term
    /// by the square root of the share) rather than both by the share.
    pub term_weights: bool,
    /// Möbius centring before each level sweep ([`mobius_center`]).
    pub mobius: bool,
    /// Whether the targets see each vertex at the centroid of its cluster.
    pub centroids: bool,
    /// Whether a split that cannot be placed re-embeds its level ([`reembed`]).
    pub reembed: bool,
    /// At a level sweep, a level with more than this fraction of needle
    /// faces (an angle below 1 degree) is re-embedded (the better layout is
    /// kept), at most `max_reembeds` times and for at most
    /// `reembed_budget * n + 50000` vertices in total (the work stays O(n log n)).
    pub needle_fraction: f64,
    pub max_reembeds: u32,
    pub reembed_budget: f64,
    /// Whether consecutive splits whose `kept` vertices are at least 4
    /// edges apart are placed in parallel when there is more than one
    /// thread (module `batch`): the same map, bit for bit, either way.
    pub parallel_splits: bool,
    /// Tests only: the local placement of every split whose `removed` is a
    /// multiple of this fails (0: none), so that the whole-layout attempts
    /// and the undoing of a batch's later splits run.
    #[cfg(test)]
    pub fail_local_every: u32,
    /// Tests only: batches however short they are (no stretch of splits
    /// one by one, `MIN_MEAN_BATCH`).
    #[cfg(test)]
    pub always_batch: bool,
}

impl Default for ReinsertOptions {
    fn default() -> Self {
        ReinsertOptions {
            local_rounds: 1,
            neighbours: 4,
            area_blend: 0.3,
            halvings: 6,
            eps_halvings: 64,
            pair: true,
            target_first: true,
            move_kept: true,
            level_sweeps: 1,
            level_ratio: 2.0,
            coarse_ratio: 1.25,
            coarse_below: 8000,
            area_weight: BALANCED_AREA_WEIGHT,
            angle_square: true,
            coarse_area_weight: coarse_area_weight(BALANCED_AREA_WEIGHT),
            coarse_work: 20_000,
            coarse_iterations: 10,
            newton_below: 0,
            newton_iterations: 0,
            level_min_angle_deg: 3.0,
            term_weights: true,
            mobius: true,
            centroids: true,
            reembed: true,
            needle_fraction: 0.002,
            max_reembeds: 0,
            reembed_budget: 0.5,
            parallel_splits: true,
            #[cfg(test)]
            fail_local_every: 0,
            #[cfg(test)]
            always_batch: false,
        }
    }
}

impl ReinsertOptions {
    /// The options of the pipeline's first attempt at step 5 for a map of
    /// area weight `w`: the defaults, with the coarse levels' area weight
    /// of [`coarse_area_weight`], their work of [`coarse_work`] and their
    /// Newton steps of [`newton_levels`].
    pub fn for_area_weight(w: f64) -> Self {
        let (newton_below, newton_iterations) = newton_levels(w);
        ReinsertOptions {
            area_weight: w,
            coarse_area_weight: coarse_area_weight(w),
            coarse_work: coarse_work(w),
            newton_below,
            newton_iterations,
            ..ReinsertOptions::default()
        }
    }

    /// The options of the pipeline's second attempt at step 5, after the
    /// first could not place a split: those of the earlier releases (up to
    /// the last bits of the spherical area, which the energy has summed as
    /// a series for small faces since [`crate::optimize::energy::spherical_area`]
    /// came in, these are the step 5 they ran; the final phase after it
    /// weights its faces' terms as [`term_weights`] has since). The
    /// levels' energy has no square of the angle term and weights both
    /// terms of a face by its share, the coarse levels (below 2000
    /// vertices) weigh area as the rest, and they run up to 20 iterations
    /// for at most 4000 vertex visits.
    pub fn previous(w: f64) -> Self {
        ReinsertOptions {
            area_weight: w,
            angle_square: false,
            coarse_below: 2000,
            coarse_area_weight: 0.0,
            coarse_work: 4_000,
            coarse_iterations: 20,
            term_weights: false,
            ..ReinsertOptions::default()
        }
    }

    /// The options of the pipeline's third attempt at step 5, after a
    /// split could not be placed ([`crate::pipeline`]), for a map of area
    /// weight `w`: the coarse levels weigh area at least
    /// [`retry_coarse_area_weight`], and the levels of fewer than 8000
    /// vertices may run twice the iterations (for up to 8000 vertex visits,
    /// at most 40). Area spread while the mesh is
    /// coarse leaves room for the splits of long thin parts, which the
    /// coarse levels otherwise crush.
    ///
    /// Measured with `tube_study --large` (9 tubes, 3 weights): all 27 maps
    /// certified with these options, 18 without a retry, 24 with the area
    /// weight alone. The tubes are sensitive to the amount of work: with
    /// 8000 visits and at most 20 iterations, or 20000 and 60, the 10^4
    /// cylinder or the 16-turn spiral was refused again at some weight.
    pub fn retry(w: f64) -> Self {
        ReinsertOptions {
            coarse_area_weight: retry_coarse_area_weight(w),
            coarse_work: 8_000,
            coarse_iterations: 40,
            ..ReinsertOptions::previous(w)
        }
    }

    /// The options of the pipeline's fourth and last attempt at step 5,
    /// after the first three could not place a split, for a map of area
    /// weight `w`: those of the first attempt for an area weight of at
    /// least [`SPREAD_LEVEL_AREA_WEIGHT`] (the levels, coarse and fine, weigh
    /// area at least that, with the logarithmic angle term of
    /// [`crate::optimize::energy::angle_log`], and take Newton steps below
    /// 2000 vertices, [`newton_levels`]; 0.97 and gradient steps until the
    /// Newton levels came in);
    /// the final phase keeps the map's own weight. The levels weight both
    /// terms of a face by its share, as the first attempt did before
    /// [`term_weights`]. Of all the options
    /// tried, these spread a long thin part the most while the mesh is
    /// coarse (`tube_study --large` has certified every tube at area weight
    /// 0.97 with them), at the cost of the map's angles.
    ///
    /// Measured: with the terms weighted as the first attempt weights
    /// them, in this attempt and in the second and third, the conformal
    /// map of the large 10^3 straight tube (32,002 vertices) was refused
    /// by all four (the first at split 3384 of 31998, the last at 1878).
    ///
    /// Measured: a change in the last bits of the spherical area (its
    /// series for small faces) made the balanced map of the small 10^3
    /// straight tube refused by the first three attempts (at splits 2284,
    /// 187 and 1012 of 3184), and these options certified it.
    pub fn spread(w: f64) -> Self {
        ReinsertOptions {
            term_weights: false,
            ..ReinsertOptions::for_area_weight(w.max(SPREAD_LEVEL_AREA_WEIGHT))
        }
    }

    /// Placement only: the `eps` construction (and the rescue, with the
    /// re-embedding only as the last resort of a split), `kept` moving
    /// once after each split, no other optimization.
    pub fn placement_only() -> Self {
        ReinsertOptions {
            local_rounds: 0,
            neighbours: 0,
            pair: false,
            target_first: false,
            level_sweeps: 0,
            mobius: false,
            max_reembeds: 0,
            ..ReinsertOptions::default()
        }
    }
}

#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ReinsertStats {
    pub splits: u64,
    /// Splits placed with both ends at once.
    pub pair: u64,
    /// Splits placed at the shape-aware target of `removed`.
    pub direct: u64,
    /// Splits placed by the `eps` construction.
    pub eps: u64,
    /// Splits that needed the rescue.
    pub rescued: u64,
    /// Möbius magnifications applied by the rescue.
    pub zooms: u64,
    /// Levels laid out afresh ([`reembed`]), and their total vertex count.
    pub reembeds: u64,
    pub reembedded: u64,
    /// Accepted Möbius centrings.
    pub centrings: u64,
    /// Accepted optimization moves.
    pub moves: u64,
    /// Levels at which the optimizer ran.
    pub levels: u64,
    /// Smallest `eps` (a distance on the unit sphere) that the construction needed.
    pub min_eps: f64,
    /// Splits of a parallel batch undone and made again because an earlier
    /// split of the batch needed the whole layout (0 on one thread).
    pub undone: u64,
}

/// Replays every collapse of `pm` in reverse. On entry `sphere` holds a valid
/// embedding of the current level of `pm` (alive vertices, unit vectors, every
/// face positive); on success it holds one of the full mesh. `reference`
/// holds the PCA-normalized input positions (for shape-aware placement).
pub fn reinsert(
    pm: &mut ProgressiveMesh,
    sphere: &mut [DVec3],
    reference: &[DVec3],
    area_weight: f64,
    threads: &Threads,
    progress: &mut Progress,
) -> Result<ReinsertStats> {
    let opts = ReinsertOptions {
        area_weight,
        ..ReinsertOptions::default()
    };
    reinsert_with(pm, sphere, reference, &opts, threads, progress)
}

const NO_SKIP: [u32; 2] = [u32::MAX; 2];

/// Re-embedded vertices that do not count against `reembed_budget` (small meshes are cheap).
const REEMBED_FREE: u64 = 50_000;

/// The buffers of one split's placement and local moves.
#[derive(Default)]
struct Scratch {
    opp: Vec<(u32, u32)>,
    coarse: Vec<(u32, u32)>,
    nb: Vec<u32>,
}

/// Splits a batch takes at most (module `batch`).
const MAX_BATCH: usize = 512;

/// Below this mean length of the batches, the splits go one by one for
/// `SERIAL_STRETCH` splits. Measured: the 3,198,018-vertex refinement of
/// nefertiti (its flat, evenly subdivided regions make many collapses of
/// equal cost, taken in a row, next to each other) had batches of 3.1
/// splits on average, and its step 5 took 48.0 s against 39.3 s for splits
/// one by one; the 799,506-vertex one had 63 and nefertiti 19.
const MIN_MEAN_BATCH: f64 = 8.0;
const SERIAL_STRETCH: u64 = 4096;

/// Reusable buffers and per-vertex state.
#[derive(Default)]
struct Work {
    scratch: Scratch,
    moved: Vec<DVec3>,
    /// Input area each vertex stands for (its cluster; see [`clusters`]).
    cluster: Vec<f64>,
    /// The alive vertices, in the order they became alive, and each one's index there.
    alive: Vec<u32>,
    slot: Vec<u32>,
    /// Per face of the mesh, its index in the current level's faces ([`level_refs`]).
    face_slot: Vec<u32>,
}

/// [`reinsert`] with every option.
pub fn reinsert_with(
    pm: &mut ProgressiveMesh,
    sphere: &mut [DVec3],
    reference: &[DVec3],
    opts: &ReinsertOptions,
    threads: &Threads,
    progress: &mut Progress,
) -> Result<ReinsertStats> {
    let n = pm.vertex_count();
    if sphere.len() < n || reference.len() < n {
        return err(
            Status::CertificationFailed,
            format!(
                "reinsertion needs {n} positions, got {} on the sphere and {} reference",
                sphere.len(),
                reference.len()
            ),
        );
    }
    // The entry embedding must be valid: everything below relies on it.
    for f in 0..pm.face_count() as u32 {
        if pm.is_face_alive(f) {
            let [a, b, c] = pm.tri(f).map(|v| sphere[v as usize]);
            if orient_origin(a, b, c) != 1 {
                return err(
                    Status::CertificationFailed,
                    format!(
                        "reinsertion started from an invalid embedding: face {f} {:?} is not positive",
                        pm.tri(f)
                    ),
                );
            }
        }
    }
    let total = pm.collapses().len();
    let mut stats = ReinsertStats {
        min_eps: f64::INFINITY,
        ..ReinsertStats::default()
    };
    let mut work = Work::default();
    let Clusters {
        area,
        mut sum,
        snapshot,
    } = clusters(pm, reference);
    work.cluster = area;
    let mut rep: Vec<DVec3> = if opts.centroids {
        (0..n)
            .map(|v| centroid(work.cluster[v], sum[v], reference[v]))
            .collect()
    } else {
        Vec::new()
    };
    work.alive = (0..n as u32).filter(|&v| pm.is_vertex_alive(v)).collect();
    work.slot = vec![u32::MAX; n];
    for (i, &v) in work.alive.iter().enumerate() {
        work.slot[v as usize] = i as u32;
    }
    let blend = opts.area_blend.clamp(0.0, 1.0);
    let ratio = if opts.level_ratio.is_finite() {
        opts.level_ratio.max(1.01)
    } else {
        f64::INFINITY
    };
    // Small levels are optimized more often (every coarse_ratio): they are
    // cheap, and where a long thin part is laid out before its rings crowd.
    let coarse_ratio = opts.coarse_ratio.clamp(1.01, ratio);
    let full = work.alive.len() + pm.collapses().len();
    let grow = |m: usize| {
        if m < opts.coarse_below {
            m as f64 * coarse_ratio
        } else {
            fine_level_after(m, full, ratio)
        }
    };
    let mut next_level = grow(work.alive.len());
    // The levels keep at least a little area term: with angles alone a long
    // part is crushed exponentially while the mesh is coarse, past what
    // later splits can be placed in (conformal maps of tubes).
    // The angle term's square is that of the levels' area weight (the
    // map's, raised to MIN_LEVEL_AREA_WEIGHT), at the coarse levels too.
    let level_weight = opts.area_weight.max(MIN_LEVEL_AREA_WEIGHT);
    let square = if opts.angle_square {
        angle_square(level_weight)
    } else {
        0.0
    };
    let weights = Weights {
        square,
        ..Weights::from_area_weight(level_weight)
    };
    let coarse_weights = Weights {
        square,
        ..Weights::from_area_weight(level_weight.max(opts.coarse_area_weight))
    };
    let min_angle = opts.level_min_angle_deg.to_radians().clamp(1e-6, 1.0);
    progress.report(Stage::Reinsert, 0.0)?;
    // One split at a time on one thread; on more, batches of consecutive
    // splits that do not see each other, placed in parallel (the same map,
    // bit for bit: see `batch`).
    let parallel = opts.parallel_splits && threads.count() > 1;
    // Batches pay only when they are long: while their mean length
    // (a moving average) is below MIN_MEAN_BATCH, the splits go one by
    // one for SERIAL_STRETCH splits, then batches are tried again.
    let (mut mean_batch, mut serial_until) = (MIN_MEAN_BATCH * 2.0, 0u64);
    #[cfg(test)]
    let stretch = !opts.always_batch;
    #[cfg(not(test))]
    let stretch = true;
    let mut admission = Admission::new(if parallel { n } else { 0 });
    let mut tasks: Vec<Task> = Vec::new();
    // How many of the next splits the next batch takes, when they were
    // admitted while the last batch was placed.
    let mut pending: Option<usize> = None;
    // The loop runs on the calling thread, each batch's placement on the
    // pool. (Run on the pool, the loop was a little faster, but the level
    // structures it allocated there raised the library's peak at 799,506
    // vertices from 495 MB to 511 and 557 MB in two runs: the worker
    // threads' own malloc arenas.)
    loop {
        // The batch: the admitted splits, or as many as are admitted now.
        let single = !parallel || (stretch && stats.splits < serial_until);
        tasks.clear();
        let limit = batch_limit(work.alive.len(), stats.splits, next_level, opts, single);
        if let Some(count) = pending.take() {
            for _ in 0..count {
                tasks.push(split_next(
                    pm, &mut work, &mut sum, &mut rep, &snapshot, reference, opts,
                ));
            }
        } else {
            admission.begin();
            while tasks.len() < limit {
                match pm.collapses().last() {
                    Some(next) if single || admission.admits(pm, next) => {}
                    _ => break,
                }
                tasks.push(split_next(
                    pm, &mut work, &mut sum, &mut rep, &snapshot, reference, opts,
                ));
            }
        }
        if tasks.is_empty() {
            break;
        }
        if !single && stretch {
            mean_batch += (tasks.len() as f64 - mean_batch) / 16.0;
            if mean_batch < MIN_MEAN_BATCH {
                serial_until = stats.splits + tasks.len() as u64 + SERIAL_STRETCH;
                mean_batch = MIN_MEAN_BATCH * 2.0;
            }
        }
        let level_due = opts.level_sweeps > 0 && work.alive.len() as f64 >= next_level;
        let shape = shape_of(opts, &rep, reference);
        // Each split placed within its neighbourhood and moved (the
        // first that could not be is finished below, the later ones
        // undone); the next batch admitted meanwhile.
        let failed = if single {
            place_in_turn(
                pm,
                sphere,
                shape,
                &mut tasks,
                opts,
                blend,
                &mut work.scratch,
            )
        } else {
            let next_limit = batch_limit(
                work.alive.len(),
                stats.splits + tasks.len() as u64,
                if level_due {
                    grow(work.alive.len())
                } else {
                    next_level
                },
                opts,
                false,
            );
            let (failed, admitted) = threads.run(|| {
                place_together(
                    pm,
                    sphere,
                    shape,
                    &mut tasks,
                    opts,
                    blend,
                    &mut admission,
                    next_limit,
                )
            });
            if failed.is_none() {
                pending = Some(admitted);
            }
            failed
        };
        let kept = failed.map_or(tasks.len(), |j| j + 1);
        for t in tasks[kept..].iter().rev() {
            undo_split(pm, &mut work, &mut sum, &mut rep, opts, t);
        }
        stats.undone += (tasks.len() - kept) as u64;
        for t in &tasks[..kept] {
            stats.merge(&t.stats);
            stats.splits += 1;
        }
        if let Some(j) = failed {
            let shape = shape_of(opts, &rep, reference);
            finish_split(
                pm,
                sphere,
                shape,
                &tasks[j].c,
                opts,
                blend,
                &mut work,
                &mut stats,
                total,
                threads,
            )?;
        }
        debug_assert!(
            tasks[..kept].iter().all(|t| {
                star_valid(pm, sphere, t.c.removed) && star_valid(pm, sphere, t.c.kept)
            })
        );
        if opts.level_sweeps > 0 && work.alive.len() as f64 >= next_level {
            let shape = shape_of(opts, &rep, reference);
            let w = if work.alive.len() < opts.coarse_below {
                coarse_weights
            } else {
                weights
            };
            optimize_current_level(
                pm, sphere, shape, opts, w, min_angle, &mut work, &mut stats, threads,
            );
            next_level = grow(work.alive.len());
        }
        if stats.splits % PROGRESS_EVERY == 0 {
            progress.report(Stage::Reinsert, stats.splits as f64 / total as f64)?;
        }
    }
    if opts.mobius && stats.splits > 0 {
        let faces = alive_faces(pm);
        stats.centrings += mobius_center(pm, &faces, sphere, &mut work, threads) as u64;
    }
    let shape = shape_of(opts, &rep, reference);
    renew(pm, sphere, shape, opts, &work, &mut stats, threads);
    if stats.min_eps == f64::INFINITY {
        stats.min_eps = 0.0;
    }
    progress.report(Stage::Reinsert, 1.0)?;
    Ok(stats)
}

/// The size of the next fine level after one of `m` vertices, on the way
/// to the full mesh of `full` vertices: the least `full / ratio^k` (`k >=
/// 1`) above `m`, or infinity when `m` is at least `full / ratio` (the
/// final phase comes next).
///
/// Counted down from the full mesh (until c3ec426 the fine levels were
/// counted up from the coarse ones, `m * ratio`), so that the last level
/// is always half the mesh: before, it fell anywhere from half to all of
/// it, and its optimizer's buffers (about 370 bytes per vertex) set the
/// library's peak. Measured at 799,506 vertices (`bench_pipeline
/// --subdivide 2 --repeat 1 --stage-memory`): the last level 399,753
/// vertices instead of 554,816, the library peak 491 MB against 545-549
/// (now step 2's), step 5 466 MB against about 546. The maps: with
/// `energy_study --rotate 4` on nefertiti (levels of 12,492 and 24,985
/// vertices instead of 16,558 and 33,116; medians of five maps), the
/// balanced log-area std 0.228 against 0.226 and D_A mean 0.5683
/// against 0.5662 (largest 0.5737 against 0.5751), the authalic
/// log-area std 0.025 as before, the conformal D_A mean 0.0603 against
/// 0.0613; with `--subdivide 1 --rotate 2` (medians of three maps) the
/// balanced D_A mean of cheburashka 0.953 against 0.922 and homer 0.801
/// against 0.776 (log-area std 0.420 against 0.414, 0.542 against
/// 0.537), fandisk and nefertiti within 0.006, the authalic log-area
/// std within 0.001; the meshes under 16,000 vertices have no fine level
/// and keep their maps.
fn fine_level_after(m: usize, full: usize, ratio: f64) -> f64 {
    if !ratio.is_finite() {
        return f64::INFINITY;
    }
    let mut t = full as f64;
    while t / ratio > m as f64 {
        t /= ratio;
    }
    if t >= full as f64 { f64::INFINITY } else { t }
}

/// The centroid of a cluster of input area `a` and area-weighted sum of
/// positions `s`, or `own` (the vertex's input position) for no area.
fn centroid(a: f64, s: DVec3, own: DVec3) -> DVec3 {
    if a > 0.0 { s / a } else { own }
}

/// The positions the targets and the level references see: the cluster
/// centroids `rep` with `opts.centroids`, the input's otherwise.
fn shape_of<'a>(opts: &ReinsertOptions, rep: &'a [DVec3], reference: &'a [DVec3]) -> &'a [DVec3] {
    if opts.centroids { rep } else { reference }
}

/// Splits between two progress reports of step 5.
const PROGRESS_EVERY: u64 = 8192;

/// The most splits the next batch may take, with `alive` vertices alive
/// and `splits` made: it ends at the split that completes a level
/// (`next_level` alive vertices) and at the next multiple of
/// [`PROGRESS_EVERY`] splits, and takes one split when `single`.
fn batch_limit(
    alive: usize,
    splits: u64,
    next_level: f64,
    opts: &ReinsertOptions,
    single: bool,
) -> usize {
    if single {
        return 1;
    }
    let to_report = (PROGRESS_EVERY - splits % PROGRESS_EVERY) as usize;
    let to_level = if opts.level_sweeps > 0 {
        ((next_level - alive as f64).ceil() as usize).max(1)
    } else {
        usize::MAX
    };
    MAX_BATCH.min(to_report).min(to_level)
}

/// Makes the next split of the history and the reinsertion's bookkeeping
/// of it: `removed` alive (`work.alive`, `work.slot`), `kept`'s cluster
/// given back what `removed` brought into it (`work.cluster`, `sum`, and
/// the centroid `rep`). What it overwrote is saved in the task.
fn split_next(
    pm: &mut ProgressiveMesh,
    work: &mut Work,
    sum: &mut [DVec3],
    rep: &mut [DVec3],
    snapshot: &[(f64, DVec3)],
    reference: &[DVec3],
    opts: &ReinsertOptions,
) -> Task {
    let next = *pm.collapses().last().expect("a split is left");
    let kept_faces = pm.faces_of(next.kept).into();
    let c = pm.split().expect("a split is left");
    let (r, k) = (c.removed as usize, c.kept as usize);
    let saved = Saved {
        slot: work.slot[r],
        cluster: work.cluster[k],
        sum: sum[k],
        rep: if opts.centroids { rep[k] } else { DVec3::ZERO },
    };
    work.slot[r] = work.alive.len() as u32;
    work.alive.push(c.removed);
    let (ka, ks) = snapshot[pm.collapses().len()];
    work.cluster[k] = ka;
    sum[k] = ks;
    if opts.centroids {
        rep[k] = centroid(ka, ks, reference[k]);
    }
    Task {
        c,
        kept_faces,
        saved,
        placed: false,
        writes: Default::default(),
        stats: ReinsertStats::empty(),
    }
}

/// Undoes [`split_next`] (the last split made).
fn undo_split(
    pm: &mut ProgressiveMesh,
    work: &mut Work,
    sum: &mut [DVec3],
    rep: &mut [DVec3],
    opts: &ReinsertOptions,
    t: &Task,
) {
    let (r, k) = (t.c.removed as usize, t.c.kept as usize);
    pm.unsplit(&t.c, &t.kept_faces);
    work.alive.pop();
    work.slot[r] = t.saved.slot;
    work.cluster[k] = t.saved.cluster;
    sum[k] = t.saved.sum;
    if opts.centroids {
        rep[k] = t.saved.rep;
    }
}

/// The splits of a batch placed and moved one after the other on the
/// sphere ([`split_task`]), up to the first that could not be placed
/// within its neighbourhood (returned).
fn place_in_turn(
    pm: &ProgressiveMesh,
    sphere: &mut [DVec3],
    shape: &[DVec3],
    tasks: &mut [Task],
    opts: &ReinsertOptions,
    blend: f64,
    scratch: &mut Scratch,
) -> Option<usize> {
    for (i, t) in tasks.iter_mut().enumerate() {
        t.placed = split_task(pm, sphere, shape, &t.c, opts, blend, scratch, &mut t.stats);
        if !t.placed {
            return Some(i);
        }
    }
    None
}

/// The splits of a batch placed and moved in parallel, each on an
/// [`Overlay`] of `sphere`, whose writes are then applied in the
/// history's order up to the first split that could not be placed within
/// its neighbourhood (returned, with the overlays after it dropped);
/// meanwhile the next batch is admitted (at most `next_limit` splits:
/// the count is returned).
#[allow(clippy::too_many_arguments)]
fn place_together(
    pm: &ProgressiveMesh,
    sphere: &mut [DVec3],
    shape: &[DVec3],
    tasks: &mut [Task],
    opts: &ReinsertOptions,
    blend: f64,
    admission: &mut Admission,
    next_limit: usize,
) -> (Option<usize>, usize) {
    let base: &[DVec3] = sphere;
    let ((), admitted) = rayon::join(
        || {
            tasks
                .par_iter_mut()
                .for_each_init(Scratch::default, |scratch, t| {
                    let mut ov = Overlay::new(base);
                    t.placed =
                        split_task(pm, &mut ov, shape, &t.c, opts, blend, scratch, &mut t.stats);
                    t.writes = ov.writes;
                })
        },
        || admission.admit_next(pm, next_limit),
    );
    let failed = tasks.iter().position(|t| !t.placed);
    let applied = failed.map_or(tasks.len(), |j| j + 1);
    for t in &tasks[..applied] {
        for &(v, p) in &t.writes {
            sphere[v as usize] = p;
        }
    }
    (failed, admitted)
}

/// The split `c`, which could not be placed within its neighbourhood,
/// finished on its own: the placement's attempts that move the whole
/// layout ([`place_global`]), as the last resort the level laid out
/// afresh ([`reembed`]) and the split placed again, then its local moves.
#[allow(clippy::too_many_arguments)]
fn finish_split(
    pm: &mut ProgressiveMesh,
    sphere: &mut [DVec3],
    shape: &[DVec3],
    c: &Collapse,
    opts: &ReinsertOptions,
    blend: f64,
    work: &mut Work,
    stats: &mut ReinsertStats,
    total: usize,
    threads: &Threads,
) -> Result<()> {
    let (r, k) = (c.removed, c.kept);
    let label = |mut e: crate::error::Error, splits: u64| {
        e.message = format!(
            "vertex split {splits} of {total} (vertex {r} out of vertex {k}): {}",
            e.message
        );
        e
    };
    if let Err(e) = place_global(pm, sphere, shape, c, opts, blend, work, stats, threads) {
        // Last resort: undo the split, lay the whole level out afresh (its
        // own shortest-edge hierarchy down to a tetrahedron, then this
        // reinsertion), split again and retry.
        if !opts.reembed {
            return Err(label(e, stats.splits));
        }
        pm.collapse(r, k);
        if !reembed(pm, sphere, shape, opts, threads) {
            return Err(label(e, stats.splits));
        }
        stats.reembeds += 1;
        stats.reembedded += pm.alive_vertices() as u64;
        let c2 = pm.split().expect("the collapse just made");
        place(pm, sphere, shape, &c2, opts, blend, work, stats, threads)
            .map_err(|e| label(e, stats.splits))?;
    }
    local_moves(pm, sphere, shape, c, opts, blend, &mut work.scratch, stats);
    Ok(())
}

/// The optimizer on the current level, each time it has grown by the
/// level ratio: after a Möbius centring and (if it has many needles) a
/// fresh layout, [`optimize_level`] with the level's references.
#[allow(clippy::too_many_arguments)]
fn optimize_current_level(
    pm: &ProgressiveMesh,
    sphere: &mut [DVec3],
    shape: &[DVec3],
    opts: &ReinsertOptions,
    w: Weights,
    min_angle: f64,
    work: &mut Work,
    stats: &mut ReinsertStats,
    threads: &Threads,
) {
    // The level's faces first (the centring and the re-embedding move
    // vertices only): the centring then visits them alone.
    let mut sub = pm.extract();
    if opts.mobius {
        stats.centrings += mobius_center(pm, &sub.faces, sphere, work, threads) as u64;
    }
    renew(pm, sphere, shape, opts, work, stats, threads);
    stats.levels += 1;
    let refs = level_refs(pm, &sub, shape, work, min_angle, opts.term_weights, threads);
    // The optimizer needs the level's vertices and faces only (8 bytes a
    // face and 4 a vertex of the mesh less at its peak).
    (sub.local, sub.faces) = (Vec::new(), Vec::new());
    stats.moves += optimize_level(&sub, sphere, &refs, w, opts, threads);
}

/// Runs the optimizer on the current level of `pm`: `opts.level_sweeps`
/// iterations (each a global step and a local sweep), more on small levels
/// (up to `opts.coarse_iterations`, for at most `opts.coarse_work` vertex
/// visits), where they are cheap and where the area they spread matters
/// most; below `opts.newton_below` vertices, up to `opts.newton_iterations`
/// projected Newton steps instead.
fn optimize_level(
    sub: &SubMesh,
    sphere: &mut [DVec3],
    local_refs: &[FaceRef],
    weights: Weights,
    opts: &ReinsertOptions,
    threads: &Threads,
) -> u64 {
    let mut local: Vec<DVec3> = sub.vertices.iter().map(|&v| sphere[v as usize]).collect();
    let extra = (opts.coarse_work / sub.vertices.len().max(1)) as u32;
    let newton = sub.vertices.len() < opts.newton_below;
    let iterations = if newton {
        opts.newton_iterations
    } else {
        opts.level_sweeps.max(extra.min(opts.coarse_iterations))
    };
    let mesh = optimize::FixedMesh::new(local.len(), &sub.tris);
    let Ok(st) = optimize::optimize_embedding(
        &mut local,
        &mesh,
        local_refs,
        weights,
        iterations,
        newton,
        false,
        threads,
        &mut Progress::none(),
        None,
    ) else {
        return 0;
    };
    for (i, &v) in sub.vertices.iter().enumerate() {
        sphere[v as usize] = local[i];
    }
    st.moves
}

/// The vertex visits of each coarse level ([`ReinsertOptions::coarse_work`])
/// in the first attempt at step 5 for a map of area weight `w`: 20,000, and
/// up to twice that as the angle term turns logarithmic
/// ([`crate::optimize::energy::angle_log`]: 20,000 up to the weight 0.95,
/// 40,000 from 0.97 on, so for the authalic 0.99; the balanced and
/// conformal maps are unchanged). With the logarithm the coarse levels
/// have more area left to spread when the default work runs out.
///
/// Measured with `energy_study --weight 0.99` on the shared meshes (the
/// final phase's default 4 iterations), 20,000 against 40,000 visits: the
/// log-area std of homer 0.154 against 0.109, dino 0.797 against 0.620,
/// nefertiti 0.074 against 0.064, spot 0.083 against 0.079, cheburashka
/// 0.135 against 0.140 (cactus, blobby and fandisk the same to 3 digits);
/// at 30,000 and 60,000 homer had 0.122 and 0.113, cheburashka 0.136 and
/// 0.138. Up to 20 iterations per level with 40,000 visits made most of
/// them worse (cactus 0.499, cheburashka 0.160). Nefertiti's reinsertion
/// took 1.35 s against 1.11 s.
///
/// The same work on meshes of every size. Less of it above 10,000
/// vertices for the balanced energy (20,000 x 10,000/n, at least 6000:
/// 876a935, reverted) gave nefertiti (49,971 vertices) better angles
/// (`energy_study --weight 0.77 --rotate 4`: median D_A mean 0.577
/// against 0.638) but, with `--subdivide 1`, worse maps of the other
/// shapes once they are large: the median log-area std of homer (24,002
/// vertices) 0.666 against 0.589, cheburashka (26,674) 0.491 against
/// 0.432, dino (15,662) 2.156 against 1.923 with its D_A mean 54.9
/// against 10.4. Limbs need the coarse levels' area at any size.
pub fn coarse_work(w: f64) -> usize {
    (20_000.0 * (1.0 + crate::optimize::energy::angle_log(w))) as usize
}

/// The Newton steps of the levels ([`ReinsertOptions::newton_below`],
/// [`ReinsertOptions::newton_iterations`]) in the first attempt at step 5
/// for a map of area weight `w`: below 2000 vertices, up to 100 iterations,
/// from the weight [`SPREAD_AREA_WEIGHT`] on (so for the authalic 0.99 and
/// in [`ReinsertOptions::spread`], the balanced energy's respreading of a
/// crushed map); none below it.
///
/// The area of a long part is spread, or not, at the levels below a few
/// thousand vertices: `tube_study --large --slices` showed the large
/// authalic 10^3 tube with a smooth bump of slice ratios (0.21 at one end,
/// 3.5 in the middle, 0.09 at the other) that the final phase did not
/// change, and the levels' gradient steps left it as they found it from
/// about 200 vertices on (`docs/experiments/level-newton.md`). Newton steps
/// converge there. Measured with `tube_study --large --weight authalic`
/// (with [`crate::optimize::guard::MIN_EDGE_DOT`], without which Newton
/// levels of 100 iterations lost the small helix to an antipodal edge),
/// least slice ratios against the build before (the tests ask for 1/3):
/// large 10^4 cylinder 0.803 (0.030), 10^3 0.822 (0.090), bent 0.696
/// (0.116), spiral 0.753 (1.8e-11); small 10^2 0.985 (0.989), 10^3 0.705
/// (0.947), bent 0.991 (0.990), helix 0.894 (0.919), spiral 0.967 (0.957).
/// With 24 iterations (and the bound at `-1 + 1e-6`) the large bent tube
/// and spiral had 0.36 and 0.11.
///
/// The shared meshes' authalic maps (docs/results.md) are a little worse
/// and still within 0.15: log-area std cactus 0.141 (0.147 before), dino
/// 0.092 (0.074), cheburashka 0.032 (0.030), homer 0.026 (0.024),
/// nefertiti 0.024 (0.011), spot 0.022 (0.018), blobby and fandisk the same.
/// Nefertiti's authalic map takes about twice as long: `energy_study
/// --weight authalic`, alternating with the build before, 9.11, 11.02 and
/// 8.48 s against 4.06, 4.48 and 5.34 s (the final phase's moves 680,166
/// against 269,849), the same without the antipodal bound. The balanced
/// energy's first attempt has no Newton levels: its maps are unchanged.
///
/// Not for the lower weights: with them on the balanced energy's first
/// attempt (measured with the bound at `-1 + 1e-6`) the large tubes spread
/// (0.70 to 0.78) but the small straight 10^2, bent, helix and spiral
/// tubes were crushed (0.04 to 0.14, against 0.66 to 0.95 without them),
/// and the conformal tubes stayed crushed, with step 5 taking 5 to 20
/// times as long.
pub fn newton_levels(w: f64) -> (usize, u32) {
    if w >= SPREAD_AREA_WEIGHT {
        (2000, 100)
    } else {
        (0, 0)
    }
}

/// The least area weight of the levels in [`ReinsertOptions::spread`]:
/// the authalic energy's, so that they take its Newton steps below 2000
/// vertices ([`newton_levels`]). Measured with `tube_study --large
/// --weight balanced` (the balanced energy respreads a crushed map with
/// these levels, `pipeline::rebalance`), least slice ratio of the nine
/// tubes (the tests ask for 1/4): the least of them 0.494 at 0.99 and
/// 0.356 at 0.98; at 0.97 (the weight before, with
/// the Newton levels) the small helix was crushed (5.8e-3; its respread
/// map had a log-area std of 2.54, against 0.64 at 0.99).
pub const SPREAD_LEVEL_AREA_WEIGHT: f64 = 0.99;

/// The least area weight of the final phase in [`ReinsertOptions::spread`]'s
/// attempts (the
/// authalic energy's until it became 0.99; the angle term is all
/// logarithmic from this weight on, [`crate::optimize::energy::angle_log`]).
pub const SPREAD_AREA_WEIGHT: f64 = 0.97;

/// The least area weight of the optimizer at the levels of step 5.
const MIN_LEVEL_AREA_WEIGHT: f64 = 0.05;

/// The least area weight of the levels below `coarse_below` vertices in
/// the pipeline's first attempt at step 5, for a map with area weight `w`:
/// from `w` toward 0.95 in proportion to `w / 0.75` (0.95 from 0.75 on,
/// so for the balanced 0.77; 0 for angles alone, `w` from 0.95 on).
///
/// Measured with `energy_study --weight 0.75` on the eight shared meshes
/// (the earlier releases against this one, with the angle term's square
/// and this coarse work): the log-area std over Praun-Hoppe's went from
/// 1.28 to 0.94 on cheburashka, 2.31 to 1.85 on dino, 1.27 to 1.01 on
/// homer and 1.16 to 0.76 on nefertiti. The conformal energy must not get
/// it: at area weight 0, with 0.95 at the coarse levels (a modified
/// build), the D_A mean of blobby rose from 0.0010 to 0.045.
pub fn coarse_area_weight(w: f64) -> f64 {
    let w = w.clamp(0.0, 1.0);
    if w >= 0.95 {
        w
    } else {
        w + (0.95 - w) * (w / 0.75).min(1.0)
    }
}

/// The least area weight of the coarse levels in the pipeline's third
/// attempt at step 5 ([`ReinsertOptions::retry`]), for a map with area
/// weight `w`: 0.95, or halfway from `w` to 1 when that is more.
pub fn retry_coarse_area_weight(w: f64) -> f64 {
    (0.5 * (1.0 + w)).max(0.95)
}

/// The optimizer's reference of every alive face of the level, in the
/// order of `sub.faces` (the level [`ProgressiveMesh::extract`] gives):
/// the shape of the triangle of its corners' `shape` positions (cluster
/// centroids), regularized below `min_angle`, and its share of the input
/// area (the area its corners' clusters stand for, [`face_target`]; at
/// least a thousandth of the mean), with the weights of its terms
/// ([`term_weights`]) if `weighted` (otherwise its share).
fn level_refs(
    pm: &ProgressiveMesh,
    sub: &SubMesh,
    shape: &[DVec3],
    work: &mut Work,
    min_angle: f64,
    weighted: bool,
    threads: &Threads,
) -> Vec<FaceRef> {
    let Work {
        alive,
        cluster,
        face_slot: slot,
        ..
    } = work;
    let cluster: &[f64] = cluster;
    // Every alive face's reference, in parallel; then the sums over the
    // faces in the order of `alive` (each face from its least corner), as
    // they always were.
    let mut refs: Vec<FaceRef> = threads.run(|| {
        sub.faces
            .par_iter()
            .map(|&f| {
                let t = pm.tri(f);
                FaceRef::new(
                    reference_cots(
                        shape[t[0] as usize],
                        shape[t[1] as usize],
                        shape[t[2] as usize],
                        min_angle,
                    ),
                    face_target(pm, cluster, t),
                )
            })
            .collect()
    });
    // Where each face of the level is in `sub.faces` (`slot` has one
    // entry per face of the mesh, set for the level's faces here).
    slot.resize(pm.face_count(), u32::MAX);
    for (i, &f) in sub.faces.iter().enumerate() {
        slot[f as usize] = i as u32;
    }
    let slot: &[u32] = slot;
    // In the order of `alive` (rayon's collect keeps it), so the sums below
    // are the same for any number of threads.
    let faces: Vec<usize> = threads.run(|| {
        alive
            .par_iter()
            .with_min_len(optimize::cg::MIN_LEN)
            .flat_map_iter(|&v| {
                pm.faces_of(v).iter().copied().filter(move |&f| {
                    let t = pm.tri(f);
                    t[0].min(t[1]).min(t[2]) == v
                })
            })
            .map(|f| slot[f as usize] as usize)
            .collect()
    });
    let total: f64 = faces.iter().map(|&i| refs[i].share).sum();
    let floor = 1e-3 * total / faces.len().max(1) as f64;
    let mut sum = 0.0;
    for &i in &faces {
        let r = &mut refs[i];
        r.share = r.share.max(floor);
        sum += r.share;
    }
    if sum > 0.0 {
        for &i in &faces {
            refs[i].share /= sum;
        }
    }
    if weighted {
        term_weights(&mut refs, faces.iter().copied());
    } else {
        for &i in &faces {
            let r = &mut refs[i];
            (r.angle_weight, r.area_weight) = (r.share, r.share);
        }
    }
    refs
}

fn star_valid(pm: &ProgressiveMesh, sphere: &[DVec3], v: u32) -> bool {
    pm.faces_of(v).iter().all(|&f| {
        let [a, b, c] = pm.tri(f).map(|w| sphere[w as usize]);
        valid_face(a, b, c)
    })
}

/// The opposite edges `(a, b)` of the alive faces `(v, a, b)` around `v`,
/// skipping the faces in `skip`.
fn gather(pm: &ProgressiveMesh, v: u32, skip: [u32; 2], out: &mut Vec<(u32, u32)>) {
    out.clear();
    for &f in pm.faces_of(v) {
        if f != skip[0] && f != skip[1] {
            out.push(ProgressiveMesh::opposite_edge(pm.tri(f), v));
        }
    }
}

/// The shape-aware target of vertex `v` (at `p` on the sphere) with fan
/// faces `opp`: 3D mean-value weights of `shape`, blended with the
/// area-equalizing target (fan areas proportional to the 3D areas).
fn target<S: Index<usize, Output = DVec3> + ?Sized>(
    v: u32,
    p: DVec3,
    opp: &[(u32, u32)],
    sphere: &S,
    shape: &[DVec3],
    blend: f64,
) -> Option<DVec3> {
    let pv = shape[v as usize];
    let mut acc = DVec3::ZERO;
    let mut uniform = DVec3::ZERO;
    // One pass for both targets: each fan face's 3D vectors, lengths and
    // cross product serve the mean-value weight and the area fit.
    let mut fit = (blend > 0.0).then(|| AreaFit::new(p));
    for &(a, b) in opp {
        let (sa, sb) = (sphere[a as usize], sphere[b as usize]);
        let ua = shape[a as usize] - pv;
        let ub = shape[b as usize] - pv;
        let (la, lb) = (ua.length(), ub.length());
        let s = ua.cross(ub).length();
        let t = half_tan(la, lb, s, ua.dot(ub));
        if la > 0.0 && lb > 0.0 {
            acc += (t / la) * sa + (t / lb) * sb;
        }
        uniform += sa;
        if let Some(f) = &mut fit
            && !f.add(sa, sb, 0.5 * s)
        {
            fit = None;
        }
    }
    let mvc = unit(acc).or_else(|| unit(uniform))?;
    if let Some(t) = fit.and_then(AreaFit::solve) {
        return unit((1.0 - blend) * mvc + blend * t).or(Some(mvc));
    }
    Some(mvc)
}

/// One guarded move of `v` toward its target. Returns whether it moved.
fn optimize<S: Positions + ?Sized>(
    pm: &ProgressiveMesh,
    sphere: &mut S,
    shape: &[DVec3],
    v: u32,
    opts: &ReinsertOptions,
    blend: f64,
    work: &mut Scratch,
) -> bool {
    gather(pm, v, NO_SKIP, &mut work.opp);
    let p = sphere[v as usize];
    let Some(t) = target(v, p, &work.opp, sphere, shape, blend) else {
        return false;
    };
    let opp = &work.opp;
    let sp: &S = sphere;
    match line_search(p, t, opts.halvings, |q| fan_ok(q, opp, sp)) {
        Move::Accepted(q) => {
            sphere.set(v as usize, q);
            true
        }
        _ => false,
    }
}

/// What each vertex stands for at the current level: the input vertices
/// collapsed into it (itself included), by their barycentric areas (a third
/// of the incident input faces) and area-weighted position sum; and, per
/// collapse, the kept vertex's values before it absorbed the removed one
/// (restored exactly at the split). The input's faces are recovered from
/// the current ones by undoing the relinks of every collapse.
struct Clusters {
    area: Vec<f64>,
    sum: Vec<DVec3>,
    snapshot: Vec<(f64, DVec3)>,
}

fn clusters(pm: &ProgressiveMesh, reference: &[DVec3]) -> Clusters {
    let mut tris: Vec<[u32; 3]> = (0..pm.face_count() as u32).map(|f| pm.tri(f)).collect();
    for c in pm.collapses().iter().rev() {
        for &f in pm.relinked(c) {
            for w in tris[f as usize].iter_mut() {
                if *w == c.kept {
                    *w = c.removed;
                }
            }
        }
    }
    let mut area = vec![0.0; pm.vertex_count()];
    for t in &tris {
        let [a, b, c] = t.map(|v| reference[v as usize]);
        let third = (b - a).cross(c - a).length() / 6.0;
        for &v in t {
            area[v as usize] += third;
        }
    }
    drop(tris);
    let mut sum: Vec<DVec3> = area.iter().zip(reference).map(|(&a, &p)| a * p).collect();
    let mut snapshot = Vec::with_capacity(pm.collapses().len());
    for c in pm.collapses() {
        let (k, r) = (c.kept as usize, c.removed as usize);
        snapshot.push((area[k], sum[k]));
        area[k] += area[r];
        let sr = sum[r];
        sum[k] += sr;
    }
    Clusters {
        area,
        sum,
        snapshot,
    }
}

/// The input area that face `t` stands for: each corner's cluster area
/// shared among its faces.
#[inline]
fn face_target(pm: &ProgressiveMesh, cluster: &[f64], t: [u32; 3]) -> f64 {
    t.iter()
        .map(|&c| cluster[c as usize] / pm.faces_of(c).len().max(1) as f64)
        .sum()
}

/// Möbius centring. Mean-value moves are (nearly) invariant under Möbius
/// transformations of the sphere, so a layout drifts toward one that
/// crowds the surface into a small cap (the collapse of Alexa's
/// relaxation). With `m` the centre of the target areas (each face's input
/// area at its centroid), the hyperbolic translation of the ball that sends
/// `m` to the origin spreads that cap out again. Applied only when every
/// alive face stays positive (exact check on the rounded result), with `m`
/// halved up to 8 times otherwise.
/// `faces` are the alive faces of `pm` in increasing order ([`alive_faces`]).
fn mobius_center(
    pm: &ProgressiveMesh,
    faces: &[u32],
    sphere: &mut [DVec3],
    work: &mut Work,
    threads: &Threads,
) -> bool {
    let (mut m, mut total) = (DVec3::ZERO, 0.0);
    for &f in faces {
        let t = pm.tri(f);
        let w = face_target(pm, &work.cluster, t);
        m += w * (sphere[t[0] as usize] + sphere[t[1] as usize] + sphere[t[2] as usize]);
        total += 3.0 * w;
    }
    if !(total > 0.0) {
        return false;
    }
    let a = m / total;
    if !(a.length() > 1e-3 && a.length() < 0.9) {
        return false;
    }
    mobius_apply(pm, faces, sphere, work, a, NO_SKIP, 8, threads)
}

/// The alive faces of `pm`, in increasing order.
fn alive_faces(pm: &ProgressiveMesh) -> Vec<u32> {
    (0..pm.face_count() as u32)
        .filter(|&f| pm.is_face_alive(f))
        .collect()
}

/// Applies to every alive vertex the hyperbolic translation of the ball
/// that sends `a` (|a| < 1) to the origin (it maps the sphere onto itself,
/// preserving angles), if every alive face but those in `skip` stays
/// positive (exact check); else retries with `a` halved, at most `halvings`
/// times. Returns whether it applied one. `faces` are the alive faces of
/// `pm` ([`alive_faces`]).
#[allow(clippy::too_many_arguments)]
fn mobius_apply(
    pm: &ProgressiveMesh,
    faces: &[u32],
    sphere: &mut [DVec3],
    work: &mut Work,
    mut a: DVec3,
    skip: [u32; 2],
    halvings: u32,
    threads: &Threads,
) -> bool {
    let Work {
        alive, slot, moved, ..
    } = work;
    moved.resize(alive.len(), DVec3::ZERO);
    for _ in 0..=halvings {
        let aa = a.length_squared();
        let pos: &[DVec3] = sphere;
        let ok = threads.run(|| {
            moved
                .par_iter_mut()
                .zip(alive.par_iter())
                .for_each(|(m, &v)| {
                    let x = pos[v as usize];
                    let d = 1.0 - 2.0 * a.dot(x) + aa;
                    *m = ((1.0 - aa) * (x - a) / d - a).normalize();
                });
            let moved: &[DVec3] = moved;
            moved.par_iter().all(|p| p.is_finite())
                && faces.par_iter().all(|&f| {
                    if f == skip[0] || f == skip[1] {
                        return true;
                    }
                    let t = pm.tri(f).map(|v| moved[slot[v as usize] as usize]);
                    valid_face(t[0], t[1], t[2])
                })
        });
        if ok {
            for (i, &v) in alive.iter().enumerate() {
                sphere[v as usize] = moved[i];
            }
            return true;
        }
        a *= 0.5;
    }
    false
}

/// Lays the current level of `pm` out afresh: its own hierarchy (greedy
/// shortest-edge collapses of the level, on the `shape` positions, down to
/// a tetrahedron), the tetrahedron's projection or a regular one, then this
/// reinsertion (without a nested re-embedding). On success every alive
/// vertex has a new position and every alive face is positive (by
/// construction, as for any reinsertion); on failure nothing changes.
fn reembed(
    pm: &ProgressiveMesh,
    sphere: &mut [DVec3],
    shape: &[DVec3],
    opts: &ReinsertOptions,
    threads: &Threads,
) -> bool {
    let sub = pm.extract();
    let pos: Vec<DVec3> = sub.vertices.iter().map(|&v| shape[v as usize]).collect();
    let mut local = ProgressiveMesh::new(pos.len(), &sub.tris);
    shortest_edge_collapses(&mut local, &pos, 4);
    let mut layout = pos.clone();
    crate::visibility::fallback(&mut local, &mut layout);
    let nested = ReinsertOptions {
        reembed: false,
        max_reembeds: 0,
        ..*opts
    };
    if reinsert_with(
        &mut local,
        &mut layout,
        &pos,
        &nested,
        threads,
        &mut Progress::none(),
    )
    .is_err()
    {
        return false;
    }
    for (i, &v) in sub.vertices.iter().enumerate() {
        sphere[v as usize] = layout[i];
    }
    true
}

/// A level whose layout has many needles (faces with an angle below 1
/// degree) is laid out afresh ([`reembed`]), and the layout with fewer
/// needles kept.
fn renew(
    pm: &ProgressiveMesh,
    sphere: &mut [DVec3],
    shape: &[DVec3],
    opts: &ReinsertOptions,
    work: &Work,
    stats: &mut ReinsertStats,
    threads: &Threads,
) {
    let level = work.alive.len() as u64;
    if stats.reembeds >= opts.max_reembeds as u64
        || (stats.reembedded + level) as f64
            > opts.reembed_budget * work.slot.len() as f64 + REEMBED_FREE as f64
    {
        return;
    }
    let bad = needles(pm, sphere, threads);
    if bad as f64 <= opts.needle_fraction * pm.alive_faces() as f64 {
        return;
    }
    let before: Vec<DVec3> = work.alive.iter().map(|&v| sphere[v as usize]).collect();
    if reembed(pm, sphere, shape, opts, threads) {
        stats.reembeds += 1;
        stats.reembedded += level;
        if needles(pm, sphere, threads) >= bad {
            for (i, &v) in work.alive.iter().enumerate() {
                sphere[v as usize] = before[i];
            }
        }
    }
}

/// Alive faces with an angle below 1 degree on the sphere.
fn needles(pm: &ProgressiveMesh, sphere: &[DVec3], threads: &Threads) -> usize {
    let limit = 1f64.to_radians().cos();
    threads.run(|| {
        (0..pm.face_count() as u32)
            .into_par_iter()
            .filter(|&f| pm.is_face_alive(f))
            .filter(|&f| {
                let p = pm.tri(f).map(|v| sphere[v as usize]);
                (0..3).any(|i| {
                    let u = (p[(i + 1) % 3] - p[i]).normalize_or_zero();
                    let w = (p[(i + 2) % 3] - p[i]).normalize_or_zero();
                    u.dot(w) > limit
                })
            })
            .count()
    })
}

/// Greedy collapses of the shortest edges (lengths of `pos`; the kept
/// vertex stays), under the link condition, down to `target` vertices.
pub fn shortest_edge_collapses(pm: &mut ProgressiveMesh, pos: &[DVec3], target: usize) {
    use std::cmp::Reverse;
    use std::collections::BinaryHeap;
    let key = |a: u32, b: u32| {
        let l = (pos[a as usize] - pos[b as usize]).length();
        Reverse((l.to_bits(), a.min(b), a.max(b)))
    };
    let mut heap = BinaryHeap::new();
    for f in 0..pm.face_count() as u32 {
        let t = pm.tri(f);
        for i in 0..3 {
            if t[i] < t[(i + 1) % 3] {
                heap.push(key(t[i], t[(i + 1) % 3]));
            }
        }
    }
    let mut nb: Vec<u32> = Vec::new();
    while pm.alive_vertices() > target.max(4) {
        let (removed, kept) = match heap.pop() {
            Some(Reverse((_, a, b))) => {
                if !pm.is_vertex_alive(a) || !pm.is_vertex_alive(b) {
                    continue;
                }
                if pm.can_collapse(a, b) {
                    (a, b)
                } else if pm.can_collapse(b, a) {
                    (b, a)
                } else {
                    continue;
                }
            }
            // An edge refused earlier may have become collapsible: scan.
            None => match pm.any_collapse() {
                Some(e) => e,
                None => return,
            },
        };
        pm.collapse(removed, kept);
        nb.clear();
        for &f in pm.faces_of(kept) {
            nb.extend(pm.tri(f).into_iter().filter(|&w| w != kept));
        }
        nb.sort_unstable();
        nb.dedup();
        for &w in &nb {
            heap.push(key(kept, w));
        }
    }
}

/// In the tangent plane at `pk`, the unit bisector of the counter-clockwise
/// sector from the direction of `sr` to that of `sl`.
fn bisector(pk: DVec3, sr: DVec3, sl: DVec3) -> Option<DVec3> {
    let rh = unit(sr - pk * sr.dot(pk))?;
    let lh = unit(sl - pk * sl.dot(pk))?;
    let mut th = pk.dot(rh.cross(lh)).atan2(rh.dot(lh));
    if th <= 0.0 {
        th += std::f64::consts::TAU;
    }
    let h = 0.5 * th;
    unit(h.cos() * rh + h.sin() * pk.cross(rh))
}

/// One split of a batch (module `batch`): its placement within its
/// neighbourhood ([`place_local`]), then the local moves after it.
/// Returns false, with the moves not made, when the placement needs the
/// attempts that move the whole layout ([`place_global`]).
#[allow(clippy::too_many_arguments)]
fn split_task<S: Positions + ?Sized>(
    pm: &ProgressiveMesh,
    sphere: &mut S,
    shape: &[DVec3],
    c: &Collapse,
    opts: &ReinsertOptions,
    blend: f64,
    work: &mut Scratch,
    stats: &mut ReinsertStats,
) -> bool {
    if !place_local(pm, sphere, shape, c, opts, blend, work, stats) {
        return false;
    }
    local_moves(pm, sphere, shape, c, opts, blend, work, stats);
    true
}

/// The guarded moves after a split: `kept`, then `local_rounds` rounds of
/// `removed` and `kept`, then up to `neighbours` ring neighbours of
/// `removed` and `removed` again.
#[allow(clippy::too_many_arguments)]
fn local_moves<S: Positions + ?Sized>(
    pm: &ProgressiveMesh,
    sphere: &mut S,
    shape: &[DVec3],
    c: &Collapse,
    opts: &ReinsertOptions,
    blend: f64,
    work: &mut Scratch,
    stats: &mut ReinsertStats,
) {
    let (r, k) = (c.removed, c.kept);
    macro_rules! mv {
        ($v:expr) => {
            stats.moves += optimize(pm, sphere, shape, $v, opts, blend, work) as u64
        };
    }
    if opts.move_kept {
        mv!(k);
    }
    for _ in 0..opts.local_rounds {
        mv!(r);
        mv!(k);
    }
    if opts.neighbours > 0 {
        work.nb.clear();
        for &f in pm.faces_of(r) {
            let (a, _) = ProgressiveMesh::opposite_edge(pm.tri(f), r);
            if a != k && work.nb.len() < opts.neighbours as usize {
                work.nb.push(a);
            }
        }
        work.nb.sort_unstable();
        let nb = std::mem::take(&mut work.nb);
        for &u in &nb {
            mv!(u);
        }
        work.nb = nb;
        if opts.local_rounds > 0 {
            mv!(r);
        }
    }
}

/// Places the split `c` (see the module notes): [`place_local`], then
/// [`place_global`].
#[allow(clippy::too_many_arguments)]
fn place(
    pm: &ProgressiveMesh,
    sphere: &mut [DVec3],
    shape: &[DVec3],
    c: &Collapse,
    opts: &ReinsertOptions,
    blend: f64,
    work: &mut Work,
    stats: &mut ReinsertStats,
    threads: &Threads,
) -> Result<()> {
    if place_local(pm, sphere, shape, c, opts, blend, &mut work.scratch, stats) {
        return Ok(());
    }
    place_global(pm, sphere, shape, c, opts, blend, work, stats, threads)
}

/// The attempts at placing the split `c` that move only `kept`, `removed`
/// and `kept`'s ring: the constructions of [`try_place`], then again after
/// each of the three rescues ([`rescue`]). Returns whether one succeeded.
#[allow(clippy::too_many_arguments)]
fn place_local<S: Positions + ?Sized>(
    pm: &ProgressiveMesh,
    sphere: &mut S,
    shape: &[DVec3],
    c: &Collapse,
    opts: &ReinsertOptions,
    blend: f64,
    work: &mut Scratch,
    stats: &mut ReinsertStats,
) -> bool {
    #[cfg(test)]
    if opts.fail_local_every > 0 && c.removed % opts.fail_local_every == 0 {
        return false;
    }
    for attempt in 0..4u32 {
        if attempt > 0 {
            rescue(pm, sphere, shape, c, attempt, work);
        }
        if try_place(pm, sphere, shape, c, opts, blend, work, stats, attempt > 0) {
            return true;
        }
    }
    false
}

/// The attempts after [`place_local`]'s: the whole layout magnified
/// around `kept` (Möbius, three strengths), the constructions of
/// [`try_place`] after each.
#[allow(clippy::too_many_arguments)]
fn place_global(
    pm: &ProgressiveMesh,
    sphere: &mut [DVec3],
    shape: &[DVec3],
    c: &Collapse,
    opts: &ReinsertOptions,
    blend: f64,
    work: &mut Work,
    stats: &mut ReinsertStats,
    threads: &Threads,
) -> Result<()> {
    let (r, k) = (c.removed as usize, c.kept as usize);
    for t in [0.9, 0.99, 0.999] {
        sphere[r] = sphere[k];
        let faces = alive_faces(pm);
        if mobius_apply(pm, &faces, sphere, work, t * sphere[k], c.dead, 0, threads) {
            stats.zooms += 1;
        }
        if try_place(
            pm,
            sphere,
            shape,
            c,
            opts,
            blend,
            &mut work.scratch,
            stats,
            true,
        ) {
            return Ok(());
        }
    }
    err(
        Status::DidNotConverge,
        "no position in the kernel of its ring passed the exact orientation check, \
         even after moving the split vertex and its ring and magnifying the layout around it",
    )
}

/// One try at placing the split `c` from `removed` coincident with
/// `kept`: both ends at once ([`pair_place`]), `removed` at its target,
/// or the `eps` construction ([`eps_place`]) followed by a guarded move
/// toward the target. `rescued`: the try follows a rescue (counted in the
/// stats). Returns whether it placed the split.
#[allow(clippy::too_many_arguments)]
fn try_place<S: Positions + ?Sized>(
    pm: &ProgressiveMesh,
    sphere: &mut S,
    shape: &[DVec3],
    c: &Collapse,
    opts: &ReinsertOptions,
    blend: f64,
    work: &mut Scratch,
    stats: &mut ReinsertStats,
    rescued: bool,
) -> bool {
    let (r, k) = (c.removed as usize, c.kept as usize);
    let pk = sphere[k];
    sphere.set(r, pk);
    let rescued = rescued as u64;
    if opts.pair {
        if let Some((xk, xr)) = pair_place(pm, sphere, c, work) {
            sphere.set(k, xk);
            sphere.set(r, xr);
            stats.pair += 1;
            stats.rescued += rescued;
            return true;
        }
    }
    gather(pm, c.removed, NO_SKIP, &mut work.opp);
    let goal = target(c.removed, pk, &work.opp, sphere, shape, blend);
    if opts.target_first {
        if let Some(t) = goal {
            if fan_ok(t, &work.opp, sphere) {
                sphere.set(r, t);
                stats.direct += 1;
                stats.rescued += rescued;
                return true;
            }
        }
    }
    if let Some((q, eps)) = eps_place(pk, c, &work.opp, sphere, opts.eps_halvings) {
        stats.eps += 1;
        stats.rescued += rescued;
        stats.min_eps = stats.min_eps.min(eps);
        sphere.set(r, q);
        if let Some(t) = goal {
            let opp = &work.opp;
            let sp: &S = sphere;
            if let Move::Accepted(q2) = line_search(q, t, opts.halvings, |x| fan_ok(x, opp, sp)) {
                sphere.set(r, q2);
            }
        }
        return true;
    }
    false
}

/// Both ends of the split at once: `kept` and `removed` as the solution of
/// the 2-vertex Tutte system `x_v = sum_j x_j / deg(v)` (each end's
/// neighbours, the other end included, at their sphere positions; in 3D,
/// then normalized), pulled toward `kept`'s old position (halving, 3
/// tries) until the exact check of every face of both passes. Uniform
/// weights: 3D mean-value weights would put the two ends as close as the
/// (short) collapsed edge is in 3D, next to a ring that is far on a coarse
/// level, and start needles. `None` when no try passes.
fn pair_place<S: Index<usize, Output = DVec3> + ?Sized>(
    pm: &ProgressiveMesh,
    sphere: &S,
    c: &Collapse,
    work: &mut Scratch,
) -> Option<(DVec3, DVec3)> {
    let (r, k) = (c.removed, c.kept);
    gather(pm, r, NO_SKIP, &mut work.opp);
    gather(pm, k, NO_SKIP, &mut work.coarse);
    // Each face (v, a, b) counts a and b once: every neighbour twice.
    let system = |opp: &[(u32, u32)], other: u32| -> (DVec3, f64, f64) {
        let (mut b, mut w, mut wo) = (DVec3::ZERO, 0.0, 0.0);
        for &(x, y) in opp {
            for z in [x, y] {
                w += 1.0;
                if z == other {
                    wo += 1.0;
                } else {
                    b += sphere[z as usize];
                }
            }
        }
        (b, w, wo)
    };
    let (bk, wk, wkr) = system(&work.coarse, r);
    let (br, wr, wrk) = system(&work.opp, k);
    let det = wk * wr - wkr * wrk;
    if !(det > 0.0) {
        return None;
    }
    let yk = (bk * wr + br * wkr) / det;
    let xk = unit(yk)?;
    let xr = unit((br + wrk * yk) / wr)?;
    let pk = sphere[k as usize];
    let pos = |z: u32, qk: DVec3, qr: DVec3| {
        if z == k {
            qk
        } else if z == r {
            qr
        } else {
            sphere[z as usize]
        }
    };
    let mut t = 1.0;
    for _ in 0..3 {
        let qk = unit(pk + t * (xk - pk))?;
        let qr = unit(pk + t * (xr - pk))?;
        let ok = work
            .coarse
            .iter()
            .all(|&(a, b)| valid_face(qk, pos(a, qk, qr), pos(b, qk, qr)))
            && work
                .opp
                .iter()
                .all(|&(a, b)| valid_face(qr, pos(a, qk, qr), pos(b, qk, qr)));
        if ok {
            return Some((qk, qr));
        }
        t *= 0.5;
    }
    None
}

/// The `eps` construction: `normalize(pk + eps d)` for the bisector `d` (and
/// the direction toward the centroid of `removed`'s side), halving `eps`.
fn eps_place<S: Index<usize, Output = DVec3> + ?Sized>(
    pk: DVec3,
    c: &Collapse,
    opp: &[(u32, u32)],
    sphere: &S,
    halvings: u32,
) -> Option<(DVec3, f64)> {
    let d1 = bisector(pk, sphere[c.right as usize], sphere[c.left as usize]);
    let mut side = DVec3::ZERO;
    let mut shortest = f64::INFINITY;
    for &(a, _) in opp {
        if a == c.kept {
            continue;
        }
        let sa = sphere[a as usize];
        side += sa;
        let d = (sa - pk).length();
        if d > 0.0 {
            shortest = shortest.min(d);
        }
    }
    let d2 = unit(side - pk * side.dot(pk));
    if !shortest.is_finite() {
        return None;
    }
    for d in [d1, d2].into_iter().flatten() {
        // Start at half the (floating-point estimate of the) depth of the
        // kernel along d: the faces not on the edge bound how far removed
        // may go; the two faces on the edge only need d inside the sector.
        let mut depth = f64::INFINITY;
        for &(a, b) in opp {
            if a == c.kept || b == c.kept {
                continue;
            }
            let nrm = sphere[a as usize].cross(sphere[b as usize]);
            let dn = d.dot(nrm);
            if dn < 0.0 {
                depth = depth.min(pk.dot(nrm) / -dn);
            }
        }
        let mut eps = if depth.is_finite() && depth > 0.0 {
            0.5 * depth.min(1.0)
        } else {
            0.5 * shortest.min(1.0)
        };
        for _ in 0..halvings {
            if let Some(q) = unit(pk + eps * d) {
                if q != pk && fan_ok(q, opp, sphere) {
                    return Some((q, eps));
                }
            }
            eps *= 0.5;
        }
    }
    None
}

/// At the coarse level (`removed` coincident with `kept`), moves `kept` deeper
/// into its kernel (attempt 1), then also its ring neighbours toward their
/// centroids (attempts 2, 3). Only moves that keep every non-vanishing face
/// positive are made.
fn rescue<S: Positions + ?Sized>(
    pm: &ProgressiveMesh,
    sphere: &mut S,
    shape: &[DVec3],
    c: &Collapse,
    attempt: u32,
    work: &mut Scratch,
) {
    let (r, k) = (c.removed, c.kept);
    let coarse_star = |work: &mut Scratch| {
        gather(pm, k, c.dead, &mut work.coarse);
        gather(pm, r, c.dead, &mut work.opp);
        work.coarse.extend_from_slice(&work.opp);
    };
    if attempt >= 2 {
        coarse_star(work);
        work.nb.clear();
        work.nb.extend(work.coarse.iter().map(|p| p.0));
        work.nb.sort_unstable();
        work.nb.dedup();
        let nb = std::mem::take(&mut work.nb);
        for &u in &nb {
            gather(pm, u, c.dead, &mut work.opp);
            let p = sphere[u as usize];
            let Some(t) = unit(work.opp.iter().map(|&(a, _)| sphere[a as usize]).sum()) else {
                continue;
            };
            let opp = &work.opp;
            let sp: &S = sphere;
            if let Move::Accepted(q) = line_search(p, t, 30, |x| fan_ok(x, opp, sp)) {
                sphere.set(u as usize, q);
            }
        }
        work.nb = nb;
    }
    coarse_star(work);
    let p = sphere[k as usize];
    let uniform: DVec3 = work.coarse.iter().map(|&(a, _)| sphere[a as usize]).sum();
    let t = if attempt == 1 {
        target(k, p, &work.coarse, sphere, shape, 0.0).or_else(|| unit(uniform))
    } else {
        unit(uniform)
    };
    let Some(t) = t else {
        return;
    };
    let coarse = &work.coarse;
    let sp: &S = sphere;
    if let Move::Accepted(q) = line_search(p, t, 30, |x| fan_ok(x, coarse, sp)) {
        sphere.set(k as usize, q);
        sphere.set(r as usize, q);
    }
}

/// tan(alpha / 2) for the angle alpha between two vectors of lengths `la`
/// and `lb`, with `s` the length of their cross product and `d` their dot
/// product; bounded for nearly opposite vectors (and 0 for a zero vector).
#[inline]
fn half_tan(la: f64, lb: f64, s: f64, d: f64) -> f64 {
    let c = la * lb + d;
    let t = s / c.max(1e-6 * la * lb);
    if t.is_finite() { t } else { 0.0 }
}

/// The area-equalizing target of a vertex at `p` with fan faces
/// `(p, a, b)` whose 3D areas are `mu`: in the gnomonic tangent plane at
/// `p` the fan areas are affine in the vertex position, so the position
/// whose areas are proportional to `mu` (in least squares) solves a 2x2
/// system. Built one face at a time ([`AreaFit::add`]); no target when a
/// neighbour is not in the open hemisphere of `p` or the system is
/// singular.
///
/// With `c_k` twice the fan area of face k at the current position and
/// `g_k` its gradient, the wanted change is `c_sum mu_k / mu_sum - c_k`;
/// the normal equations need `sum g g^T`, `sum g mu` and `sum g c`.
struct AreaFit {
    p: DVec3,
    e1: DVec3,
    e2: DVec3,
    c_sum: f64,
    mu_sum: f64,
    m: [f64; 3],
    gm: [f64; 2],
    gc: [f64; 2],
}

impl AreaFit {
    fn new(p: DVec3) -> AreaFit {
        let (e1, e2) = p.any_orthonormal_pair();
        AreaFit {
            p,
            e1,
            e2,
            c_sum: 0.0,
            mu_sum: 0.0,
            m: [0.0; 3],
            gm: [0.0; 2],
            gc: [0.0; 2],
        }
    }

    /// Adds the face `(p, a, b)` of 3D area `mu`; false when `a` or `b` is
    /// not in the open hemisphere of `p` (then there is no target).
    #[inline]
    fn add(&mut self, a: DVec3, b: DVec3, mu: f64) -> bool {
        let (da, db) = (a.dot(self.p), b.dot(self.p));
        if !(da > 1e-3 && db > 1e-3) {
            return false;
        }
        let (ga, gb) = (a / da, b / db);
        let (e1, e2) = (self.e1, self.e2);
        let (ax, ay, bx, by) = (ga.dot(e1), ga.dot(e2), gb.dot(e1), gb.dot(e2));
        let c = ax * by - ay * bx;
        let (g0, g1) = (ay - by, bx - ax);
        self.c_sum += c;
        self.mu_sum += mu;
        self.m[0] += g0 * g0;
        self.m[1] += g0 * g1;
        self.m[2] += g1 * g1;
        self.gm[0] += g0 * mu;
        self.gm[1] += g1 * mu;
        self.gc[0] += g0 * c;
        self.gc[1] += g1 * c;
        true
    }

    fn solve(self) -> Option<DVec3> {
        if !(self.mu_sum > 0.0 && self.c_sum > 0.0) {
            return None;
        }
        let s = self.c_sum / self.mu_sum;
        let (r0, r1) = (s * self.gm[0] - self.gc[0], s * self.gm[1] - self.gc[1]);
        let [m00, m01, m11] = self.m;
        let det = m00 * m11 - m01 * m01;
        if !(det.abs() > 1e-300) {
            return None;
        }
        let x = (m11 * r0 - m01 * r1) / det;
        let y = (m00 * r1 - m01 * r0) / det;
        unit(self.p + x * self.e1 + y * self.e2)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::certify::certify;
    use crate::normalize::pca_normalize;
    use crate::shapes;
    use crate::visibility::fallback;

    #[test]
    fn the_coarse_area_weight_leaves_angles_alone_and_authalic_maps_as_they_are() {
        assert_eq!(coarse_area_weight(0.0), 0.0);
        assert!((coarse_area_weight(0.75) - 0.95).abs() < 1e-12);
        assert_eq!(coarse_area_weight(0.97), 0.97);
        // The coarse levels' work: the default's up to 0.95, twice it from 0.97 on.
        assert_eq!(coarse_work(0.0), ReinsertOptions::default().coarse_work);
        assert_eq!(coarse_work(crate::options::BALANCED_AREA_WEIGHT), 20_000);
        assert_eq!(coarse_work(0.95), 20_000);
        assert_eq!(coarse_work(0.96), 30_000);
        assert_eq!(coarse_work(0.99), 40_000);
        let mut last = 0.0;
        for i in 0..=100 {
            let w = i as f64 / 100.0;
            let c = coarse_area_weight(w);
            assert!(c >= w && c >= last, "{w}: {c}");
            last = c;
        }
        // The later attempts are the earlier releases' options.
        let p = ReinsertOptions::previous(0.75);
        assert!(!p.angle_square && p.coarse_below == 2000 && p.coarse_area_weight == 0.0);
        assert_eq!((p.coarse_work, p.coarse_iterations), (4_000, 20));
        let r = ReinsertOptions::retry(0.75);
        assert!(!r.angle_square && r.coarse_below == 2000);
        assert_eq!((r.coarse_work, r.coarse_iterations), (8_000, 40));
        // Only the first attempt weights the levels' terms apart from the share.
        assert!(ReinsertOptions::for_area_weight(0.77).term_weights);
        assert!(!p.term_weights && !r.term_weights && !ReinsertOptions::spread(0.77).term_weights);
    }

    /// A hierarchy of a generated shape: the visibility fallback on the
    /// full-resolution, PCA-normalized mesh (it collapses until the level projects).
    fn hierarchy(s: &shapes::Shape) -> (ProgressiveMesh, Vec<DVec3>, Vec<DVec3>, Vec<[u32; 3]>) {
        let mesh = crate::mesh::Mesh::new(
            s.positions.clone(),
            s.triangles.clone(),
            &Default::default(),
        )
        .unwrap();
        let tris = mesh.outward_triangles().into_owned();
        let mut reference = s.positions.clone();
        pca_normalize(&mut reference, None);
        let mut pm = ProgressiveMesh::new(reference.len(), &tris);
        let mut sphere = reference.clone();
        fallback(&mut pm, &mut sphere);
        (pm, sphere, reference, tris)
    }

    /// Greedy collapses in index order (any legal edge) down to a tetrahedron:
    /// a harsh hierarchy with high valences.
    fn to_tetrahedron(pm: &mut ProgressiveMesh) {
        while pm.alive_vertices() > 4 {
            let (v, u) = pm.any_collapse().expect("a collapsible edge");
            pm.collapse(v, u);
        }
    }

    fn run(s: &shapes::Shape, opts: &ReinsertOptions) -> (Vec<DVec3>, ReinsertStats) {
        let (mut pm, mut sphere, reference, tris) = hierarchy(s);
        let collapses = pm.collapses().len() as u64;
        let stats = reinsert_with(
            &mut pm,
            &mut sphere,
            &reference,
            opts,
            &Threads::new(2).unwrap(),
            &mut Progress::none(),
        )
        .unwrap_or_else(|e| panic!("{}: {e}", s.name));
        assert_eq!(pm.collapses().len(), 0);
        assert_eq!(stats.splits, collapses);
        certify(&sphere, &tris).unwrap_or_else(|e| panic!("{}: {e}", s.name));
        (sphere, stats)
    }

    fn small_hard_shapes() -> Vec<shapes::Shape> {
        vec![
            shapes::twisted_starfish(3),
            shapes::bent_dumbbell(3),
            shapes::noisy_blob(3),
            shapes::irregular_ellipsoid(3),
            shapes::tetrahedron(),
            shapes::cube(),
            shapes::inward(shapes::twisted_starfish(2)),
        ]
    }

    #[test]
    fn every_hard_shape_is_certified_after_reinsertion() {
        for s in small_hard_shapes() {
            for opts in [
                ReinsertOptions::default(),
                ReinsertOptions::placement_only(),
            ] {
                run(&s, &opts);
            }
        }
    }

    /// The fixture's level-4 shapes (slow in a debug build: the fallback
    /// that builds the hierarchy is quadratic). `cargo test --release -- --ignored`.
    #[test]
    #[ignore]
    fn every_level_4_hard_shape_is_certified_after_reinsertion() {
        for s in shapes::hard_shapes() {
            run(&s, &ReinsertOptions::default());
        }
    }

    #[test]
    fn eps_construction_alone_is_valid_and_used() {
        let s = shapes::twisted_starfish(3);
        let (_, stats) = run(&s, &ReinsertOptions::placement_only());
        assert!(stats.splits > 100, "{stats:?}");
        assert_eq!(stats.eps, stats.splits, "{stats:?}");
        assert_eq!(stats.direct + stats.pair, 0);
    }

    #[test]
    fn from_a_tetrahedron_with_high_valences() {
        for s in [shapes::noisy_blob(3), shapes::twisted_starfish(3)] {
            let (mut pm, mut sphere, reference, tris) = hierarchy(&s);
            to_tetrahedron(&mut pm);
            // A valid embedding of the tetrahedron: the fallback replaces it by a regular one.
            let mut pos = reference.clone();
            assert_eq!(fallback(&mut pm, &mut pos), 0);
            let sub = pm.extract();
            for &v in &sub.vertices {
                sphere[v as usize] = pos[v as usize];
            }
            let stats = reinsert(
                &mut pm,
                &mut sphere,
                &reference,
                0.5,
                &Threads::new(2).unwrap(),
                &mut Progress::none(),
            )
            .unwrap_or_else(|e| panic!("{}: {e}", s.name));
            assert_eq!(stats.splits as usize, s.positions.len() - 4);
            certify(&sphere, &tris).unwrap_or_else(|e| panic!("{}: {e}", s.name));
        }
    }

    /// A split at the floating-point floor: `kept` sits 1e-16 inside the arc
    /// of two of `removed`'s neighbours, so `removed` would have to go in a
    /// band thinner than the rounding of a unit vector. The rescue must move
    /// `kept` deeper into its kernel and then place `removed`.
    #[test]
    fn rescue_at_the_floating_point_floor() {
        let (pos, tris) = shapes::icosphere(1);
        let mut pm = ProgressiveMesh::new(pos.len(), &tris);
        let kept = pm.ring(0)[0];
        assert!(pm.can_collapse(0, kept));
        let c = pm.collapse(0, kept);
        // removed's side of kept's ring: the relinked faces, minus those touching right/left.
        let (b1, b2) = pm
            .relinked(&c)
            .iter()
            .map(|&f| ProgressiveMesh::opposite_edge(pm.tri(f), kept))
            .find(|&(a, b)| ![c.left, c.right].contains(&a) && ![c.left, c.right].contains(&b))
            .expect("an inner edge on removed's side");
        let mut sphere = pos.clone();
        let (s1, s2) = (sphere[b1 as usize], sphere[b2 as usize]);
        let mid = (s1 + s2).normalize();
        let inward = s1.cross(s2).normalize();
        let mut t = 1e-17;
        loop {
            let q = (mid + t * inward).normalize();
            if orient_origin(q, s1, s2) == 1 {
                sphere[kept as usize] = q;
                break;
            }
            t *= 2.0;
        }
        let depth = sphere[kept as usize].dot(inward);
        assert!(depth < 1e-15, "kept must be at the floor, depth {depth:e}");
        assert!(
            star_valid(&pm, &sphere, kept),
            "the crafted coarse level must be valid"
        );
        let reference = pos.clone();
        let stats = reinsert_with(
            &mut pm,
            &mut sphere,
            &reference,
            &ReinsertOptions::placement_only(),
            &Threads::new(2).unwrap(),
            &mut Progress::none(),
        )
        .unwrap();
        assert_eq!(stats.splits, 1);
        assert_eq!(stats.rescued, 1, "{stats:?}");
        certify(&sphere, &tris).unwrap();
    }

    #[test]
    fn an_impossible_budget_is_an_error_not_an_invalid_map() {
        let s = shapes::twisted_starfish(2);
        let (mut pm, mut sphere, reference, _) = hierarchy(&s);
        let opts = ReinsertOptions {
            eps_halvings: 0,
            ..ReinsertOptions::placement_only()
        };
        let e = reinsert_with(
            &mut pm,
            &mut sphere,
            &reference,
            &opts,
            &Threads::new(2).unwrap(),
            &mut Progress::none(),
        )
        .unwrap_err();
        assert_eq!(e.status, Status::DidNotConverge);
        assert!(e.message.contains("vertex split 1 of"), "{}", e.message);
    }

    #[test]
    fn deterministic() {
        let s = shapes::twisted_starfish(3);
        let (a, sa) = run(&s, &ReinsertOptions::default());
        let (b, sb) = run(&s, &ReinsertOptions::default());
        assert_eq!(sa, sb);
        assert!(a.iter().zip(&b).all(|(x, y)| x.to_array() == y.to_array()));
    }

    /// Splits placed in parallel batches give the map of splits placed one
    /// by one, bit for bit, also when a split of a batch needs the whole
    /// layout and the later ones are undone (forced here).
    #[test]
    fn batches_place_the_splits_as_one_by_one() {
        let serial = ReinsertOptions {
            parallel_splits: false,
            ..ReinsertOptions::default()
        };
        let mut undone = 0;
        for s in [shapes::twisted_starfish(4), shapes::bent_dumbbell(4)] {
            for fail in [0, 11] {
                let run_with = |opts: &ReinsertOptions, threads: usize| {
                    let (mut pm, mut sphere, reference, tris) = hierarchy(&s);
                    let opts = ReinsertOptions {
                        fail_local_every: fail,
                        always_batch: true,
                        ..*opts
                    };
                    let stats = reinsert_with(
                        &mut pm,
                        &mut sphere,
                        &reference,
                        &opts,
                        &Threads::new(threads as u32).unwrap(),
                        &mut Progress::none(),
                    )
                    .unwrap_or_else(|e| panic!("{}: {e}", s.name));
                    certify(&sphere, &tris).unwrap_or_else(|e| panic!("{}: {e}", s.name));
                    (sphere, stats)
                };
                let (a, sa) = run_with(&serial, 1);
                assert_eq!(sa.undone, 0);
                if fail > 0 {
                    // Every forced split is finished by the whole-layout attempts.
                    assert!(
                        sa.rescued >= (sa.splits / fail as u64) / 2,
                        "{}: {sa:?}",
                        s.name
                    );
                }
                for threads in [2, 3] {
                    let (b, mut sb) = run_with(&ReinsertOptions::default(), threads);
                    undone += sb.undone;
                    sb.undone = 0;
                    assert_eq!(sa, sb, "{} fail {fail} threads {threads}", s.name);
                    assert!(
                        a.iter().zip(&b).all(|(x, y)| x.to_array() == y.to_array()),
                        "{} fail {fail} threads {threads}",
                        s.name
                    );
                }
            }
        }
        assert!(undone > 0, "no batch was undone");
    }

    #[test]
    fn refuses_an_invalid_start() {
        let s = shapes::twisted_starfish(2);
        let (mut pm, mut sphere, reference, _) = hierarchy(&s);
        let v = (0..pm.vertex_count() as u32)
            .find(|&v| pm.is_vertex_alive(v))
            .unwrap();
        sphere[v as usize] = -sphere[v as usize];
        let e = reinsert(
            &mut pm,
            &mut sphere,
            &reference,
            0.5,
            &Threads::new(2).unwrap(),
            &mut Progress::none(),
        )
        .unwrap_err();
        assert_eq!(e.status, Status::CertificationFailed);
    }

    #[test]
    fn bisector_points_into_the_sector() {
        let pk = DVec3::Z;
        let d = bisector(pk, DVec3::X, DVec3::Y).unwrap();
        assert!((d - DVec3::new(1.0, 1.0, 0.0).normalize()).length() < 1e-12);
        // A reflex sector (270 degrees counter-clockwise from +y to +x).
        let d = bisector(pk, DVec3::Y, DVec3::X).unwrap();
        assert!((d - DVec3::new(-1.0, -1.0, 0.0).normalize()).length() < 1e-12);
    }

    /// The last resort lays a level out afresh, validly.
    #[test]
    fn reembedding_a_level_is_valid() {
        let s = shapes::bent_dumbbell(3);
        let (mut pm, mut sphere, reference, _) = hierarchy(&s);
        // Replay half of the splits, then re-embed that level.
        let half = pm.collapses().len() / 2;
        let mut opts = ReinsertOptions::default();
        opts.max_reembeds = 0;
        for _ in 0..half {
            pm.split();
        }
        // The split-off vertices need positions: lay the level out afresh.
        assert!(reembed(
            &pm,
            &mut sphere,
            &reference,
            &opts,
            &Threads::new(2).unwrap()
        ));
        let sub = pm.extract();
        let local: Vec<DVec3> = sub.vertices.iter().map(|&v| sphere[v as usize]).collect();
        certify(&local, &sub.tris).unwrap();
    }

    /// A layout crowded toward one pole by a Möbius transformation is
    /// spread out again by the centring, and stays valid.
    #[test]
    fn mobius_centring_undoes_a_crowding() {
        let (pos, tris) = shapes::icosphere(2);
        let pm = ProgressiveMesh::new(pos.len(), &tris);
        let mut work = Work::default();
        work.alive = (0..pos.len() as u32).collect();
        work.slot = work.alive.clone();
        work.cluster = clusters(&pm, &pos).area;
        let mut sphere = pos.clone();
        let threads = Threads::new(2).unwrap();
        // Crowd: the translation sending -0.6 z to the origin pushes mass toward +z.
        let faces = alive_faces(&pm);
        assert!(mobius_apply(
            &pm,
            &faces,
            &mut sphere,
            &mut work,
            DVec3::new(0.0, 0.0, -0.6),
            NO_SKIP,
            0,
            &threads
        ));
        let mass_z = |s: &[DVec3]| s.iter().map(|p| p.z).sum::<f64>() / s.len() as f64;
        let crowded = mass_z(&sphere);
        assert!(crowded > 0.3, "{crowded}");
        for _ in 0..5 {
            mobius_center(&pm, &faces, &mut sphere, &mut work, &threads);
        }
        let after = mass_z(&sphere);
        assert!(after.abs() < 0.01, "{crowded} -> {after}");
        certify(&sphere, &tris).unwrap();
    }
}
