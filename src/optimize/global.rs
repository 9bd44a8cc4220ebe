//! A step of every vertex at once: a Sobolev-preconditioned gradient step,
//! bounded by the first root of each face's orientation cubic.
//!
//! Local moves fix what is wrong near a vertex, but area that is missing on
//! one side of the sphere and in excess on the other moves only a ring per
//! sweep. The gradient `G` of the whole mesh's energy (tangent at each
//! vertex), smoothed by solving `(L + eps I) X = G` with the graph
//! Laplacian `L` (conjugate gradients, warm-started), moves all vertices
//! coherently: low frequencies of the gradient are amplified by up to
//! `1 / eps` against the high ones.
//!
//! Validity along the step `p_i(t) = normalize(p_i + t d_i)`: the sign of
//! a face is that of `det(p_i + t d_i, p_j + t d_j, p_k + t d_k) = c0 + c1
//! t + c2 t^2 + c3 t^3` (see `sphere-optimization-notes.md`). With `c0 > 0`,
//! the cubic is at least `c0 + min(c1, 0) t + min(c2, 0) t^2 + min(c3, 0)
//! t^3`, which decreases on `t > 0`; its root is a safe bound for the face,
//! and the step is at most 0.8 of the smallest over the faces. Then Armijo
//! backtracking on the energy, and the exact check of every face on the
//! stored, rounded unit vectors (halving again if one fails).
//!
//! The few nearly degenerate faces must not stop the step of the whole
//! mesh (their cubic's root is near 0): the vertices of the faces whose
//! bound is below the step the rest may take stand still in this step
//! ([`freeze_blocking`]), and that step is a displacement: at most 4
//! times the largest move of the last step if it was taken as tried, that
//! move if it took halvings, and at most [`MAX_MOVE`]. Without this,
//! measured on the shared meshes, every
//! global step after the first of a phase gained 1e-3 to 1e-7 of the
//! energy against 1e-1 to 1e-2 for a sweep of local moves (each step
//! could be at most 4 times the one before, and the first was bounded by
//! freshly crushed faces).
//!
//! The direction (not the gradient) is clipped at [`CLIP`] times the 90th
//! percentile of its lengths ([`clip_direction`]). With the barrier
//! gradients (up to 1e8 times the rest's) cut to 3 times their 90th
//! percentile before the solve instead (a build measured and dropped), the
//! authalic log-area std fell further (dino 0.92, homer 0.27), but needles
//! that the local moves could not open were left on the generated starfish
//! (one face with a corner of 0.03 degrees held 92% of eq. 5; D_A mean
//! 25.8 before, 399 with it). Our reading: only the unclipped barrier
//! gradient, solved, keeps a needle from forming at the levels.

use glam::DVec3;

use super::cg::{self, Buffers};
use super::energy::{FaceRef, Weights, face_energy, face_gradient};
use super::guard::{unit, valid_face};
use super::{FixedMesh, Topology, corner_of, faces_around};
use crate::adjacency::Neighbours;
use rayon::prelude::*;

/// The regularization of the preconditioner (relative to the unit weights of the graph Laplacian).
const EPS: f64 = 0.01;
/// Conjugate-gradient iterations per solve, and the relative residual at which it stops.
const CG_ITERATIONS: usize = 12;
const CG_TOLERANCE: f64 = 1e-2;
/// Halvings of the step before the global step gives up.
const HALVINGS: u32 = 10;

use super::cg::{FACE_MIN_LEN, MIN_LEN, dot, sum};

/// Buffers and the state that carries from one step to the next (the
/// graph Laplacian is the mesh's neighbours, [`FixedMesh::neighbours`]).
pub struct Global {
    /// Per face: its energy; the gradient at the corners of a chunk of
    /// faces ([`energy_and_gradient`]).
    fe: Vec<f64>,
    fg: Vec<[DVec3; 3]>,
    x: Vec<DVec3>,
    g: Vec<DVec3>,
    /// The solver's work vectors; between solves two of them hold the
    /// direction of the step and the trial positions of its line search
    /// ([`Buffers::spare`]: 48 bytes per vertex fewer than vectors of their own).
    cg: Buffers<DVec3>,
    /// One length per vertex ([`clip_direction`]) when the mesh has
    /// fewer faces than vertices (vertices used by no face); otherwise
    /// empty, and the step measures the lengths in `fe`, which holds
    /// nothing it needs between the energies and the step bound.
    lens: Vec<f64>,
    /// How far the next step may move a vertex (nearly radians; at most
    /// [`MAX_MOVE`]): 4 times the largest move of the last step when it
    /// was taken as tried, that move when it took halvings.
    reach: f64,
}

impl Global {
    /// The buffers for `mesh`.
    pub fn new(mesh: &FixedMesh) -> Global {
        let (n, tris) = (mesh.vertex_count(), mesh.tris());
        let z = vec![DVec3::ZERO; n];
        Global {
            fe: vec![0.0; tris.len()],
            fg: Vec::new(),
            x: z.clone(),
            g: z,
            cg: Buffers::new(n, DVec3::ZERO),
            lens: if tris.len() >= n {
                Vec::new()
            } else {
                vec![0.0; n]
            },
            reach: f64::INFINITY,
        }
    }

    /// y = (L + eps I) x.
    fn apply(offsets: &[u32], nbrs: &[u32], x: &[DVec3], y: &mut [DVec3]) {
        y.par_iter_mut()
            .with_min_len(MIN_LEN)
            .enumerate()
            .for_each(|(v, y)| {
                let (lo, hi) = (offsets[v] as usize, offsets[v + 1] as usize);
                let mut acc = ((hi - lo) as f64 + EPS) * x[v];
                for &u in &nbrs[lo..hi] {
                    acc -= x[u as usize];
                }
                *y = acc;
            });
    }

    /// Solves `(L + eps I) x = g` by Jacobi-preconditioned conjugate
    /// gradients, from the previous solution.
    fn solve(&mut self, nb: &Neighbours) {
        let (offsets, nbrs) = (nb.offsets(), nb.flat());
        let diag = |v: usize| (offsets[v + 1] - offsets[v]) as f64 + EPS;
        cg::solve(
            |x, y| Self::apply(offsets, nbrs, x, y),
            |v, r| r / diag(v),
            &self.g,
            &mut self.x,
            &mut self.cg,
            CG_ITERATIONS,
            CG_TOLERANCE,
        );
    }

    /// One step of every vertex. `sphere` holds a valid embedding (every
    /// face of `tris` positive, exact); on return it holds one again, with
    /// a lower energy when the step was taken. Returns whether it was,
    /// and the energy before the step (infinite if a face is positive by
    /// the exact test only) in full and capped ([`Energies`]).
    pub fn step(
        &mut self,
        mesh: &FixedMesh,
        sphere: &mut [DVec3],
        refs: &[FaceRef],
        w: Weights,
    ) -> (bool, Energies) {
        let tris = mesh.tris();
        let pos: &[DVec3] = sphere;
        let e0 = energy_and_gradient(mesh, pos, refs, w, &mut self.fe, &mut self.fg, &mut self.g);
        if !e0.is_finite() {
            // A face positive by the exact test but not in floating
            // point: no gradient step can be trusted around it.
            return (false, Energies::INFINITE);
        }
        let e0 = Energies::of(e0, &self.fe, refs);
        self.solve(mesh.neighbours());
        let (dir, trial) = self.cg.spare();
        // The direction: -X, tangent at each vertex.
        dir.par_iter_mut()
            .with_min_len(MIN_LEN)
            .zip(self.x.par_iter())
            .zip(pos.par_iter())
            .for_each(|((d, x), q)| *d = -(*x - x.dot(*q) * *q));
        let lens = if self.fe.len() >= dir.len() {
            &mut self.fe[..dir.len()]
        } else {
            &mut self.lens[..]
        };
        clip_direction(dir, lens);
        let reach = self.reach.min(MAX_MOVE);
        let t0 = reach / longest(dir);
        freeze_blocking(mesh, pos, dir, t0);
        let slope = dot(&self.g, dir);
        if !(slope < 0.0) {
            self.x.iter_mut().for_each(|x| *x = DVec3::ZERO);
            return (false, e0);
        }
        let t_max = max_step(tris, pos, dir, &mut self.fe);
        let t = (0.8 * t_max).min(t0);
        if !(t > 0.0 && t.is_finite()) {
            return (false, e0);
        }
        let dmax = longest(dir);
        let taken = search(
            tris,
            sphere,
            dir,
            t,
            |e, t| e <= e0.total + 1e-4 * t * slope,
            refs,
            w,
            trial,
            &mut self.fe,
        );
        match taken {
            Some(ta) => {
                // Accepted as tried: the next may go 4 times as far;
                // after halvings, as far as this one went.
                let grow = if ta < t { 1.0 } else { 4.0 };
                self.reach = grow * ta * dmax;
                (true, e0)
            }
            None => {
                self.reach = 4.0 * t * dmax * 0.5f64.powi(HALVINGS as i32 + 1);
                (false, e0)
            }
        }
    }
}

/// The largest displacement a global step may give a vertex (the length
/// of its tangent move before renormalization, nearly radians).
const MAX_MOVE: f64 = 0.05;

/// A vertex's move in a global step is at most this many times the 90th
/// percentile of the moves' lengths.
const CLIP: f64 = 3.0;

/// Shortens every vector of `dir` longer than [`CLIP`] times the 90th
/// percentile of their lengths to that length (`lens`: one value per
/// vertex, scratch).
///
/// The direction is the smoothed gradient, and next to a nearly
/// degenerate face the barrier's gradient is up to 1e8 times the rest's:
/// those few vertices and the rings around them would set the length of
/// the step for all. Clipped, they still move in the direction the solve
/// gave them, only not farther than the bound, and the rest can take its
/// step.
/// Clipping the gradient before the solve instead (a build measured and
/// dropped) leaves a needle on the generated starfish, whose D_A mean
/// rose from 25.8 to 399; with this one it is 24.0 (docs/results.md).
fn clip_direction(dir: &mut [DVec3], lens: &mut [f64]) {
    if dir.is_empty() {
        return;
    }
    lens.par_iter_mut()
        .with_min_len(MIN_LEN)
        .zip(dir.par_iter())
        .for_each(|(l, d)| *l = d.length());
    let k = lens.len() * 9 / 10;
    let cap = CLIP * *lens.select_nth_unstable_by(k, |a, b| a.total_cmp(b)).1;
    if !(cap > 0.0 && cap.is_finite()) {
        return;
    }
    dir.par_iter_mut().with_min_len(MIN_LEN).for_each(|d| {
        let l = d.length();
        if l > cap {
            *d *= cap / l;
        }
    });
}

/// The longest vector of `dir`.
fn longest(dir: &[DVec3]) -> f64 {
    dir.par_iter()
        .with_min_len(MIN_LEN)
        .map(|d| d.length_squared())
        .reduce(|| 0.0, f64::max)
        .sqrt()
}

/// Rounds of [`freeze_blocking`].
const FREEZE_ROUNDS: usize = 8;

/// Sets to zero the direction of the vertices of every face that the
/// cubic bound of [`max_step`] stops before step `t` (its lower-bound
/// polynomial is not positive at `t`), in rounds, because a frozen vertex
/// changes the bound of its other faces: the first round tests every
/// face, the next ones the faces around the vertices the round before
/// froze (the others' directions are as they were). A face whose three
/// corners stand still passes, so the rounds end; after
/// [`FREEZE_ROUNDS`] the step bound takes care of any face left. Each
/// round reads the directions as the round before left them, so the
/// result is the same for any thread count.
///
/// Without this, the few faces that are nearly degenerate stop the step
/// of every vertex at a fraction of what the rest of the mesh could take.
fn freeze_blocking(mesh: &FixedMesh, pos: &[DVec3], dir: &mut [DVec3], t: f64) {
    if !(t > 0.0 && t.is_finite()) {
        return;
    }
    let tris = mesh.tris();
    let blocks = |tr: &[u32; 3], d: &[DVec3]| {
        let (c0, c1, c2, c3) = cubic(tr, pos, d);
        let at_t = c0 + t * (c1 + t * (c2 + t * c3));
        at_t.is_nan() || at_t <= 0.0
    };
    let d: &[DVec3] = dir;
    let mut frozen: Vec<u32> = tris
        .par_iter()
        .with_min_len(MIN_LEN)
        .filter(|tr| blocks(tr, d))
        .flat_map_iter(|tr| tr.iter().copied())
        .collect();
    for round in 1..=FREEZE_ROUNDS {
        frozen.retain(|&v| dir[v as usize] != DVec3::ZERO);
        frozen.sort_unstable();
        frozen.dedup();
        for &v in &frozen {
            dir[v as usize] = DVec3::ZERO;
        }
        if frozen.is_empty() || round == FREEZE_ROUNDS {
            return;
        }
        let d: &[DVec3] = dir;
        frozen = faces_around(mesh, &frozen)
            .par_iter()
            .with_min_len(MIN_LEN)
            .filter(|&&f| blocks(&tris[f as usize], d))
            .flat_map_iter(|&f| tris[f as usize].iter().copied())
            .collect();
    }
}

/// The coefficients of a face's orientation cubic along `dir`, with the
/// non-constant ones replaced by their negative parts (the lower bound of
/// [`max_step`]).
fn cubic(t: &[u32; 3], pos: &[DVec3], dir: &[DVec3]) -> (f64, f64, f64, f64) {
    let (c0, c1, c2, c3) = full_cubic(t, pos, dir);
    (c0, c1.min(0.0), c2.min(0.0), c3.min(0.0))
}

/// The coefficients of a face's orientation cubic along `dir`:
/// `det(p_i + t d_i, p_j + t d_j, p_k + t d_k) = c0 + c1 t + c2 t^2 + c3 t^3`
/// (the renormalization scales each corner by a positive factor and keeps
/// the sign).
fn full_cubic(t: &[u32; 3], pos: &[DVec3], dir: &[DVec3]) -> (f64, f64, f64, f64) {
    let [pi, pj, pk] = t.map(|v| pos[v as usize]);
    let [di, dj, dk] = t.map(|v| dir[v as usize]);
    let c0 = pi.dot(pj.cross(pk));
    let c1 = di.dot(pj.cross(pk)) + dj.dot(pk.cross(pi)) + dk.dot(pi.cross(pj));
    let c2 = pi.dot(dj.cross(dk)) + pj.dot(dk.cross(di)) + pk.dot(di.cross(dj));
    let c3 = di.dot(dj.cross(dk));
    (c0, c1, c2, c3)
}

/// A face's energy per unit of its weight counts at most this much in
/// [`Energies::capped`].
const CAP: f64 = 1e3;

/// The energy of a mesh before a global step: `total`, the sum of the
/// faces' energies, and `capped`, the same sum with each face's term per
/// unit of its weight (the mean of the weights of its two terms,
/// [`FaceRef`]) capped at [`CAP`]. A few nearly degenerate
/// faces can hold nearly all of the total (1e295 on a crushed tube), and
/// then the rest of the mesh can improve a lot without changing the total
/// visibly: the convergence test of [`super::optimize_embedding`] looks at
/// both.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Energies {
    pub total: f64,
    pub capped: f64,
}

impl Energies {
    pub const INFINITE: Energies = Energies {
        total: f64::INFINITY,
        capped: f64::INFINITY,
    };

    /// From the total and the faces' energies `fe`.
    pub(super) fn of(total: f64, fe: &[f64], refs: &[FaceRef]) -> Energies {
        Energies {
            total,
            capped: super::cg::capped_sum(
                fe,
                |f| 0.5 * (refs[f].angle_weight + refs[f].area_weight),
                CAP,
            ),
        }
    }
}

/// The energy of every face at `pos` into `fe` (infinite where it is not
/// positive) and its gradient at the corners into `fg`; returns their sum.
pub(super) fn face_gradients(
    tris: &[[u32; 3]],
    pos: &[DVec3],
    refs: &[FaceRef],
    w: Weights,
    fe: &mut [f64],
    fg: &mut [[DVec3; 3]],
) -> f64 {
    fill_face_gradients(tris, pos, refs, w, fe, fg);
    sum(fe)
}

/// The energy of each face of `tris` at `pos` into `fe` (infinite where
/// it is not positive) and its gradient at the corners into `fg` (left as
/// it was where the energy is infinite), in parallel.
fn fill_face_gradients(
    tris: &[[u32; 3]],
    pos: &[DVec3],
    refs: &[FaceRef],
    w: Weights,
    fe: &mut [f64],
    fg: &mut [[DVec3; 3]],
) {
    fe.par_iter_mut()
        .with_min_len(FACE_MIN_LEN)
        .zip(fg.par_iter_mut())
        .zip(tris.par_iter().zip(refs.par_iter()))
        .for_each(
            |((e, g), (t, r))| match face_gradient(&t.map(|v| pos[v as usize]), r, w) {
                Some((fe, fg)) => {
                    *e = fe;
                    *g = fg;
                }
                None => *e = f64::INFINITY,
            },
        );
}

/// Faces per chunk of [`energy_and_gradient`].
const GRADIENT_CHUNK: usize = 16_384;

/// [`face_gradients`] and [`tangent_gradient`] with the faces' gradients
/// held one chunk of [`GRADIENT_CHUNK`] faces at a time (in `chunk`)
/// instead of for the whole mesh (72 bytes per face, 115 MB at 1.6M
/// faces): each chunk's faces in parallel, then added to their corners'
/// sums in face order. A vertex's faces are listed in increasing order
/// ([`crate::adjacency::VertexFaces`]), so each vertex sums the same terms
/// in the same order as [`tangent_gradient`], and the values are the
/// same. The per-face energies go to `fe`; returns their sum. `g` is only
/// meaningful when the sum is finite.
pub(super) fn energy_and_gradient(
    mesh: &FixedMesh,
    pos: &[DVec3],
    refs: &[FaceRef],
    w: Weights,
    fe: &mut [f64],
    chunk: &mut Vec<[DVec3; 3]>,
    g: &mut [DVec3],
) -> f64 {
    let tris = mesh.tris();
    g.iter_mut().for_each(|x| *x = DVec3::ZERO);
    for (c, fe) in fe.chunks_mut(GRADIENT_CHUNK).enumerate() {
        let base = c * GRADIENT_CHUNK;
        let (tris, refs) = (&tris[base..base + fe.len()], &refs[base..base + fe.len()]);
        chunk.resize(fe.len(), [DVec3::ZERO; 3]);
        fill_face_gradients(tris, pos, refs, w, fe, chunk);
        for (t, fg) in tris.iter().zip(chunk.iter()) {
            for (&v, d) in t.iter().zip(fg) {
                g[v as usize] += *d;
            }
        }
    }
    g.par_iter_mut()
        .with_min_len(MIN_LEN)
        .zip(pos.par_iter())
        .for_each(|(g, q)| *g -= g.dot(*q) * *q);
    sum(fe)
}

/// The gradient of the mesh's energy at each vertex from its faces' `fg`,
/// projected on the tangent plane.
pub(super) fn tangent_gradient(
    mesh: &FixedMesh,
    pos: &[DVec3],
    fg: &[[DVec3; 3]],
    g: &mut [DVec3],
) {
    g.par_iter_mut()
        .with_min_len(MIN_LEN)
        .enumerate()
        .for_each(|(v, g)| {
            let mut acc = DVec3::ZERO;
            for &f in mesh.faces_of(v as u32) {
                acc += fg[f as usize][corner_of(mesh.tri(f), v as u32)];
            }
            let q = pos[v];
            *g = acc - acc.dot(q) * q;
        });
}

/// The energy of the mesh at `pos` (infinite if a face is not positive),
/// with `fe` as the per-face buffer.
pub(super) fn mesh_energy(
    pos: &[DVec3],
    tris: &[[u32; 3]],
    refs: &[FaceRef],
    w: Weights,
    fe: &mut [f64],
) -> f64 {
    fe.par_iter_mut()
        .with_min_len(FACE_MIN_LEN)
        .zip(tris.par_iter().zip(refs.par_iter()))
        .for_each(|(e, (t, r))| *e = face_energy(&t.map(|v| pos[v as usize]), r, w));
    sum(fe)
}

/// The largest step along `dir` (the positions `normalize(pos + t dir)`)
/// that keeps every face positive in exact arithmetic, by the cubic bound:
/// a bracket `[hi / 3, hi]` of each face's root first (cheap), then the
/// root itself only for the faces whose bracket reaches below the smallest
/// `hi`, the only ones that can hold the smallest root. `scratch` holds one
/// value per face.
pub(super) fn max_step(
    tris: &[[u32; 3]],
    pos: &[DVec3],
    dir: &[DVec3],
    scratch: &mut [f64],
) -> f64 {
    scratch
        .par_iter_mut()
        .with_min_len(FACE_MIN_LEN)
        .zip(tris.par_iter())
        .for_each(|(h, t)| {
            let (c0, c1, c2, c3) = cubic(t, pos, dir);
            *h = root_bracket(c0, c1, c2, c3);
        });
    let hi_min = scratch
        .par_iter()
        .with_min_len(MIN_LEN)
        .copied()
        .reduce(|| f64::INFINITY, f64::min);
    let brackets = &*scratch;
    tris.par_iter()
        .with_min_len(FACE_MIN_LEN)
        .zip(brackets.par_iter())
        .filter(|(_, h)| **h / 3.0 <= hi_min)
        .map(|(t, _)| {
            let (c0, c1, c2, c3) = cubic(t, pos, dir);
            safe_root(c0, c1, c2, c3)
        })
        .reduce(|| f64::INFINITY, f64::min)
}

/// The largest step along `dir` up to `cap` that keeps every face
/// positive, by the first positive root of each face's own orientation
/// cubic ([`first_root`]) rather than of its lower bound ([`max_step`]):
/// `cap` when no face's cubic reaches zero below it. The Newton step
/// ([`super::newton`]) takes it, with `cap` the step it can take at most
/// over the 0.8 it keeps from the bound.
///
/// The lower bound drops the positive parts of the coefficients, and
/// where they matter it is far below the root: measured with
/// `energy_study --newton --rotate 4` (medians of five maps, 4
/// iterations), the conformal energy's (area weight 0) D_A mean of
/// cheburashka 0.0480 against 0.1001 with the lower bound, homer 0.0310
/// against 0.0481, spot 0.0064 against 0.0073, nefertiti 0.0613 against
/// 0.0617 (blobby, fandisk, cactus, dino the same); the authalic maps
/// (0.99) within 0.001 of their log-area std. The gradient step keeps the
/// lower bound: its step is a displacement set by its reach, and with the
/// exact root there as well the maps moved both ways (at the area weight
/// 0, dino's D_A mean 1.257 against 1.222).
pub(super) fn max_step_within(tris: &[[u32; 3]], pos: &[DVec3], dir: &[DVec3], cap: f64) -> f64 {
    tris.par_iter()
        .with_min_len(FACE_MIN_LEN)
        .map(|t| {
            let (c0, c1, c2, c3) = full_cubic(t, pos, dir);
            first_root(c0, c1, c2, c3, cap)
        })
        .reduce(|| cap, f64::min)
}

/// For `c0 > 0`: the first `t` in `(0, cap)` at which the cubic
/// `c0 + c1 t + c2 t^2 + c3 t^3` reaches zero, from below (bisection, so
/// the polynomial is positive at the value returned, in floating point);
/// `cap` when it stays positive on `[0, cap]`; 0 when `c0 <= 0`. Between
/// the zeros of the derivative the polynomial is monotone, so the first
/// piece whose end is not positive holds the root.
pub(super) fn first_root(c0: f64, c1: f64, c2: f64, c3: f64, cap: f64) -> f64 {
    if !(c0 > 0.0) {
        return 0.0;
    }
    let f = |t: f64| c0 + t * (c1 + t * (c2 + t * c3));
    // The zeros of the derivative c1 + 2 c2 t + 3 c3 t^2 in (0, cap), in order.
    let mut ends = [cap; 3];
    let mut n = 0;
    let mut add = |x: f64| {
        if x > 0.0 && x < cap {
            ends[n] = x;
            n += 1;
        }
    };
    let (a, b, c) = (3.0 * c3, 2.0 * c2, c1);
    if a != 0.0 {
        let disc = b * b - 4.0 * a * c;
        if disc >= 0.0 {
            // The two roots without cancellation.
            let q = -0.5 * (b + b.signum() * disc.sqrt());
            let (r0, r1) = (q / a, if q != 0.0 { c / q } else { q / a });
            add(r0.min(r1));
            if r1 != r0 {
                add(r0.max(r1));
            }
        }
    } else if b != 0.0 {
        add(-c / b);
    }
    let mut lo = 0.0;
    for &end in &ends[..n + 1] {
        if !(f(end) > 0.0) {
            return bisect_positive(f, lo, end, 60);
        }
        lo = end;
    }
    cap
}

/// Backtracking from step `t` along `dir`: the first of `t`, `t / 2`, ...
/// (`HALVINGS` halvings) whose positions `normalize(pos + t dir)` have an
/// energy that `accept(energy, t)` takes and every face positive (exact,
/// on the rounded unit vectors) is stored in `sphere`, and its step
/// returned. `trial` holds one position per vertex, `fe` one value per face.
#[allow(clippy::too_many_arguments)]
pub(super) fn search(
    tris: &[[u32; 3]],
    sphere: &mut [DVec3],
    dir: &[DVec3],
    mut t: f64,
    accept: impl Fn(f64, f64) -> bool,
    refs: &[FaceRef],
    w: Weights,
    trial: &mut [DVec3],
    fe: &mut [f64],
) -> Option<f64> {
    for _ in 0..=HALVINGS {
        let pos: &[DVec3] = sphere;
        let ok = trial
            .par_iter_mut()
            .with_min_len(MIN_LEN)
            .zip(pos.par_iter().zip(dir.par_iter()))
            .map(|(q, (p, d))| match unit(*p + t * *d) {
                Some(u) => {
                    *q = u;
                    true
                }
                None => false,
            })
            .reduce(|| true, |a, b| a && b);
        let trial_ro: &[DVec3] = trial;
        let accepted = ok
            && accept(mesh_energy(trial_ro, tris, refs, w, fe), t)
            && tris.par_iter().with_min_len(FACE_MIN_LEN).all(|tr| {
                let [a, b, c] = tr.map(|v| trial_ro[v as usize]);
                valid_face(a, b, c)
            });
        if accepted {
            sphere.copy_from_slice(trial);
            return Some(t);
        }
        t *= 0.5;
    }
    None
}

/// For `c0 > 0` and `c1, c2, c3 <= 0`: the smallest `t` at which one of
/// the negative terms alone reaches `c0`. The polynomial's positive root
/// lies in `[hi / 3, hi]` (at `hi / 3` each term is at most `c0 / 3`, and
/// smaller for the higher powers). 0 when `c0 <= 0`; infinite when every
/// other coefficient is zero.
pub(super) fn root_bracket(c0: f64, c1: f64, c2: f64, c3: f64) -> f64 {
    if !(c0 > 0.0) {
        return 0.0;
    }
    let mut hi = f64::INFINITY;
    if c1 < 0.0 {
        hi = hi.min(c0 / -c1);
    }
    if c2 < 0.0 {
        hi = hi.min((c0 / -c2).sqrt());
    }
    if c3 < 0.0 {
        hi = hi.min((c0 / -c3).cbrt());
    }
    hi
}

/// The positive root of `c0 + c1 t + c2 t^2 + c3 t^3` with `c0 > 0` and
/// `c1, c2, c3 <= 0` (a decreasing function of `t > 0`), from below:
/// bisection on the bracket of [`root_bracket`], so the value returned has
/// the polynomial positive. Infinite when every coefficient but `c0` is zero.
pub(super) fn safe_root(c0: f64, c1: f64, c2: f64, c3: f64) -> f64 {
    let hi = root_bracket(c0, c1, c2, c3);
    if !(hi > 0.0 && hi.is_finite()) {
        return hi;
    }
    let f = |t: f64| c0 + t * (c1 + t * (c2 + t * c3));
    let lo = hi / 3.0;
    if !(f(lo) > 0.0) {
        return 0.0;
    }
    bisect_positive(f, lo, hi, 30)
}

/// `steps` bisections of `[lo, hi]` (`f(lo) > 0`, `f(hi)` not), keeping
/// the end where `f` is positive: returns a `t` with `f(t) > 0`, within
/// `(hi - lo) / 2^steps` below the first sign change the halvings meet.
fn bisect_positive(f: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64, steps: u32) -> f64 {
    for _ in 0..steps {
        let mid = 0.5 * (lo + hi);
        if f(mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The octahedron on the unit sphere, outward.
    fn octahedron() -> (Vec<DVec3>, Vec<[u32; 3]>) {
        let pos = vec![
            DVec3::X,
            -DVec3::X,
            DVec3::Y,
            -DVec3::Y,
            DVec3::Z,
            -DVec3::Z,
        ];
        let tris = vec![
            [0, 2, 4],
            [2, 1, 4],
            [1, 3, 4],
            [3, 0, 4],
            [2, 0, 5],
            [1, 2, 5],
            [3, 1, 5],
            [0, 3, 5],
        ];
        (pos, tris)
    }

    #[test]
    fn clipping_shortens_only_the_outlying_moves() {
        let mut dir: Vec<DVec3> = (0..20)
            .map(|i| DVec3::new(1.0 + i as f64 * 0.01, 0.0, 0.0))
            .collect();
        dir[7] = DVec3::new(0.0, 1e8, 0.0);
        let orig = dir.clone();
        let mut lens = vec![0.0; dir.len()];
        clip_direction(&mut dir, &mut lens);
        // The 90th percentile is 1.19 (the 19th of 20 lengths): the
        // outlier is cut to 3 times it, in its own direction.
        assert!(
            (dir[7].y - 3.0 * 1.19).abs() < 1e-12 && dir[7].x == 0.0,
            "{}",
            dir[7]
        );
        for v in (0..20).filter(|&v| v != 7) {
            assert_eq!(dir[v], orig[v]);
        }
    }

    #[test]
    fn freezing_lets_the_rest_take_the_step() {
        let (pos, tris) = octahedron();
        let mesh = FixedMesh::new(pos.len(), &tris);
        let mut fe = vec![0.0; tris.len()];
        // The top vertex pushed through the centre (its four faces
        // degenerate at t = 1/3), the others turned a little about the Z
        // axis, which alone could go on to 10.
        let mut dir: Vec<DVec3> = pos.iter().map(|p| 0.01 * DVec3::Z.cross(*p)).collect();
        dir[4] = -3.0 * DVec3::Z;
        assert!(max_step(&tris, &pos, &dir, &mut fe) < 1.0);
        let before = dir.clone();
        freeze_blocking(&mesh, &pos, &mut dir, 10.0);
        assert!(max_step(&tris, &pos, &dir, &mut fe) >= 10.0);
        // The top and its ring stand still; the bottom keeps its rotation.
        for v in [0, 1, 2, 3, 4] {
            assert_eq!(dir[v], DVec3::ZERO, "vertex {v}");
        }
        assert_eq!(dir[5], before[5]);
    }

    #[test]
    fn safe_root_is_below_the_root() {
        for &(c0, c1, c2, c3) in &[
            (1.0, -1.0, 0.0, 0.0),
            (1.0, 0.0, -4.0, 0.0),
            (2.0, -1.0, -1.0, -1.0),
            (1e-20, -1.0, -1e5, -1e9),
        ] {
            let t = safe_root(c0, c1, c2, c3);
            let f = |t: f64| c0 + t * (c1 + t * (c2 + t * c3));
            assert!(t > 0.0 && f(t) > 0.0 && f(t * 1.01) < f(t));
            assert!(
                f(t * (1.0 + 1e-6)) <= 0.0,
                "{t} is not within 1e-6 of the root"
            );
        }
        assert_eq!(safe_root(1.0, 0.0, 0.0, 0.0), f64::INFINITY);
        assert_eq!(safe_root(0.0, -1.0, 0.0, 0.0), 0.0);
    }

    #[test]
    fn first_root_is_the_first_positive_root_and_above_the_safe_one() {
        // k (r1 - t)(r2 - t)(r3 - t), the sign of k chosen so that c0 > 0.
        let from_roots = |k: f64, r: [f64; 3]| {
            let (s1, s2, s3) = (
                r[0] + r[1] + r[2],
                r[0] * r[1] + r[1] * r[2] + r[2] * r[0],
                r[0] * r[1] * r[2],
            );
            let k = k.abs() * s3.signum();
            (k * s3, -k * s2, k * s1, -k)
        };
        for (k, r, first) in [
            (1.0, [0.5, 2.0, -1.0], 0.5),
            (1.0, [-1.0, 0.3, 0.7], 0.3),
            // A double root where the cubic only touches zero.
            (1.0, [0.6, 0.6, -2.0], 0.6),
            (-1.0, [-0.2, -0.5, 0.9], 0.9),
        ] {
            let (c0, c1, c2, c3) = from_roots(k, r);
            let f = |t: f64| c0 + t * (c1 + t * (c2 + t * c3));
            let t = first_root(c0, c1, c2, c3, 10.0);
            assert!(f(t) > 0.0 && (t - first).abs() < 1e-7, "{r:?}: {t}");
            assert!(safe_root(c0, c1.min(0.0), c2.min(0.0), c3.min(0.0)) <= t);
            // Below the cap only.
            assert_eq!(first_root(c0, c1, c2, c3, 0.9 * first), 0.9 * first);
        }
        // Positive on the whole range: the cap; not positive at 0: 0.
        assert_eq!(first_root(1.0, -1.0, 1.0, 0.0, 5.0), 5.0);
        assert_eq!(first_root(0.0, 1.0, 0.0, 0.0, 5.0), 0.0);
        // A deterministic sweep: never below the lower bound's root, and
        // the polynomial positive at every sample below it.
        let mut x = 0x2545_f491_4f6c_dd1d_u64;
        let mut next = || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        for _ in 0..2000 {
            let (c0, c1, c2, c3) = (
                next().abs() + 1e-3,
                4.0 * next(),
                4.0 * next(),
                4.0 * next(),
            );
            let t = first_root(c0, c1, c2, c3, 3.0);
            let f = |t: f64| c0 + t * (c1 + t * (c2 + t * c3));
            assert!(t >= safe_root(c0, c1.min(0.0), c2.min(0.0), c3.min(0.0)).min(3.0));
            assert!((1..100).all(|i| f(t * i as f64 / 100.0) > 0.0));
        }
    }
}
