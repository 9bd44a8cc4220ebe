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

use glam::DVec3;

use super::energy::{FaceRef, Weights, face_energy, face_gradient};
use super::guard::{positive, unit};

/// The regularization of the preconditioner (relative to the unit weights of the graph Laplacian).
const EPS: f64 = 0.01;
/// Conjugate-gradient iterations per solve, and the relative residual at which it stops.
const CG_ITERATIONS: usize = 12;
const CG_TOLERANCE: f64 = 1e-2;
/// Halvings of the step before the global step gives up.
const HALVINGS: u32 = 10;

/// Buffers and the state that carries from one step to the next.
pub struct Global {
    offsets: Vec<u32>,
    nbrs: Vec<u32>,
    x: Vec<DVec3>,
    g: Vec<DVec3>,
    r: Vec<DVec3>,
    z: Vec<DVec3>,
    p: Vec<DVec3>,
    ap: Vec<DVec3>,
    trial: Vec<DVec3>,
    /// The last accepted step length (the next starts at most at 4 times it).
    t_last: f64,
}

impl Global {
    pub fn new(n: usize, tris: &[[u32; 3]]) -> Global {
        let mut pairs: Vec<(u32, u32)> = Vec::with_capacity(6 * tris.len());
        for t in tris {
            for i in 0..3 {
                let (a, b) = (t[i], t[(i + 1) % 3]);
                pairs.push((a, b));
                pairs.push((b, a));
            }
        }
        pairs.sort_unstable();
        pairs.dedup();
        let mut offsets = vec![0u32; n + 1];
        for &(a, _) in &pairs {
            offsets[a as usize + 1] += 1;
        }
        for i in 0..n {
            offsets[i + 1] += offsets[i];
        }
        let nbrs = pairs.into_iter().map(|(_, b)| b).collect();
        let z = vec![DVec3::ZERO; n];
        Global {
            offsets,
            nbrs,
            x: z.clone(),
            g: z.clone(),
            r: z.clone(),
            z: z.clone(),
            p: z.clone(),
            ap: z.clone(),
            trial: z,
            t_last: f64::INFINITY,
        }
    }

    #[inline]
    fn degree(&self, v: usize) -> f64 {
        (self.offsets[v + 1] - self.offsets[v]) as f64
    }

    /// y = (L + eps I) x.
    fn apply(&self, x: &[DVec3], y: &mut [DVec3]) {
        for v in 0..x.len() {
            let (lo, hi) = (self.offsets[v] as usize, self.offsets[v + 1] as usize);
            let mut acc = (self.degree(v) + EPS) * x[v];
            for &u in &self.nbrs[lo..hi] {
                acc -= x[u as usize];
            }
            y[v] = acc;
        }
    }

    /// Solves `(L + eps I) x = g` by Jacobi-preconditioned conjugate
    /// gradients, from the previous solution.
    fn solve(&mut self) {
        let n = self.g.len();
        let mut x = std::mem::take(&mut self.x);
        let mut ap = std::mem::take(&mut self.ap);
        self.apply(&x, &mut ap);
        let dot = |a: &[DVec3], b: &[DVec3]| a.iter().zip(b).map(|(u, v)| u.dot(*v)).sum::<f64>();
        let bnorm = dot(&self.g, &self.g).sqrt();
        for v in 0..n {
            self.r[v] = self.g[v] - ap[v];
            self.z[v] = self.r[v] / (self.degree(v) + EPS);
            self.p[v] = self.z[v];
        }
        let mut rz = dot(&self.r, &self.z);
        for _ in 0..CG_ITERATIONS {
            if !(dot(&self.r, &self.r).sqrt() > CG_TOLERANCE * bnorm) {
                break;
            }
            self.apply(&self.p, &mut ap);
            let pap = dot(&self.p, &ap);
            if !(pap > 0.0) {
                break;
            }
            let alpha = rz / pap;
            for v in 0..n {
                x[v] += alpha * self.p[v];
                self.r[v] -= alpha * ap[v];
                self.z[v] = self.r[v] / (self.degree(v) + EPS);
            }
            let rz_next = dot(&self.r, &self.z);
            let beta = rz_next / rz;
            rz = rz_next;
            for v in 0..n {
                self.p[v] = self.z[v] + beta * self.p[v];
            }
        }
        self.x = x;
        self.ap = ap;
    }

    /// One step of every vertex. `sphere` holds a valid embedding (every
    /// face of `tris` positive, exact); on return it holds one again, with
    /// a lower energy when the step was taken. Returns whether it was,
    /// and the energy before the step (infinite if a face is positive by
    /// the exact test only).
    pub fn step(&mut self, sphere: &mut [DVec3], tris: &[[u32; 3]], refs: &[FaceRef], w: Weights) -> (bool, f64) {
        let n = sphere.len();
        self.g.iter_mut().for_each(|g| *g = DVec3::ZERO);
        let mut e0 = 0.0;
        for (t, r) in tris.iter().zip(refs) {
            let p = t.map(|v| sphere[v as usize]);
            let Some((e, g)) = face_gradient(&p, r, w) else {
                // A face positive by the exact test but not in floating
                // point: no gradient step can be trusted around it.
                return (false, f64::INFINITY);
            };
            e0 += e;
            for i in 0..3 {
                self.g[t[i] as usize] += g[i];
            }
        }
        for v in 0..n {
            let q = sphere[v];
            let g = self.g[v];
            self.g[v] = g - g.dot(q) * q;
        }
        self.solve();
        // The direction: -X, tangent at each vertex.
        let mut slope = 0.0;
        for v in 0..n {
            let q = sphere[v];
            let d = -(self.x[v] - self.x[v].dot(q) * q);
            self.p[v] = d;
            slope += self.g[v].dot(d);
        }
        if !(slope < 0.0) {
            self.x.iter_mut().for_each(|x| *x = DVec3::ZERO);
            return (false, e0);
        }
        // The cubic bound.
        let mut t_max = f64::INFINITY;
        for t in tris {
            let [pi, pj, pk] = t.map(|v| sphere[v as usize]);
            let [di, dj, dk] = t.map(|v| self.p[v as usize]);
            let c0 = pi.dot(pj.cross(pk));
            let c1 = di.dot(pj.cross(pk)) + dj.dot(pk.cross(pi)) + dk.dot(pi.cross(pj));
            let c2 = pi.dot(dj.cross(dk)) + pj.dot(dk.cross(di)) + pk.dot(di.cross(dj));
            let c3 = di.dot(dj.cross(dk));
            t_max = t_max.min(safe_root(c0, c1.min(0.0), c2.min(0.0), c3.min(0.0)));
        }
        let mut t = (0.8 * t_max).min(4.0 * self.t_last);
        if !(t > 0.0 && t.is_finite()) {
            return (false, e0);
        }
        for _h in 0..=HALVINGS {
            let mut ok = true;
            for v in 0..n {
                match unit(sphere[v] + t * self.p[v]) {
                    Some(q) => self.trial[v] = q,
                    None => {
                        ok = false;
                        break;
                    }
                }
            }
            if ok {
                let mut e = 0.0;
                for (tr, r) in tris.iter().zip(refs) {
                    e += face_energy(&tr.map(|v| self.trial[v as usize]), r, w);
                    if e == f64::INFINITY {
                        break;
                    }
                }
                if e <= e0 + 1e-4 * t * slope
                    && tris.iter().all(|tr| {
                        let [a, b, c] = tr.map(|v| self.trial[v as usize]);
                        positive(a, b, c)
                    })
                {
                    sphere.copy_from_slice(&self.trial);
                    self.t_last = t;
                    return (true, e0);
                }
            }
            t *= 0.5;
        }
        self.t_last = t;
        (false, e0)
    }
}

/// The positive root of `c0 + c1 t + c2 t^2 + c3 t^3` with `c0 > 0` and
/// `c1, c2, c3 <= 0` (a decreasing function of `t > 0`), from below:
/// bisection on a bracket, so the value returned has the polynomial
/// positive. Infinite when every coefficient is zero.
fn safe_root(c0: f64, c1: f64, c2: f64, c3: f64) -> f64 {
    if !(c0 > 0.0) {
        return 0.0;
    }
    if c1 == 0.0 && c2 == 0.0 && c3 == 0.0 {
        return f64::INFINITY;
    }
    let f = |t: f64| c0 + t * (c1 + t * (c2 + t * c3));
    // Each negative term alone reaches c0 at its own t; the root is below the smallest.
    let mut hi = f64::INFINITY;
    for (c, k) in [(c1, 1.0), (c2, 2.0), (c3, 3.0)] {
        if c < 0.0 {
            hi = hi.min((c0 / -c).powf(1.0 / k));
        }
    }
    // The root is at least a third of that: at hi/3 each term is at most c0/3.
    let mut lo = hi / 3.0;
    if !(f(lo) > 0.0) {
        return 0.0;
    }
    for _ in 0..30 {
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

    #[test]
    fn safe_root_is_below_the_root() {
        for &(c0, c1, c2, c3) in &[(1.0, -1.0, 0.0, 0.0), (1.0, 0.0, -4.0, 0.0), (2.0, -1.0, -1.0, -1.0), (1e-20, -1.0, -1e5, -1e9)] {
            let t = safe_root(c0, c1, c2, c3);
            let f = |t: f64| c0 + t * (c1 + t * (c2 + t * c3));
            assert!(t > 0.0 && f(t) > 0.0 && f(t * 1.01) < f(t));
            assert!(f(t * (1.0 + 1e-6)) <= 0.0, "{t} is not within 1e-6 of the root");
        }
        assert_eq!(safe_root(1.0, 0.0, 0.0, 0.0), f64::INFINITY);
        assert_eq!(safe_root(0.0, -1.0, 0.0, 0.0), 0.0);
    }
}
