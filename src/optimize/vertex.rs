//! A Newton step of one vertex in its tangent plane, bounded by the kernel
//! of its 1-ring.
//!
//! The star of `v` is the fan of faces `(v, a, b)`. Moving `v` from `q`
//! along a tangent direction `d` to `normalize(q + t d)` changes the sign
//! of no face as long as `det(q + t d, a, b) = q . (a x b) + t d . (a x b)`
//! stays positive (normalizing multiplies a row of the determinant by a
//! positive number): linear in `t`, so the largest safe step is the
//! smallest `(q . n) / (-d . n)` over the faces with `d . n < 0`. The step
//! starts at 0.9 of that bound (or 1, the Newton step, if smaller), halves
//! until the energy decreases enough (Armijo) and every face of the star
//! passes the exact check on the rounded unit vector.

use glam::DVec3;

use super::energy::{FaceRef, Opposite, Weights, face_energy_at, face_newton_at};
use super::guard::{unit, valid_face};

/// One face `(v, a, b)` of a star: the reference, rotated so that its
/// first corner is `v`, and the opposite edge (its positions and what the
/// energy needs of them, [`Opposite`]).
#[derive(Clone, Copy, Debug)]
pub struct StarFace {
    pub r: FaceRef,
    pub o: Opposite,
}

impl StarFace {
    #[inline]
    pub fn new(a: DVec3, b: DVec3, r: FaceRef) -> StarFace {
        StarFace {
            o: Opposite::new(a, b, &r),
            r,
        }
    }
}

/// Every face of the star positive with its vertex at `q` (exact).
#[inline]
fn star_positive(q: DVec3, star: &[StarFace]) -> bool {
    star.iter().all(|f| valid_face(q, f.o.a, f.o.b))
}

/// The star's energy with `v` at `q`, or some value above `limit` once
/// the partial sum passes it (every face's energy is positive, so the
/// full sum would be above it too: the caller's comparison with `limit`
/// comes out the same, for fewer faces evaluated).
#[inline]
fn star_energy(q: DVec3, star: &[StarFace], w: Weights, limit: f64) -> f64 {
    let mut e = 0.0;
    for f in star {
        e += face_energy_at(q, &f.o, &f.r, w);
        if e > limit {
            break;
        }
    }
    e
}

/// A vertex is left where it is when the first-order gain of a move across
/// a tenth of its star is below this fraction of the star's energy.
const CONVERGED: f64 = 1e-4;

/// A star whose energy is above this many times its least tries the jump
/// toward the centroid of its ring first.
const JUMP_ABOVE: f64 = 4.0;

/// From `q` toward the centroid of the ring (each neighbour counts once: it
/// closes two faces of the fan), along the great circle: the first of the
/// full, half and quarter steps that lowers the star's energy and passes
/// the exact check.
fn jump(q: DVec3, e0: f64, star: &[StarFace], w: Weights) -> Option<DVec3> {
    let mut c = DVec3::ZERO;
    for f in star {
        c += f.o.a + f.o.b;
    }
    let target = unit(c)?;
    let mut t = 1.0;
    for _ in 0..3 {
        if let Some(qn) = unit(q + t * (target - q))
            && qn != q
            && star_energy(qn, star, w, e0) < e0
            && star_positive(qn, star)
        {
            return Some(qn);
        }
        t *= 0.5;
    }
    None
}

/// Halvings of the step before a vertex is left where it is.
const HALVINGS: u32 = 12;

/// A descent step of the star's energy from `q` (valid: every face of the
/// star positive). Returns the new position, which passed the exact check
/// of every face of the star, or `None` when no step of the line search
/// both decreased the energy and passed the check.
pub fn vertex_step(q: DVec3, star: &[StarFace], w: Weights) -> Option<DVec3> {
    let (t1, t2) = q.any_orthonormal_pair();
    let (mut e0, mut g, mut h) = (0.0, DVec3::ZERO, [0.0; 3]);
    let mut near = f64::INFINITY;
    for f in star {
        let (fe, fg, fh) = face_newton_at(q, &f.o, &f.r, w, t1, t2)?;
        e0 += fe;
        g += fg;
        for i in 0..3 {
            h[i] += fh[i];
        }
        near = near.min((f.o.a - q).length_squared());
    }
    let g2 = [g.dot(t1), g.dot(t2)];
    if !(g2[0] * g2[0] + g2[1] * g2[1] > 0.0) || !e0.is_finite() {
        return None;
    }
    // A star far from its least energy (a crushed corner, a sliver):
    // first the jump toward the centroid of the ring, which opens crushed
    // stars that Newton steps, hemmed in by the barrier, only nibble at.
    let least: f64 = star
        .iter()
        .map(|f| f.r.angle_weight * w.angle + f.r.area_weight * w.area + f.r.share * w.product)
        .sum();
    if e0 > JUMP_ABOVE * least
        && let Some(q) = jump(q, e0, star, w)
    {
        return Some(q);
    }
    // Converged: a move across a tenth of the star would gain too little.
    if (g2[0] * g2[0] + g2[1] * g2[1]).sqrt() * 0.1 * near.sqrt() < CONVERGED * e0 {
        return None;
    }
    // On the sphere, the Hessian along the retraction gains -(g . q) I.
    let curv = g.dot(q);
    let (mut a, b, mut c) = (h[0] - curv, h[1], h[2] - curv);
    let step2 = if a.is_finite() && b.is_finite() && c.is_finite() {
        // Make it positive definite: shift the smaller eigenvalue up to a
        // fraction of the larger.
        let mean = 0.5 * (a + c);
        let rad = (0.25 * (a - c) * (a - c) + b * b).sqrt();
        let (lo, hi) = (mean - rad, mean + rad);
        let floor = 1e-3 * hi.abs().max(1e-300);
        if lo < floor {
            a += floor - lo;
            c += floor - lo;
        }
        let det = a * c - b * b;
        [
            -(c * g2[0] - b * g2[1]) / det,
            -(a * g2[1] - b * g2[0]) / det,
        ]
    } else {
        // Gradient step scaled to a tenth of the nearest neighbour's distance.
        let gl = (g2[0] * g2[0] + g2[1] * g2[1]).sqrt();
        let k = 0.1 * near.sqrt() / gl;
        [-k * g2[0], -k * g2[1]]
    };
    let d = step2[0] * t1 + step2[1] * t2;
    let slope = g.dot(d);
    if !(slope < 0.0) || !d.is_finite() {
        return None;
    }
    // The kernel bound: det(q + t d, a, b) > 0 for t below each face's root.
    let mut t_max = f64::INFINITY;
    for f in star {
        let n = f.o.cross;
        let rate = d.dot(n);
        if rate < 0.0 {
            t_max = t_max.min(q.dot(n) / -rate);
        }
    }
    let mut t = (0.9 * t_max).min(1.0);
    for _ in 0..=HALVINGS {
        if let Some(qn) = unit(q + t * d)
            && qn != q
        {
            let limit = e0 + 1e-4 * t * slope;
            let e = star_energy(qn, star, w, limit);
            if e <= limit && star_positive(qn, star) {
                return Some(qn);
            }
        }
        t *= 0.5;
    }
    None
}
