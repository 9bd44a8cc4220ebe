//! Step 4: the visibility check and the radial projection (eq. 4), and the
//! fallback that guarantees a valid base embedding when flattening alone
//! does not reach visibility.
//!
//! "Visible" is defined exactly: after the PCA of step 3 the centroid is the
//! origin, and a face (a, b, c), outward wound, is visible when the exact
//! predicate `orient(0, a, b, c)` is positive. All faces visible means the
//! radial projection is a local homeomorphism on every face; it is a
//! bijection when, in addition, the projected faces cover the sphere once
//! (their spherical areas add up to 4 pi). Both are checked after the
//! projection, on the rounded unit vectors themselves.

use std::collections::BTreeSet;

use glam::DVec3;

use crate::mesh::NONE;
use crate::predicates::{det_origin, orient_origin};
use crate::progressive::ProgressiveMesh;

/// Faces (indices into `tris`) that are not strictly visible from the origin.
pub fn invisible_faces(positions: &[DVec3], tris: &[[u32; 3]]) -> Vec<u32> {
    tris.iter()
        .enumerate()
        .filter(|(_, t)| {
            orient_origin(
                positions[t[0] as usize],
                positions[t[1] as usize],
                positions[t[2] as usize],
            ) <= 0
        })
        .map(|(f, _)| f as u32)
        .collect()
}

/// Eq. (4): `p / |p|` for every listed point (all when `None`).
pub fn project(positions: &mut [DVec3], which: Option<&[u32]>) {
    let f = |p: DVec3| {
        if p.length_squared() > 0.0 {
            p.normalize()
        } else {
            DVec3::Z
        }
    };
    match which {
        Some(w) => {
            for &i in w {
                positions[i as usize] = f(positions[i as usize]);
            }
        }
        None => {
            for p in positions.iter_mut() {
                *p = f(*p);
            }
        }
    }
}

/// Signed area of the spherical triangle (a, b, c) on the unit sphere
/// (Van Oosterom & Strackee: `2 atan2(N, D)`, `N = det(a, b, c)`, `D = 1 +
/// a.b + b.c + c.a`): positive for counter-clockwise seen from outside.
/// Its sign is that of the exact orientation: where the floating-point
/// `N` is too small to trust, its sign is the exact predicate's
/// ([`det_origin`]), and a face of zero orientation has no area. Without
/// it, a positive face of nearly half the sphere (its corners near one
/// great circle, `D < 0`) whose `N` rounded to a negative number came out
/// as -2 pi instead of 2 pi, and the covering degree of a valid map as 0.
pub fn spherical_area(a: DVec3, b: DVec3, c: DVec3) -> f64 {
    let (det, sign) = det_origin(a, b, c);
    let num = match sign {
        1 => det.abs(),
        -1 => -det.abs(),
        _ => return 0.0,
    };
    let den = 1.0 + a.dot(b) + b.dot(c) + c.dot(a);
    2.0 * num.atan2(den)
}

/// How many times the projected faces cover the sphere (rounded), from the
/// sum of their signed spherical areas.
pub fn covering_degree(sphere: &[DVec3], tris: &[[u32; 3]]) -> (i64, f64) {
    let total: f64 = tris
        .iter()
        .map(|t| {
            spherical_area(
                sphere[t[0] as usize],
                sphere[t[1] as usize],
                sphere[t[2] as usize],
            )
        })
        .sum();
    ((total / (4.0 * std::f64::consts::PI)).round() as i64, total)
}

/// A point from which every face is strictly visible (exact check), if the
/// central-cut ellipsoid method finds one: the kernel of the closed surface
/// is { x : n_f . (x - a_f) < 0 for every face f }, a 3-variable linear
/// feasibility problem. `None` means none was found (the kernel is empty or
/// thinner than the method resolves in its iteration budget).
pub fn kernel_point(local: &[DVec3], tris: &[[u32; 3]]) -> Option<DVec3> {
    let planes: Vec<(DVec3, f64)> = tris
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|v| local[v as usize]);
            let n = (b - a).cross(c - a).normalize_or_zero();
            (n, n.dot(a))
        })
        .collect();
    let mut c = DVec3::ZERO;
    let mut p = glam::DMat3::from_diagonal(DVec3::splat(4.0)); // ball of radius 2
    let shift = |c: DVec3| -> Vec<DVec3> { local.iter().map(|&q| q - c).collect() };
    for _ in 0..3000 {
        let (mut worst, mut wf) = (f64::NEG_INFINITY, 0);
        for (f, &(n, d)) in planes.iter().enumerate() {
            let g = n.dot(c) - d;
            if g > worst {
                worst = g;
                wf = f;
            }
        }
        if worst < 0.0 {
            let bad = invisible_faces(&shift(c), tris);
            match bad.first() {
                None => {
                    // All faces visible: the radial map from c is a branched
                    // covering; require degree 1 (no branch points) as step 4 does.
                    let mut s = shift(c);
                    project(&mut s, None);
                    return (invisible_faces(&s, tris).is_empty()
                        && covering_degree(&s, tris).0 == 1)
                        .then_some(c);
                }
                Some(&f) => wf = f as usize,
            }
        }
        let a = planes[wf].0;
        let pa = p * a;
        let q = a.dot(pa);
        if q.is_nan() || q <= 1e-300 {
            return None;
        }
        let b = pa / q.sqrt();
        c -= b / 4.0;
        p = (p - glam::DMat3::from_cols(b * b.x, b * b.y, b * b.z) * 0.5) * (9.0 / 8.0);
        if p.determinant() < 1e-36 {
            return None;
        }
    }
    None
}

/// The fallback of step 4. Collapses edges at the faces of the current level
/// of `pm` that fail visibility for `positions` (indexed by original vertex
/// id; the kept vertex of a collapse stays where it is), until every face is
/// visible and the projection covers the sphere once. Each collapse keeps the
/// mesh a simplicial sphere (link condition), so this always ends, at the
/// latest at a tetrahedron; a tetrahedron that is still not visible (an
/// inverted one) gets the corners of a regular tetrahedron. Returns the
/// number of collapses made. On return, `positions` of the alive vertices
/// are on the unit sphere and the level is a valid spherical embedding.
pub fn fallback(pm: &mut ProgressiveMesh, positions: &mut [DVec3]) -> usize {
    let is_hidden = |pm: &ProgressiveMesh, positions: &[DVec3], f: u32| {
        let t = pm.tri(f).map(|v| positions[v as usize]);
        orient_origin(t[0], t[1], t[2]) <= 0
    };
    let all_hidden = |pm: &ProgressiveMesh, positions: &[DVec3]| -> BTreeSet<u32> {
        (0..pm.face_count() as u32)
            .filter(|&f| pm.is_face_alive(f) && is_hidden(pm, positions, f))
            .collect()
    };
    let mut collapses = 0;
    let mut kernel_tried_at = None;
    // Faces hidden from the origin, kept up to date locally after each collapse.
    let mut hidden = all_hidden(pm, positions);
    loop {
        if hidden.is_empty() {
            // Project, then verify on the rounded unit vectors themselves.
            let sub = pm.extract();
            for &v in &sub.vertices {
                let p = positions[v as usize];
                positions[v as usize] = if p.length_squared() > 0.0 {
                    p.normalize()
                } else {
                    DVec3::Z
                };
            }
            let local: Vec<DVec3> = sub
                .vertices
                .iter()
                .map(|&v| positions[v as usize])
                .collect();
            let bad = invisible_faces(&local, &sub.tris);
            if bad.is_empty() && covering_degree(&local, &sub.tris).0 == 1 {
                return collapses;
            }
            hidden = bad.iter().map(|&f| sub.faces[f as usize]).collect();
        }
        // Now and then (after 0, 1, 2, 4, 8, ... collapses), on meshes small
        // enough for it to be cheap, look for another centre that sees every face.
        if (collapses == 0 || collapses.is_power_of_two())
            && kernel_tried_at != Some(collapses)
            && pm.alive_faces() <= 20_000
        {
            kernel_tried_at = Some(collapses);
            let sub = pm.extract();
            let raw: Vec<DVec3> = sub
                .vertices
                .iter()
                .map(|&v| positions[v as usize])
                .collect();
            if let Some(c) = kernel_point(&raw, &sub.tris) {
                for &v in &sub.vertices {
                    positions[v as usize] -= c;
                }
                hidden = all_hidden(pm, positions);
                continue;
            }
        }
        if pm.alive_vertices() <= 4 {
            regular_tetrahedron(pm, &pm.extract(), positions);
            return collapses;
        }
        // Among the collapses of the edges of hidden faces, take the one that
        // hides the fewest faces around the kept vertex afterwards (the kept
        // vertex stays where it is), then the shortest. With no hidden face
        // (the fault is the covering degree), any valid collapse.
        let mut best: Option<(i64, f64, u32, u32)> = None;
        for &f in hidden.iter().take(256) {
            let t = pm.tri(f);
            for i in 0..3 {
                for (removed, kept) in [(t[i], t[(i + 1) % 3]), (t[(i + 1) % 3], t[i])] {
                    if !pm.can_collapse(removed, kept) {
                        continue;
                    }
                    let score = collapse_score(pm, positions, removed, kept);
                    let len =
                        (positions[removed as usize] - positions[kept as usize]).length_squared();
                    if best.is_none_or(|b| (score, len) < (b.0, b.1)) {
                        best = Some((score, len, removed, kept));
                    }
                }
            }
        }
        let (removed, kept) = match best {
            Some((_, _, r, k)) => (r, k),
            None => pm
                .any_collapse()
                .expect("a simplicial sphere with more than 4 vertices has a collapsible edge"),
        };
        let c = pm.collapse(removed, kept);
        collapses += 1;
        for d in c.dead {
            hidden.remove(&d);
        }
        for &f in pm.faces_of(kept) {
            if is_hidden(pm, positions, f) {
                hidden.insert(f);
            } else {
                hidden.remove(&f);
            }
        }
    }
}

/// Change in the number of faces hidden from the origin around `removed`
/// and `kept` if `removed` collapses into `kept` (which stays in place).
/// Orientation against the origin does not change when a vertex is scaled
/// positively, so the unprojected positions give the projected signs.
fn collapse_score(pm: &ProgressiveMesh, positions: &[DVec3], removed: u32, kept: u32) -> i64 {
    let hidden = |t: [u32; 3], sub: Option<(u32, u32)>| {
        let p = t.map(|v| match sub {
            Some((from, to)) if v == from => positions[to as usize],
            _ => positions[v as usize],
        });
        (orient_origin(p[0], p[1], p[2]) <= 0) as i64
    };
    // The faces of `kept` that do not touch `removed` are the same before
    // and after: they add as much to both counts, so they are not counted.
    let mut change = 0;
    for &f in pm.faces_of(removed) {
        let t = pm.tri(f);
        change -= hidden(t, None);
        if !t.contains(&kept) {
            change += hidden(t, Some((removed, kept)));
        }
    }
    change
}

fn regular_tetrahedron(
    pm: &ProgressiveMesh,
    sub: &crate::progressive::SubMesh,
    positions: &mut [DVec3],
) {
    debug_assert_eq!(pm.alive_vertices(), 4);
    let corners = [
        DVec3::new(1.0, 1.0, 1.0),
        DVec3::new(1.0, -1.0, -1.0),
        DVec3::new(-1.0, 1.0, -1.0),
        DVec3::new(-1.0, -1.0, 1.0),
    ]
    .map(|p| p.normalize());
    // corners (0, 1, 2) wind counter-clockwise seen from outside: give them
    // to the first face, in its order, and the last corner to the fourth vertex.
    let t = sub.tris[0];
    let fourth = (0..4u32).find(|l| !t.contains(l)).unwrap_or(NONE);
    let order = [t[0], t[1], t[2], fourth];
    for (k, &l) in order.iter().enumerate() {
        positions[sub.vertices[l as usize] as usize] = corners[k];
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shapes;

    #[test]
    fn sphere_is_visible_and_covers_once() {
        let (p, t) = shapes::icosphere(2);
        assert!(invisible_faces(&p, &t).is_empty());
        let (deg, total) = covering_degree(&p, &t);
        assert_eq!(deg, 1);
        assert!((total - 4.0 * std::f64::consts::PI).abs() < 1e-9);
    }

    #[test]
    fn fallback_reaches_a_valid_base_for_a_starfish() {
        let s = shapes::twisted_starfish(3);
        let mut pos = s.positions.clone();
        crate::normalize::pca_normalize(&mut pos, None);
        let mut pm = ProgressiveMesh::new(pos.len(), &s.triangles);
        fallback(&mut pm, &mut pos);
        let sub = pm.extract();
        let local: Vec<DVec3> = sub.vertices.iter().map(|&v| pos[v as usize]).collect();
        assert!(invisible_faces(&local, &sub.tris).is_empty());
        assert_eq!(covering_degree(&local, &sub.tris).0, 1);
    }

    #[test]
    fn inverted_tetrahedron_is_replaced() {
        let s = shapes::tetrahedron();
        let mut pos: Vec<DVec3> = s.positions.iter().map(|p| -*p).collect();
        let mut pm = ProgressiveMesh::new(4, &s.triangles);
        assert_eq!(fallback(&mut pm, &mut pos), 0);
        assert!(invisible_faces(&pos, &s.triangles).is_empty());
    }
}
