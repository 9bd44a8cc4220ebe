//! A projected Newton step of every vertex at once, in tangent coordinates.
//!
//! Gradient steps, even smoothed ([`super::global`]), converge slowly on
//! this energy: its barriers make it stiff where faces are small or thin
//! and soft elsewhere, so a step that is safe for the stiffest face does
//! little for the rest. Newton's step weighs every vertex by the curvature
//! of the energy around it, as Schmidt et al. do for their maps between
//! surfaces.
//!
//! - **Coordinates.** Each vertex `p` moves in its tangent plane, with an
//!   orthonormal basis `(t1, t2)`: `p(u) = normalize(p + u1 t1 + u2 t2)`.
//! - **Hessian.** Per face, the 6x6 Hessian of its energy in the tangent
//!   coordinates of its three corners, by forward differences of the exact
//!   gradient (step `1e-4` of the face's smallest altitude). A face's
//!   energy does not change when the sphere turns, so three of the six
//!   directions (the rotations) carry nothing but the curvature of the
//!   coordinates and rounding: the Hessian is restricted to the other three
//!   (a 3x3 matrix), its negative eigenvalues there set to zero (Jacobi's
//!   method), as in the projected Newton of Teran et al. This halves the
//!   cost of a 6x6 projection and measured the same maps.
//! - **System.** `(H + mu I) u = -g`, `mu` a small fraction of the mean
//!   diagonal (the energy does not change under rotations of the sphere, so
//!   `H` alone is singular), solved by conjugate gradients with the 2x2
//!   diagonal blocks as preconditioner, stopped early (a truncated Newton
//!   step: every iterate is a descent direction).
//! - **Validity.** As for every step of the optimizer: the step is at most
//!   0.8 of the first root of each face's orientation cubic (the cubic
//!   itself, `global::max_step_within`, not the lower bound of the
//!   gradient step), then Armijo
//!   backtracking, then the exact check of every face on the stored unit
//!   vectors ([`super::global::search`]).
//!
//! The Hessians are kept per face (21 doubles: the upper triangle) and
//! summed into one 2x2 block per vertex and per neighbour, each row by its
//! own vertex: the same result for any number of threads.

use glam::{DVec2, DVec3};
use rayon::prelude::*;

use super::cg::{self, Buffers, dot, sum};
use super::energy::{FaceRef, Weights, face_gradient};
use super::global::{Energies, face_gradients, max_step_within, search, tangent_gradient};
use super::{FixedMesh, Topology, corner_of};
use crate::adjacency::Neighbours;

/// Conjugate-gradient iterations per Newton system, and the relative residual at which it stops.
const CG_ITERATIONS: usize = 100;
const CG_TOLERANCE: f64 = 1e-3;
/// The finite-difference step, relative to the face's smallest altitude.
const FD_STEP: f64 = 1e-4;
/// The regularization `mu`, relative to the mean diagonal entry of `H`.
const MU: f64 = 1e-6;

/// Position of entry `(a, b)`, `a <= b`, in the upper triangle of a 6x6 matrix (row by row).
#[inline]
fn upper(a: usize, b: usize) -> usize {
    let (a, b) = if a <= b { (a, b) } else { (b, a) };
    a * 6 - a * (a.saturating_sub(1)) / 2 + (b - a)
}

/// Replaces the symmetric matrix `m` by its projection on the positive
/// semidefinite matrices (negative eigenvalues set to zero), by cyclic
/// Jacobi rotations.
pub(crate) fn project_psd(m: &mut [[f64; 6]; 6]) {
    if semidefinite(m) {
        return;
    }
    let mut v = [[0.0; 6]; 6];
    for (i, row) in v.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    let norm: f64 = m.iter().flatten().map(|x| x * x).sum();
    if !(norm > 0.0 && norm.is_finite()) {
        return;
    }
    for _ in 0..16 {
        let mut off = 0.0;
        for p in 0..6 {
            for q in p + 1..6 {
                off += m[p][q] * m[p][q];
            }
        }
        if off <= 1e-20 * norm {
            break;
        }
        for p in 0..6 {
            for q in p + 1..6 {
                let apq = m[p][q];
                if apq == 0.0 {
                    continue;
                }
                let theta = (m[q][q] - m[p][p]) / (2.0 * apq);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for row in m.iter_mut() {
                    let (kp, kq) = (row[p], row[q]);
                    row[p] = c * kp - s * kq;
                    row[q] = s * kp + c * kq;
                }
                for k in 0..6 {
                    let (pk, qk) = (m[p][k], m[q][k]);
                    m[p][k] = c * pk - s * qk;
                    m[q][k] = s * pk + c * qk;
                }
                for row in v.iter_mut() {
                    let (kp, kq) = (row[p], row[q]);
                    row[p] = c * kp - s * kq;
                    row[q] = s * kp + c * kq;
                }
            }
        }
    }
    let lambda: [f64; 6] = std::array::from_fn(|k| m[k][k].max(0.0));
    for a in 0..6 {
        for b in 0..6 {
            m[a][b] = (0..6).map(|k| v[a][k] * lambda[k] * v[b][k]).sum();
        }
    }
}

/// Whether the symmetric matrix `m` is positive semidefinite up to
/// rounding: a Cholesky factorization with no pivot below `-1e-9` of the
/// largest diagonal entry (pivots within that of zero count as zero: the
/// 3x3 matrices of [`project_without_rotations`] come padded with zero rows).
fn semidefinite(m: &[[f64; 6]; 6]) -> bool {
    let big = (0..6).map(|i| m[i][i]).fold(0.0, f64::max);
    if !(big > 0.0) {
        return false;
    }
    let tol = 1e-9 * big;
    let mut l = [[0.0; 6]; 6];
    for j in 0..6 {
        let mut d = m[j][j];
        for k in 0..j {
            d -= l[j][k] * l[j][k];
        }
        if d < -tol {
            return false;
        }
        if d <= tol {
            // A zero pivot: semidefinite only if the rest of its column is zero too.
            for i in j + 1..6 {
                let mut s = m[i][j];
                for k in 0..j {
                    s -= l[i][k] * l[j][k];
                }
                if s.abs() > tol {
                    return false;
                }
            }
            continue;
        }
        let d = d.sqrt();
        l[j][j] = d;
        for i in j + 1..6 {
            let mut s = m[i][j];
            for k in 0..j {
                s -= l[i][k] * l[j][k];
            }
            l[i][j] = s / d;
        }
    }
    true
}

/// An orthonormal basis of the tangent plane at the unit vector `p`.
#[inline]
fn tangent_basis(p: DVec3) -> [DVec3; 2] {
    let a = if p.x.abs() < 0.9 { DVec3::X } else { DVec3::Y };
    let t1 = (a - a.dot(p) * p).normalize();
    [t1, p.cross(t1)]
}

/// The projected Hessian of one face's energy in the tangent coordinates
/// of its corners (upper triangle), or zeros where it cannot be formed.
fn face_hessian(
    p: &[DVec3; 3],
    g0: &[DVec3; 3],
    basis: &[[DVec3; 2]; 3],
    r: &FaceRef,
    w: Weights,
) -> [f64; 21] {
    let twice = (p[1] - p[0]).cross(p[2] - p[0]).length();
    let longest = (p[1] - p[0])
        .length()
        .max((p[2] - p[1]).length())
        .max((p[0] - p[2]).length());
    let h = FD_STEP * twice / longest;
    let mut out = [0.0; 21];
    if !(h > 0.0 && h.is_finite()) {
        return out;
    }
    // The tangent gradient at p, then one forward difference per coordinate.
    let base: [f64; 6] = std::array::from_fn(|a| basis[a / 2][a % 2].dot(g0[a / 2]));
    let mut m = [[0.0; 6]; 6];
    for i in 0..3 {
        for j in 0..2 {
            let mut q = *p;
            let raw = p[i] + h * basis[i][j];
            let len = raw.length();
            q[i] = raw / len;
            let Some((_, g)) = face_gradient(&q, r, w) else {
                return out;
            };
            for k in 0..3 {
                for l in 0..2 {
                    let t = basis[k][l];
                    let d = if k == i {
                        (t - t.dot(q[i]) * q[i]).dot(g[k]) / len
                    } else {
                        t.dot(g[k])
                    };
                    m[2 * k + l][2 * i + j] = (d - base[2 * k + l]) / h;
                }
            }
        }
    }
    for a in 0..6 {
        for b in a + 1..6 {
            let s = 0.5 * (m[a][b] + m[b][a]);
            m[a][b] = s;
            m[b][a] = s;
        }
    }
    if m.iter().flatten().any(|x| !x.is_finite()) {
        return out;
    }
    // The rotation about axis w moves corner i along w x p_i, whose
    // coordinate along t_ij is w . (p_i x t_ij).
    let rot: [[f64; 3]; 6] =
        std::array::from_fn(|a| p[a / 2].cross(basis[a / 2][a % 2]).to_array());
    project_without_rotations(&mut m, &rot);
    for a in 0..6 {
        for b in a..6 {
            out[upper(a, b)] = m[a][b];
        }
    }
    out
}

/// Projects the symmetric `m` on the positive semidefinite matrices that
/// vanish on the columns of `rot` (6x3: the tangent coordinates of the
/// three rotations of the face, along which its energy does not change):
/// `m` restricted to an orthonormal basis `C` of their complement (3x3),
/// its negative eigenvalues set to zero (Jacobi), and back, `C M+ C^T`.
pub(crate) fn project_without_rotations(m: &mut [[f64; 6]; 6], rot: &[[f64; 3]; 6]) {
    // Orthonormal basis of the rotations, then of their complement
    // (Gram-Schmidt): `basis[..count]`, on the stack (this runs for every face).
    let mut basis = [[0.0f64; 6]; 6];
    let mut count = 0;
    let orth = |mut x: [f64; 6], basis: &mut [[f64; 6]; 6], count: &mut usize, min: f64| {
        for _ in 0..2 {
            for b in &basis[..*count] {
                let d: f64 = (0..6).map(|k| x[k] * b[k]).sum();
                for k in 0..6 {
                    x[k] -= d * b[k];
                }
            }
        }
        let n = (0..6).map(|k| x[k] * x[k]).sum::<f64>().sqrt();
        if n > min {
            basis[*count] = x.map(|v| v / n);
            *count += 1;
        }
    };
    for w in 0..3 {
        let col: [f64; 6] = std::array::from_fn(|a| rot[a][w]);
        let scale = (0..6).map(|k| col[k] * col[k]).sum::<f64>().sqrt();
        orth(col, &mut basis, &mut count, 1e-9 * scale.max(1e-300));
    }
    let rotations = count;
    for k in 0..6 {
        if count == 6 {
            break;
        }
        let mut e = [0.0; 6];
        e[k] = 1.0;
        orth(e, &mut basis, &mut count, 0.3);
    }
    if count != 6 {
        return project_psd(m);
    }
    let c = &basis[rotations..];
    let r = c.len();
    // M = C^T m C.
    let mut small = [[0.0; 6]; 6];
    let mut mc = [[0.0f64; 6]; 6];
    for (mc, col) in mc.iter_mut().zip(c) {
        *mc = std::array::from_fn(|a| (0..6).map(|b| m[a][b] * col[b]).sum());
    }
    for i in 0..r {
        for j in 0..r {
            small[i][j] = (0..6).map(|a| c[i][a] * mc[j][a]).sum();
        }
    }
    // Pad to 6x6 with zeros and reuse the projection (the padding stays zero).
    project_psd(&mut small);
    for a in 0..6 {
        for b in 0..6 {
            let mut x = 0.0;
            for i in 0..r {
                for j in 0..r {
                    x += c[i][a] * small[i][j] * c[j][b];
                }
            }
            m[a][b] = x;
        }
    }
}

/// The 2x2 block `(i, k)` (corners of a face) of a face's Hessian.
#[inline]
fn block(h: &[f64; 21], i: usize, k: usize) -> [[f64; 2]; 2] {
    let at = |a: usize, b: usize| h[upper(a, b)];
    [
        [at(2 * i, 2 * k), at(2 * i, 2 * k + 1)],
        [at(2 * i + 1, 2 * k), at(2 * i + 1, 2 * k + 1)],
    ]
}

/// Buffers of the Newton step, reused from one step to the next.
pub struct Newton {
    /// The neighbours of each vertex; the assembled matrix has one 2x2
    /// block per neighbour (`off`, aligned with them) and one per vertex (`diag`).
    nb: Neighbours,
    off: Vec<[f64; 4]>,
    diag: Vec<[f64; 4]>,
    basis: Vec<[DVec3; 2]>,
    hess: Vec<[f64; 21]>,
    fe: Vec<f64>,
    fg: Vec<[DVec3; 3]>,
    g3: Vec<DVec3>,
    /// The right-hand side: minus the gradient in tangent coordinates.
    rhs: Vec<DVec2>,
    /// Inverses of the diagonal blocks `(a, b, c)` of `[[a, b], [b, c]]`.
    dinv: Vec<[f64; 3]>,
    x: Vec<DVec2>,
    cg: Buffers<DVec2>,
    dir: Vec<DVec3>,
    trial: Vec<DVec3>,
}

impl Newton {
    pub fn new(mesh: &FixedMesh) -> Newton {
        let (n, f) = (mesh.vertex_count(), mesh.tris().len());
        let z2 = vec![DVec2::ZERO; n];
        let nb = mesh.neighbours().clone();
        Newton {
            off: vec![[0.0; 4]; nb.flat().len()],
            diag: vec![[0.0; 4]; n],
            nb,
            basis: vec![[DVec3::ZERO; 2]; n],
            hess: vec![[0.0; 21]; f],
            fe: vec![0.0; f],
            fg: vec![[DVec3::ZERO; 3]; f],
            g3: vec![DVec3::ZERO; n],
            rhs: z2.clone(),
            dinv: vec![[0.0; 3]; n],
            x: z2,
            cg: Buffers::new(n, DVec2::ZERO),
            dir: vec![DVec3::ZERO; n],
            trial: vec![DVec3::ZERO; n],
        }
    }

    /// y = (H + mu I) x, with the assembled blocks (`mu` is in `diag`).
    fn apply(nb: &Neighbours, off: &[[f64; 4]], diag: &[[f64; 4]], x: &[DVec2], y: &mut [DVec2]) {
        let (offsets, nbrs) = (nb.offsets(), nb.flat());
        let mul =
            |b: &[f64; 4], x: DVec2| DVec2::new(b[0] * x.x + b[1] * x.y, b[2] * x.x + b[3] * x.y);
        y.par_iter_mut().enumerate().for_each(|(v, y)| {
            let mut acc = mul(&diag[v], x[v]);
            for s in offsets[v] as usize..offsets[v + 1] as usize {
                acc += mul(&off[s], x[nbrs[s] as usize]);
            }
            *y = acc;
        });
    }

    /// Sums the faces' Hessians into the blocks of each vertex's row (mu on the diagonal).
    fn assemble(&mut self, mesh: &FixedMesh, mu: f64) {
        let (offsets, nbrs) = (self.nb.offsets(), self.nb.flat());
        let hess = &self.hess;
        let n = self.diag.len();
        let mut rows: Vec<&mut [[f64; 4]]> = Vec::with_capacity(n);
        let mut rest: &mut [[f64; 4]] = &mut self.off;
        for v in 0..n {
            let (a, b) = rest.split_at_mut((offsets[v + 1] - offsets[v]) as usize);
            rows.push(a);
            rest = b;
        }
        rows.into_par_iter()
            .zip(self.diag.par_iter_mut())
            .enumerate()
            .for_each(|(v, (row, d))| {
                row.iter_mut().for_each(|b| *b = [0.0; 4]);
                *d = [mu, 0.0, 0.0, mu];
                let lo = offsets[v] as usize;
                let around = &nbrs[lo..lo + row.len()];
                for &f in mesh.faces_of(v as u32) {
                    let t = mesh.tri(f);
                    let i = corner_of(t, v as u32);
                    let h = &hess[f as usize];
                    for (k, &u) in t.iter().enumerate() {
                        let b = block(h, i, k);
                        let target = if k == i {
                            &mut *d
                        } else {
                            match around.iter().position(|&x| x == u) {
                                Some(s) => &mut row[s],
                                None => continue,
                            }
                        };
                        target[0] += b[0][0];
                        target[1] += b[0][1];
                        target[2] += b[1][0];
                        target[3] += b[1][1];
                    }
                }
            });
    }

    /// One Newton step of every vertex. `sphere` holds a valid embedding
    /// (every face positive, exact); on return it holds one again, with a
    /// lower energy when the step was taken. Returns whether it was, and
    /// the energy before the step (infinite if a face is positive by the
    /// exact test only).
    pub fn step(
        &mut self,
        mesh: &FixedMesh,
        sphere: &mut [DVec3],
        refs: &[FaceRef],
        w: Weights,
    ) -> (bool, Energies) {
        let tris = mesh.tris();
        let pos: &[DVec3] = sphere;
        self.basis
            .par_iter_mut()
            .zip(pos.par_iter())
            .for_each(|(b, &p)| *b = tangent_basis(p));
        let e0 = face_gradients(tris, pos, refs, w, &mut self.fe, &mut self.fg);
        if !e0.is_finite() {
            return (false, Energies::INFINITE);
        }
        let e0 = Energies::of(e0, &self.fe, refs);
        let (basis, fg) = (&self.basis, &self.fg);
        self.hess
            .par_iter_mut()
            .zip(fg.par_iter())
            .zip(tris.par_iter().zip(refs.par_iter()))
            .for_each(|((h, g0), (t, r))| {
                *h = face_hessian(
                    &t.map(|v| pos[v as usize]),
                    g0,
                    &t.map(|v| basis[v as usize]),
                    r,
                    w,
                )
            });
        tangent_gradient(mesh, pos, &self.fg, &mut self.g3);
        {
            let (g3, basis) = (&self.g3, &self.basis);
            self.rhs.par_iter_mut().enumerate().for_each(|(v, b)| {
                *b = -DVec2::new(g3[v].dot(basis[v][0]), g3[v].dot(basis[v][1]));
            });
        }
        // mu, then the assembled matrix and the inverses of its diagonal blocks.
        let hess = &self.hess;
        let trace: Vec<f64> = hess
            .par_iter()
            .map(|h| (0..6).map(|a| h[upper(a, a)]).sum::<f64>())
            .collect();
        let mu = MU * sum(&trace) / (2 * pos.len()).max(1) as f64;
        if !(mu > 0.0 && mu.is_finite()) {
            return (false, e0);
        }
        self.assemble(mesh, mu);
        self.dinv
            .par_iter_mut()
            .zip(self.diag.par_iter())
            .for_each(|(inv, d)| {
                let (a, b, c) = (d[0], 0.5 * (d[1] + d[2]), d[3]);
                let det = a * c - b * b;
                *inv = if det > 0.0 {
                    [c / det, -b / det, a / det]
                } else {
                    [1.0 / a, 0.0, 1.0 / c]
                };
            });
        self.solve();
        // The direction, in 3D.
        {
            let (basis, x) = (&self.basis, &self.x);
            self.dir
                .par_iter_mut()
                .enumerate()
                .for_each(|(v, d)| *d = x[v].x * basis[v][0] + x[v].y * basis[v][1]);
        }
        let slope = dot(&self.g3, &self.dir);
        if !(slope < 0.0) {
            return (false, e0);
        }
        // The full step is 1, and 0.8 of the bound is kept.
        let t_max = max_step_within(tris, pos, &self.dir, 1.0 / 0.8);
        let t = (0.8 * t_max).min(1.0);
        if !(t > 0.0 && t.is_finite()) {
            return (false, e0);
        }
        let taken = search(
            tris,
            sphere,
            &self.dir,
            t,
            |e, t| e <= e0.total + 1e-4 * t * slope,
            refs,
            w,
            &mut self.trial,
            &mut self.fe,
        );
        (taken.is_some(), e0)
    }

    /// Solves `(H + mu I) x = -g` from zero by conjugate gradients with the
    /// inverse diagonal blocks as preconditioner, at most `CG_ITERATIONS`.
    fn solve(&mut self) {
        let (nb, off, diag, dinv) = (&self.nb, &self.off, &self.diag, &self.dinv);
        self.x.par_iter_mut().for_each(|x| *x = DVec2::ZERO);
        cg::solve(
            |x, y| Self::apply(nb, off, diag, x, y),
            |v, r| {
                let d = &dinv[v];
                DVec2::new(d[0] * r.x + d[1] * r.y, d[1] * r.x + d[2] * r.y)
            },
            &self.rhs,
            &mut self.x,
            &mut self.cg,
            CG_ITERATIONS,
            CG_TOLERANCE,
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn projection_keeps_a_positive_matrix_and_clamps_a_negative_eigenvalue() {
        // A random symmetric positive definite matrix B B^T + I comes back unchanged.
        let mut s = 12345u64;
        let mut rnd = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        };
        let b: [[f64; 6]; 6] = std::array::from_fn(|_| std::array::from_fn(|_| rnd()));
        let mut m = [[0.0; 6]; 6];
        for i in 0..6 {
            for j in 0..6 {
                m[i][j] =
                    (0..6).map(|k| b[i][k] * b[j][k]).sum::<f64>() + if i == j { 1.0 } else { 0.0 };
            }
        }
        let orig = m;
        project_psd(&mut m);
        for i in 0..6 {
            for j in 0..6 {
                assert!((m[i][j] - orig[i][j]).abs() < 1e-12, "{i} {j}");
            }
        }
        // diag(2, -3, 1, ...) rotated: the -3 becomes 0.
        let mut d = [[0.0; 6]; 6];
        let lambda = [2.0, -3.0, 1.0, 0.5, 4.0, 1.5];
        for i in 0..6 {
            d[i][i] = lambda[i];
        }
        let (c, s) = (0.6f64, 0.8f64);
        let rot = |m: &mut [[f64; 6]; 6]| {
            for row in m.iter_mut() {
                let (a, b) = (row[0], row[1]);
                row[0] = c * a - s * b;
                row[1] = s * a + c * b;
            }
            for k in 0..6 {
                let (a, b) = (m[0][k], m[1][k]);
                m[0][k] = c * a - s * b;
                m[1][k] = s * a + c * b;
            }
        };
        rot(&mut d);
        project_psd(&mut d);
        // Back: rotate by the inverse (s -> -s) and compare with diag(2, 0, 1, ...).
        let (c2, s2) = (c, -s);
        for row in d.iter_mut() {
            let (a, b) = (row[0], row[1]);
            row[0] = c2 * a - s2 * b;
            row[1] = s2 * a + c2 * b;
        }
        for k in 0..6 {
            let (a, b) = (d[0][k], d[1][k]);
            d[0][k] = c2 * a - s2 * b;
            d[1][k] = s2 * a + c2 * b;
        }
        let want = [2.0, 0.0, 1.0, 0.5, 4.0, 1.5];
        for i in 0..6 {
            for j in 0..6 {
                let e = if i == j { want[i] } else { 0.0 };
                assert!((d[i][j] - e).abs() < 1e-12, "{i} {j}: {}", d[i][j]);
            }
        }
    }

    #[test]
    fn the_projection_without_rotations_is_semidefinite_and_blind_to_rotations() {
        // A face on the sphere, its tangent bases and rotation columns.
        let p = [
            DVec3::new(1.0, 0.2, 0.1).normalize(),
            DVec3::new(0.1, 1.0, 0.3).normalize(),
            DVec3::new(0.2, 0.1, 1.0).normalize(),
        ];
        let basis = p.map(tangent_basis);
        let rot: [[f64; 3]; 6] =
            std::array::from_fn(|a| p[a / 2].cross(basis[a / 2][a % 2]).to_array());
        // An indefinite symmetric matrix.
        let mut m = [[0.0; 6]; 6];
        for i in 0..6 {
            for j in 0..6 {
                m[i][j] = ((i * 7 + j * 7 + i * j) % 11) as f64 - 5.0;
            }
        }
        project_without_rotations(&mut m, &rot);
        for w in 0..3 {
            for a in 0..6 {
                let x: f64 = (0..6).map(|b| m[a][b] * rot[b][w]).sum();
                assert!(x.abs() < 1e-9, "rotation {w} not in the null space: {x}");
            }
        }
        assert!(semidefinite(&m) || m.iter().flatten().all(|&x| x.abs() < 1e-12));
        // Projecting again changes nothing.
        let once = m;
        project_without_rotations(&mut m, &rot);
        for a in 0..6 {
            for b in 0..6 {
                assert!((m[a][b] - once[a][b]).abs() < 1e-9);
            }
        }
    }

    #[test]
    fn upper_triangle_indices_cover_21_slots_once() {
        let mut seen = [false; 21];
        for a in 0..6 {
            for b in a..6 {
                let i = upper(a, b);
                assert!(!seen[i]);
                seen[i] = true;
                assert_eq!(upper(b, a), i);
            }
        }
        assert!(seen.iter().all(|&x| x));
    }
}
