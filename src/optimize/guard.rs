//! Validity-guarded moves: the exact orientation check every accepted
//! position passes, with a floating-point filter in front of it.
//!
//! Moving one vertex with all of its faces positive keeps a bijective
//! embedding bijective: its 1-ring is the boundary of the embedded rest of
//! the mesh, a simple closed curve, so a fan of positive triangles from the
//! vertex winds around it exactly once. Moving many vertices at once with
//! every face positive keeps the covering degree (a continuous integer
//! along a path of embeddings with positive faces), hence 1.
//!
//! Both arguments need every edge to be a well-defined minor arc: an edge
//! whose ends are antipodal has none, and its two faces can then be
//! positive while each takes a different half great circle (the layout is
//! no longer an embedding, and the certificate finds it covering the
//! sphere 0 or 2 times). Measured: with Newton steps at the coarse levels
//! of step 5 (`docs/experiments/level-newton.md`), the helix tube's level
//! of 44 vertices had an edge whose ends had a dot product of -1 in
//! floating point, every face positive by the exact test, and signed
//! areas summing to 18.51 (1.47 times 4 pi); the map was refused at the
//! end. The default levels had such edges too (dot products of -1 at the
//! helix's levels of 1613, 2017 and 2522 vertices), without losing a map.
//! So a valid position also keeps every edge's ends [`MIN_EDGE_DOT`] away
//! from antipodal ([`valid_face`]).

use glam::DVec3;

use crate::predicates::det_origin;

/// `p / |p|`, or `None` when `p` is zero or not finite.
#[inline]
pub(crate) fn unit(p: DVec3) -> Option<DVec3> {
    let l = p.length();
    (l.is_finite() && l > 1e-150).then(|| p / l)
}

/// Every face `(q, a, b)` for the listed opposite edges valid ([`valid_face`]).
#[inline]
pub(crate) fn fan_ok<S: std::ops::Index<usize, Output = DVec3> + ?Sized>(
    q: DVec3,
    opp: &[(u32, u32)],
    sphere: &S,
) -> bool {
    opp.iter()
        .all(|&(a, b)| valid_face(q, sphere[a as usize], sphere[b as usize]))
}

/// The least dot product of an edge's ends in a valid layout
/// ([`valid_face`]): `-1 + 1e-12`, an edge at least 1.4e-6 radians short
/// of a half great circle, whose minor arc is well defined in doubles
/// (the cross product of its ends has a length of at least 1.4e-6).
///
/// Measured with `tube_study --large --weight authalic --weight balanced`
/// (with the Newton levels, `reinsert::newton_levels`): at `1e-12` every
/// one of the 18 maps meets its slice bound; at `1e-15` the authalic 10^4
/// cylinder (0.030) and the balanced small 10^2 tube (0.025) were crushed.
/// Without the Newton levels, `1e-6` crushed the balanced small 10^2 tube
/// (0.024, against 0.945 with no bound) and made the large tubes' final
/// phases two to three times longer. The balanced maps of the shared
/// meshes are the same with the bound; the conformal map of nefertiti
/// changed (D_A mean 0.0685 against 0.0515, `energy_study --weight conformal`).
pub(crate) const MIN_EDGE_DOT: f64 = -1.0 + 1e-12;

/// Whether the face `(a, b, c)` of unit vectors is valid: positive (exact,
/// [`positive`]) and no edge's ends nearly antipodal ([`MIN_EDGE_DOT`];
/// see the module notes). Every position the optimizer and step 5 accept
/// passes it for every face it moves.
#[inline]
pub(crate) fn valid_face(a: DVec3, b: DVec3, c: DVec3) -> bool {
    a.dot(b) > MIN_EDGE_DOT
        && b.dot(c) > MIN_EDGE_DOT
        && c.dot(a) > MIN_EDGE_DOT
        && positive(a, b, c)
}

/// The outcome of a guarded move.
pub enum Move {
    /// A valid new position.
    Accepted(DVec3),
    /// Every tried step failed the check.
    Refused,
    /// Already at the target (to rounding).
    Stay,
}

/// From the valid position `p` toward `target`: `normalize(p + t (target - p))`
/// for `t = 1, 1/2, ...` (`halvings` times), the first that `ok` accepts.
#[inline]
pub(crate) fn line_search(
    p: DVec3,
    target: DVec3,
    halvings: u32,
    mut ok: impl FnMut(DVec3) -> bool,
) -> Move {
    let delta = target - p;
    if !(delta.length_squared() > 1e-28) {
        return Move::Stay;
    }
    let mut t = 1.0;
    for _ in 0..=halvings {
        let Some(q) = unit(p + t * delta) else {
            return Move::Refused;
        };
        if q == p {
            return Move::Stay;
        }
        if ok(q) {
            return Move::Accepted(q);
        }
        t *= 0.5;
    }
    Move::Refused
}

/// Whether `orient_origin(a, b, c) == 1`, through the floating-point
/// filter of [`det_origin`].
#[inline]
pub(crate) fn positive(a: DVec3, b: DVec3, c: DVec3) -> bool {
    det_origin(a, b, c).1 == 1
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::predicates::orient_origin;

    #[test]
    fn filtered_orientation_agrees_with_the_exact_predicate() {
        // Near-degenerate triples: c close to the plane of a, b and the origin.
        let mut x: u64 = 12345;
        let mut rnd = || {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (x >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        let mut undecided = 0;
        for i in 0..20000 {
            let a = DVec3::new(rnd(), rnd(), rnd()).normalize();
            let b = DVec3::new(rnd(), rnd(), rnd()).normalize();
            let t = rnd();
            let off = 10f64.powi(-((i % 18) as i32)) * rnd();
            let c = (a * t + b * (1.0 - t) + a.cross(b) * off).normalize();
            for (p, q, r) in [(a, b, c), (b, c, a), (c, b, a)] {
                let exact = orient_origin(p, q, r) == 1;
                assert_eq!(positive(p, q, r), exact, "{p:?} {q:?} {r:?}");
                undecided += (orient_origin(p, q, r) == 0) as u32;
            }
        }
        assert!(undecided < 60000);
    }

    #[test]
    fn line_search_refuses_everything_when_nothing_is_valid() {
        let p = DVec3::X;
        match line_search(p, DVec3::Y, 4, |_| false) {
            Move::Refused => {}
            _ => panic!("must refuse"),
        }
        match line_search(p, p, 4, |_| true) {
            Move::Stay => {}
            _ => panic!("must stay"),
        }
    }
}
