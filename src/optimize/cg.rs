//! Preconditioned conjugate gradients on one small vector per vertex: the
//! solver of the global step's smoothing ([`super::global`], 3D vectors)
//! and of the Newton system ([`super::newton`], tangent coordinates). Every
//! sum is taken in fixed chunks, so the result does not depend on the
//! number of threads.

use std::ops::{Add, AddAssign, Mul, Sub, SubAssign};

use glam::{DVec2, DVec3};
use rayon::prelude::*;

/// Sums in chunks of this many terms, the chunks' sums then added in
/// order: the same result for any number of threads. The certificate and
/// the metrics split their loops in the same chunks.
pub const CHUNK: usize = 4096;
/// The element-wise loops of the optimizer's global steps split their
/// arrays into pieces of at least this many elements: the levels of a
/// few hundred vertices run on one thread instead of paying for waking
/// the others at each of the step's dozens of loops (the results are the
/// same; the sums go by [`CHUNK`] whatever the split). On the first
/// iterator of a zip: a zip splits no finer than its finest-grained side.
pub const MIN_LEN: usize = 1024;
/// The loops of the global steps over faces that evaluate a face's energy,
/// gradient or orientation cubic (a few hundred flops each) split no finer
/// than this: enough work per piece to pay for another thread at the
/// levels of a few hundred vertices, where [`MIN_LEN`] kept them on one.
pub const FACE_MIN_LEN: usize = 128;

/// A vector per vertex: what the solver needs of it.
pub trait Field:
    Copy
    + Send
    + Sync
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<f64, Output = Self>
    + AddAssign
    + SubAssign
{
    fn dot(self, other: Self) -> f64;
}

impl Field for DVec2 {
    #[inline]
    fn dot(self, other: Self) -> f64 {
        DVec2::dot(self, other)
    }
}

impl Field for DVec3 {
    #[inline]
    fn dot(self, other: Self) -> f64 {
        DVec3::dot(self, other)
    }
}

/// A sum that does not depend on how the work is split among threads.
pub fn sum(x: &[f64]) -> f64 {
    x.par_chunks(CHUNK)
        .map(|c| c.iter().sum::<f64>())
        .collect::<Vec<f64>>()
        .iter()
        .sum()
}

/// The sum of `x[i]` capped at `cap * weight[i]`, as [`sum`].
pub fn capped_sum(x: &[f64], weight: impl Fn(usize) -> f64 + Sync, cap: f64) -> f64 {
    x.par_chunks(CHUNK)
        .enumerate()
        .map(|(c, xs)| {
            xs.iter()
                .enumerate()
                .map(|(i, &e)| e.min(cap * weight(c * CHUNK + i)))
                .sum::<f64>()
        })
        .collect::<Vec<f64>>()
        .iter()
        .sum()
}

/// The dot product of two fields, as [`sum`].
pub fn dot<V: Field>(a: &[V], b: &[V]) -> f64 {
    a.par_chunks(CHUNK)
        .zip(b.par_chunks(CHUNK))
        .map(|(x, y)| chunk_dot(x, y))
        .collect::<Vec<f64>>()
        .iter()
        .sum()
}

/// The dot product of one chunk of [`dot`], in order.
#[inline]
fn chunk_dot<V: Field>(x: &[V], y: &[V]) -> f64 {
    x.iter().zip(y).map(|(u, v)| u.dot(*v)).sum::<f64>()
}

/// The solver's work vectors (one entry per vertex each). The
/// preconditioned residual is not stored: [`solve`] applies the
/// preconditioner where it needs it (a vector per vertex less: 19 MB for
/// the final phase at 799,506 vertices).
pub struct Buffers<V> {
    r: Vec<V>,
    p: Vec<V>,
    ap: Vec<V>,
}

impl<V: Field> Buffers<V> {
    pub fn new(n: usize, zero: V) -> Self {
        Buffers {
            r: vec![zero; n],
            p: vec![zero; n],
            ap: vec![zero; n],
        }
    }

    /// Two of the work vectors, for the caller's use between solves:
    /// [`solve`] writes every entry of each before it reads one, so what
    /// they held before a solve does not matter.
    pub fn spare(&mut self) -> (&mut [V], &mut [V]) {
        (&mut self.r, &mut self.ap)
    }
}

/// Solves `A x = b` from the `x` given (a warm start), with `apply(x, y)`
/// writing `y = A x` and `precondition(v, r)` the preconditioner's action
/// at vertex `v`: at most `iterations` steps, stopping when the residual is
/// at most `tolerance` times `|b|` or the curvature `p.Ap` is not positive.
pub fn solve<V: Field>(
    apply: impl Fn(&[V], &mut [V]),
    precondition: impl Fn(usize, V) -> V + Sync,
    b: &[V],
    x: &mut [V],
    bufs: &mut Buffers<V>,
    iterations: usize,
    tolerance: f64,
) {
    let Buffers { r, p, ap } = bufs;
    apply(x, ap);
    let bnorm = dot(b, b).sqrt();
    // p starts as the preconditioned residual z, so r . z is r . p.
    r.par_iter_mut()
        .with_min_len(MIN_LEN)
        .zip(p.par_iter_mut())
        .enumerate()
        .for_each(|(v, (r, p))| {
            *r = b[v] - ap[v];
            *p = precondition(v, *r);
        });
    let (mut rz, mut rr) = (dot(r, p), dot(r, r));
    for _ in 0..iterations {
        if !(rr.sqrt() > tolerance * bnorm) {
            break;
        }
        apply(p, ap);
        let pap = dot(p, ap);
        if !(pap > 0.0) {
            break;
        }
        let alpha = rz / pap;
        // The update and the two dot products of the new residual in one
        // pass, chunk by chunk: each chunk's sums are those of [`dot`] (the
        // same terms in the same order, `z` the preconditioned residual),
        // so the values are the same.
        let (p_ro, ap_ro) = (&*p, &*ap);
        let precondition = &precondition;
        let partial: Vec<(f64, f64)> = x
            .par_chunks_mut(CHUNK)
            .zip(r.par_chunks_mut(CHUNK))
            .enumerate()
            .map(|(c, (xs, rs))| {
                let base = c * CHUNK;
                for (i, (x, r)) in xs.iter_mut().zip(rs.iter_mut()).enumerate() {
                    let v = base + i;
                    *x += p_ro[v] * alpha;
                    *r -= ap_ro[v] * alpha;
                }
                let rz = rs
                    .iter()
                    .enumerate()
                    .map(|(i, r)| r.dot(precondition(base + i, *r)))
                    .sum::<f64>();
                (rz, chunk_dot(rs, rs))
            })
            .collect();
        let rz_next: f64 = partial.iter().map(|s| s.0).sum();
        rr = partial.iter().map(|s| s.1).sum();
        let beta = rz_next / rz;
        rz = rz_next;
        p.par_iter_mut()
            .with_min_len(MIN_LEN)
            .zip(r.par_iter())
            .enumerate()
            .for_each(|(v, (p, r))| *p = precondition(v, *r) + *p * beta);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_a_small_system_from_a_warm_start() {
        // A = tridiagonal (4, -1) on 50 vertices, 2D vectors; b = A x_true.
        let n = 50;
        let apply = |x: &[DVec2], y: &mut [DVec2]| {
            for v in 0..n {
                let mut acc = x[v] * 4.0;
                if v > 0 {
                    acc -= x[v - 1];
                }
                if v + 1 < n {
                    acc -= x[v + 1];
                }
                y[v] = acc;
            }
        };
        let truth: Vec<DVec2> = (0..n)
            .map(|v| DVec2::new(v as f64, 1.0 - v as f64))
            .collect();
        let mut b = vec![DVec2::ZERO; n];
        apply(&truth, &mut b);
        let mut x = vec![DVec2::splat(0.5); n];
        let mut bufs = Buffers::new(n, DVec2::ZERO);
        solve(apply, |_, r| r * 0.25, &b, &mut x, &mut bufs, 200, 1e-12);
        for (a, t) in x.iter().zip(&truth) {
            assert!((*a - *t).length() < 1e-9, "{a} vs {t}");
        }
    }
}
