//! The certificate checked before any method returns success: every face
//! positively oriented by the exact predicate against the origin (which
//! also excludes degenerate faces), every point on the unit sphere to
//! 1e-12, and covering degree 1. A closed surface mapped with every face
//! positive and degree 1 is mapped bijectively: an orientation-preserving
//! branched covering of degree one has no branch points.
//!
//! The degree is counted exactly ([`exact_degree`]): the number of faces
//! whose spherical triangle holds a point on no edge's great circle, by the
//! exact predicate. The sum of the faces' spherical areas (4 pi times the
//! degree in exact arithmetic) is reported beside it, but it does not
//! decide: a positive face can be nearly a hemisphere (three corners close
//! to one great circle, far apart), and there the floating-point area can
//! come out as -2 pi instead of 2 pi, which would make a valid map fail the
//! check, or an invalid one pass it.

use glam::DVec3;
use rayon::prelude::*;

use crate::error::{Result, Status, err};
// Faces (or vertices) per chunk of the parallel loops: the chunks' results
// are combined in order, so the certificate does not depend on the number
// of threads.
use crate::optimize::cg::CHUNK;
use crate::predicates::orient_origin;
use crate::visibility::spherical_area;

/// Largest accepted | |p| - 1 |.
pub const UNIT_TOLERANCE: f64 = 1e-12;

#[derive(Clone, Debug, Default, PartialEq)]
pub struct Certificate {
    /// Faces with a negative exact orientation against the origin.
    pub flipped: Vec<u32>,
    /// Faces with a zero exact orientation (corners coplanar with the origin).
    pub degenerate: Vec<u32>,
    /// Points farther than [`UNIT_TOLERANCE`] from the unit sphere (or not finite).
    pub off_sphere: Vec<u32>,
    pub degree: i64,
    pub area_sum: f64,
}

impl Certificate {
    pub fn is_valid(&self) -> bool {
        self.flipped.is_empty()
            && self.degenerate.is_empty()
            && self.off_sphere.is_empty()
            && self.degree == 1
    }
}

/// Checks `sphere` (one point per vertex) against outward-wound `tris`.
/// Vertices used by no face are not checked for being on the sphere unless
/// listed in tris. Its loops run on the current thread pool (all cores when
/// called outside one).
pub fn check(sphere: &[DVec3], tris: &[[u32; 3]]) -> Certificate {
    let mut c = Certificate::default();
    // Per chunk: its flipped and degenerate faces and its spherical area.
    let parts: Vec<(Vec<u32>, Vec<u32>, f64)> = tris
        .par_chunks(CHUNK)
        .enumerate()
        .map(|(i, chunk)| {
            let (mut flipped, mut degenerate, mut area) = (Vec::new(), Vec::new(), 0.0);
            for (j, t) in chunk.iter().enumerate() {
                let f = (i * CHUNK + j) as u32;
                let [a, b, d] = t.map(|v| sphere[v as usize]);
                match orient_origin(a, b, d) {
                    1 => {}
                    0 => degenerate.push(f),
                    _ => flipped.push(f),
                }
                area += spherical_area(a, b, d);
            }
            (flipped, degenerate, area)
        })
        .collect();
    let mut total = 0.0;
    for (flipped, degenerate, area) in parts {
        c.flipped.extend(flipped);
        c.degenerate.extend(degenerate);
        total += area;
    }
    let mut used = vec![false; sphere.len()];
    for t in tris {
        for &v in t {
            used[v as usize] = true;
        }
    }
    c.off_sphere = sphere
        .par_chunks(CHUNK)
        .zip(used.par_chunks(CHUNK))
        .enumerate()
        .flat_map_iter(|(i, (points, used))| {
            points
                .iter()
                .zip(used)
                .enumerate()
                .filter(|&(_, (p, &u))| u && !((p.length() - 1.0).abs() <= UNIT_TOLERANCE))
                .map(move |(j, _)| (i * CHUNK + j) as u32)
        })
        .collect();
    c.area_sum = total;
    c.degree = if c.flipped.is_empty() && c.degenerate.is_empty() {
        // No generic point among the candidates: 0, which fails the check.
        exact_degree(sphere, tris).unwrap_or(0)
    } else {
        (total / (4.0 * std::f64::consts::PI)).round() as i64
    };
    c
}

/// Candidate points tried by [`exact_degree`].
const DEGREE_CANDIDATES: usize = 64;

/// The covering degree of a map whose faces are all positive (exact
/// orientation against the origin), counted exactly: the number of faces
/// whose spherical triangle holds a point `p`. A positive face `(a, b, c)`
/// (less than a hemisphere) is the intersection of the three hemispheres
/// `det(a, b, x) > 0`, `det(b, c, x) > 0`, `det(c, a, x) > 0`, so each
/// containment is three exact signs. `p` is a positive combination of a
/// face's corners (any nonzero vector names a point; its length does not
/// change a sign); when it lies on the great circle of some edge (a zero
/// sign), the next candidate is tried. `None` when none of
/// `DEGREE_CANDIDATES` is generic, or the mesh has no face.
pub fn exact_degree(sphere: &[DVec3], tris: &[[u32; 3]]) -> Option<i64> {
    let n = tris.len();
    if n == 0 {
        return None;
    }
    'candidates: for i in 0..DEGREE_CANDIDATES {
        // Spread over the mesh, with weights that differ from candidate to
        // candidate (a symmetric point, such as a regular tetrahedron's face
        // centre, lies on the great circles of the edges opposite it).
        let [a, b, c] = tris[(i * n / DEGREE_CANDIDATES) % n].map(|v| sphere[v as usize]);
        let x = i as f64;
        let p = a + (1.0 + 0.618 * (x + 1.0)) * b + (1.0 + 0.414 * (x + 1.0) * (x + 1.0)) * c;
        if !p.is_finite() || p == DVec3::ZERO {
            continue;
        }
        // Per face: Some(whether it holds p), None when p is on one of its
        // edges' great circles.
        let count = tris
            .par_iter()
            .map(|t| {
                let [a, b, c] = t.map(|v| sphere[v as usize]);
                for (u, w) in [(a, b), (b, c), (c, a)] {
                    match orient_origin(u, w, p) {
                        1 => {}
                        0 => return None,
                        _ => return Some(0),
                    }
                }
                Some(1)
            })
            .try_reduce(|| 0i64, |x, y| Some(x + y));
        match count {
            Some(count) => return Some(count),
            None => continue 'candidates,
        }
    }
    None
}

/// [`check`], as a result: `CertificationFailed` naming the first fault.
pub fn certify(sphere: &[DVec3], tris: &[[u32; 3]]) -> Result<Certificate> {
    let c = check(sphere, tris);
    if let Some(&f) = c.flipped.first() {
        return err(
            Status::CertificationFailed,
            format!(
                "face {f} is flipped on the sphere ({} flipped faces)",
                c.flipped.len()
            ),
        );
    }
    if let Some(&f) = c.degenerate.first() {
        return err(
            Status::CertificationFailed,
            format!(
                "face {f} is degenerate on the sphere ({} degenerate faces)",
                c.degenerate.len()
            ),
        );
    }
    if let Some(&v) = c.off_sphere.first() {
        return err(
            Status::CertificationFailed,
            format!(
                "vertex {v} is off the unit sphere by {:e} ({} such vertices)",
                (sphere[v as usize].length() - 1.0).abs(),
                c.off_sphere.len()
            ),
        );
    }
    if c.degree != 1 {
        return err(
            Status::CertificationFailed,
            format!(
                "the faces cover the sphere {} times (area sum {} = {} x 4 pi)",
                c.degree,
                c.area_sum,
                c.area_sum / (4.0 * std::f64::consts::PI)
            ),
        );
    }
    Ok(c)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shapes::icosphere;
    use crate::visibility::{covering_degree, spherical_area};

    #[test]
    fn a_valid_icosphere_has_degree_one() {
        let (p, t) = icosphere(3);
        let p: Vec<DVec3> = p.iter().map(|x| x.normalize()).collect();
        let c = check(&p, &t);
        assert!(c.is_valid(), "{c:?}");
        assert_eq!(exact_degree(&p, &t), Some(1));
    }

    /// Every face of a double covering is positive; only the degree sees it.
    #[test]
    fn a_double_covering_is_refused() {
        // The octahedron's band of four faces around each pole, wound twice:
        // the poles and 8 equator points at 90 degree steps, going round
        // twice (the second round 1e-3 radians further on), each face
        // spanning 90 degrees, so the 16 faces cover the sphere twice.
        let mut p = vec![DVec3::Z, -DVec3::Z];
        for i in 0..8 {
            let a = i as f64 * std::f64::consts::FRAC_PI_2;
            let a = a + if i >= 4 { 1e-3 } else { 0.0 };
            p.push(DVec3::new(a.cos(), a.sin(), 0.0));
        }
        let mut t = Vec::new();
        for i in 0..8u32 {
            let (u, w) = (2 + i, 2 + (i + 1) % 8);
            t.push([0, u, w]);
            t.push([1, w, u]);
        }
        let c = check(&p, &t);
        assert!(c.flipped.is_empty() && c.degenerate.is_empty(), "{c:?}");
        assert_eq!(c.degree, 2);
        assert!(certify(&p, &t).unwrap_err().message.contains("2 times"));
    }

    /// A tetrahedron with one face nearly a hemisphere: its corners 120
    /// degrees apart, a hair above the equator (then turned). The face is
    /// positive (exact), but its floating-point determinant is negative
    /// for some tilts; the exact count says degree 1, and so do the signed
    /// areas, whose sign is the exact one (before, such a face's area came
    /// out near -2 pi and the area sum said degree 0).
    #[test]
    fn a_face_of_nearly_a_hemisphere_is_counted_exactly() {
        let mut seen_wrong_sign = false;
        for k in 0..2000 {
            let z = 1e-17 * (1.0 + (k % 50) as f64 * 0.37) * if k % 3 == 0 { 10.0 } else { 1.0 };
            let phase = 0.1 + 0.013 * k as f64;
            let mut p: Vec<DVec3> = (0..3)
                .map(|i| {
                    let a = phase + i as f64 * std::f64::consts::TAU / 3.0;
                    DVec3::new(a.cos(), a.sin(), z)
                })
                .collect();
            p.push(-DVec3::Z);
            // Turned off the axes, so that the determinant cancels O(1) terms.
            let axis = DVec3::new(1.0, 2.0, 3.0 + k as f64 * 0.01).normalize();
            let turn = glam::DQuat::from_axis_angle(axis, 0.7 + 0.001 * k as f64);
            let p: Vec<DVec3> = p.iter().map(|&x| (turn * x).normalize()).collect();
            let t = vec![[0, 1, 2], [0, 3, 1], [1, 3, 2], [2, 3, 0]];
            if t.iter()
                .any(|t| orient_origin(p[t[0] as usize], p[t[1] as usize], p[t[2] as usize]) != 1)
            {
                continue;
            }
            let c = check(&p, &t);
            assert!(c.is_valid(), "tilt {k}: {c:?}");
            if !(p[0].dot(p[1].cross(p[2])) > 0.0) {
                seen_wrong_sign = true;
            }
            let area = spherical_area(p[0], p[1], p[2]);
            assert!(
                (area - std::f64::consts::TAU).abs() < 1e-9,
                "tilt {k}: {area}"
            );
            assert_eq!(covering_degree(&p, &t).0, 1, "tilt {k}");
        }
        assert!(
            seen_wrong_sign,
            "no tilt made the floating-point determinant wrong: the test tests nothing"
        );
    }
}
