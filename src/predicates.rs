//! Exact geometric predicates, with the sign convention used across the crate.
//!
//! Every predicate is exact for ANY finite input, whatever its scale:
//! Shewchuk's adaptive predicates (the `robust` crate) are exact only while
//! no product overflows or underflows, so they are called when every
//! coordinate is zero or within [2^-200, 2^200] in magnitude (then every
//! intermediate of the exact expansion stays a normal number: products of
//! three differences are multiples of 2^-756 and below 2^610). Any other
//! input is decided by the same determinant in exact big-integer
//! arithmetic on the coordinates' binary expansions ([`Big`]), which has no
//! range limit. Both paths give the exact sign, so which one runs never
//! changes a result.

use glam::DVec3;
use rayon::prelude::*;
use robust::{Coord, Coord3D, orient2d, orient3d};

fn c3(p: DVec3) -> Coord3D<f64> {
    Coord3D {
        x: p.x,
        y: p.y,
        z: p.z,
    }
}

/// Whether Shewchuk's predicates are exact on `x`: zero, or a magnitude in
/// [2^-200, 2^200] (biased exponent in [823, 1223]).
#[inline]
fn in_safe_range(x: f64) -> bool {
    let e = (x.to_bits() >> 52) & 0x7ff;
    x == 0.0 || (823..=1223).contains(&e)
}

#[inline]
fn all_safe(points: &[DVec3]) -> bool {
    points
        .iter()
        .all(|p| in_safe_range(p.x) && in_safe_range(p.y) && in_safe_range(p.z))
}

/// Exact sign of det[a, b, c] = a . (b x c): positive when the triangle
/// (a, b, c) winds counter-clockwise seen from outside a sphere centred at
/// the origin, i.e. when the origin lies below its plane. Returns -1, 0 or 1.
pub fn orient_origin(a: DVec3, b: DVec3, c: DVec3) -> i32 {
    orient(DVec3::ZERO, a, b, c)
}

/// `det[a, b, c] = a . (b x c)` in floating point (the same bits as
/// `a.dot(b.cross(c))`) and its exact sign, with a filter in front of the
/// exact predicate: the floating-point value's sign is trusted when it
/// exceeds 1e-15 times its permanent (Shewchuk's stage-A bound for
/// orient3d is (7 + 56 eps) eps = 7.8e-16 for the same expression
/// structure; the differences with the origin are exact); otherwise
/// [`orient_origin`] decides.
#[inline]
pub fn det_origin(a: DVec3, b: DVec3, c: DVec3) -> (f64, i32) {
    let (p0, q0) = (b.y * c.z, b.z * c.y);
    let (p1, q1) = (b.z * c.x, b.x * c.z);
    let (p2, q2) = (b.x * c.y, b.y * c.x);
    let det = a.x * (p0 - q0) + a.y * (p1 - q1) + a.z * (p2 - q2);
    let perm = a.x.abs() * (p0.abs() + q0.abs())
        + a.y.abs() * (p1.abs() + q1.abs())
        + a.z.abs() * (p2.abs() + q2.abs());
    let bound = 1e-15 * perm;
    let sign = if det > bound {
        1
    } else if det < -bound {
        -1
    } else {
        orient_origin(a, b, c)
    };
    (det, sign)
}

/// Exact sign of the orientation of d relative to the triangle (a, b, c):
/// +1 when d lies below (on the inner side of) the counter-clockwise plane of
/// a, b, c. This is the sign convention in which a tetrahedron (d, a, b, c)
/// with d inside a convex, outward-wound surface is positive.
pub fn orient(d: DVec3, a: DVec3, b: DVec3, c: DVec3) -> i32 {
    if !all_safe(&[a, b, c, d]) {
        return exact_orient3d(a, b, c, d);
    }
    // robust::orient3d(a, b, c, d) is negative when d lies above the
    // counter-clockwise plane of a, b, c; we want +1 when d lies below.
    let s = orient3d(c3(a), c3(b), c3(c), c3(d));
    if s > 0.0 {
        1
    } else if s < 0.0 {
        -1
    } else {
        0
    }
}

/// Exact sign of the 2D orientation of (a, b, c) in the coordinate plane (i, j).
fn orient_2d(a: DVec3, b: DVec3, c: DVec3, i: usize, j: usize) -> i32 {
    let safe = [a, b, c]
        .iter()
        .all(|p| in_safe_range(p[i]) && in_safe_range(p[j]));
    if !safe {
        return exact_orient2d([a[i], a[j]], [b[i], b[j]], [c[i], c[j]]);
    }
    let o = |p: DVec3| Coord { x: p[i], y: p[j] };
    let s = orient2d(o(a), o(b), o(c));
    if s > 0.0 {
        1
    } else if s < 0.0 {
        -1
    } else {
        0
    }
}

/// Exactly whether three points are collinear (the triangle has zero area):
/// all three coordinate-plane projections are degenerate.
pub fn collinear(a: DVec3, b: DVec3, c: DVec3) -> bool {
    [(0, 1), (1, 2), (2, 0)]
        .iter()
        .all(|&(i, j)| orient_2d(a, b, c, i, j) == 0)
}

/// Exact sign of the signed volume enclosed by the closed surface `tris`
/// (sum over faces of det[a, b, c], six times the volume): +1, -1, or 0 when
/// it is exactly zero. Any finite coordinates, any scale.
///
/// A floating-point filter decides almost every mesh: the points are
/// rescaled by a power of two (exactly, or the filter is skipped) so that
/// the largest coordinate is below 1, centred on their centroid, and the sum
/// is trusted when it exceeds a bound on its rounding error (the rounding
/// of the translation included: translating a closed surface does not
/// change its volume). Otherwise the sum is computed exactly in [`Big`].
pub fn volume_sign(points: &[DVec3], tris: &[[u32; 3]]) -> i32 {
    if tris.is_empty() {
        return 0;
    }
    let largest = |t: &[u32; 3]| {
        t.iter()
            .map(|&v| points[v as usize].abs().max_element())
            .fold(0.0, f64::max)
    };
    let max = if crate::mesh::parallel() {
        tris.par_iter().map(largest).reduce(|| 0.0, f64::max)
    } else {
        tris.iter().map(largest).fold(0.0, f64::max)
    };
    if max == 0.0 {
        return 0;
    }
    if let Some(s) = volume_filter(points, tris, unit_exponent(max)) {
        return s;
    }
    exact_volume_sign(points, tris)
}

/// The power of two `k` such that `max * 2^k` lies in [0.5, 1) (`max` finite, > 0).
pub fn unit_exponent(max: f64) -> i32 {
    let bits = max.to_bits();
    let e = ((bits >> 52) & 0x7ff) as i32;
    let binary_exponent = if e == 0 {
        // subnormal: max = frac * 2^-1074, frac < 2^52
        let frac = bits & ((1u64 << 52) - 1);
        63 - frac.leading_zeros() as i32 - 1074
    } else {
        e - 1023
    };
    // max in [2^be, 2^(be+1)): times 2^-(be+1) is in [0.5, 1)
    -(binary_exponent + 1)
}

/// `x * 2^k`, in at most two exact multiplications by powers of two (exact
/// whenever the result is a normal number or zero).
pub fn scale_pow2(x: f64, k: i32) -> f64 {
    let pow = |e: i32| f64::from_bits(((e + 1023) as u64) << 52);
    let k1 = k / 2;
    let k2 = k - k1;
    x * pow(k1) * pow(k2)
}

/// Faces per chunk of [`volume_filter`]'s sums.
const VOLUME_CHUNK: usize = 4096;

fn volume_filter(points: &[DVec3], tris: &[[u32; 3]], k: i32) -> Option<i32> {
    let scaled = |v: u32| -> Option<DVec3> {
        let p = points[v as usize];
        let q = DVec3::new(scale_pow2(p.x, k), scale_pow2(p.y, k), scale_pow2(p.z, k));
        // exact unless a coordinate fell below the normal range
        let ok = |x: f64, y: f64| (x == 0.0) == (y == 0.0) && (y == 0.0 || y.is_normal());
        (ok(p.x, q.x) && ok(p.y, q.y) && ok(p.z, q.z)).then_some(q)
    };
    // Both sums in chunks of faces in parallel, the chunks' sums added in
    // order (the same value for any number of threads). In chunks of k
    // terms, m chunks, the sum's rounding error is bounded as a serial
    // sum's of k + m <= n terms, within the bound below; only the sign is
    // used, and the volume does not depend on the centre `c`.
    // (`map_indices` collects into vectors allocated here: a worker
    // thread's first allocation reserves an arena of its own, see
    // `optimize::Threads`.)
    let centre = |ts: &[[u32; 3]]| {
        let mut c = DVec3::ZERO;
        for &v in ts.iter().flatten() {
            c += scaled(v)?;
        }
        Some(c)
    };
    let chunks = tris.len().div_ceil(VOLUME_CHUNK);
    let chunk = |i: usize| &tris[i * VOLUME_CHUNK..((i + 1) * VOLUME_CHUNK).min(tris.len())];
    let sums = crate::mesh::map_indices(chunks, |i| centre(chunk(i)));
    let mut c = DVec3::ZERO;
    for s in sums {
        c += s?;
    }
    let c = c / (3 * tris.len()) as f64;
    let volume = |ts: &[[u32; 3]]| {
        let (mut vol, mut perm) = (0.0f64, 0.0f64);
        for t in ts {
            let [a, b, d] = [scaled(t[0])? - c, scaled(t[1])? - c, scaled(t[2])? - c];
            vol += a.dot(b.cross(d));
            let (a, b, d) = (a.abs(), b.abs(), d.abs());
            perm += a.x * (b.y * d.z + b.z * d.y)
                + a.y * (b.x * d.z + b.z * d.x)
                + a.z * (b.x * d.y + b.y * d.x);
        }
        Some((vol, perm))
    };
    let parts = crate::mesh::map_indices(chunks, |i| volume(chunk(i)));
    let (mut vol, mut perm) = (0.0f64, 0.0f64);
    for part in parts {
        let (v, p) = part?;
        vol += v;
        perm += p;
    }
    let n = tris.len() as f64;
    let u = f64::EPSILON / 2.0;
    let bound = (2.0 * n + 64.0) * u * perm * (1.0 + 1e-6) + (n + 1.0) * 64.0 * f64::MIN_POSITIVE;
    if !(vol.is_finite() && bound.is_finite()) {
        return None;
    }
    if vol > bound {
        Some(1)
    } else if vol < -bound {
        Some(-1)
    } else {
        None
    }
}

fn exact_volume_sign(points: &[DVec3], tris: &[[u32; 3]]) -> i32 {
    let emin = min_exponent(tris.iter().flatten().map(|&v| points[v as usize]));
    let mut cache: std::collections::HashMap<u32, [Big; 3]> = std::collections::HashMap::new();
    let mut sum = Big::default();
    for t in tris {
        let [a, b, d] = t.map(|v| {
            cache
                .entry(v)
                .or_insert_with(|| {
                    let p = points[v as usize];
                    [Big::of(p.x, emin), Big::of(p.y, emin), Big::of(p.z, emin)]
                })
                .clone()
        });
        sum = sum.add(&det3(&a, &b, &d));
    }
    sum.signum()
}

/// `x = (-1)^neg * m * 2^e` with `m` odd (or zero).
fn decompose(x: f64) -> (bool, u64, i32) {
    let bits = x.to_bits();
    let neg = bits >> 63 == 1;
    let be = ((bits >> 52) & 0x7ff) as i32;
    let frac = bits & ((1u64 << 52) - 1);
    let (m, e) = if be == 0 {
        (frac, -1074)
    } else {
        (frac | (1u64 << 52), be - 1075)
    };
    if m == 0 {
        return (false, 0, 0);
    }
    let tz = m.trailing_zeros();
    (neg, m >> tz, e + tz as i32)
}

/// The smallest binary exponent among the nonzero coordinates (0 when all are zero).
fn min_exponent(points: impl Iterator<Item = DVec3>) -> i32 {
    let mut emin = i32::MAX;
    for p in points {
        for x in p.to_array() {
            let (_, m, e) = decompose(x);
            if m != 0 {
                emin = emin.min(e);
            }
        }
    }
    if emin == i32::MAX { 0 } else { emin }
}

fn big3(p: DVec3, emin: i32) -> [Big; 3] {
    [Big::of(p.x, emin), Big::of(p.y, emin), Big::of(p.z, emin)]
}

fn det3(a: &[Big; 3], b: &[Big; 3], c: &[Big; 3]) -> Big {
    let m0 = b[1].mul(&c[2]).sub(&b[2].mul(&c[1]));
    let m1 = b[0].mul(&c[2]).sub(&b[2].mul(&c[0]));
    let m2 = b[0].mul(&c[1]).sub(&b[1].mul(&c[0]));
    a[0].mul(&m0).sub(&a[1].mul(&m1)).add(&a[2].mul(&m2))
}

/// Shewchuk's orient3d(a, b, c, d) sign, det[a - d; b - d; c - d], exactly.
fn exact_orient3d(a: DVec3, b: DVec3, c: DVec3, d: DVec3) -> i32 {
    let emin = min_exponent([a, b, c, d].into_iter());
    let [a, b, c, d] = [a, b, c, d].map(|p| big3(p, emin));
    let diff = |p: &[Big; 3]| [p[0].sub(&d[0]), p[1].sub(&d[1]), p[2].sub(&d[2])];
    det3(&diff(&a), &diff(&b), &diff(&c)).signum()
}

/// Shewchuk's orient2d(a, b, c) sign, (a - c) x (b - c), exactly.
fn exact_orient2d(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> i32 {
    let p = |q: [f64; 2]| DVec3::new(q[0], q[1], 0.0);
    let emin = min_exponent([p(a), p(b), p(c)].into_iter());
    let [a, b, c] = [a, b, c].map(|q| [Big::of(q[0], emin), Big::of(q[1], emin)]);
    let (ax, ay) = (a[0].sub(&c[0]), a[1].sub(&c[1]));
    let (bx, by) = (b[0].sub(&c[0]), b[1].sub(&c[1]));
    ax.mul(&by).sub(&ay.mul(&bx)).signum()
}

/// A signed integer of any size (sign and magnitude, 32-bit limbs, least
/// significant first, no leading zero limb): just enough arithmetic for the
/// exact determinants above.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Big {
    neg: bool,
    mag: Vec<u32>,
}

impl Big {
    /// The finite `x` as an integer in units of 2^emin (`emin` at most the
    /// exponent of `x`'s lowest set bit).
    fn of(x: f64, emin: i32) -> Big {
        let (neg, m, e) = decompose(x);
        if m == 0 {
            return Big::default();
        }
        let shift = (e - emin) as u32;
        let mut mag = vec![0u32; (shift / 32) as usize];
        let mut v = (m as u128) << (shift % 32);
        while v != 0 {
            mag.push(v as u32);
            v >>= 32;
        }
        Big { neg, mag }
    }

    fn signum(&self) -> i32 {
        if self.mag.is_empty() {
            0
        } else if self.neg {
            -1
        } else {
            1
        }
    }

    fn trimmed(mut mag: Vec<u32>, neg: bool) -> Big {
        while mag.last() == Some(&0) {
            mag.pop();
        }
        let neg = neg && !mag.is_empty();
        Big { neg, mag }
    }

    fn cmp_mag(a: &[u32], b: &[u32]) -> std::cmp::Ordering {
        a.len()
            .cmp(&b.len())
            .then_with(|| a.iter().rev().cmp(b.iter().rev()))
    }

    fn add_mag(a: &[u32], b: &[u32]) -> Vec<u32> {
        let (a, b) = if a.len() >= b.len() { (a, b) } else { (b, a) };
        let mut out = Vec::with_capacity(a.len() + 1);
        let mut carry = 0u64;
        for i in 0..a.len() {
            let s = a[i] as u64 + *b.get(i).unwrap_or(&0) as u64 + carry;
            out.push(s as u32);
            carry = s >> 32;
        }
        if carry != 0 {
            out.push(carry as u32);
        }
        out
    }

    /// |a| - |b| for |a| >= |b|.
    fn sub_mag(a: &[u32], b: &[u32]) -> Vec<u32> {
        let mut out = Vec::with_capacity(a.len());
        let mut borrow = 0i64;
        for i in 0..a.len() {
            let mut d = a[i] as i64 - *b.get(i).unwrap_or(&0) as i64 - borrow;
            borrow = 0;
            if d < 0 {
                d += 1 << 32;
                borrow = 1;
            }
            out.push(d as u32);
        }
        out
    }

    fn add(&self, o: &Big) -> Big {
        if self.neg == o.neg {
            return Big::trimmed(Big::add_mag(&self.mag, &o.mag), self.neg);
        }
        match Big::cmp_mag(&self.mag, &o.mag) {
            std::cmp::Ordering::Less => Big::trimmed(Big::sub_mag(&o.mag, &self.mag), o.neg),
            _ => Big::trimmed(Big::sub_mag(&self.mag, &o.mag), self.neg),
        }
    }

    fn sub(&self, o: &Big) -> Big {
        let minus = Big {
            neg: !o.neg && !o.mag.is_empty(),
            mag: o.mag.clone(),
        };
        self.add(&minus)
    }

    fn mul(&self, o: &Big) -> Big {
        if self.mag.is_empty() || o.mag.is_empty() {
            return Big::default();
        }
        let mut out = vec![0u32; self.mag.len() + o.mag.len()];
        for (i, &x) in self.mag.iter().enumerate() {
            let mut carry = 0u64;
            for (j, &y) in o.mag.iter().enumerate() {
                let t = x as u64 * y as u64 + out[i + j] as u64 + carry;
                out[i + j] = t as u32;
                carry = t >> 32;
            }
            let mut k = i + o.mag.len();
            while carry != 0 {
                let t = out[k] as u64 + carry;
                out[k] = t as u32;
                carry = t >> 32;
                k += 1;
            }
        }
        Big::trimmed(out, self.neg != o.neg)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sign_convention() {
        let (a, b, c) = (DVec3::X, DVec3::Y, DVec3::Z);
        assert_eq!(orient_origin(a, b, c), 1);
        assert_eq!(orient_origin(a, c, b), -1);
        assert_eq!(orient_origin(a, b, a + b), 0);
        assert!(collinear(DVec3::ZERO, DVec3::ONE, DVec3::splat(2.0)));
        assert!(!collinear(DVec3::ZERO, DVec3::X, DVec3::Y));
    }

    /// A small deterministic generator (xorshift64*).
    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> u64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            self.0.wrapping_mul(0x2545F4914F6CDD1D)
        }
        fn unit(&mut self) -> f64 {
            (self.next() >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        }
        /// A coordinate on a coarse grid (so that exact zeros and ties are frequent).
        fn grid(&mut self) -> f64 {
            (self.next() % 9) as f64 - 4.0
        }
    }

    #[test]
    fn exact_paths_agree_with_shewchuk_in_its_safe_range() {
        let mut r = Rng(0x9E3779B97F4A7C15);
        for i in 0..20000 {
            let p = |r: &mut Rng| {
                if i % 2 == 0 {
                    DVec3::new(r.unit(), r.unit(), r.unit())
                } else {
                    DVec3::new(r.grid(), r.grid(), r.grid())
                }
            };
            let (a, b, c, d) = (p(&mut r), p(&mut r), p(&mut r), p(&mut r));
            assert_eq!(
                orient(d, a, b, c),
                exact_orient3d(a, b, c, d),
                "{a} {b} {c} {d}"
            );
            let s = robust::orient2d(
                Coord { x: a.x, y: a.y },
                Coord { x: b.x, y: b.y },
                Coord { x: c.x, y: c.y },
            );
            assert_eq!(
                (s > 0.0) as i32 - (s < 0.0) as i32,
                exact_orient2d([a.x, a.y], [b.x, b.y], [c.x, c.y])
            );
        }
    }

    #[test]
    fn predicates_are_invariant_under_any_power_of_two() {
        let mut r = Rng(12345);
        for _ in 0..3000 {
            let p = |r: &mut Rng| DVec3::new(r.unit(), r.unit(), r.unit());
            let (a, b, c, d) = (p(&mut r), p(&mut r), p(&mut r), p(&mut r));
            let want = orient(d, a, b, c);
            let col = collinear(a, b, a + (b - a) * 0.5);
            for k in [-1000, -600, -300, -100, 100, 300, 600, 1000] {
                let s = |q: DVec3| q * scale_pow2(1.0, k);
                assert_eq!(orient(s(d), s(a), s(b), s(c)), want, "k = {k}");
                assert_eq!(collinear(s(a), s(b), s(a + (b - a) * 0.5)), col, "k = {k}");
            }
        }
    }

    #[test]
    fn extreme_ranges_within_one_predicate() {
        // The faces of the tetrahedron with a vertex at z = 1e300.
        let (o, x, y, z) = (DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::new(0.0, 0.0, 1e300));
        assert_eq!(orient(o, x, y, z), 1);
        assert_eq!(orient(o, y, x, z), -1);
        assert!(!collinear(o, x, z));
        // Products that underflow in floating point: 1e-300^3.
        let t = 1e-300;
        assert_eq!(orient(o, x * t, y * t, DVec3::Z * t), 1);
        assert!(!collinear(o, x * t, y * t));
        // 1e300 and 1e-300 in the same determinant: 1e300 * 1e-300 = 1.
        assert!(!collinear(
            o,
            DVec3::new(1e300, 0.0, 0.0),
            DVec3::new(0.0, 1e-300, 0.0)
        ));
        assert!(collinear(
            o,
            DVec3::new(1e300, 1e-300, 0.0),
            DVec3::new(2e300, 2e-300, 0.0)
        ));
        // subnormals
        let s = f64::from_bits(1);
        assert_eq!(orient(o, x * s, y * s, DVec3::Z * s), 1);
        assert_eq!(orient(o, x * s, y * s, DVec3::Z * f64::MAX), 1);
    }

    #[test]
    fn volume_sign_at_any_scale() {
        let p = vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z];
        let t = vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];
        let inward: Vec<[u32; 3]> = t.iter().map(|f| [f[0], f[2], f[1]]).collect();
        for k in [-1074 + 2, -1000, -300, 0, 300, 1000, 1022] {
            let q: Vec<DVec3> = p.iter().map(|&v| v * scale_pow2(1.0, k)).collect();
            assert_eq!(volume_sign(&q, &t), 1, "k = {k}");
            assert_eq!(volume_sign(&q, &inward), -1, "k = {k}");
        }
        let mut thin = p.clone();
        thin[3].z = 1e300;
        assert_eq!(volume_sign(&thin, &t), 1);
        assert_eq!(exact_volume_sign(&thin, &t), 1);
        let flat: Vec<DVec3> = p.iter().map(|&v| DVec3::new(v.x, v.y, 0.0)).collect();
        assert_eq!(volume_sign(&flat, &t), 0);
        assert_eq!(unit_exponent(1.0), -1);
        assert_eq!(unit_exponent(0.75), 0);
        assert_eq!(unit_exponent(f64::from_bits(1)), 1073);
    }
}
