//! Quadrics. Every input face adds its plane quadric, weighted by its
//! area, to its three corners (GH97 "area weighting": the error of a
//! position is the area-weighted sum of squared plane distances, whatever
//! the tessellation). Each vertex quadric also gets a tiny isotropic term
//! `REGULARIZE * (area / 3) * |x - v|^2` (1e-3): on flat or creased regions
//! the plane quadrics are singular, and without it every collapse there
//! costs 0, the optimum is undefined and collapses sweep in id order into
//! slivers and folds (on a flat-subdivided mesh it cut the refused
//! collapses from 1.3 M to 50 k). A collapse adds the two quadrics.

use super::*;

/// `x^T A x + 2 b.x + c` with `A` symmetric (xx, xy, xz, yy, yz, zz).
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct Quadric {
    pub(super) a: [f64; 6],
    pub(super) b: [f64; 3],
    pub(super) c: f64,
}

impl Quadric {
    /// `w * (n.x + d)^2` for the plane through `p` with unit normal `n`.
    pub(super) fn plane(n: DVec3, p: DVec3, w: f64) -> Quadric {
        let d = -n.dot(p);
        Quadric {
            a: [
                w * n.x * n.x,
                w * n.x * n.y,
                w * n.x * n.z,
                w * n.y * n.y,
                w * n.y * n.z,
                w * n.z * n.z,
            ],
            b: [w * n.x * d, w * n.y * d, w * n.z * d],
            c: w * d * d,
        }
    }
    pub(super) fn add(&self, o: &Quadric) -> Quadric {
        let mut r = *self;
        for i in 0..6 {
            r.a[i] += o.a[i];
        }
        for i in 0..3 {
            r.b[i] += o.b[i];
        }
        r.c += o.c;
        r
    }
    pub(super) fn eval(&self, x: DVec3) -> f64 {
        let [xx, xy, xz, yy, yz, zz] = self.a;
        let ax = DVec3::new(
            xx * x.x + xy * x.y + xz * x.z,
            xy * x.x + yy * x.y + yz * x.z,
            xz * x.x + yz * x.y + zz * x.z,
        );
        (x.dot(ax) + 2.0 * (self.b[0] * x.x + self.b[1] * x.y + self.b[2] * x.z) + self.c).max(0.0)
    }
    /// The minimizer `-A^-1 b`, when `A` is well conditioned.
    pub(super) fn optimum(&self) -> Option<DVec3> {
        let [xx, xy, xz, yy, yz, zz] = self.a;
        let c00 = yy * zz - yz * yz;
        let c01 = xz * yz - xy * zz;
        let c02 = xy * yz - xz * yy;
        let det = xx * c00 + xy * c01 + xz * c02;
        let tr = xx + yy + zz;
        if !(tr > 0.0) || !(det > COND_MIN * tr * tr * tr) {
            return None;
        }
        let c11 = xx * zz - xz * xz;
        let c12 = xy * xz - xx * yz;
        let c22 = xx * yy - xy * xy;
        let [bx, by, bz] = self.b;
        let x = -(c00 * bx + c01 * by + c02 * bz) / det;
        let y = -(c01 * bx + c11 * by + c12 * bz) / det;
        let z = -(c02 * bx + c12 * by + c22 * bz) / det;
        let r = DVec3::new(x, y, z);
        r.is_finite().then_some(r)
    }
}
