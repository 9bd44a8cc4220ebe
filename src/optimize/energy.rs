//! The distortion energy of one face, and its gradient.
//!
//! A face `(p0, p1, p2)` of the sphere mesh is compared with its reference:
//! the shape of the input triangle it stands for (its three cotangents) and
//! its share of the input's area. With `A` the area of the chord (planar)
//! triangle, `A_s` the area of the spherical triangle (the sphere has
//! `4 pi`, so `4 pi share` is the area the face should have) and
//! `C = sum_i cot_i |e_i|^2` (`e_i` the sphere edge opposite corner `i`,
//! `cot_i` the reference's cotangent at `i`), the face's distortion is
//!
//! ```text
//! d = angle * f(m)  +  area * (g + 1/r) / 2,
//! f(m) = (1 - log) * (m + square * (m - 1)^2)  +  log * (1 + ln m),
//! m = C / (4 A),      r = A_s / (4 pi share),
//! g = ((1 - chord) A_s + chord A) / (4 pi share)
//! ```
//!
//! - `m = C / (4 A)` is half the MIPS energy `|J|^2 / det J` of the linear map
//!   `J` from the reference triangle to the chord triangle: 1 for a
//!   similarity, larger for any change of angles, infinite when the sphere
//!   triangle degenerates. It does not depend on the reference's area.
//! - `square * (m - 1)^2` makes a needle cost as eq. (5) counts it: for a
//!   corner crushed to the angle `t`, `m` grows like `1 / t` but the
//!   corner's term in eq. (5) like `1 / t^2`. It is 0 for a similarity,
//!   and its weight [`angle_square`] is 1 from the area weight 0.75 to the
//!   area weight 0.85 (so at the balanced 0.77) and 0 for angles alone and
//!   from 0.95 on (the authalic 0.99).
//! - `1 + ln m` ([`angle_log`]: the whole angle term from the area weight
//!   0.97 on, none up to 0.95) is what the authalic energy keeps of the
//!   angles: still a barrier (infinite for a degenerate face, 1 for a
//!   similarity, as `m` is), but one that grows like the logarithm of a
//!   face's stretch instead of linearly. Where an area-preserving map must
//!   stretch faces (the rim where a limb leaves the body is a short loop on
//!   the surface and a long one on the sphere), a term linear in the
//!   stretch keeps them wider, so larger, than their share: with an angle
//!   weight `a`, a loop stretched `k` times leaves its faces about
//!   `k sqrt(a / (1 - a))` times their share (about `k / 6` at the weight
//!   0.97); with the logarithm, about their share.
//! - `(r + 1/r) / 2` is 1 when the face has exactly its share of the
//!   sphere, and grows without bound when it is crushed or blown up.
//!   Spherical areas, not chord areas: on coarse levels a face can cover a
//!   good part of the sphere, where its chord triangle's area says little
//!   (it shrinks again as the face grows past a hemisphere).
//! - `g`, the growth part of the area term, is `r` at the levels of step 5
//!   (`chord` 0) and the chord area's ratio in the final phase (`chord` 1,
//!   [`FINAL_CHORD`]); the barrier part `1/r` stays spherical. The sphere
//!   mesh a user gets is made of chord triangles, and its area figures
//!   (the log-area std) are theirs. The two areas agree on a small face of
//!   ordinary shape, but not on a spherical sliver: a long face whose three
//!   corners are close to one great circle has almost no spherical area,
//!   while its chord triangle, seen edge-on from the centre, can be large
//!   (on cactus' authalic map, one face spanning 85 degrees had a chord
//!   area 14 times its spherical one, and the chord areas summed to 15.7
//!   against the sphere's 12.6). Judged by the spherical area alone, the
//!   final phase made such faces and the figures worse with more
//!   iterations (cactus' authalic log-area std 0.391 after 4, 0.468 after
//!   400); see [`FINAL_CHORD`] for what the chord area changed.
//!
//! - With the power `p` ([`Weights::power`], 1 but in the authalic
//!   energy's steep iterations, [`STEEP_POWER`]) the area term is
//!   `(g^p + r^-p) / (2 p^2) + 1 - 1/p^2`: the same at `p = 1`, the same
//!   value 1 and curvature at a face of exactly its share, but growing like
//!   the p-th power of a face's growth or shrinkage. The sum over the faces
//!   then weighs the worst faces more against the many nearly right ones,
//!   which is what the log-area std counts (see [`STEEP_POWER`]). Those
//!   iterations weigh the angle term less too ([`STEEP_ANGLE`]).
//!
//! Both terms are barriers: the energy is infinite for a face that is not
//! positively oriented (in floating point; the exact check is separate).
//! The face's energy is `d` with each term weighted by its own weight
//! ([`FaceRef`], [`term_weights`]: the angle term by `1 / F`, the area
//! term by the square root of the share, normalized); with both weighted
//! by `share` the mesh's energy would be the mean of `d` over the
//! reference surface. `angle` and `area` come from the
//! options' area weight `w`: `area = w`, `angle = max(1 - w, MIN_ANGLE)`,
//! `square = angle_square(w)`.

use glam::DVec3;

use crate::predicates::orient_origin;

/// The angle term never drops below this weight: with area alone a sliver
/// of the right area would cost nothing.
pub const MIN_ANGLE: f64 = 0.02;

/// The weights of the two terms of the energy.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Weights {
    pub angle: f64,
    pub area: f64,
    /// Weight of the product of the two terms (the symmetric Dirichlet
    /// energy of the chord triangle is `4 * angle term * area term` up to
    /// the chord/spherical area difference). Measured on the shared meshes
    /// (`energy_study`), it trades area for angles like the sum with an area
    /// weight of 0.5, so the presets leave it at 0.
    pub product: f64,
    /// Weight of the square `(m - 1)^2` beside the angle term `m` (see the
    /// module notes).
    pub square: f64,
    /// Share of the angle term taken as `1 + ln m` instead of `m + square
    /// (m - 1)^2` ([`angle_log`]; see the module notes).
    pub log: f64,
    /// Share of the area term's growth part measured by the chord area
    /// instead of the spherical one (see the module notes): 0 from
    /// [`Weights::from_area_weight`] (the levels of step 5), [`FINAL_CHORD`]
    /// in the final phase.
    pub chord: f64,
    /// The power `p` of the area term (see the module notes): 1 but in the
    /// authalic energy's steep iterations ([`STEEP_POWER`]).
    pub power: f64,
}

/// The chord share of the final phase's area term (see the module notes).
///
/// Measured with `energy_study --weight 0.77 --weight 0.99` on the shared
/// meshes, against the same build with the spherical area (0), 4 iterations
/// of gradient steps (`energy_study` sets the area weight, so its 0.99
/// takes no Newton steps unless asked, where `Energy::Authalic` now does):
/// the authalic log-area std of cactus 0.281 against 0.391, dino 0.473
/// against 0.573, cheburashka 0.089 against 0.138, homer 0.081
/// against 0.100, nefertiti 0.058 against 0.059 (blobby, fandisk, spot
/// within 0.004), its D_A mean higher on cactus (35.4 against 22.2), dino
/// (114 against 73) and cheburashka (7.3 against 6.1); the balanced maps
/// hardly change (cactus' log-area std 0.815 against 0.844, dino's 1.428
/// against 1.440, the rest within 0.003, every D_A mean within 3%). With
/// more iterations the authalic maps now keep improving instead of
/// getting worse (`--iterations 100`: dino 0.151, cactus 0.210). At the
/// levels of step 5 as well (chord share 1 from some level size on) it
/// gave cactus and dino lower figures still, but the authalic helix tube
/// of `tests/tubes.rs` came out crushed (least slice ratio 0.26 and 0.31
/// against the bound 1/3) with the chord area from the first level on and
/// from 300 vertices on, though not from 100: the levels keep the
/// spherical area.
pub const FINAL_CHORD: f64 = 1.0;

/// The area term's power in the steep iterations that end the authalic
/// energy's final phase ([`crate::options::AUTHALIC_STEEP_ITERATIONS_PER_SWEEP`]).
///
/// At power 1 a face crushed or blown up `k` times costs about `k / 2`:
/// cactus' authalic map converged (at 24 iterations as at 96) with a
/// log-area std of 0.169, most of it from a few dozen faces on the spines
/// (without its 25 worst faces, 0.139). At power 3 they cost about
/// `k^3 / 18` and the optimizer trades them against the rest. In the
/// experiment that led here (the power set for the whole final phase by a
/// switch since removed, so not rerunnable as is), `energy_study --weight
/// 0.99 --newton --iterations 24 --rotate 4` (medians of five maps) gave
/// at power 3 against 1: cactus 0.142 against 0.161, dino 0.099 against 0.105 (powers 2,
/// 2.5, 3.5, 4 and 5 gave cactus 0.172 unturned, 0.140, 0.139, 0.141 and
/// 0.144, and from 4 on some dino maps far worse, 0.248 and 0.467); but
/// the small tubes of `tests/tubes.rs` were left crushed (`tube_study
/// --weight 0.99 --newton --iterations 24`: the 10^3 tube's least slice
/// ratio 0.038, the spiral's 0.182, against 0.902 and 0.914): the steep
/// term moves long parts' area more slowly. So the final phase runs at
/// power 1 first, which spreads them, and then at this power.
pub const STEEP_POWER: f64 = 3.0;

/// The angle term's weight in the steep iterations (at most: the weight
/// of the phase before them when that is lower): a tenth of
/// [`MIN_ANGLE`], the authalic energy's weight in the iterations before.
/// The angle term there is all logarithmic ([`angle_log`]), still a
/// barrier, so every face stays positive at any weight; what a lower one
/// changes is how far the area term may stretch faces to give them their
/// share, and after the iterations at power 1 have spread the long parts
/// the stretch that is left is mostly what the barrier held back.
///
/// The time is about the same: nefertiti's authalic map took 4.91 and
/// 5.13 s against 4.92 and 4.50 s (`energy_study nefertiti.obj --weight
/// authalic`, this build and the one before it, alternately).
///
/// Measured with `energy_study --weight authalic --rotate 4` (medians of
/// five maps; the largest in brackets), at 0.002 against the weight 0.02
/// of the iterations before: the log-area std of cactus 0.136 (0.147)
/// against 0.143 (0.153), dino 0.078 (0.090) against 0.093 (0.103),
/// cheburashka 0.031 against 0.045, homer 0.024 against 0.043, spot 0.018
/// against 0.036, nefertiti 0.011 against 0.023, blobby 0.007 against
/// 0.014, fandisk 0.013 against 0.021; the D_A mean lower on most (homer
/// 14.8 against 25.9, cheburashka 11.8 against 16.3, dino 113 against
/// 117; blobby 0.129 against 0.117, fandisk 0.252 against 0.237). At 0.01
/// and 0.005 cactus' median was 0.138 and 0.136, dino's 0.084 and 0.081,
/// cheburashka's 0.038 and 0.034; at 0.001 the same as at 0.002 within
/// 0.001. The small tubes of `tests/tubes.rs` spread further (`tube_study
/// --weight authalic`, least slice ratios at 0.002 against 0.02): the 10^3
/// tube 0.947 against 0.930, the helix 0.919 against 0.902, the spiral
/// 0.957 against 0.937, the bent one 0.990 against 0.965; the large
/// 10^4 and bent tubes (`tube_study --large --only 1e4`, `--only bent`)
/// keep their figures to three digits (still crushed, certified).
pub const STEEP_ANGLE: f64 = 0.002;

/// The weight of the angle term's square for the area weight `w`: 1 from
/// 0.75 to 0.85 (the balanced 0.77, [`crate::options::BALANCED_AREA_WEIGHT`], inside),
/// falling linearly to 0 at both 0 (the conformal
/// energy's final phase keeps plain MIPS; step 5's levels, which keep an
/// area weight of at least 0.05, have 1/15) and 0.95 (the authalic energy, 0.99, has
/// none: with a weight of 0.16 there, its tubes came out more crushed,
/// the least slice ratio of the 10^2 tube 0.033 instead of 0.17).
///
/// Measured with `energy_study --weight 0.75` on the eight shared meshes,
/// against a build of the same defaults with the square removed: the D_A
/// mean over Praun-Hoppe's went from 1.09 to 0.60 on cheburashka, 1.15 to
/// 0.56 on homer, 1.78 to 1.09 on nefertiti and 1.56 to 0.92 on spot,
/// while the log-area std rose (homer from 0.76 to 1.01 of Praun-Hoppe's,
/// dino from 1.31 to 1.85). With the coarse levels of the earlier releases
/// instead, the square alone made the log-area std worse than the D_A
/// mean got better (one mesh at both of Praun-Hoppe's figures, as
/// without it); the two together meet both on four. The plateau up to
/// 0.85 came with the balanced weight 0.85 of 7e3b947 to e27ccde.
pub fn angle_square(w: f64) -> f64 {
    let w = w.clamp(0.0, 1.0);
    if w <= 0.75 {
        w / 0.75
    } else if w <= 0.85 {
        1.0
    } else {
        ((0.95 - w) / 0.1).max(0.0)
    }
}

/// The share of the angle term that is `1 + ln m` (see the module notes)
/// for the area weight `w`: 0 up to 0.95 (so the balanced energy, its
/// coarse levels at 0.95 included, and the conformal one are as before),
/// rising linearly to 1 at 0.97 ([`crate::reinsert::SPREAD_AREA_WEIGHT`])
/// and 1 above (the authalic 0.99).
///
/// Measured with `energy_study --weight 0.97` on the shared meshes, this
/// against the plain `m` (291798d), the final phase's default 4
/// iterations: the log-area std went from 0.246 to 0.164 on cheburashka,
/// 0.287 to 0.137 on homer, 1.017 to 0.874 on dino, 0.110 to 0.077 on
/// nefertiti; the D_A mean rose (dino 24 to 65: thinner faces where the
/// map stretches). A build with the logarithm (without the constant 1)
/// from 0.95 on, so also on the balanced energy's coarse levels, made the
/// balanced maps' angles worse (cheburashka's D_A mean 0.91 to 1.92),
/// hence none up to 0.95.
pub fn angle_log(w: f64) -> f64 {
    ((w.clamp(0.0, 1.0) - 0.95) / 0.02).clamp(0.0, 1.0)
}

impl Weights {
    /// From a weight `w` in [0, 1] of area against angles.
    pub fn from_area_weight(w: f64) -> Weights {
        let w = w.clamp(0.0, 1.0);
        Weights {
            angle: (1.0 - w).max(MIN_ANGLE),
            area: w,
            product: 0.0,
            square: angle_square(w),
            log: angle_log(w),
            chord: 0.0,
            power: 1.0,
        }
    }

    /// The angle term `f(m)` alone (the value of [`Weights::angle_term`]).
    #[inline(always)]
    fn angle_value(&self, m: f64) -> f64 {
        let excess = m - 1.0;
        let plain = m + self.square * excess * excess;
        if self.log == 0.0 {
            return plain;
        }
        (1.0 - self.log) * plain + self.log * (1.0 + m.ln())
    }

    /// The angle term `f(m)` and its first and second derivatives (see
    /// the module notes).
    #[inline]
    fn angle_term(&self, m: f64) -> (f64, f64, f64) {
        let f = self.angle_value(m);
        let excess = m - 1.0;
        let plain = (1.0 + 2.0 * self.square * excess, 2.0 * self.square);
        if self.log == 0.0 {
            return (f, plain.0, plain.1);
        }
        let (k, l) = (1.0 - self.log, self.log);
        (f, k * plain.0 + l / m, k * plain.1 - l / (m * m))
    }
}

/// What a face is compared with: the cotangents of its reference triangle
/// at its three corners (in the face's corner order) and its share of the
/// reference area (the shares of a mesh sum to 1), and the weights of its
/// two terms in the mesh's energy ([`term_weights`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FaceRef {
    pub cot: [f64; 3],
    /// The face's share of the reference area: the area term's target.
    pub share: f64,
    /// The weights of the face's angle and area terms (each sums to 1
    /// over the mesh). The product term, which the presets leave out, is
    /// weighted by `share`.
    pub angle_weight: f64,
    pub area_weight: f64,
}

impl FaceRef {
    /// A reference whose two terms are weighted by its share, as in the
    /// continuous energy (the mean of `d` over the reference surface);
    /// [`term_weights`] gives the weights the optimizer uses.
    pub fn new(cot: [f64; 3], share: f64) -> FaceRef {
        FaceRef {
            cot,
            share,
            angle_weight: share,
            area_weight: share,
        }
    }

    /// The same reference with the corners rotated so that corner `i` comes first.
    #[inline]
    pub fn rotated(&self, i: usize) -> FaceRef {
        let c = self.cot;
        FaceRef {
            cot: [c[i], c[(i + 1) % 3], c[(i + 2) % 3]],
            ..*self
        }
    }
}

/// Sets the weights of the two terms of the faces `faces` of `refs` (their
/// shares set; the sums run in the order of `faces`): every face's angle
/// term weighs the same, `1 / F`, and its area term weighs in proportion
/// to the square root of its share.
///
/// The figures the maps are judged by count faces, not area: the D_A mean
/// of eq. (5) is a mean over the faces' angles and the log-area std a
/// standard deviation over faces, each face counting once. Weighted by
/// share (the continuous energy), a small face counts for little in both
/// terms, and the optimizer gives it up first: a face of a tenth of the
/// mean share blown up 20 times costs a tenth of what a mean face blown up
/// as much costs, and moves the log-area std as much. The angle term
/// weighted per face is what eq. (5) counts; the area term weighted by the
/// square root of the share sits halfway (on a logarithmic scale) between
/// the share and the face.
///
/// Measured with `energy_study --weight 0.77 --rotate 4` (five maps per
/// mesh, each turned by 0 to 4 millionths of a radian: the same map up to
/// rounding), against b8caf5d, which weighted both terms by share: six of
/// the eight shared meshes have the medians of both figures at or below
/// Praun-Hoppe's instead of five, and on those six every one of the five
/// maps does (at b8caf5d the largest of cheburashka's, homer's and spot's
/// log-area std and nefertiti's D_A mean did not). Medians, new against
/// b8caf5d: log-area std of homer 0.508 against 0.552, cheburashka 0.437
/// against 0.447, dino 1.490 against 1.522, nefertiti 0.226 against
/// 0.243, spot 0.265 against 0.282, blobby 0.121 against 0.198, fandisk
/// 0.172 against 0.185, cactus 0.832 against 0.830; D_A mean of homer
/// 0.746 against 1.211, dino 3.61 against 4.23, nefertiti 0.566 against
/// 0.638 (largest 0.576 against 0.855; Praun-Hoppe 0.617), spot 0.600
/// against 0.665, blobby 0.0712 against 0.0726, fandisk 0.1033 against
/// 0.1027. The authalic energy (`--weight 0.99`), log-area std medians:
/// cactus 0.378 against 0.432, dino 0.573 against 0.660, homer 0.112
/// against 0.120, cheburashka 0.138 against 0.140 (largest 0.146 against
/// 0.157, above the 0.15 target), spot 0.082 against 0.071. The conformal
/// energy (`--weight 0 --newton`): D_A medians of blobby 0.0009 against
/// 0.0010, spot 0.0076 against 0.0081, fandisk 0.0013 as before.
/// Other weightings, measured the same way on a scratch build:
/// both terms per face made blobby's D_A mean 0.0773 (above 0.073); the
/// area per face and the angle by share, 0.0904; the angle per face and
/// the area by share left the log-area std of homer at 0.632 and of
/// cheburashka at 0.468 (above 0.574 and 0.465).
pub fn term_weights(refs: &mut [FaceRef], faces: impl Iterator<Item = usize> + Clone) {
    let count = faces.clone().count();
    if count == 0 {
        return;
    }
    let per_face = 1.0 / count as f64;
    let total: f64 = faces.clone().map(|f| refs[f].share.sqrt()).sum();
    for f in faces {
        let r = &mut refs[f];
        r.angle_weight = per_face;
        r.area_weight = if total > 0.0 {
            r.share.sqrt() / total
        } else {
            per_face
        };
    }
}

/// Cotangents of the angles at `p0`, `p1`, `p2` of a reference triangle.
/// Angles below `min_angle` (radians) are regularized: the three angles are
/// blended toward 60 degrees just enough that the smallest is `min_angle`
/// (they still sum to pi). A degenerate or non-finite triangle gets an
/// equilateral stand-in. Coarse levels of a hierarchy have 3D triangles
/// that are slivers although the surface they stand for is not; matching
/// them would make slivers on the sphere.
pub fn reference_cots(p0: DVec3, p1: DVec3, p2: DVec3, min_angle: f64) -> [f64; 3] {
    let twice = (p1 - p0).cross(p2 - p0).length();
    let third = 1.0 / 3f64.sqrt();
    if !(twice > 0.0 && twice.is_finite()) {
        return [third; 3];
    }
    let d0 = (p1 - p0).dot(p2 - p0);
    let d1 = (p2 - p1).dot(p0 - p1);
    let d2 = (p0 - p2).dot(p1 - p2);
    let cots = [d0 / twice, d1 / twice, d2 / twice];
    let limit = 1.0 / min_angle.tan();
    if cots.iter().all(|&c| c <= limit && c.is_finite()) {
        return cots;
    }
    let ang = [twice.atan2(d0), twice.atan2(d1), twice.atan2(d2)];
    let lo = ang[0].min(ang[1]).min(ang[2]);
    let sixty = std::f64::consts::FRAC_PI_3;
    let t = ((min_angle - lo) / (sixty - lo)).clamp(0.0, 1.0);
    ang.map(|x| 1.0 / ((1.0 - t) * x + t * sixty).tan())
}

/// The quantities a face's energy is made of: twice the chord triangle's
/// area vector `n`, `C = sum_i cot_i |e_i|^2`, and the numerator `N` and
/// denominator `D` of the spherical area `2 atan2(N, D)` (Van Oosterom and
/// Strackee: `N = det(p0, p1, p2)`, `D = 1 + p0.p1 + p1.p2 + p2.p0`).
/// `None` when the face is not positive. Where `N <= 0` in floating point
/// the exact predicate decides, and a positive face gets the least positive
/// `N` (a face of nearly half the sphere, `D < 0`: `N = 0`, half the sphere).
struct Parts {
    n: DVec3,
    c: f64,
    num: f64,
    den: f64,
    e: [DVec3; 3],
}

/// What a face's energy needs of its edge opposite the first corner
/// (`a`, `b`: the second and third corners): the same for every position
/// of the first corner, so a vertex's step computes it once per face of its
/// star instead of at every evaluation (the values are the same, bit for
/// bit, as computed from the three corners).
#[derive(Clone, Copy, Debug)]
pub struct Opposite {
    pub a: DVec3,
    pub b: DVec3,
    /// `a x b`: `det(q, a, b) = q . (a x b)`.
    pub cross: DVec3,
    dot: f64,
    /// The first corner's term of `C`: `cot_0 |b - a|^2`.
    c0: f64,
}

impl Opposite {
    #[inline]
    pub fn new(a: DVec3, b: DVec3, r: &FaceRef) -> Opposite {
        Opposite {
            a,
            b,
            cross: a.cross(b),
            dot: a.dot(b),
            c0: r.cot[0] * (b - a).length_squared(),
        }
    }
}

#[inline]
fn parts(p: &[DVec3; 3], r: &FaceRef) -> Option<Parts> {
    parts_at(p[0], &Opposite::new(p[1], p[2], r), r)
}

/// The [`Parts`] of the face `(q, o.a, o.b)`.
#[inline(always)]
fn parts_at(q: DVec3, o: &Opposite, r: &FaceRef) -> Option<Parts> {
    let e = [o.b - o.a, q - o.b, o.a - q];
    let n = e[2].cross(-e[1]);
    let mut num = q.dot(o.cross);
    let den = 1.0 + q.dot(o.a) + o.dot + o.b.dot(q);
    if !(num > 0.0) {
        if orient_origin(q, o.a, o.b) != 1 {
            return None;
        }
        // Positive, but too thin (or too close to half the sphere) for
        // the sign of N in floating point: nearly half the sphere, or a
        // sliver with a tiny but positive area, whose huge energy pushes
        // it open (rather than an infinite one that would freeze its
        // corners).
        num = if den < 0.0 { 0.0 } else { 1e-300 };
    }
    if !(n.length_squared() > 0.0) {
        return None;
    }
    let c = o.c0 + r.cot[1] * e[1].length_squared() + r.cot[2] * e[2].length_squared();
    Some(Parts { n, c, num, den, e })
}

/// The value of a face's energy and what its derivatives need: the
/// [`Parts`], the chord and spherical areas, the target area, and the
/// coefficients of the energy's derivative with respect to `C`, the chord
/// area and the spherical area.
struct Terms {
    q: Parts,
    nh: DVec3,
    chord: f64,
    sph: f64,
    target: f64,
    energy: f64,
    /// Weights of the derivatives of `m` and of the area term,
    /// `angle_weight * angle * f'(m) + share * product * area term` and
    /// `area_weight * area + share * product * m`, and of
    /// `(grad m)(grad m)^T` in the Hessian, `angle_weight * angle * f''(m)`
    /// (the weights of [`FaceRef`]).
    km: f64,
    ka: f64,
    kmm: f64,
    /// [`Weights::chord`].
    chord_share: f64,
    /// The derivatives of the area term with respect to the growth area
    /// and the spherical area, and the second derivatives (see [`area_slopes`]);
    /// unused at power 1, where the terms keep their own closed forms (so
    /// that every map outside the steep iterations stays the same, bit for bit).
    slopes: [f64; 4],
    /// [`Weights::power`].
    power: f64,
}

/// What a face's energy value is made of: the length of `n` (twice the
/// chord area), the chord, spherical and target areas, `m` and the area
/// term `a` (see the module notes).
struct Value {
    len: f64,
    chord: f64,
    sph: f64,
    target: f64,
    m: f64,
    a: f64,
}

impl Value {
    #[inline(always)]
    fn of(q: &Parts, r: &FaceRef, w: Weights) -> Value {
        let len = q.n.length();
        let chord = 0.5 * len;
        let target = FOUR_PI * r.share;
        let sph = spherical_area(q.num, q.den);
        let growth = (1.0 - w.chord) * sph + w.chord * chord;
        let m = q.c / (4.0 * chord);
        let a = if w.power == 1.0 {
            0.5 * (growth / target + target / sph)
        } else {
            let p = w.power;
            ((growth / target).powf(p) + (target / sph).powf(p)) / (2.0 * p * p) + 1.0
                - 1.0 / (p * p)
        };
        Value {
            len,
            chord,
            sph,
            target,
            m,
            a,
        }
    }

    /// The face's energy with the angle term `f = f(m)`.
    #[inline(always)]
    fn energy(&self, r: &FaceRef, w: Weights, f: f64) -> f64 {
        r.angle_weight * w.angle * f
            + r.area_weight * w.area * self.a
            + r.share * w.product * self.m * self.a
    }
}

#[inline(always)]
fn terms(q: Parts, r: &FaceRef, w: Weights) -> Option<Terms> {
    let v = Value::of(&q, r, w);
    let Value {
        len,
        chord,
        sph,
        target,
        m,
        a,
    } = v;
    let (f, df, ddf) = w.angle_term(m);
    Some(Terms {
        nh: q.n / len,
        q,
        chord,
        sph,
        target,
        energy: v.energy(r, w, f),
        km: r.angle_weight * w.angle * df + r.share * w.product * a,
        ka: r.area_weight * w.area + r.share * w.product * m,
        kmm: r.angle_weight * w.angle * ddf,
        chord_share: w.chord,
        slopes: if w.power == 1.0 {
            [0.0; 4]
        } else {
            area_slopes(&v, w)
        },
        power: w.power,
    })
}

impl Terms {
    /// The derivatives of `C`, the chord area and the spherical area with
    /// respect to corner `i` (Euclidean; their tangent parts are the
    /// derivatives along the sphere).
    #[inline]
    fn corner(&self, p: &[DVec3; 3], r: &FaceRef, i: usize) -> (DVec3, DVec3, DVec3) {
        let (j, l) = ((i + 1) % 3, (i + 2) % 3);
        self.corner_with(p, r, i, p[j].cross(p[l]))
    }

    /// [`Terms::corner`] with the cross product of the two other corners
    /// (`p[i + 1] x p[i + 2]`) given.
    #[inline]
    fn corner_with(
        &self,
        p: &[DVec3; 3],
        r: &FaceRef,
        i: usize,
        cross: DVec3,
    ) -> (DVec3, DVec3, DVec3) {
        let (j, l) = ((i + 1) % 3, (i + 2) % 3);
        let e = self.q.e;
        // e[j] = p_i - p_l, e[l] = p_j - p_i.
        let dc = 2.0 * r.cot[j] * e[j] - 2.0 * r.cot[l] * e[l];
        let dchord = 0.5 * self.nh.cross(e[i]);
        let (num, den) = (self.q.num, self.q.den);
        let dsph = 2.0 / (num * num + den * den) * (den * cross - num * (p[j] + p[l]));
        (dc, dchord, dsph)
    }

    /// The energy's gradient from the derivatives of [`Terms::corner`].
    #[inline]
    fn gradient(&self, (dc, dchord, dsph): (DVec3, DVec3, DVec3)) -> DVec3 {
        let chord = self.chord;
        let dd_dc = self.km / (4.0 * chord);
        let c = self.chord_share;
        let (dd_dchord, dd_dsph) = if self.power == 1.0 {
            (
                -self.km * self.q.c / (4.0 * chord * chord) + self.ka * 0.5 * c / self.target,
                self.ka * 0.5 * ((1.0 - c) / self.target - self.target / (self.sph * self.sph)),
            )
        } else {
            let [dg, ds, _, _] = self.slopes;
            (
                -self.km * self.q.c / (4.0 * chord * chord) + self.ka * c * dg,
                self.ka * ((1.0 - c) * dg + ds),
            )
        };
        dd_dc * dc + dd_dchord * dchord + dd_dsph * dsph
    }
}

/// The energy of a face: `d` with its terms weighted by the face's
/// weights (see the module notes); infinite when the face is not
/// positively oriented or has no area.
#[inline]
pub fn face_energy(p: &[DVec3; 3], r: &FaceRef, w: Weights) -> f64 {
    parts(p, r).map_or(f64::INFINITY, |q| energy_value(&q, r, w))
}

/// [`face_energy`] of the face `(q, o.a, o.b)`.
#[inline]
pub fn face_energy_at(q: DVec3, o: &Opposite, r: &FaceRef, w: Weights) -> f64 {
    parts_at(q, o, r).map_or(f64::INFINITY, |p| energy_value(&p, r, w))
}

/// The energy of [`terms`] alone (the same [`Value`]), without what the
/// derivatives need: the line searches evaluate the energy far more often
/// than its gradient.
#[inline(always)]
fn energy_value(q: &Parts, r: &FaceRef, w: Weights) -> f64 {
    let v = Value::of(q, r, w);
    v.energy(r, w, w.angle_value(v.m))
}

/// The energy of a face and its (Euclidean) gradient with respect to each
/// corner; the tangent part is the derivative along the sphere. `None`
/// where the energy is infinite.
#[inline]
pub fn face_gradient(p: &[DVec3; 3], r: &FaceRef, w: Weights) -> Option<(f64, [DVec3; 3])> {
    let t = terms(parts(p, r)?, r, w)?;
    let g = [0, 1, 2].map(|i| t.gradient(t.corner(p, r, i)));
    Some((t.energy, g))
}

/// The energy of a face, its (Euclidean) gradient with respect to the
/// first corner and an approximation of its Hessian in the tangent basis
/// `(t1, t2)` at that corner, as `[h11, h12, h22]`: exact for the angle
/// term, Gauss-Newton for the area term (the term with the second
/// derivative of the spherical area is left out) and for their product
/// (the square of the angle term: exact).
/// `None` where the energy is infinite.
#[inline]
pub fn face_newton_first(
    p: &[DVec3; 3],
    r: &FaceRef,
    w: Weights,
    t1: DVec3,
    t2: DVec3,
) -> Option<(f64, DVec3, [f64; 3])> {
    face_newton_at(p[0], &Opposite::new(p[1], p[2], r), r, w, t1, t2)
}

/// [`face_newton_first`] of the face `(q, o.a, o.b)`.
#[inline]
pub fn face_newton_at(
    q: DVec3,
    o: &Opposite,
    r: &FaceRef,
    w: Weights,
    t1: DVec3,
    t2: DVec3,
) -> Option<(f64, DVec3, [f64; 3])> {
    let p = [q, o.a, o.b];
    let t = terms(parts_at(q, o, r)?, r, w)?;
    let (dc, da, ds) = t.corner_with(&p, r, 0, o.cross);
    let (chord, c) = (t.chord, t.q.c);
    // The same gradient as [`Terms::gradient`], grouped by term.
    let dm = dc / (4.0 * chord) - c * da / (4.0 * chord * chord);
    let cs = t.chord_share;
    let [sg, ss, sgg, sss] = t.slopes;
    let plain = t.power == 1.0;
    let dr = if plain {
        0.5 * ((1.0 - cs) / t.target - t.target / (t.sph * t.sph)) * ds + 0.5 * cs / t.target * da
    } else {
        ((1.0 - cs) * sg + ss) * ds + cs * sg * da
    };
    let grad = t.km * dm + t.ka * dr;
    // Second derivatives, in the tangent basis.
    let (c1, c2) = ([dc.dot(t1), dc.dot(t2)], [da.dot(t1), da.dot(t2)]);
    let st = [ds.dot(t1), ds.dot(t2)];
    let u = p[1] - p[2];
    let (k1, k2) = (t1.cross(u), t2.cross(u));
    let (n1, n2) = (t.nh.dot(k1), t.nh.dot(k2));
    let ha = [
        (k1.dot(k1) - n1 * n1) / (4.0 * chord),
        (k1.dot(k2) - n1 * n2) / (4.0 * chord),
        (k2.dot(k2) - n2 * n2) / (4.0 * chord),
    ];
    let hc = 2.0 * (r.cot[1] + r.cot[2]);
    let (a1, a2, a3) = (
        4.0 * chord,
        4.0 * chord * chord,
        2.0 * chord * chord * chord,
    );
    let hm = |i: usize, j: usize, h_a: f64| {
        let delta = if i == j { 1.0 } else { 0.0 };
        hc * delta / a1 - (c1[i] * c2[j] + c2[i] * c1[j]) / a2 + c * c2[i] * c2[j] / a3
            - c * h_a / a2
    };
    let gs = if plain {
        t.target / (t.sph * t.sph * t.sph)
    } else {
        sss + (1.0 - cs) * (1.0 - cs) * sgg
    };
    let (km, ka) = (t.km, t.ka);
    // The angle term's second derivative along m: f''(m) (grad m)(grad m)^T.
    let ks = t.kmm;
    let dm2 = [dm.dot(t1), dm.dot(t2)];
    // The chord part of the area term is linear in the chord area, whose
    // Hessian is `ha`.
    let kc = if plain {
        ka * 0.5 * cs / t.target
    } else {
        ka * cs * sg
    };
    // With a power above 1 the growth part is curved too: its second
    // derivative along the chord area.
    let kgg = ka * cs * cs * sgg;
    let ca = [da.dot(t1), da.dot(t2)];
    let h = [
        km * hm(0, 0, ha[0]) + ka * gs * st[0] * st[0] + ks * dm2[0] * dm2[0] + kc * ha[0],
        km * hm(0, 1, ha[1]) + ka * gs * st[0] * st[1] + ks * dm2[0] * dm2[1] + kc * ha[1],
        km * hm(1, 1, ha[2]) + ka * gs * st[1] * st[1] + ks * dm2[1] * dm2[1] + kc * ha[2],
    ];
    let h = if kgg == 0.0 {
        h
    } else {
        [
            h[0] + kgg * ca[0] * ca[0],
            h[1] + kgg * ca[0] * ca[1],
            h[2] + kgg * ca[1] * ca[1],
        ]
    };
    Some((t.energy, grad, h))
}

const FOUR_PI: f64 = 4.0 * std::f64::consts::PI;

/// The area term's derivatives with respect to the growth area and the
/// spherical area, and its second derivatives with respect to each (the
/// Gauss-Newton curvature of the local steps): at power 1, `1 / (2 T)`,
/// `-T / (2 S^2)`, 0 and `T / S^3`.
#[inline(always)]
fn area_slopes(v: &Value, w: Weights) -> [f64; 4] {
    let (t, s) = (v.target, v.sph);
    let g = (1.0 - w.chord) * s + w.chord * v.chord;
    let p = w.power;
    let (gr, sr) = ((g / t).powf(p), (t / s).powf(p));
    [
        gr / (2.0 * p * g),
        -sr / (2.0 * p * s),
        (p - 1.0) * gr / (2.0 * p * g * g),
        (p + 1.0) * sr / (2.0 * p * s * s),
    ]
}

/// Below this ratio `N / D`, [`spherical_area`] sums the series of the
/// arc tangent instead of calling `atan2`.
const SERIES_BELOW: f64 = 0.02;

/// The spherical area `2 atan2(N, D)` of a face from the numerator and
/// denominator of [`Parts`]. Almost every face of a fine level has `N / D`
/// far below 1 (a face of a 50,000-vertex map about 3e-5); for those the
/// series `x - x^3/3 + x^5/5 - x^7/7 + x^9/9` with `x = N / D` is
/// used: its first omitted term is at most `x^10 / 11 < 1e-18` of `x`
/// for `x < 0.02`, far below the rounding of a double, and it costs a
/// fraction of `atan2` (which the profile of nefertiti's map showed at
/// 10% of the whole run).
#[inline]
pub fn spherical_area(num: f64, den: f64) -> f64 {
    if den > 0.0 && num >= 0.0 && num < SERIES_BELOW * den {
        let x = num / den;
        let x2 = x * x;
        let poly = 1.0 / 9.0;
        let poly = 1.0 / 7.0 - x2 * poly;
        let poly = 1.0 / 5.0 - x2 * poly;
        let poly = 1.0 / 3.0 - x2 * poly;
        2.0 * (x - x * x2 * poly)
    } else {
        2.0 * num.atan2(den)
    }
}

/// Area of the chord (planar) triangle.
pub fn chord_area(p: &[DVec3; 3]) -> f64 {
    0.5 * (p[1] - p[0]).cross(p[2] - p[0]).length()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tri() -> [DVec3; 3] {
        [
            DVec3::new(1.0, 0.1, 0.2).normalize(),
            DVec3::new(0.2, 1.0, 0.1).normalize(),
            DVec3::new(0.1, 0.3, 1.0).normalize(),
        ]
    }

    #[test]
    fn gradient_matches_finite_differences() {
        let p = tri();
        let by_share = FaceRef::new(
            reference_cots(DVec3::ZERO, DVec3::X, DVec3::new(0.3, 0.8, 0.0), 0.01),
            0.3,
        );
        // Terms weighted apart from the share (as term_weights sets them).
        let apart = FaceRef {
            angle_weight: 0.05,
            area_weight: 0.7,
            ..by_share
        };
        for ((r, w, chord), power) in [by_share, apart]
            .into_iter()
            .flat_map(|r| {
                [0.0, 0.5, 0.96, 0.99]
                    .into_iter()
                    .flat_map(move |w| [0.0, 0.5, FINAL_CHORD].map(move |c| (r, w, c)))
            })
            .flat_map(|c| [1.0, 2.0, 3.0].map(move |p| (c, p)))
        {
            let w = Weights {
                chord,
                power,
                ..Weights::from_area_weight(w)
            };
            let (e, g) = face_gradient(&p, &r, w).unwrap();
            // The energy alone (the line searches') is the gradient's, bit for bit.
            assert_eq!(e.to_bits(), face_energy(&p, &r, w).to_bits());
            let o = Opposite::new(p[1], p[2], &r);
            assert_eq!(e.to_bits(), face_energy_at(p[0], &o, &r, w).to_bits());
            for i in 0..3 {
                for axis in [DVec3::X, DVec3::Y, DVec3::Z] {
                    let h = 1e-6;
                    let (mut a, mut b) = (p, p);
                    a[i] += h * axis;
                    b[i] -= h * axis;
                    let fd = (face_energy(&a, &r, w) - face_energy(&b, &r, w)) / (2.0 * h);
                    assert!(
                        (fd - g[i].dot(axis)).abs() < 1e-6 * (1.0 + fd.abs()),
                        "{fd} {}",
                        g[i].dot(axis)
                    );
                }
            }
        }
    }

    #[test]
    fn the_chord_area_sees_a_spherical_sliver_that_the_spherical_area_misses() {
        // Corners near one great circle, 85 degrees apart at the ends: the
        // spherical triangle is a sliver, its chord triangle is not.
        let at = |deg: f64, z: f64| {
            let t = deg.to_radians();
            DVec3::new(t.cos(), t.sin(), z).normalize()
        };
        let sliver = [at(0.0, 0.0), at(85.0, 0.0), at(40.0, 0.02)];
        assert_eq!(orient_origin(sliver[0], sliver[1], sliver[2]), 1);
        let sph = crate::visibility::spherical_area(sliver[0], sliver[1], sliver[2]);
        let chord = chord_area(&sliver);
        assert!(chord > 5.0 * sph, "{chord} {sph}");
        let area_only = |chord| Weights {
            angle: 0.0,
            chord,
            ..Weights::from_area_weight(1.0)
        };
        let r = FaceRef::new([0.5; 3], sph / FOUR_PI);
        // With its spherical area it has its share; the chord area says it is too large.
        let (spherical, chordal) = (
            face_energy(&sliver, &r, area_only(0.0)),
            face_energy(&sliver, &r, area_only(FINAL_CHORD)),
        );
        assert!((spherical - r.share).abs() < 1e-12 * r.share, "{spherical}");
        assert!(chordal > 3.0 * spherical, "{chordal} {spherical}");
        // A small face of ordinary shape: the two agree to its size squared.
        let small = [at(10.0, 0.0), at(10.5, 0.0), at(10.25, 0.005)];
        let r = FaceRef::new([0.5; 3], 1e-6);
        let (a, b) = (
            face_energy(&small, &r, area_only(0.0)),
            face_energy(&small, &r, area_only(FINAL_CHORD)),
        );
        assert!((a - b).abs() < 1e-4 * a, "{a} {b}");
        // The Newton step's gradient is the gradient's.
        let (t1, t2) = sliver[0].any_orthonormal_pair();
        let w = Weights {
            chord: FINAL_CHORD,
            ..Weights::from_area_weight(0.99)
        };
        let r = FaceRef::new(reference_cots(DVec3::ZERO, DVec3::X, DVec3::Y, 0.01), 0.01);
        let (e, g, _) = face_newton_first(&sliver, &r, w, t1, t2).unwrap();
        let (e1, g1) = face_gradient(&sliver, &r, w).unwrap();
        assert!((e - e1).abs() < 1e-14 * e && (g - g1[0]).length() < 1e-12 * g.length());
    }

    #[test]
    fn term_weights_count_each_face_once_for_angles_and_by_root_share_for_area() {
        let shares = [0.5, 0.125, 0.02, 0.355];
        let mut refs: Vec<FaceRef> = shares.iter().map(|&s| FaceRef::new([0.5; 3], s)).collect();
        // Only faces 0, 1 and 3: face 2 keeps its share weights.
        term_weights(&mut refs, [0usize, 1, 3].into_iter());
        let root: f64 = [0.5f64, 0.125, 0.355].iter().map(|s| s.sqrt()).sum();
        for f in [0, 1, 3] {
            assert_eq!(refs[f].angle_weight, 1.0 / 3.0);
            assert!((refs[f].area_weight - shares[f].sqrt() / root).abs() < 1e-15);
            assert_eq!(refs[f].share, shares[f]);
        }
        assert_eq!(refs[2], FaceRef::new([0.5; 3], 0.02));
        let total: f64 = [0, 1, 3].iter().map(|&f| refs[f].area_weight).sum();
        assert!((total - 1.0).abs() < 1e-15);
        // A face's energy is its angle term times its angle weight plus its
        // area term times its area weight: here a similar face blown up 4 times.
        let p = tri();
        let sph = crate::visibility::spherical_area(p[0], p[1], p[2]);
        let cot = reference_cots(p[0], p[1], p[2], 0.01);
        let r = FaceRef {
            angle_weight: 0.25,
            area_weight: 0.5,
            ..FaceRef::new(cot, sph / (4.0 * FOUR_PI))
        };
        let w = Weights::from_area_weight(0.5);
        let (f, _, _) = w.angle_term(1.0);
        let expected = 0.25 * w.angle * f + 0.5 * w.area * 0.5 * (4.0 + 0.25);
        assert!(
            (face_energy(&p, &r, w) - expected).abs() < 1e-9,
            "{} {expected}",
            face_energy(&p, &r, w)
        );
    }

    #[test]
    fn newton_hessian_of_the_angle_term_matches_finite_differences() {
        let p = tri();
        let r = FaceRef::new(
            reference_cots(DVec3::ZERO, DVec3::X, DVec3::new(0.3, 0.8, 0.0), 0.01),
            0.3,
        );
        for (square, log) in [(0.0, 0.0), (1.5, 0.0), (0.0, 1.0), (1.5, 0.5)] {
            let w = Weights {
                angle: 1.0,
                area: 0.0,
                product: 0.0,
                square,
                log,
                chord: 0.0,
                power: 1.0,
            };
            newton_hessian_matches(p, r, w);
        }
    }

    fn newton_hessian_matches(p: [DVec3; 3], r: FaceRef, w: Weights) {
        let (t1, t2) = p[0].any_orthonormal_pair();
        let (e, g, h) = face_newton_first(&p, &r, w, t1, t2).unwrap();
        let (e1, g1) = face_gradient(&p, &r, w).unwrap();
        assert!((e - e1).abs() < 1e-14 && (g - g1[0]).length() < 1e-12);
        // Euclidean second derivatives of the energy along t1, t2 (moving p0 off the sphere).
        let hd = 1e-5;
        let grad_at = |d: DVec3| {
            let mut q = p;
            q[0] += d;
            face_gradient(&q, &r, w).unwrap().1[0]
        };
        let fd =
            |a: DVec3, b: DVec3| (grad_at(hd * b).dot(a) - grad_at(-hd * b).dot(a)) / (2.0 * hd);
        for (x, y) in [(fd(t1, t1), h[0]), (fd(t1, t2), h[1]), (fd(t2, t2), h[2])] {
            assert!((x - y).abs() < 1e-5 * (1.0 + x.abs()), "{x} {y}");
        }
    }

    #[test]
    fn the_series_of_the_spherical_area_agrees_with_atan2() {
        // Within two units in the last place of atan2 over the range where
        // the series is used, and exactly atan2 beyond it.
        let mut worst: f64 = 0.0;
        for i in 0..20_000 {
            let den = 0.5 + (i % 7) as f64;
            let x = SERIES_BELOW * (i as f64 / 20_000.0).powi(3);
            let num = x * den;
            let (a, b) = (spherical_area(num, den), 2.0 * num.atan2(den));
            if b > 0.0 {
                worst = worst.max((a - b).abs() / (b * f64::EPSILON));
            } else {
                assert_eq!(a, b);
            }
        }
        assert!(worst <= 2.0, "{worst} ulp");
        for (num, den) in [(0.5, 1.0), (1.0, -0.5), (0.0, -1.0), (1e-300, 1.0)] {
            let b = 2.0 * f64::atan2(num, den);
            assert!((spherical_area(num, den) - b).abs() <= 2.0 * f64::EPSILON * b.abs());
        }
    }

    #[test]
    fn minimal_for_a_scaled_copy() {
        // A sphere face that is a scaled copy of its reference, with its
        // share of the sphere, has the least energy: 1 per unit share.
        let p = tri();
        let (num, den) = (
            p[0].dot(p[1].cross(p[2])),
            1.0 + p[0].dot(p[1]) + p[1].dot(p[2]) + p[2].dot(p[0]),
        );
        let share = 2.0 * num.atan2(den) / (4.0 * std::f64::consts::PI);
        let r = FaceRef::new(
            reference_cots(p[0] * 3.0, p[1] * 3.0, p[2] * 3.0, 0.01),
            share,
        );
        let w = Weights::from_area_weight(0.5);
        let e = face_energy(&p, &r, w);
        assert!(
            (e - share * (w.angle + w.area + w.product)).abs() < 1e-12,
            "{e}"
        );
        // Flipped: infinite.
        let q = [p[0], p[2], p[1]];
        assert_eq!(face_energy(&q, &r, w), f64::INFINITY);
        assert!(face_gradient(&q, &r, w).is_none());
    }

    #[test]
    fn a_face_of_half_the_sphere_is_finite() {
        // Three points on a great circle, positive in exact arithmetic:
        // half the sphere.
        let p = [
            DVec3::X,
            DVec3::Y,
            DVec3::new(-1.0, -1e-17, 0.0).normalize(),
        ];
        let r = FaceRef::new([0.5; 3], 0.5);
        if orient_origin(p[0], p[1], p[2]) == 1 {
            let e = face_energy(&p, &r, Weights::from_area_weight(1.0));
            assert!(e.is_finite());
        }
    }

    /// `f` of the area weight changes by at most `most` over each step of
    /// 1/1000 from 0 to 1 (continuous, with a bounded slope).
    fn assert_steps_at_most(f: fn(f64) -> f64, most: f64) {
        for i in 0..1000 {
            let (a, b) = (i as f64 / 1000.0, (i + 1) as f64 / 1000.0);
            assert!((f(a) - f(b)).abs() <= most, "{a}");
        }
    }

    #[test]
    fn the_square_of_the_angle_term_is_the_balanced_energys() {
        // 1 at the balanced weight, none for angles alone or for the
        // authalic weight, continuous in between.
        assert_eq!(angle_square(0.75), 1.0);
        assert_eq!(angle_square(crate::options::BALANCED_AREA_WEIGHT), 1.0);
        assert_eq!(angle_square(0.0), 0.0);
        assert_eq!(angle_square(0.95), 0.0);
        assert_eq!(angle_square(0.97), 0.0);
        assert_eq!(Weights::from_area_weight(0.97).square, 0.0);
        // Slopes 4/3 below 0.75 and 10 from 0.85 to 0.95.
        assert_steps_at_most(angle_square, 0.0101);
        // A needle costs more with it, a similarity the same.
        let p = tri();
        let r = FaceRef::new(
            reference_cots(DVec3::ZERO, DVec3::X, DVec3::new(0.5, 0.8, 0.0), 0.01),
            0.3,
        );
        let w = Weights::from_area_weight(0.75);
        assert!(face_energy(&p, &r, w) > face_energy(&p, &r, Weights { square: 0.0, ..w }));
    }

    #[test]
    fn the_logarithm_of_the_angle_term_is_the_authalic_energys() {
        // None up to 0.95 (the balanced energy and its coarse levels), all
        // from 0.97 on (the authalic 0.99), continuous in between.
        assert_eq!(angle_log(0.0), 0.0);
        assert_eq!(angle_log(crate::options::BALANCED_AREA_WEIGHT), 0.0);
        assert_eq!(angle_log(0.95), 0.0);
        assert!((angle_log(0.96) - 0.5).abs() < 1e-12);
        assert_eq!(angle_log(0.97), 1.0);
        assert_eq!(Weights::from_area_weight(0.99).log, 1.0);
        // Slope 50 from 0.95 to 0.97.
        assert_steps_at_most(angle_log, 0.0501);
        // A similarity costs the same (f(1) = 1); a stretched face less
        // than with m, and more than a similarity.
        let p = tri();
        let share = 0.3;
        let similar = FaceRef::new(reference_cots(p[0], p[1], p[2], 0.01), share);
        let plain = Weights {
            log: 0.0,
            ..Weights::from_area_weight(0.99)
        };
        let log = Weights::from_area_weight(0.99);
        let (a, b) = (
            face_energy(&p, &similar, log),
            face_energy(&p, &similar, plain),
        );
        assert!((a - b).abs() < 1e-12 * b, "{a} {b}");
        let stretched = FaceRef::new(
            reference_cots(DVec3::ZERO, DVec3::X, DVec3::new(0.5, 0.05, 0.0), 0.01),
            share,
        );
        let (a, b) = (
            face_energy(&p, &stretched, log),
            face_energy(&p, &stretched, plain),
        );
        assert!(a < b && a > share * (log.angle + log.area), "{a} {b}");
    }

    #[test]
    fn regularized_cotangents_are_a_triangle() {
        let c = reference_cots(
            DVec3::ZERO,
            DVec3::X,
            DVec3::new(0.5, 1e-9, 0.0),
            3f64.to_radians(),
        );
        // The angles sum to pi.
        let sum: f64 = c
            .iter()
            .map(|&x| (1.0 / x).atan().rem_euclid(std::f64::consts::PI))
            .sum();
        assert!((sum - std::f64::consts::PI).abs() < 1e-9, "{sum}");
        assert_eq!(
            reference_cots(DVec3::ZERO, DVec3::X, DVec3::X, 0.05),
            [1.0 / 3f64.sqrt(); 3]
        );
    }
}
