//! Beyond the paper: the optimizer of the sphere embedding. It runs at
//! every level of step 5 (each time the reinsertion has grown the mesh by
//! a fixed factor, see [`crate::reinsert`]) and, as a final phase, on the
//! full mesh ([`optimize`]). Area is spread while the mesh is coarse, where
//! one vertex stands for a whole region and a local move shifts area across
//! the sphere; the final phase fixes what is left, with global steps for
//! the low frequencies and local sweeps for the rest.
//!
//! | what | where |
//! |---|---|
//! | the energy of a face (area and angle terms, their weights) | [`energy`] |
//! | a Newton step of one vertex, bounded by the kernel of its ring | [`vertex`] |
//! | a preconditioned step of all vertices, bounded by each face's orientation cubic | [`global`] |
//! | a projected Newton step of all vertices (the final phase, when asked for), bounded the same way | [`newton`] |
//! | the exact check every accepted position passes | [`guard`] |
//!
//! # Never losing injectivity
//! Every accepted position passes the exact orientation test of every face
//! it belongs to, evaluated on the stored unit vectors; every step is also
//! bounded beforehand so that, in exact arithmetic, no face reaches zero
//! along it (linear bound for one vertex, cubic for all). So every face
//! stays positive, and the covering degree, an integer that cannot jump
//! along a path of embeddings with positive faces, stays 1: the map stays
//! a bijection. [`crate::certify`] checks the result again at the end.
//!
//! # Energies
//! One energy with a weight between area and angles ([`energy`]): the
//! options' `energy` is a preset of that weight (`balanced` 0.77,
//! `conformal` 0, `authalic` 0.99) and `area_weight` overrides it. Both terms
//! are barriers (infinite for a degenerate triangle), so needles cost.

pub mod cg;
pub mod energy;
pub mod global;
pub mod guard;
pub mod newton;
pub mod vertex;

use glam::DVec3;
use rayon::prelude::*;

use crate::adjacency::{Neighbours, VertexFaces};
use crate::error::Result;
use crate::progress::{Progress, Stage};
use crate::progressive::ProgressiveMesh;

pub use energy::{FaceRef, Weights};
use vertex::{StarFace, vertex_step};

/// The threads a call's parallel loops run on (the setup and final
/// measurement of step 2, step 5, the final phase, the certificate and
/// the metrics): a pool of its own per call, so that
/// `threads` is honoured and calls do not share workers. Results never
/// depend on the number of threads (colour classes, sums in fixed chunks).
/// The pipeline makes one pool per call, after its memory probe: worker
/// threads reserve address space of their own (glibc's per-thread arenas),
/// which under an address-space limit (`ulimit -v`) made a later probe
/// refuse a small mesh that fits. Validation runs on the pool too, before
/// the map, which then does not probe again.
pub struct Threads {
    pool: rayon::ThreadPool,
}

impl Threads {
    /// `n` threads; 0: one per core.
    pub fn new(n: u32) -> Result<Threads> {
        match rayon::ThreadPoolBuilder::new()
            .num_threads(n as usize)
            .thread_name(|i| format!("spherize-{i}"))
            .build()
        {
            Ok(pool) => Ok(Threads { pool }),
            Err(e) => crate::error::err(
                crate::error::Status::OutOfMemory,
                format!("could not start {n} threads: {e}"),
            ),
        }
    }

    /// Runs `f` on the pool (the calling thread waits).
    pub fn run<R: Send>(&self, f: impl FnOnce() -> R + Send) -> R {
        self.pool.install(f)
    }

    /// The number of threads of the pool.
    pub fn count(&self) -> usize {
        self.pool.current_num_threads()
    }
}

/// The connectivity a sweep needs: the faces around a vertex and the corners of a face.
pub trait Topology {
    fn faces_of(&self, v: u32) -> &[u32];
    fn tri(&self, f: u32) -> [u32; 3];
}

impl Topology for ProgressiveMesh {
    #[inline]
    fn faces_of(&self, v: u32) -> &[u32] {
        ProgressiveMesh::faces_of(self, v)
    }
    #[inline]
    fn tri(&self, f: u32) -> [u32; 3] {
        ProgressiveMesh::tri(self, f)
    }
}

/// A fixed mesh: its triangles and, per vertex, the faces around it and
/// its neighbours (compressed rows), built once for every phase that runs
/// on it (the colouring, the global step's Laplacian).
pub struct FixedMesh<'a> {
    tris: &'a [[u32; 3]],
    faces: VertexFaces,
    nb: Neighbours,
}

impl<'a> FixedMesh<'a> {
    pub fn new(n: usize, tris: &'a [[u32; 3]]) -> Self {
        let faces = VertexFaces::new(n, tris);
        let nb = Neighbours::new(&faces, tris);
        FixedMesh { tris, faces, nb }
    }
}

impl<'a> FixedMesh<'a> {
    pub fn tris(&self) -> &'a [[u32; 3]] {
        self.tris
    }
    pub fn vertex_count(&self) -> usize {
        self.faces.vertex_count()
    }
    /// The faces around each vertex.
    pub fn vertex_faces(&self) -> &VertexFaces {
        &self.faces
    }
    /// The neighbours of each vertex (sorted).
    pub fn neighbours(&self) -> &Neighbours {
        &self.nb
    }
}

/// The corner (0, 1 or 2) at which face `t` has vertex `v` (0 if it has not).
#[inline]
pub fn corner_of(t: [u32; 3], v: u32) -> usize {
    t.iter().position(|&x| x == v).unwrap_or(0)
}

impl Topology for FixedMesh<'_> {
    #[inline]
    fn faces_of(&self, v: u32) -> &[u32] {
        self.faces.of(v)
    }
    #[inline]
    fn tri(&self, f: u32) -> [u32; 3] {
        self.tris[f as usize]
    }
}

/// The step of vertex `v` (see [`vertex_step`]), its star gathered into `star`.
fn step_vertex<T: Topology>(
    topo: &T,
    v: u32,
    sphere: &[DVec3],
    refs: &[FaceRef],
    w: Weights,
    star: &mut Vec<StarFace>,
) -> Option<DVec3> {
    star.clear();
    for &f in topo.faces_of(v) {
        let t = topo.tri(f);
        let i = corner_of(t, v);
        star.push(StarFace::new(
            sphere[t[(i + 1) % 3] as usize],
            sphere[t[(i + 2) % 3] as usize],
            refs[f as usize].rotated(i),
        ));
    }
    if star.is_empty() {
        return None;
    }
    vertex_step(sphere[v as usize], star, w)
}

/// Colour classes of the distinct `vertices` of a mesh with neighbours
/// `nb`: no two vertices of a class share a face (greedy colouring in the
/// order given; in a triangle mesh two vertices share a face only if they
/// are neighbours). The steps of the vertices of a class are independent
/// of each other, so a class can move in parallel and the result is the
/// same for any number of threads.
pub fn colour_classes(nb: &Neighbours, vertices: &[u32]) -> Vec<Vec<u32>> {
    let mut colour = vec![u32::MAX; nb.vertex_count()];
    let mut classes: Vec<Vec<u32>> = Vec::new();
    let mut used: Vec<bool> = Vec::new();
    for &v in vertices {
        used.clear();
        used.resize(classes.len() + 1, false);
        for &u in nb.of(v) {
            let c = colour[u as usize];
            if c != u32::MAX {
                used[c as usize] = true;
            }
        }
        let c = used.iter().position(|&x| !x).unwrap_or(classes.len());
        if c == classes.len() {
            classes.push(Vec::new());
        }
        colour[v as usize] = c as u32;
        classes[c].push(v);
    }
    classes
}

/// Classes smaller than this move on the calling thread (the same result).
/// A vertex step costs about a microsecond, so a class of a few dozen
/// vertices already pays for a second thread: at 256 (until 038e5ce) the
/// levels of step 5 below about 2000 vertices, which run up to 10
/// iterations each, swept on one thread.
const PARALLEL_CLASS: usize = 32;

/// A sweep of [`vertex_step`] over the colour classes in turn, each class
/// in parallel. Returns the number of moves.
pub fn sweep_classes<T: Topology + Sync>(
    topo: &T,
    classes: &[Vec<u32>],
    sphere: &mut [DVec3],
    refs: &[FaceRef],
    w: Weights,
    moved: &mut Vec<Option<DVec3>>,
) -> u64 {
    let mut moves = 0;
    for class in classes {
        let pos: &[DVec3] = sphere;
        if class.len() >= PARALLEL_CLASS {
            class
                .par_iter()
                .map_init(Vec::new, |star, &v| {
                    step_vertex(topo, v, pos, refs, w, star)
                })
                .collect_into_vec(moved);
        } else {
            let mut star = Vec::new();
            moved.clear();
            moved.extend(
                class
                    .iter()
                    .map(|&v| step_vertex(topo, v, pos, refs, w, &mut star)),
            );
        }
        for (&v, q) in class.iter().zip(moved.iter()) {
            if let Some(q) = q {
                sphere[v as usize] = *q;
                moves += 1;
            }
        }
    }
    moves
}

/// Options of the final phase ([`optimize`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OptimizeOptions {
    /// Weight of area against angles, in [0, 1] (see [`energy`]).
    pub area_weight: f64,
    /// Iterations: each a global step, then a local sweep of every vertex. Default 4.
    pub iterations: u32,
    /// Reference angles below this (degrees) are regularized ([`energy::reference_cots`]). Default 1.
    pub min_angle_deg: f64,
    /// Reference areas below this fraction of the mean face area are raised to it. Default 1e-3.
    pub min_share: f64,
    /// Projected Newton steps ([`newton`]) instead of preconditioned
    /// gradient steps: lower distortion per iteration, each iteration
    /// several times dearer. Default false.
    pub newton: bool,
    /// Iterations after `iterations` with the area term raised to the
    /// power [`energy::STEEP_POWER`] (the authalic energy's, see
    /// [`crate::options::AUTHALIC_STEEP_ITERATIONS_PER_SWEEP`]). Default 0.
    pub steep_iterations: u32,
}

impl Default for OptimizeOptions {
    fn default() -> Self {
        OptimizeOptions {
            area_weight: crate::options::BALANCED_AREA_WEIGHT,
            iterations: 4,
            min_angle_deg: 1.0,
            min_share: 1e-3,
            newton: false,
            steep_iterations: 0,
        }
    }
}

/// What the final phase did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct OptimizeStats {
    /// Accepted single-vertex moves.
    pub moves: u64,
    /// Global steps tried, and accepted.
    pub iterations: u64,
    pub global_steps: u64,
}

/// The references of the faces of a mesh: cotangents of `reference`'s
/// triangles (regularized below `min_angle` radians) and area shares
/// (areas below `min_share` times the mean raised to it).
pub fn face_refs(
    reference: &[DVec3],
    tris: &[[u32; 3]],
    min_angle: f64,
    min_share: f64,
) -> Vec<FaceRef> {
    let areas: Vec<f64> = tris
        .iter()
        .map(|t| energy::chord_area(&t.map(|v| reference[v as usize])))
        .collect();
    let mean = areas.iter().sum::<f64>() / tris.len().max(1) as f64;
    let floor = min_share * mean;
    let total: f64 = areas.iter().map(|&a| a.max(floor)).sum();
    let mut refs: Vec<FaceRef> = tris
        .iter()
        .zip(&areas)
        .map(|(t, &a)| {
            let [p0, p1, p2] = t.map(|v| reference[v as usize]);
            let share = if total > 0.0 {
                a.max(floor) / total
            } else {
                1.0 / tris.len() as f64
            };
            FaceRef::new(energy::reference_cots(p0, p1, p2, min_angle), share)
        })
        .collect();
    energy::term_weights(&mut refs, 0..tris.len());
    refs
}

/// The step of all vertices that each iteration of [`optimize_embedding`] takes.
enum GlobalStep {
    Newton(Box<newton::Newton>),
    Gradient(Box<global::Global>),
}

/// Iterations stop when one gained less than this fraction of the energy.
const TOLERANCE: f64 = 1e-4;

/// The engine of every phase: `iterations` times, a global step of all
/// vertices (a projected Newton step with `newton`, [`newton`], after a
/// first local sweep; otherwise the preconditioned gradient step of
/// [`global`]), then a local sweep of every vertex, until `iterations` or
/// convergence (`capped_stop`: see the test below). `sphere` holds a valid embedding of `tris` (every face
/// positive); `refs` has one entry per face. Every accepted step keeps
/// every face positive (exact check).
pub fn optimize_embedding(
    sphere: &mut [DVec3],
    mesh: &FixedMesh,
    refs: &[FaceRef],
    w: Weights,
    iterations: u32,
    newton: bool,
    capped_stop: bool,
    threads: &Threads,
    progress: &mut Progress,
    stage: Option<Stage>,
) -> Result<OptimizeStats> {
    let mut stats = OptimizeStats::default();
    let tris = mesh.tris();
    if iterations == 0 || tris.is_empty() {
        return Ok(stats);
    }
    let vertices: Vec<u32> = (0..sphere.len() as u32)
        .filter(|&v| !mesh.faces_of(v).is_empty())
        .collect();
    let classes = colour_classes(mesh.neighbours(), &vertices);
    // One of the two global steps, with its buffers.
    let mut step = if newton {
        GlobalStep::Newton(Box::new(newton::Newton::new(mesh)))
    } else {
        GlobalStep::Gradient(Box::new(global::Global::new(mesh)))
    };
    let mut moved = Vec::new();
    if newton {
        // A Newton phase starts with a local sweep: the faces that step 5
        // leaves nearly degenerate dominate the energy (28 on dino's
        // authalic map, 1.23 after one sweep), and their orientation
        // cubics bound the first Newton step to nothing (3.7e-12 of it on
        // dino); the gradient step freezes such faces' vertices instead
        // (global::freeze_blocking), which did not help Newton's.
        //
        // Measured with `energy_study --newton --rotate 4` (medians of five
        // maps, 4 iterations), against the same build without it: at the
        // area weight 0.99 (the authalic energy) the log-area std of dino
        // 0.261 against 0.345, cactus 0.205 against 0.213, cheburashka
        // 0.063 against 0.069, homer 0.051 against 0.054, nefertiti 0.027
        // against 0.032, spot 0.039 against 0.042 (blobby, fandisk the
        // same); at 0 (the conformal one) the D_A mean of dino 1.222
        // against 1.253, cactus 0.654 against 0.661, homer 0.0481 against
        // 0.0493, spot 0.0073 against 0.0076, cheburashka 0.1001 against
        // 0.0973, nefertiti 0.0617 against 0.0613 (blobby, fandisk the
        // same). A sweep first for the gradient steps too (the balanced
        // energy) moved its figures both ways (spot's log-area std 0.289
        // to 0.350, homer's D_A mean 0.740 to 0.685), so it is Newton's
        // alone. Freezing the blocking faces' vertices in the Newton step
        // (at step 1, when the bound was below 0.1) left dino's 0.346.
        stats.moves += threads.run(|| sweep_classes(mesh, &classes, sphere, refs, w, &mut moved));
    }
    let mut last = global::Energies::INFINITE;
    for it in 0..iterations {
        if let Some(stage) = stage {
            progress.report(stage, it as f64 / iterations as f64)?;
        }
        stats.iterations += 1;
        let (stepped, e) = match &mut step {
            GlobalStep::Newton(nt) => threads.run(|| nt.step(mesh, sphere, refs, w)),
            GlobalStep::Gradient(gl) => threads.run(|| gl.step(mesh, sphere, refs, w)),
        };
        stats.global_steps += stepped as u64;
        // Converged: the last iteration gained less than TOLERANCE of the
        // energy, and with `capped_stop` also of the energy with each
        // face's term capped (see global::Energies: a few nearly degenerate
        // faces must not hide the progress of the rest). The levels of
        // step 5 stop on the total alone: measured with tube_study, the
        // capped test there made the small 10^3 straight tube refused.
        let capped_done = !capped_stop || last.capped - e.capped < TOLERANCE * e.capped;
        if last.total - e.total < TOLERANCE * e.total && capped_done {
            break;
        }
        last = e;
        stats.moves += threads.run(|| sweep_classes(mesh, &classes, sphere, refs, w, &mut moved));
    }
    Ok(stats)
}

/// The final phase: optimizes the valid embedding `sphere` of the mesh
/// `tris` (outward wound, every face positive) toward `reference` (the
/// PCA-normalized input positions). Every accepted step keeps every face
/// positive (exact check).
pub fn optimize(
    sphere: &mut [DVec3],
    reference: &[DVec3],
    tris: &[[u32; 3]],
    opts: &OptimizeOptions,
    threads: &Threads,
    progress: &mut Progress,
) -> Result<OptimizeStats> {
    if opts.iterations == 0 || tris.is_empty() {
        progress.report(Stage::Relax, 1.0)?;
        return Ok(OptimizeStats::default());
    }
    let mesh = FixedMesh::new(sphere.len(), tris);
    let refs = face_refs(
        reference,
        tris,
        opts.min_angle_deg.to_radians().clamp(1e-6, 1.0),
        opts.min_share,
    );
    let w = final_weights(opts.area_weight);
    // The iterations, then the steep ones if any: the same phase with the area
    // term's power raised (energy::STEEP_POWER) and the angle barrier's
    // weight lowered (energy::STEEP_ANGLE), from the map the first ones
    // left, reporting the last part of the stage by their share of the
    // iterations.
    let all = f64::from(opts.iterations) + f64::from(opts.steep_iterations);
    let first = f64::from(opts.iterations) / all;
    let phases = [
        (w, opts.iterations, 0.0, first),
        (steep_weights(w), opts.steep_iterations, first, 1.0),
    ];
    let mut stats = OptimizeStats::default();
    let mut w = w;
    for (phase, iterations, lo, hi) in phases.into_iter().filter(|p| p.1 > 0) {
        let more = progress.within(lo, hi, |progress| {
            optimize_embedding(
                sphere,
                &mesh,
                &refs,
                phase,
                iterations,
                opts.newton,
                true,
                threads,
                progress,
                Some(Stage::Relax),
            )
        })?;
        stats.moves += more.moves;
        stats.iterations += more.iterations;
        stats.global_steps += more.global_steps;
        w = phase;
    }
    // The sweeps around crushed faces, at the last phase's weights.
    stats.moves += crushed_sweeps(sphere, reference, &mesh, &refs, w, threads);
    progress.report(Stage::Relax, 1.0)?;
    Ok(stats)
}

/// The weights of the final phase's energy for the area weight `w`: those
/// of the levels, with the growth of a face's area measured by its chord
/// triangle ([`energy::FINAL_CHORD`]).
pub fn final_weights(w: f64) -> Weights {
    Weights {
        chord: energy::FINAL_CHORD,
        ..Weights::from_area_weight(w)
    }
}

/// The weights of the steep iterations that follow a final phase of
/// weights `w` ([`OptimizeOptions::steep_iterations`]): the area term at
/// the power [`energy::STEEP_POWER`], the angle term's weight at most
/// [`energy::STEEP_ANGLE`].
pub fn steep_weights(w: Weights) -> Weights {
    Weights {
        power: energy::STEEP_POWER,
        angle: w.angle.min(energy::STEEP_ANGLE),
        ..w
    }
}

/// A corner is crushed when its angle on the sphere is below 1/CRUSHED of
/// its input angle: its term in eq. 5 is then at least (CRUSHED - 1)^2.
const CRUSHED: f64 = 2.0;
/// Sweeps of the crushed-face phase, and its budget of vertex visits per vertex of the mesh.
const CRUSHED_SWEEPS: u32 = 20;
const CRUSHED_BUDGET: f64 = 0.5;

/// Faces with a crushed corner (planar angles of the sphere mesh and of the input).
fn crushed(sphere: &[DVec3], reference: &[DVec3], tris: &[[u32; 3]], f: usize) -> bool {
    let t = tris[f];
    let s = crate::metrics::angles(
        sphere[t[0] as usize],
        sphere[t[1] as usize],
        sphere[t[2] as usize],
    );
    let m = crate::metrics::angles(
        reference[t[0] as usize],
        reference[t[1] as usize],
        reference[t[2] as usize],
    );
    (0..3).any(|i| s[i] * CRUSHED < m[i])
}

/// The faces around the vertices `verts`, each once, in increasing order.
fn faces_around(mesh: &FixedMesh, verts: &[u32]) -> Vec<u32> {
    let mut faces: Vec<u32> = verts
        .iter()
        .flat_map(|&v| mesh.faces_of(v).iter().copied())
        .collect();
    faces.sort_unstable();
    faces.dedup();
    faces
}

/// The last part of the final phase: local sweeps over the corners of
/// crushed faces and their neighbours only (a few faces whose terms
/// dominate eq. 5 and that need many local moves to open up), until none
/// is left, their number has not dropped for 5 sweeps, or the budget is
/// spent. Each sweep moves the vertices in colour classes, a class in
/// parallel; the search for crushed faces is parallel too.
fn crushed_sweeps(
    sphere: &mut [DVec3],
    reference: &[DVec3],
    mesh: &FixedMesh,
    refs: &[FaceRef],
    w: Weights,
    threads: &Threads,
) -> u64 {
    let tris = mesh.tris();
    let pos: &[DVec3] = sphere;
    let mut faces: Vec<u32> = threads.run(|| {
        (0..tris.len())
            .into_par_iter()
            .filter(|&f| crushed(pos, reference, tris, f))
            .map(|f| f as u32)
            .collect()
    });
    let (mut best, mut stall, mut visits, mut moves) = (usize::MAX, 0, 0usize, 0u64);
    let budget = (CRUSHED_BUDGET * sphere.len() as f64) as usize;
    let mut moved = Vec::new();
    let mut mark = vec![false; sphere.len()];
    let mut verts: Vec<u32> = Vec::new();
    for _ in 0..CRUSHED_SWEEPS {
        if faces.is_empty() || visits > budget {
            break;
        }
        if faces.len() < best {
            (best, stall) = (faces.len(), 0);
        } else {
            stall += 1;
            if stall >= 5 {
                break;
            }
        }
        verts.clear();
        for &f in &faces {
            for &v in &tris[f as usize] {
                for &g in mesh.faces_of(v) {
                    for &u in &tris[g as usize] {
                        if !mark[u as usize] {
                            mark[u as usize] = true;
                            verts.push(u);
                        }
                    }
                }
            }
        }
        verts.sort_unstable();
        visits += verts.len();
        // In colour classes, each in parallel: the same moves for any
        // number of threads.
        let classes = colour_classes(mesh.neighbours(), &verts);
        moves += threads.run(|| sweep_classes(mesh, &classes, sphere, refs, w, &mut moved));
        // Only faces around the visited vertices can have changed.
        let near = faces_around(mesh, &verts);
        for &v in &verts {
            mark[v as usize] = false;
        }
        faces.retain(|f| near.binary_search(f).is_err());
        let pos: &[DVec3] = sphere;
        let again: Vec<u32> = threads.run(|| {
            near.into_par_iter()
                .filter(|&f| crushed(pos, reference, tris, f as usize))
                .collect()
        });
        faces.extend(again);
        faces.sort_unstable();
    }
    moves
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::predicates::orient_origin;
    use crate::{Options, metrics, shapes, spherize};

    fn energy_of(sphere: &[DVec3], refs: &[FaceRef], tris: &[[u32; 3]], w: Weights) -> f64 {
        tris.iter()
            .zip(refs)
            .map(|(t, r)| energy::face_energy(&t.map(|v| sphere[v as usize]), r, w))
            .sum()
    }

    /// The map of `s` before the final phase, its PCA-normalized positions
    /// and its outward triangles (what the final phase starts from).
    fn before_final_phase(s: &shapes::Shape) -> (Vec<DVec3>, Vec<DVec3>, Vec<[u32; 3]>) {
        let opts = Options {
            relax_sweeps: 0,
            ..Options::default()
        };
        let sphere = spherize(&s.positions, &s.triangles, &opts, &mut Progress::none())
            .unwrap()
            .sphere;
        let mut reference = s.positions.clone();
        crate::normalize::pca_normalize(&mut reference, None);
        let tris = crate::mesh::Mesh::new(
            s.positions.clone(),
            s.triangles.clone(),
            &crate::mesh::ValidateOptions::default(),
        )
        .unwrap()
        .outward_triangles()
        .into_owned();
        (sphere, reference, tris)
    }

    /// The final phase with the options `o` on `threads` threads, from `start`.
    fn final_phase(
        start: &[DVec3],
        reference: &[DVec3],
        tris: &[[u32; 3]],
        o: &OptimizeOptions,
        threads: u32,
    ) -> (Vec<DVec3>, OptimizeStats) {
        let mut sphere = start.to_vec();
        let stats = optimize(
            &mut sphere,
            reference,
            tris,
            o,
            &Threads::new(threads).unwrap(),
            &mut Progress::none(),
        )
        .unwrap();
        (sphere, stats)
    }

    /// Asserts that every face of `tris` on `sphere` is positive (exact test).
    fn assert_positive(sphere: &[DVec3], tris: &[[u32; 3]], name: &str) {
        for t in tris {
            let [a, b, c] = t.map(|v| sphere[v as usize]);
            assert_eq!(orient_origin(a, b, c), 1, "{name}: face {t:?}");
        }
    }

    #[test]
    fn the_map_is_the_same_for_any_thread_count() {
        let s = shapes::bent_dumbbell(3);
        let run = |threads| {
            let opts = Options {
                threads,
                ..Options::default()
            };
            spherize(&s.positions, &s.triangles, &opts, &mut Progress::none())
                .unwrap()
                .sphere
        };
        let one = run(1);
        for threads in [2, 3, 0] {
            let other = run(threads);
            assert!(
                one.iter()
                    .zip(&other)
                    .all(|(a, b)| a.to_array().map(f64::to_bits) == b.to_array().map(f64::to_bits)),
                "{threads} threads differ from 1"
            );
        }
    }

    #[test]
    fn the_final_phase_keeps_every_face_positive_and_lowers_the_energy() {
        for s in [shapes::twisted_starfish(3), shapes::bent_dumbbell(3)] {
            let (start, reference, tris) = before_final_phase(&s);
            let o = OptimizeOptions::default();
            let refs = face_refs(&reference, &tris, o.min_angle_deg.to_radians(), o.min_share);
            let w = final_weights(o.area_weight);
            let before = energy_of(&start, &refs, &tris, w);
            let (sphere, stats) = final_phase(&start, &reference, &tris, &o, 2);
            let after = energy_of(&sphere, &refs, &tris, w);
            assert!(
                stats.moves > 0 && after < before,
                "{}: {before} -> {after}",
                s.name
            );
            assert_positive(&sphere, &tris, s.name);
        }
    }

    #[test]
    fn steep_iterations_keep_every_face_positive_and_lower_the_steep_energy() {
        for s in [shapes::twisted_starfish(3), shapes::bent_dumbbell(3)] {
            let (start, reference, tris) = before_final_phase(&s);
            let run = |steep_iterations: u32| {
                let o = OptimizeOptions {
                    area_weight: 0.99,
                    newton: true,
                    steep_iterations,
                    ..OptimizeOptions::default()
                };
                final_phase(&start, &reference, &tris, &o, 2)
            };
            let ((plain, ps), (steep, ss)) = (run(0), run(4));
            let o = OptimizeOptions::default();
            let refs = face_refs(&reference, &tris, o.min_angle_deg.to_radians(), o.min_share);
            let w = steep_weights(final_weights(0.99));
            let (ep, es) = (
                energy_of(&plain, &refs, &tris, w),
                energy_of(&steep, &refs, &tris, w),
            );
            assert!(
                es < ep && ss.iterations > ps.iterations,
                "{}: steep energy {ep} without, {es} with; iterations {} and {}",
                s.name,
                ps.iterations,
                ss.iterations
            );
            assert_positive(&steep, &tris, s.name);
        }
    }

    #[test]
    fn newton_steps_keep_every_face_positive_go_lower_and_do_not_depend_on_threads() {
        for s in [shapes::twisted_starfish(3), shapes::bent_dumbbell(3)] {
            let (start, reference, tris) = before_final_phase(&s);
            let run = |newton: bool, threads: u32| {
                let o = OptimizeOptions {
                    newton,
                    ..OptimizeOptions::default()
                };
                final_phase(&start, &reference, &tris, &o, threads).0
            };
            let o = OptimizeOptions::default();
            let refs = face_refs(&reference, &tris, o.min_angle_deg.to_radians(), o.min_share);
            let w = final_weights(o.area_weight);
            let (gradient, newton) = (run(false, 2), run(true, 2));
            let (before, eg, en) = (
                energy_of(&start, &refs, &tris, w),
                energy_of(&gradient, &refs, &tris, w),
                energy_of(&newton, &refs, &tris, w),
            );
            // Newton's phase ends about as low as the gradient phase
            // (whose direction is clipped and whose step freezes the
            // limiting faces, global.rs), or lower: 4.621 against 4.908
            // on the starfish, 2.050 against 2.146 on the dumbbell.
            assert!(
                en < 1.01 * eg && eg < before,
                "{}: {before} -> gradient {eg}, newton {en}",
                s.name
            );
            assert_positive(&newton, &tris, s.name);
            let one = run(true, 1);
            assert!(
                one.iter()
                    .zip(&newton)
                    .all(|(a, b)| a.to_array().map(f64::to_bits) == b.to_array().map(f64::to_bits)),
                "{}: 1 and 2 threads differ",
                s.name
            );
        }
    }

    #[test]
    fn the_area_weight_trades_angles_for_area() {
        let s = shapes::bent_dumbbell(3);
        let run = |w: f64| {
            let opts = Options {
                area_weight: Some(w),
                ..Options::default()
            };
            let out = spherize(&s.positions, &s.triangles, &opts, &mut Progress::none()).unwrap();
            metrics::measure(&s.positions, &out.sphere, &s.triangles)
        };
        let (conformal, authalic) = (run(0.0), run(0.99));
        assert!(
            authalic.log_area_std < 0.5 * conformal.log_area_std,
            "{} vs {}",
            authalic.log_area_std,
            conformal.log_area_std
        );
        assert!(
            conformal.angle_mean < authalic.angle_mean,
            "{} vs {}",
            conformal.angle_mean,
            authalic.angle_mean
        );
    }
}
