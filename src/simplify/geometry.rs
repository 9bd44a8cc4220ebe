//! Distances, radii and qualities of triangles, used by every part of the
//! simplification.

use super::*;

/// Squared distance from `p` to the triangle `(a, b, c)` (Ericson, Real-Time
/// Collision Detection, 5.1.5), with a segment fallback for degenerate input.
#[inline]
pub(super) fn dist2_point_tri(p: DVec3, a: DVec3, b: DVec3, c: DVec3) -> f64 {
    let ab = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = ab.dot(ap);
    let d2 = ac.dot(ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return ap.length_squared();
    }
    let bp = p - b;
    let d3 = ab.dot(bp);
    let d4 = ac.dot(bp);
    if d3 >= 0.0 && d4 <= d3 {
        return bp.length_squared();
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return (ap - ab * v).length_squared();
    }
    let cp = p - c;
    let d5 = ab.dot(cp);
    let d6 = ac.dot(cp);
    if d6 >= 0.0 && d5 <= d6 {
        return cp.length_squared();
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return (ap - ac * w).length_squared();
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return (bp - (c - b) * w).length_squared();
    }
    let sum = va + vb + vc;
    if !(sum > 0.0) || !sum.is_finite() {
        return dist2_point_seg(p, a, b)
            .min(dist2_point_seg(p, b, c))
            .min(dist2_point_seg(p, c, a));
    }
    let v = vb / sum;
    let w = vc / sum;
    let d = (ap - ab * v - ac * w).length_squared();
    if d.is_finite() {
        d
    } else {
        dist2_point_seg(p, a, b)
            .min(dist2_point_seg(p, b, c))
            .min(dist2_point_seg(p, c, a))
    }
}

pub(super) fn dist2_point_seg(p: DVec3, a: DVec3, b: DVec3) -> f64 {
    let ab = b - a;
    let l = ab.length_squared();
    let t = if l > 0.0 {
        ((p - a).dot(ab) / l).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p - (a + ab * t)).length_squared()
}

/// Largest distance from a point of the triangle to its nearest corner: the
/// circumradius for a non-obtuse triangle; for one obtuse at C, the larger
/// distance from A (resp. B) to the point of AB equidistant from A and C
/// (resp. B and C), `|AC| / (2 cos A)` (resp. `|BC| / (2 cos B)`).
pub(super) fn covering_radius(a: DVec3, b: DVec3, c: DVec3) -> f64 {
    let l2 = |x: DVec3, y: DVec3| (x - y).length_squared();
    // Rotate so that the longest edge is AB.
    let e = [l2(a, b), l2(b, c), l2(c, a)];
    let [a, b, c] = if e[0] >= e[1] && e[0] >= e[2] {
        [a, b, c]
    } else if e[1] >= e[2] {
        [b, c, a]
    } else {
        [c, a, b]
    };
    let (ab, bc, ca) = (l2(a, b), l2(b, c), l2(c, a));
    let longest = ab.sqrt();
    if ab <= bc + ca {
        let twice_area = (b - a).cross(c - a).length();
        if twice_area > 0.0 {
            return ((ab * bc * ca).sqrt() / (2.0 * twice_area)).min(longest);
        }
        return longest;
    }
    let cos_a = (b - a).dot(c - a) / (ab * ca).sqrt();
    let cos_b = (a - b).dot(c - b) / (ab * bc).sqrt();
    let ra = if cos_a > 0.0 {
        ca.sqrt() / (2.0 * cos_a)
    } else {
        longest
    };
    let rb = if cos_b > 0.0 {
        bc.sqrt() / (2.0 * cos_b)
    } else {
        longest
    };
    // Both points lie on AB, so neither exceeds |AB|; guard against rounding.
    ra.max(rb).min(longest)
}

/// A triangle with the data used to prune distance queries.
#[derive(Clone, Copy, Debug)]
pub(super) struct Geom {
    pub(super) a: DVec3,
    pub(super) b: DVec3,
    pub(super) c: DVec3,
    /// Unit normal (zero for a degenerate triangle).
    pub(super) n: DVec3,
    pub(super) center: DVec3,
    pub(super) radius: f64,
}

impl Geom {
    pub(super) fn new(a: DVec3, b: DVec3, c: DVec3) -> Geom {
        let n = (b - a).cross(c - a).normalize_or_zero();
        let center = (a + b + c) / 3.0;
        // One square root: it is monotone and correctly rounded, so this is
        // exactly the largest of the three lengths.
        let radius = (a - center)
            .length_squared()
            .max((b - center).length_squared())
            .max((c - center).length_squared())
            .sqrt();
        Geom {
            a,
            b,
            c,
            n,
            center,
            radius,
        }
    }
    #[inline]
    pub(super) fn dist2(&self, p: DVec3) -> f64 {
        dist2_point_tri(p, self.a, self.b, self.c)
    }
}

/// Centroid of a triangle and the largest distance from it to a corner.
pub(super) fn corner_radius(t: [DVec3; 3]) -> (DVec3, f64) {
    let x = (t[0] + t[1] + t[2]) / 3.0;
    let r2 = (t[0] - x)
        .length_squared()
        .max((t[1] - x).length_squared())
        .max((t[2] - x).length_squared());
    (x, r2.sqrt())
}

/// Halvings needed to bring a radius `r` down to `target` (at most 12).
pub(super) fn depth_for(r: f64, target: f64) -> u8 {
    if !(target > 0.0) || !(r > target) {
        return 0;
    }
    ((r / target).log2().ceil() as i64).clamp(0, 12) as u8
}

/// Pushes the four midpoint children of `t`, with the input triangle
/// found for it.
pub(super) fn push_children(
    stack: &mut Vec<([DVec3; 3], u8, u32)>,
    t: [DVec3; 3],
    depth: u8,
    it: u32,
) {
    let [a, b, c] = t;
    let (ab, bc, ca) = ((a + b) * 0.5, (b + c) * 0.5, (c + a) * 0.5);
    for child in [[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]] {
        stack.push((child, depth + 1, it));
    }
}

/// `4 sqrt(3) area / (sum of squared edges)`, given `|cross| = 2 area`.
pub(super) fn quality(p: [DVec3; 3], cross_len: f64) -> f64 {
    let s = (p[1] - p[0]).length_squared()
        + (p[2] - p[1]).length_squared()
        + (p[0] - p[2]).length_squared();
    if s > 0.0 {
        2.0 * 3f64.sqrt() * cross_len / s
    } else {
        0.0
    }
}
