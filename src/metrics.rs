//! Distortion metrics of any map from a triangle mesh to the sphere.
//!
//! [`measure`] (and its checked form [`try_measure`]) takes the original
//! positions, the image of every vertex on the sphere and the triangles in
//! the INPUT's orientation, and fills a [`Distortion`]. The formulas are
//! documented on each field of [`Distortion`]; they flow into the C header.
//!
//! Conventions shared by every field:
//! - The sphere mesh is the triangle mesh with the same triangles on the
//!   image points: its angles and areas are those of its planar (chord)
//!   triangles, not of the spherical (geodesic) triangles. This is the
//!   reading of eqs. (5) and (6) in which both meshes are triangle meshes
//!   and every angle of a face sums with its two siblings to pi; it is also
//!   what the textured or remeshed sphere mesh looks like to a renderer.
//!   Only the covering degree uses spherical areas.
//! - Scale: both point sets are first rescaled by a power of two (exactly)
//!   so that their largest used coordinate lies in [0.5, 1); every field is
//!   invariant under a uniform scale of either mesh, so this changes no
//!   value and lets meshes of any units (1e-300 or 1e300) be measured
//!   without overflow or underflow.
//! - Orientation: the triangles may be wound outward or inward. The
//!   orientation `s` is the exact sign of the original's signed volume
//!   `sum over faces of (a - c) . ((b - c) x (d - c))`, with `c` the centroid
//!   of the vertices the faces use (`predicates::volume_sign`; +1 when that
//!   sum is positive, -1 when it is negative, +1 when it is exactly zero). A face of the map is
//!   valid when the exact predicate `orient_origin` of its image points has
//!   the sign `s`: for an inward-wound input, a valid map has every face
//!   NEGATIVE against the origin.
//! - Measurable faces: a face whose original triangle and whose sphere
//!   triangle both have a nonzero area and three nonzero angles (in floating
//!   point). Angle terms, the angle error, the log area ratio, the area
//!   ratio, the conformal distortion and the stretch are taken over the
//!   measurable faces only, because they are undefined (a division by a zero
//!   angle, a zero area or a zero singular value) on the others. The other
//!   faces still enter `area` (eq. 6, always finite) and are the ones that
//!   `degenerate` counts (a zero-area sphere triangle has its corners
//!   collinear, hence coplanar with the origin, up to rounding).
//! - NaN appears in exactly two documented cases, never silently: a mean or
//!   standard deviation over zero measurable faces (`angle_mean`,
//!   `log_area_*`, `area_ratio_std`, `angle_error_mean_deg`, `conformal_*`,
//!   `stretch_efficiency`), and `area`, `log_area_*`, `area_ratio_std` and
//!   `stretch_efficiency` when a total area (original or sphere) is zero.

use glam::DVec3;
use rayon::prelude::*;

use crate::error::{Result, Status, err};
// Faces per chunk of the measurement, and the chunked sum: each chunk is
// summed on its own and the chunks are combined in order, so the figures
// do not depend on the number of threads.
use crate::certify::exact_degree;
use crate::optimize::cg::{CHUNK, sum};
use crate::predicates::orient_origin;
use crate::visibility::spherical_area;

/// Distortion of a map from a mesh to the sphere. Angles and areas of the
/// sphere mesh are those of its (planar) triangles unless a field says otherwise.
/// T is the number of faces; "measurable" faces are those whose original and
/// sphere triangles both have nonzero area (see the module documentation);
/// M is their number.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Distortion {
    /// Eq. (5), summed over all 3T angles: sum ((a_M - a_S) / a_S)^2.
    /// a_M is a corner angle of the original triangle, a_S the same corner
    /// of the planar sphere triangle, both in radians in [0, pi]. Taken over
    /// the 3M angles of measurable faces (so a_S is never 0). 0 for the identity.
    pub angle_sum: f64,
    /// Eq. (5) divided by 3T: the mean per angle. Precisely `angle_sum / (3 M)`;
    /// NaN when M = 0.
    pub angle_mean: f64,
    /// Eq. (6): sum over faces (A_M / A_M,total - A_S / A_S,total)^2.
    /// Over all T faces (a zero-area face contributes its normalized area
    /// squared). NaN when A_M,total or A_S,total is zero.
    pub area: f64,
    /// Faces negatively oriented against the origin (exact predicate), in the input's orientation.
    /// That is, faces whose `orient_origin` sign is the opposite of the
    /// input's orientation `s` (see the module documentation): for an
    /// outward input, faces with `orient_origin(a, b, c) == -1`.
    pub flipped: u64,
    /// Faces whose corners are coplanar with the origin (exact predicate).
    /// `orient_origin(a, b, c) == 0`: this includes every face with
    /// coincident or collinear image points.
    pub degenerate: u64,
    /// Sum of signed spherical areas / 4 pi, rounded.
    /// Signed spherical areas of the geodesic triangles through the image
    /// points (normalized first; faces with a zero image point count 0),
    /// multiplied by the input's orientation `s`: 1 for a one-to-one map of
    /// either orientation, -1 for a mirrored one.
    pub covering_degree: i64,
    /// Mean and standard deviation over faces of log(normalized area ratio)
    /// (A_S / A_S,total) / (A_M / A_M,total).
    /// Natural logarithm, over the M measurable faces, unweighted;
    /// population standard deviation (divides by M). Both 0 for a map that
    /// scales every face by the same factor. NaN when M = 0 or a total area is zero.
    pub log_area_mean: f64,
    pub log_area_std: f64,
    /// Mean |a_M - a_S| over all 3T angles, in degrees.
    /// Over the 3M angles of measurable faces; NaN when M = 0.
    pub angle_error_mean_deg: f64,
    /// Area-weighted mean and maximum of the conformal distortion sigma_max / sigma_min
    /// of each face's linear map (1 for a similarity).
    /// The map of a face is the linear map J taking the original triangle's
    /// edge vectors (b - a, c - a) to the sphere triangle's, each expressed
    /// in an orthonormal 2D frame of its own plane (x along b - a, y in the
    /// plane, so both frames are right-handed w.r.t. their own triangle):
    /// J = Q P^-1. With F = |J|_F^2 and D = det J,
    /// sigma_max,min = (sqrt(F + 2D) +- sqrt(F - 2D)) / 2. The mean is
    /// weighted by the ORIGINAL face area, over measurable faces; NaN when M = 0.
    pub conformal_mean: f64,
    pub conformal_max: f64,
    /// L2 stretch efficiency 1 / L2^2 (Sander et al. 2001, as Praun and Hoppe 2003
    /// print it), in (0, 1]: 1 exactly for a map that is an isometry up to one global scale.
    /// Each measurable face's linear map J goes the other way, from the sphere triangle (the
    /// parameter domain) to the original one; its L2 stretch squared is
    /// (sigma_1^2 + sigma_2^2) / 2 = |J|_F^2 / 2, with
    /// |J|_F^2 = sum_i cot(theta_i^S) |e_i^M|^2 / (2 A_S) (theta_i^S the corner angles of
    /// the sphere triangle, e_i^M the original edge opposite corner i). Then
    /// L2^2 = (sum A_M L2(f)^2 / sum A_M) * (sum A_S / sum A_M), every sum over the M
    /// measurable faces: the second factor makes it independent of the scales of both
    /// meshes, and L2^2 >= 1 (Cauchy-Schwarz), so rounding alone can push 1 / L2^2 above 1,
    /// by a few ulps; it is clamped to 1. NaN when M = 0 or a total area is zero.
    pub stretch_efficiency: f64,
    /// Population standard deviation of the normalized area ratio
    /// r = (A_S / A_S,total) / (A_M / A_M,total) over the M measurable faces, unweighted
    /// (like `log_area_std`, without the logarithm; the totals are over all T faces).
    /// 0 for a map that scales every face by the same factor. NaN when M = 0 or a total
    /// area is zero.
    pub area_ratio_std: f64,
}

/// Measures the map `original[v] -> sphere[v]` on `tris` (the input's
/// triangles, in the input's orientation). Indices must be in range and the
/// coordinates of used vertices finite: [`try_measure`] checks both and is
/// what callers with unchecked data (the C ABI) use; this form panics with
/// that error's message instead. The pipeline calls it on validated meshes.
pub fn measure(original: &[DVec3], sphere: &[DVec3], tris: &[[u32; 3]]) -> Distortion {
    match try_measure(original, sphere, tris) {
        Ok(d) => d,
        Err(e) => panic!("metrics::measure: {e}"),
    }
}

/// [`measure`], with its preconditions checked: `IndexOutOfRange` naming the
/// face and vertex, `NonFiniteCoordinate` naming the vertex and the array.
pub fn try_measure(original: &[DVec3], sphere: &[DVec3], tris: &[[u32; 3]]) -> Result<Distortion> {
    let n = original.len().min(sphere.len());
    crate::error::probe_memory(
        crate::error::MemoryEstimate::MEASURE,
        original.len().max(sphere.len()),
        tris.len(),
        "measuring",
    )?;
    for (f, t) in tris.iter().enumerate() {
        for &v in t {
            if v as usize >= n {
                return err(
                    Status::IndexOutOfRange,
                    format!(
                        "face {f} uses vertex {v} but there are {} original and {} sphere positions",
                        original.len(),
                        sphere.len()
                    ),
                );
            }
        }
    }
    let mut used = vec![false; n];
    for t in tris {
        for &v in t {
            used[v as usize] = true;
        }
    }
    for (v, &u) in used.iter().enumerate() {
        if !u {
            continue;
        }
        for (what, p) in [("original", original[v]), ("sphere", sphere[v])] {
            if !p.is_finite() {
                return err(
                    Status::NonFiniteCoordinate,
                    format!("{what} position of vertex {v} is not finite ({p})"),
                );
            }
        }
    }
    Ok(measure_unchecked(original, sphere, tris))
}

/// +1 when the faces wind outward around the volume they enclose (see the
/// module doc): the exact sign, at any scale.
pub fn orientation(original: &[DVec3], tris: &[[u32; 3]]) -> i32 {
    if crate::predicates::volume_sign(original, tris) < 0 {
        -1
    } else {
        1
    }
}

/// The corner angles (at a, b, c) of a triangle, each atan2(|u x v|, u . v) in [0, pi].
pub(crate) fn angles(a: DVec3, b: DVec3, c: DVec3) -> [f64; 3] {
    let corner = |p: DVec3, q: DVec3, r: DVec3| {
        let (u, v) = (q - p, r - p);
        u.cross(v).length().atan2(u.dot(v))
    };
    [corner(a, b, c), corner(b, c, a), corner(c, a, b)]
}

fn area(a: DVec3, b: DVec3, c: DVec3) -> f64 {
    0.5 * (b - a).cross(c - a).length()
}

/// The edge vectors (b - a, c - a) in an orthonormal frame of the triangle's
/// plane: columns of the upper-triangular [[l, ex], [0, ey]] as (l, ex, ey),
/// with ey > 0. None when the triangle has zero area.
fn frame(a: DVec3, b: DVec3, c: DVec3) -> Option<(f64, f64, f64)> {
    let (e1, e2) = (b - a, c - a);
    let l = e1.length();
    let n = e1.cross(e2).length();
    if !(l > 0.0 && n > 0.0) {
        return None;
    }
    let x = e1 / l;
    let ex = e2.dot(x);
    let ey = n / l;
    Some((l, ex, ey))
}

/// sigma_max / sigma_min of the linear map taking triangle (a, b, c) to (p, q, r).
pub fn conformal_distortion(
    a: DVec3,
    b: DVec3,
    c: DVec3,
    p: DVec3,
    q: DVec3,
    r: DVec3,
) -> Option<f64> {
    let (pl, pex, pey) = frame(a, b, c)?;
    let (ql, qex, qey) = frame(p, q, r)?;
    // P = [[pl, pex], [0, pey]], P^-1 = [[1/pl, -pex/(pl pey)], [0, 1/pey]];
    // Q = [[ql, qex], [0, qey]]; J = Q P^-1.
    let j00 = ql / pl;
    let j01 = (qex - ql * pex / pl) / pey;
    let j10 = 0.0;
    let j11 = qey / pey;
    let f = j00 * j00 + j01 * j01 + j10 * j10 + j11 * j11;
    let d = (j00 * j11 - j01 * j10).abs();
    let s = (f + 2.0 * d).sqrt();
    let t = (f - 2.0 * d).max(0.0).sqrt();
    let (hi, lo) = ((s + t) / 2.0, (s - t) / 2.0);
    if lo > 0.0 { Some(hi / lo) } else { None }
}

/// Sander's L2 stretch squared, (sigma_1^2 + sigma_2^2) / 2 = |J|_F^2 / 2, of the linear
/// map J from the triangle (p, q, r) (the parameter domain) to the triangle (a, b, c):
/// |J|_F^2 = sum_i cot(theta_i) |e_i|^2 / (2 A), theta_i the angle of (p, q, r) at corner i,
/// e_i the edge of (a, b, c) opposite corner i, A the area of (p, q, r). With
/// cot(theta_i) = (u_i . v_i) / (2 A) for the edges u_i, v_i leaving corner i:
/// |J|_F^2 = sum_i (u_i . v_i) |e_i|^2 / (2 A)^2. Infinite or NaN when (p, q, r) has zero area.
pub fn stretch_squared(a: DVec3, b: DVec3, c: DVec3, p: DVec3, q: DVec3, r: DVec3) -> f64 {
    let twice_area = (q - p).cross(r - p).length();
    let dots = [(q - p).dot(r - p), (r - q).dot(p - q), (p - r).dot(q - r)];
    let opposite = [
        (c - b).length_squared(),
        (a - c).length_squared(),
        (b - a).length_squared(),
    ];
    let frobenius = (dots[0] * opposite[0] + dots[1] * opposite[1] + dots[2] * opposite[2])
        / (twice_area * twice_area);
    frobenius / 2.0
}

/// `points` times the power of two that puts their largest coordinate used
/// by `tris` in [0.5, 1) (unchanged when that is zero).
fn unit_scaled(points: &[DVec3], tris: &[[u32; 3]]) -> Vec<DVec3> {
    let max = tris
        .iter()
        .flatten()
        .map(|&v| points[v as usize].abs().max_element())
        .fold(0.0, f64::max);
    if max == 0.0 {
        return points.to_vec();
    }
    let k = crate::predicates::unit_exponent(max);
    points
        .iter()
        .map(|p| p.map(|x| crate::predicates::scale_pow2(x, k)))
        .collect()
}

/// A running mean and sum of squared deviations (Welford), combinable
/// (Chan et al.'s pairwise update).
#[derive(Clone, Copy, Default)]
struct Moments {
    n: f64,
    mean: f64,
    m2: f64,
}

impl Moments {
    fn push(&mut self, x: f64) {
        self.n += 1.0;
        let delta = x - self.mean;
        self.mean += delta / self.n;
        self.m2 += delta * (x - self.mean);
    }

    fn merge(self, o: Moments) -> Moments {
        if o.n == 0.0 {
            return self;
        }
        if self.n == 0.0 {
            return o;
        }
        let n = self.n + o.n;
        let delta = o.mean - self.mean;
        Moments {
            n,
            mean: self.mean + delta * (o.n / n),
            m2: self.m2 + o.m2 + delta * delta * (self.n * o.n / n),
        }
    }

    /// The population standard deviation.
    fn std(&self) -> f64 {
        (self.m2 / self.n).max(0.0).sqrt()
    }
}

/// The sums of [`measure_unchecked`] over a run of faces.
#[derive(Clone, Copy, Default)]
struct Sums {
    flipped: u64,
    degenerate: u64,
    spherical_total: f64,
    area: f64,
    measurable: u64,
    angle_sum: f64,
    angle_err: f64,
    weight_sum: f64,
    conformal_weighted: f64,
    conformal_max: f64,
    /// Over log area ratios and over area ratios.
    log_ratio: Moments,
    ratio: Moments,
    /// Sum of A_M * L2(f)^2, and both areas, over measurable faces.
    stretch_weighted: f64,
    stretch_m: f64,
    stretch_s: f64,
}

impl Sums {
    fn merge(self, o: Sums) -> Sums {
        Sums {
            flipped: self.flipped + o.flipped,
            degenerate: self.degenerate + o.degenerate,
            spherical_total: self.spherical_total + o.spherical_total,
            area: self.area + o.area,
            measurable: self.measurable + o.measurable,
            angle_sum: self.angle_sum + o.angle_sum,
            angle_err: self.angle_err + o.angle_err,
            weight_sum: self.weight_sum + o.weight_sum,
            conformal_weighted: self.conformal_weighted + o.conformal_weighted,
            conformal_max: self.conformal_max.max(o.conformal_max),
            log_ratio: self.log_ratio.merge(o.log_ratio),
            ratio: self.ratio.merge(o.ratio),
            stretch_weighted: self.stretch_weighted + o.stretch_weighted,
            stretch_m: self.stretch_m + o.stretch_m,
            stretch_s: self.stretch_s + o.stretch_s,
        }
    }
}

/// The standard deviation of log(normalized area ratio) alone, over the
/// faces with a positive area on both meshes: the `log_area_std` of
/// [`measure`] without its other figures (the same value wherever every
/// face's angles are measurable, as on a certified map of an input without
/// degenerate faces). Summed in chunks of [`CHUNK`] faces combined in
/// order: the same value for any number of threads. NaN when a total area
/// is not positive and finite or no face counts.
pub fn log_area_std(original: &[DVec3], sphere: &[DVec3], tris: &[[u32; 3]]) -> f64 {
    let (area_m, area_s) = (face_areas(original, tris), face_areas(sphere, tris));
    let Some(totals) = area_totals(&area_m, &area_s) else {
        return f64::NAN;
    };
    let moments = area_m
        .par_chunks(CHUNK)
        .zip(area_s.par_chunks(CHUNK))
        .map(|(m, s)| {
            let mut acc = Moments::default();
            for (&am, &as_) in m.iter().zip(s) {
                if am > 0.0 && as_ > 0.0 {
                    acc.push(area_ratio(am, as_, totals).ln());
                }
            }
            acc
        })
        .collect::<Vec<Moments>>()
        .into_iter()
        .fold(Moments::default(), Moments::merge);
    if moments.n > 0.0 {
        moments.std()
    } else {
        f64::NAN
    }
}

/// The total areas of the faces on the input and on the sphere mesh, when
/// both are positive and finite (otherwise the area figures are not summed).
fn area_totals(area_m: &[f64], area_s: &[f64]) -> Option<(f64, f64)> {
    let (total_m, total_s) = (sum(area_m), sum(area_s));
    (total_m > 0.0 && total_s > 0.0 && total_m.is_finite() && total_s.is_finite())
        .then_some((total_m, total_s))
}

/// A face's normalized area ratio: its share of the sphere mesh's area over
/// its share of the input's.
#[inline]
fn area_ratio(area_m: f64, area_s: f64, (total_m, total_s): (f64, f64)) -> f64 {
    (area_s / total_s) / (area_m / total_m)
}

/// Each face's area with the corners `points`.
fn face_areas(points: &[DVec3], tris: &[[u32; 3]]) -> Vec<f64> {
    tris.par_iter()
        .map(|t| {
            let [a, b, c] = t.map(|v| points[v as usize]);
            area(a, b, c)
        })
        .collect()
}

/// The sums over the faces `tris` (one chunk): `area_m` and `area_s` are
/// their areas on the input and on the sphere mesh, `s` the input's
/// orientation and `totals` the total areas (None when one is not positive
/// and finite; then the area figures are not summed).
fn chunk_sums(
    original: &[DVec3],
    sphere: &[DVec3],
    tris: &[[u32; 3]],
    (area_m, area_s): (&[f64], &[f64]),
    s: i32,
    totals: Option<(f64, f64)>,
) -> Sums {
    let mut sums = Sums::default();
    for ((t, &area_m), &area_s) in tris.iter().zip(area_m).zip(area_s) {
        let [a, b, c] = t.map(|v| original[v as usize]);
        let [p, q, r] = t.map(|v| sphere[v as usize]);

        match orient_origin(p, q, r) * s {
            0 => sums.degenerate += 1,
            x if x < 0 => sums.flipped += 1,
            _ => {}
        }
        if p != DVec3::ZERO && q != DVec3::ZERO && r != DVec3::ZERO {
            sums.spherical_total += spherical_area(p.normalize(), q.normalize(), r.normalize());
        }
        if let Some((total_m, total_s)) = totals {
            let e = area_m / total_m - area_s / total_s;
            sums.area += e * e;
        }

        let am = angles(a, b, c);
        let as_ = angles(p, q, r);
        if !(area_m > 0.0 && area_s > 0.0) || am.iter().chain(as_.iter()).any(|&x| !(x > 0.0)) {
            continue;
        }
        let Some(k) = conformal_distortion(a, b, c, p, q, r) else {
            continue;
        };
        sums.measurable += 1;
        for i in 0..3 {
            let rel = (am[i] - as_[i]) / as_[i];
            sums.angle_sum += rel * rel;
            sums.angle_err += (am[i] - as_[i]).abs();
        }
        sums.weight_sum += area_m;
        sums.conformal_weighted += area_m * k;
        sums.conformal_max = sums.conformal_max.max(k);
        sums.stretch_weighted += area_m * stretch_squared(a, b, c, p, q, r);
        sums.stretch_m += area_m;
        sums.stretch_s += area_s;
        if let Some(totals) = totals {
            let ratio = area_ratio(area_m, area_s, totals);
            sums.log_ratio.push(ratio.ln());
            sums.ratio.push(ratio);
        }
    }
    sums
}

/// The measurement proper. Its loops run on the current thread pool (all
/// cores when called outside one), in chunks of [`CHUNK`] faces combined in
/// order: the same figures for any number of threads.
fn measure_unchecked(original: &[DVec3], sphere: &[DVec3], tris: &[[u32; 3]]) -> Distortion {
    let original = &unit_scaled(original, tris)[..];
    let sphere = &unit_scaled(sphere, tris)[..];
    let s = orientation(original, tris);
    let mut d = Distortion::default();

    let (area_m, area_s) = (face_areas(original, tris), face_areas(sphere, tris));
    let totals = area_totals(&area_m, &area_s);
    let sums = tris
        .par_chunks(CHUNK)
        .zip(area_m.par_chunks(CHUNK).zip(area_s.par_chunks(CHUNK)))
        .map(|(t, a)| chunk_sums(original, sphere, t, a, s, totals))
        .collect::<Vec<Sums>>()
        .into_iter()
        .fold(Sums::default(), Sums::merge);

    d.flipped = sums.flipped;
    d.degenerate = sums.degenerate;
    d.angle_sum = sums.angle_sum;
    let rounded = (s as f64 * sums.spherical_total / (4.0 * std::f64::consts::PI)).round() as i64;
    d.covering_degree = if sums.flipped == 0 && sums.degenerate == 0 {
        // Every face positive (in the input's winding): counted exactly,
        // as the certificate counts it; the sum of the spherical areas
        // stays the fallback (it is ill-conditioned for a face with two
        // nearly antipodal corners, whose area can be anything from 0 to
        // 2 pi for a tiny change of its corners).
        let exact = if s > 0 {
            exact_degree(sphere, tris)
        } else {
            let reversed: Vec<[u32; 3]> = tris.iter().map(|t| [t[0], t[2], t[1]]).collect();
            exact_degree(sphere, &reversed)
        };
        exact.unwrap_or(rounded)
    } else {
        rounded
    };
    let measurable = sums.measurable;
    let m = measurable as f64;
    let nan_if_empty = |x: f64| if measurable > 0 { x } else { f64::NAN };
    d.angle_mean = nan_if_empty(d.angle_sum / (3.0 * m));
    d.angle_error_mean_deg = nan_if_empty((sums.angle_err / (3.0 * m)).to_degrees());
    d.conformal_mean = nan_if_empty(sums.conformal_weighted / sums.weight_sum);
    d.conformal_max = nan_if_empty(sums.conformal_max);
    if totals.is_some() {
        d.area = sums.area;
        d.log_area_mean = nan_if_empty(sums.log_ratio.mean);
        d.log_area_std = nan_if_empty(sums.log_ratio.std());
        d.area_ratio_std = nan_if_empty(sums.ratio.std());
        let l2_squared =
            (sums.stretch_weighted / sums.stretch_m) * (sums.stretch_s / sums.stretch_m);
        d.stretch_efficiency = nan_if_empty((1.0 / l2_squared).min(1.0));
    } else {
        d.area = f64::NAN;
        d.log_area_mean = f64::NAN;
        d.log_area_std = f64::NAN;
        d.area_ratio_std = f64::NAN;
        d.stretch_efficiency = f64::NAN;
    }
    d
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shapes;
    use std::f64::consts::PI;

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol * (1.0 + b.abs())
    }

    /// A tetrahedron on the sphere whose fourth face is nearly half of it:
    /// three corners a hair below one great circle, so that the origin is
    /// barely inside. Turned by many rotations (rounded), the face's
    /// determinant in floating point often has the wrong sign; wherever
    /// every face is positive exactly, its spherical area must be about
    /// 2 pi (not -2 pi), the areas must sum to 4 pi and the covering
    /// degree must be 1, as the certificate says.
    #[test]
    fn a_face_of_nearly_half_the_sphere_counts_as_such() {
        let delta = 1e-17;
        let ring = |k: f64| {
            let t = k * 2.0 * PI / 3.0;
            DVec3::new(t.cos(), t.sin(), -delta).normalize()
        };
        let base = [DVec3::Z, ring(0.0), ring(1.0), ring(2.0)];
        let tris = [[0, 1, 2], [0, 2, 3], [0, 3, 1], [1, 3, 2]];
        let mut rng = crate::random::Rng::new(99);
        let mut rnd = || rng.range(-1.0, 1.0);
        let (mut tested, mut misleading) = (0, 0);
        for _ in 0..400 {
            let q = glam::DQuat::from_xyzw(rnd(), rnd(), rnd(), rnd()).normalize();
            let p: Vec<DVec3> = base.iter().map(|&v| q * v).collect();
            let corners = |t: [u32; 3]| t.map(|v| p[v as usize]);
            if tris
                .iter()
                .any(|&t| orient_origin(corners(t)[0], corners(t)[1], corners(t)[2]) != 1)
            {
                continue;
            }
            tested += 1;
            let [a, b, c] = corners(tris[3]);
            if !(a.dot(b.cross(c)) > 0.0) {
                misleading += 1;
            }
            let big = spherical_area(a, b, c);
            assert!((big - 2.0 * PI).abs() < 1e-9, "area {big}");
            let total: f64 = tris
                .iter()
                .map(|&t| {
                    let [a, b, c] = corners(t);
                    spherical_area(a, b, c)
                })
                .sum();
            assert!((total - 4.0 * PI).abs() < 1e-9, "total {total}");
            let d = measure(&p, &p, &tris);
            assert_eq!((d.flipped, d.degenerate, d.covering_degree), (0, 0, 1));
            assert!(crate::certify::check(&p, &tris).is_valid());
        }
        // The cases the exact sign is for did occur.
        assert!(
            tested > 20 && misleading > 0,
            "{tested} tested, {misleading} misleading"
        );
    }

    #[test]
    fn identity_of_a_sphere_mesh_is_distortion_free() {
        let (p, t) = shapes::icosphere(2);
        for scale in [1.0, 3.7] {
            let original: Vec<DVec3> = p.iter().map(|&x| x * scale).collect();
            let d = measure(&original, &p, &t);
            assert!(d.angle_sum < 1e-24, "{d:?}");
            assert!(d.angle_mean < 1e-24);
            assert!(d.area < 1e-28);
            assert_eq!((d.flipped, d.degenerate, d.covering_degree), (0, 0, 1));
            assert!(
                d.log_area_mean.abs() < 1e-12 && d.log_area_std < 1e-6,
                "{d:?}"
            );
            assert!(d.angle_error_mean_deg < 1e-10);
            assert!(close(d.conformal_mean, 1.0, 1e-12) && close(d.conformal_max, 1.0, 1e-12));
            assert!(
                d.stretch_efficiency <= 1.0 && close(d.stretch_efficiency, 1.0, 1e-12),
                "{d:?}"
            );
            assert!(d.area_ratio_std < 1e-12, "{d:?}");
        }
        // A similarity onto a sphere of another radius, rotated: still 1 and 0.
        let rot = glam::DQuat::from_axis_angle(DVec3::new(1.0, 2.0, 3.0).normalize(), 0.7);
        let sphere: Vec<DVec3> = p.iter().map(|&x| 0.25 * (rot * x)).collect();
        let d = measure(&p, &sphere, &t);
        assert!(
            close(d.stretch_efficiency, 1.0, 1e-12) && d.area_ratio_std < 1e-12,
            "{d:?}"
        );
    }

    /// The radial projection of a convex, non-spherical mesh (an icosphere pushed
    /// halfway towards the cube around it) is not an isometry up to scale: its
    /// efficiency is strictly below 1 and its area ratios vary, and both agree with
    /// a direct evaluation through each face's 2x2 Jacobian.
    #[test]
    fn radial_projection_of_a_convex_mesh_against_singular_values() {
        let (p, t) = shapes::icosphere(2);
        let original: Vec<DVec3> = p
            .iter()
            .map(|x| {
                let cube = *x / x.abs().max_element();
                0.5 * (cube + *x)
            })
            .collect();
        let sphere: Vec<DVec3> = original.iter().map(|x| x.normalize()).collect();
        let d = measure(&original, &sphere, &t);
        let (mut num, mut sum_m, mut sum_s) = (0.0, 0.0, 0.0);
        let mut ratios = Vec::new();
        let total_m: f64 = t
            .iter()
            .map(|f| {
                let [a, b, c] = f.map(|v| original[v as usize]);
                area(a, b, c)
            })
            .sum();
        let total_s: f64 = t
            .iter()
            .map(|f| {
                let [a, b, c] = f.map(|v| sphere[v as usize]);
                area(a, b, c)
            })
            .sum();
        for f in &t {
            let [a, b, c] = f.map(|v| original[v as usize]);
            let [x, y, z] = f.map(|v| sphere[v as usize]);
            // J from the sphere triangle to the original one, in frames of both planes:
            // J = P Q^-1 with P, Q the upper-triangular edge matrices of `frame`.
            let (pl, pex, pey) = frame(a, b, c).unwrap();
            let (ql, qex, qey) = frame(x, y, z).unwrap();
            let j00 = pl / ql;
            let j01 = (pex - pl * qex / ql) / qey;
            let j11 = pey / qey;
            let am = area(a, b, c);
            num += am * (j00 * j00 + j01 * j01 + j11 * j11) / 2.0;
            sum_m += am;
            sum_s += area(x, y, z);
            ratios.push((area(x, y, z) / total_s) / (am / total_m));
        }
        let efficiency = 1.0 / ((num / sum_m) * (sum_s / sum_m));
        assert!(
            close(d.stretch_efficiency, efficiency, 1e-12),
            "{} vs {efficiency}",
            d.stretch_efficiency
        );
        assert!(efficiency < 0.99 && efficiency > 0.5, "{efficiency}");
        let mean = ratios.iter().sum::<f64>() / ratios.len() as f64;
        let std =
            (ratios.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / ratios.len() as f64).sqrt();
        assert!(
            close(d.area_ratio_std, std, 1e-10) && std > 0.05,
            "{} vs {std}",
            d.area_ratio_std
        );
    }

    #[test]
    fn inward_input_is_measured_in_its_own_orientation() {
        let (p, t) = shapes::icosphere(1);
        let inward: Vec<[u32; 3]> = t.iter().map(|f| [f[0], f[2], f[1]]).collect();
        assert_eq!(orientation(&p, &inward), -1);
        let d = measure(&p, &p, &inward);
        assert_eq!((d.flipped, d.degenerate, d.covering_degree), (0, 0, 1));
        // The same inward triangles on a mirrored sphere: every face flipped, degree -1.
        let mirrored: Vec<DVec3> = p.iter().map(|q| DVec3::new(-q.x, q.y, q.z)).collect();
        let d = measure(&p, &mirrored, &inward);
        assert_eq!((d.flipped, d.covering_degree), (t.len() as u64, -1));
    }

    /// Octahedron stretched by `l` along x onto the regular octahedron: every
    /// face is the triangle (l,0,0), (0,1,0), (0,0,1) mapped onto an
    /// equilateral one, so every quantity has a closed form.
    #[test]
    fn stretched_octahedron_closed_forms() {
        let unit = vec![
            DVec3::X,
            -DVec3::X,
            DVec3::Y,
            -DVec3::Y,
            DVec3::Z,
            -DVec3::Z,
        ];
        // faces (±x, ±y, ±z), wound outward
        let mut tris = Vec::new();
        for (xi, sx) in [(0u32, 1.0), (1, -1.0)] {
            for (yi, sy) in [(2u32, 1.0), (3, -1.0)] {
                for (zi, sz) in [(4u32, 1.0), (5, -1.0)] {
                    // (x, y, z) is CCW from outside when sx*sy*sz > 0
                    let f: [u32; 3] = if sx * sy * sz > 0.0 {
                        [xi, yi, zi]
                    } else {
                        [xi, zi, yi]
                    };
                    tris.push(f);
                }
            }
        }
        for l in [1.5f64, 3.0] {
            let stretched: Vec<DVec3> =
                unit.iter().map(|p| DVec3::new(l * p.x, p.y, p.z)).collect();
            let d = measure(&stretched, &unit, &tris);
            let alpha = (l * l / (l * l + 1.0)).acos();
            let beta = (PI - alpha) / 2.0;
            let third = PI / 3.0;
            let per_face =
                ((alpha - third) / third).powi(2) + 2.0 * ((beta - third) / third).powi(2);
            assert!(
                close(d.angle_sum, 8.0 * per_face, 1e-12),
                "{} vs {}",
                d.angle_sum,
                8.0 * per_face
            );
            assert!(close(d.angle_mean, per_face / 3.0, 1e-12));
            let err = ((alpha - third).abs() + 2.0 * (beta - third).abs()) / 3.0;
            assert!(close(d.angle_error_mean_deg, err.to_degrees(), 1e-12));
            assert!(d.area < 1e-30);
            assert!(d.log_area_mean.abs() < 1e-14 && d.log_area_std < 1e-12);
            // normal of the original face ∝ (1/l, 1, 1): n_x^2 = 1 / (1 + 2 l^2)
            let nx2 = 1.0 / (1.0 + 2.0 * l * l);
            let k = 1.0 / (1.0 - (1.0 - nx2) * (1.0 - 1.0 / (l * l))).sqrt();
            assert!(
                close(d.conformal_mean, k, 1e-12),
                "{} vs {k}",
                d.conformal_mean
            );
            assert!(close(d.conformal_max, k, 1e-12));
            assert_eq!((d.flipped, d.degenerate, d.covering_degree), (0, 0, 1));
            // Stretch, by hand: the sphere face is equilateral with side sqrt 2
            // (angles pi/3, cot = 1/sqrt 3, A_S = sqrt 3 / 2); the original edges opposite
            // its corners (1,0,0), (0,1,0), (0,0,1) have squared lengths 2, l^2 + 1, l^2 + 1.
            // |J|_F^2 = (1/sqrt 3)(2 + 2 (l^2 + 1)) / sqrt 3 = (2 l^2 + 4) / 3, so
            // L2(f)^2 = (l^2 + 2) / 3 on every face; A_M = sqrt(1 + 2 l^2) / 2, hence
            // L2^2 = (l^2 + 2) / 3 * sqrt 3 / sqrt(1 + 2 l^2).
            let l2 = (l * l + 2.0) / 3.0 * 3f64.sqrt() / (1.0 + 2.0 * l * l).sqrt();
            assert!(
                close(d.stretch_efficiency, 1.0 / l2, 1e-12),
                "{} vs {}",
                d.stretch_efficiency,
                1.0 / l2
            );
            let [a, b, c] = tris[0].map(|v| stretched[v as usize]);
            let [p, q, r] = tris[0].map(|v| unit[v as usize]);
            assert!(close(
                stretch_squared(a, b, c, p, q, r),
                (l * l + 2.0) / 3.0,
                1e-12
            ));
            // every face is the same: the area ratio does not vary
            assert!(d.area_ratio_std < 1e-14, "{}", d.area_ratio_std);
        }
        // l = 3 as a number: efficiency sqrt 3 sqrt 19 / 11 = sqrt 57 / 11
        let stretched: Vec<DVec3> = unit
            .iter()
            .map(|p| DVec3::new(3.0 * p.x, p.y, p.z))
            .collect();
        let d = measure(&stretched, &unit, &tris);
        assert!(
            close(d.stretch_efficiency, 0.686_348_585_024_613_6, 1e-12),
            "{}",
            d.stretch_efficiency
        );
    }

    /// An ellipsoid diag(l, 1, 1) of an icosphere mapped back onto the
    /// icosphere: each face's map is diag(1/l, 1, 1) restricted to its plane,
    /// whose singular values are 1 and sqrt(1 - (1 - n_x^2)(1 - 1/l^2)), n the
    /// unit normal of the ellipsoid face. Checks the conformal distortion and
    /// the log area ratios face by face against that closed form.
    #[test]
    fn linear_stretch_of_an_ellipsoid() {
        let (sphere, t) = shapes::icosphere(2);
        let l = 2.5;
        let ell: Vec<DVec3> = sphere
            .iter()
            .map(|p| DVec3::new(l * p.x, p.y, p.z))
            .collect();
        let d = measure(&ell, &sphere, &t);
        let mut wsum = 0.0;
        let mut kw = 0.0;
        let mut kmax: f64 = 0.0;
        let mut logs = Vec::new();
        let (mut tm, mut ts) = (0.0, 0.0);
        for f in &t {
            let [a, b, c] = f.map(|v| ell[v as usize]);
            let n = (b - a).cross(c - a).normalize();
            let s = (1.0 - (1.0 - n.x * n.x) * (1.0 - 1.0 / (l * l))).sqrt();
            let am = area(a, b, c);
            wsum += am;
            kw += am / s;
            kmax = kmax.max(1.0 / s);
            tm += am;
            ts += am * s;
            logs.push(s);
            // the closed form agrees with the face-by-face computation
            let [p, q, r] = f.map(|v| sphere[v as usize]);
            let k = conformal_distortion(a, b, c, p, q, r).unwrap();
            assert!(close(k, 1.0 / s, 1e-12));
            assert!(close(area(p, q, r) / am, s, 1e-12));
        }
        assert!(close(d.conformal_mean, kw / wsum, 1e-12));
        assert!(close(d.conformal_max, kmax, 1e-12));
        assert!(
            kmax > 2.4 && kmax <= l,
            "a face containing the x direction is stretched by ~l"
        );
        let logs_s = logs.clone();
        let logs: Vec<f64> = logs.iter().map(|s| (s * tm / ts).ln()).collect();
        let mean = logs.iter().sum::<f64>() / logs.len() as f64;
        let std = (logs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / logs.len() as f64).sqrt();
        assert!(close(d.log_area_mean, mean, 1e-10) && close(d.log_area_std, std, 1e-10));
        assert!(d.log_area_std > 0.1);
        // The map from the sphere back to the ellipsoid has singular values 1 and 1 / s:
        // L2(f)^2 = (1 + 1 / s^2) / 2, and the area ratios are s * tm / ts.
        let mut stretch = 0.0;
        for (f, s) in t.iter().zip(&logs_s) {
            let [a, b, c] = f.map(|v| ell[v as usize]);
            stretch += area(a, b, c) * (1.0 + 1.0 / (s * s)) / 2.0;
        }
        let efficiency = 1.0 / ((stretch / tm) * (ts / tm));
        assert!(
            close(d.stretch_efficiency, efficiency, 1e-12),
            "{} vs {efficiency}",
            d.stretch_efficiency
        );
        assert!(efficiency < 0.9, "{efficiency}");
        let ratios: Vec<f64> = logs_s.iter().map(|s| s * tm / ts).collect();
        let rmean = ratios.iter().sum::<f64>() / ratios.len() as f64;
        let rstd =
            (ratios.iter().map(|x| (x - rmean).powi(2)).sum::<f64>() / ratios.len() as f64).sqrt();
        assert!(
            close(d.area_ratio_std, rstd, 1e-10) && rstd > 0.1,
            "{} vs {rstd}",
            d.area_ratio_std
        );
        assert_eq!((d.flipped, d.degenerate, d.covering_degree), (0, 0, 1));
    }

    #[test]
    fn antipodal_vertex_flips_exactly_its_faces() {
        let (p, t) = shapes::icosphere(2);
        for v in [0u32, 50] {
            let mut s = p.clone();
            s[v as usize] = -s[v as usize];
            let valence = t.iter().filter(|f| f.contains(&v)).count() as u64;
            let d = measure(&p, &s, &t);
            assert_eq!((d.flipped, d.degenerate), (valence, 0), "vertex {v}");
            assert!(d.angle_sum > 1.0 && d.area > 0.0);
            // and for the inward-wound input, the same count
            let inward: Vec<[u32; 3]> = t.iter().map(|f| [f[0], f[2], f[1]]).collect();
            let d2 = measure(&p, &s, &inward);
            assert_eq!((d2.flipped, d2.degenerate), (valence, 0));
            assert_eq!(d.covering_degree, d2.covering_degree);
        }
    }

    #[test]
    fn swapped_vertices_are_counted() {
        // Exchanging the images of two adjacent vertices u, v reverses the two
        // faces on edge (u, v): each has two corners exchanged (a transposition).
        // Every other face around u (or v) becomes a fan triangle from a vertex
        // of the convex ring of u (or v), which keeps its orientation: exactly 2 flips.
        let (p, t) = shapes::icosphere(2);
        let (u, v) = (t[0][0], t[0][1]);
        let mut s = p.clone();
        s.swap(u as usize, v as usize);
        let d = measure(&p, &s, &t);
        let on_edge = t
            .iter()
            .filter(|f| f.contains(&u) && f.contains(&v))
            .count() as u64;
        assert_eq!(on_edge, 2);
        assert_eq!(
            (d.flipped, d.degenerate, d.covering_degree),
            (on_edge, 0, 1),
            "{d:?}"
        );
    }

    #[test]
    fn degenerate_faces_are_counted_and_do_not_poison() {
        let (p, t) = shapes::icosphere(2);
        let (u, v) = (t[0][0], t[0][1]);
        let mut s = p.clone();
        s[v as usize] = s[u as usize]; // edge (u, v) collapsed on the sphere
        let d = measure(&p, &s, &t);
        assert_eq!((d.degenerate, d.flipped), (2, 0), "{d:?}");
        for x in [
            d.angle_sum,
            d.angle_mean,
            d.area,
            d.log_area_mean,
            d.log_area_std,
            d.angle_error_mean_deg,
            d.conformal_mean,
            d.conformal_max,
            d.stretch_efficiency,
            d.area_ratio_std,
        ] {
            assert!(x.is_finite(), "{d:?}");
        }
        assert!(
            d.stretch_efficiency > 0.0 && d.stretch_efficiency < 1.0,
            "{d:?}"
        );
        // everything collapsed: documented NaNs, counts exact
        let all = vec![DVec3::X; p.len()];
        let d = measure(&p, &all, &t);
        assert_eq!(
            (d.degenerate, d.flipped, d.covering_degree),
            (t.len() as u64, 0, 0)
        );
        assert!(d.angle_mean.is_nan() && d.area.is_nan() && d.conformal_max.is_nan());
        assert!(
            d.stretch_efficiency.is_nan() && d.area_ratio_std.is_nan(),
            "{d:?}"
        );
        assert_eq!(d.angle_sum, 0.0);
        // the original collapsed (total original area 0): no face measurable either
        let d = measure(&all, &p, &t);
        assert!(
            d.stretch_efficiency.is_nan() && d.area_ratio_std.is_nan(),
            "{d:?}"
        );
        assert!(d.log_area_std.is_nan() && d.area.is_nan());
        // every image on one line: every sphere triangle has zero area, M = 0
        let line: Vec<DVec3> = (0..p.len())
            .map(|i| DVec3::new(i as f64, 0.0, 0.0))
            .collect();
        let d = measure(&p, &line, &t);
        assert!(
            d.stretch_efficiency.is_nan() && d.area_ratio_std.is_nan(),
            "{d:?}"
        );
    }

    #[test]
    fn bad_input_is_named() {
        let (p, t) = shapes::icosphere(0);
        let e = try_measure(&p, &p[..5], &t).unwrap_err();
        assert_eq!(e.status, Status::IndexOutOfRange);
        let mut q = p.clone();
        q[3].y = f64::NAN;
        let e = try_measure(&p, &q, &t).unwrap_err();
        assert_eq!(e.status, Status::NonFiniteCoordinate);
        assert!(e.message.contains("vertex 3"), "{}", e.message);
    }

    /// The parallel loops sum in fixed chunks: the same figures, bit for
    /// bit, on 1 and 3 threads, with faces flipped in several chunks.
    #[test]
    fn figures_do_not_depend_on_the_thread_count() {
        let s = shapes::twisted_starfish(5);
        assert!(s.triangles.len() > 4 * CHUNK);
        let radial: Vec<DVec3> = s.positions.iter().map(|p| p.normalize()).collect();
        let run = |n: u32| {
            crate::optimize::Threads::new(n).unwrap().run(|| {
                (
                    measure(&s.positions, &radial, &s.triangles),
                    crate::certify::check(&radial, &s.triangles),
                )
            })
        };
        let (d1, c1) = run(1);
        let (d3, c3) = run(3);
        assert!(
            d1.flipped > 0 && c1.flipped.len() as u64 == d1.flipped,
            "{d1:?}"
        );
        let mut chunks: Vec<usize> = c1.flipped.iter().map(|&f| f as usize / CHUNK).collect();
        chunks.dedup();
        assert!(chunks.len() >= 2, "flipped faces in chunks {chunks:?}");
        assert!(c1.flipped.windows(2).all(|w| w[0] < w[1]));
        assert_eq!(format!("{d1:?}"), format!("{d3:?}"));
        assert_eq!(c1, c3);
    }
}
