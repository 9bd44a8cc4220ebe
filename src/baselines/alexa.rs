//! Alexa's spherical relaxation ("Merging polyhedral shapes with scattered
//! features", SMI 1999 / The Visual Computer 2000), the baseline of the
//! paper's Table I.
//!
//! What is implemented (the method as the paper under reproduction
//! describes it, section II; the constants are ours and are listed below):
//! 1. Start from the radial projection of the PCA-normalized mesh (Kent et al.).
//! 2. Relaxation: every vertex is placed at the barycenter (plain average)
//!    of its neighbours, then renormalized onto the unit sphere:
//!    `v <- normalize(sum of the neighbours / valence)`. Sweeps are
//!    Gauss-Seidel in vertex order (each vertex sees the neighbours already
//!    moved in the same sweep), which is deterministic and converges about
//!    twice as fast as simultaneous (Jacobi) updates to the same fixed point.
//! 3. Anchors: left alone, this relaxation drifts to a collapse (all
//!    vertices into one point), so [`ANCHORS`] vertices are held fixed: the
//!    vertices whose projections lie farthest along +x, -x, +y, -y, +z, -z
//!    (the principal axes of the normalized mesh; ties to the lowest index),
//!    which no open hemisphere contains, so the anchored relaxation cannot
//!    collapse.
//! 4. Re-placement of the anchors: fixed anchors cannot follow the
//!    relaxation and cause fold-overs around themselves. A phase ends when
//!    the sweeps converge or after [`PHASE_ITERATIONS`] sweeps; the embedding
//!    is then checked exactly. If some face is not positive, the anchors are
//!    re-placed: the current ones are released (they relax like every other
//!    vertex from then on) and a new set is chosen by the same rule on the
//!    current embedding, among vertices that have never been anchors. A
//!    valid embedding keeps its anchors until it converges.
//! 5. Convergence: the largest displacement of any vertex in one sweep
//!    (chord length on the unit sphere) falls below [`TOLERANCE`].
//!    `opts.alexa_iterations` bounds the total number of sweeps.
//! 6. The result is checked with exact predicates: success only when every
//!    face is positive against the origin (`orient_origin == 1`) and the
//!    faces cover the sphere once; otherwise `DidNotConverge` with the
//!    number of flipped and degenerate faces. A valid embedding reached when
//!    the sweep budget runs out (not converged) is returned as a success: it
//!    is a valid map; [`AlexaStats::converged`] tells the two apart.
//!
//! The original paper's text was not available to us; points 3 and 4 (how
//! many anchors, which vertices, when and how they are re-placed) are our
//! reading of the published description ("fix several vertices (anchors)",
//! "re-place the anchors after a number of iterations"), not a transcription.

use glam::DVec3;

use crate::adjacency::{Neighbours, VertexFaces};
use crate::error::{Result, Status, err};
use crate::options::Options;
use crate::predicates::orient_origin;
use crate::progress::{Progress, Stage};
use crate::visibility::covering_degree;

/// Number of anchors (one per signed principal axis).
pub const ANCHORS: usize = 6;
/// Largest number of sweeps with one set of anchors before the embedding is checked.
pub const PHASE_ITERATIONS: u32 = 1000;
/// Convergence: the largest displacement in one sweep, in unit-sphere units.
pub const TOLERANCE: f64 = 1e-9;
/// Vertex updates between two progress reports.
const REPORT_WORK: u64 = 200_000;

/// What a run of the relaxation did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct AlexaStats {
    /// Sweeps performed.
    pub iterations: u32,
    /// Times the anchors were re-placed.
    pub replacements: u32,
    /// Whether the last phase converged (displacement below [`TOLERANCE`]).
    pub converged: bool,
    /// Largest displacement of the last sweep.
    pub last_movement: f64,
    /// Faces not positive at the end (flipped, degenerate), and the covering degree.
    pub flipped: usize,
    pub degenerate: usize,
    pub degree: i64,
}

/// Maps the PCA-normalized, outward-wound mesh. Fails with `DidNotConverge`
/// (naming the flipped-face count) rather than returning a map with flips.
pub fn alexa(
    positions: &[DVec3],
    tris: &[[u32; 3]],
    opts: &Options,
    progress: &mut Progress,
) -> Result<Vec<DVec3>> {
    alexa_with_stats(positions, tris, opts, progress).map(|(s, _)| s)
}

/// [`alexa`], with what the relaxation did.
pub fn alexa_with_stats(
    positions: &[DVec3],
    tris: &[[u32; 3]],
    opts: &Options,
    progress: &mut Progress,
) -> Result<(Vec<DVec3>, AlexaStats)> {
    let n = positions.len();
    let (offsets, nbrs) = adjacency(n, tris);
    let has_nbrs = |v: usize| offsets[v + 1] > offsets[v];

    // 1. Radial projection. A vertex at the origin gets a provisional
    // direction; it is never an anchor, so the first sweep moves it.
    let mut sphere: Vec<DVec3> = positions
        .iter()
        .map(|&p| {
            if p.length_squared() > 0.0 {
                p.normalize()
            } else {
                DVec3::Z
            }
        })
        .collect();
    let at_origin: Vec<bool> = positions.iter().map(|p| *p == DVec3::ZERO).collect();

    // 3. Anchors.
    let referenced = (0..n).filter(|&v| has_nbrs(v)).count();
    let count = ANCHORS.min(referenced);
    let mut ever = at_origin.clone();
    let mut is_anchor = vec![false; n];
    for v in choose_anchors(&sphere, &offsets, &ever, count) {
        is_anchor[v] = true;
        ever[v] = true;
    }

    let mut stats = AlexaStats::default();
    let max = opts.alexa_iterations;
    let mut phase = 0u32;
    let mut work = 0u64;
    progress.report(Stage::Baseline, 0.0)?;
    while stats.iterations < max {
        // 2. One Gauss-Seidel sweep.
        let mut largest = 0.0f64;
        for v in 0..n {
            if is_anchor[v] {
                continue;
            }
            let (lo, hi) = (offsets[v] as usize, offsets[v + 1] as usize);
            if lo == hi {
                continue;
            }
            let sum: DVec3 = nbrs[lo..hi].iter().map(|&u| sphere[u as usize]).sum();
            let len = sum.length();
            if !(len > 1e-300) {
                continue; // neighbours balanced around the origin: no direction
            }
            let next = sum / len;
            largest = largest.max((next - sphere[v]).length_squared());
            sphere[v] = next;
        }
        stats.iterations += 1;
        stats.last_movement = largest.sqrt();
        phase += 1;
        work += nbrs.len() as u64 + n as u64;
        if work >= REPORT_WORK {
            work = 0;
            progress.report(Stage::Baseline, stats.iterations as f64 / max as f64)?;
        }
        stats.converged = stats.last_movement < TOLERANCE;
        if !(stats.converged || phase >= PHASE_ITERATIONS) {
            continue;
        }
        // End of a phase: check exactly.
        phase = 0;
        let (flipped, degenerate, degree) = check(&sphere, tris);
        if flipped + degenerate == 0 && degree == 1 {
            if stats.converged {
                break;
            }
            continue;
        }
        // 4. Re-place the anchors.
        let mut fresh = choose_anchors(&sphere, &offsets, &ever, count);
        if fresh.len() < count {
            // every vertex has been an anchor (tiny meshes): allow repeats
            let none = at_origin.clone();
            fresh = choose_anchors(&sphere, &offsets, &none, count);
        }
        let mut current: Vec<usize> = (0..n).filter(|&v| is_anchor[v]).collect();
        let mut next = fresh.clone();
        current.sort_unstable();
        next.sort_unstable();
        if current == next {
            break; // nothing left to re-place (tiny meshes): the state is final
        }
        is_anchor.iter_mut().for_each(|a| *a = false);
        for v in fresh {
            is_anchor[v] = true;
            ever[v] = true;
        }
        stats.replacements += 1;
        stats.converged = false;
    }
    progress.report(Stage::Baseline, 1.0)?;

    // 6. The exact check.
    let (flipped, degenerate, degree) = check(&sphere, tris);
    stats.flipped = flipped;
    stats.degenerate = degenerate;
    stats.degree = degree;
    if flipped + degenerate > 0 || degree != 1 {
        let first = tris.iter().position(|t| {
            orient_origin(
                sphere[t[0] as usize],
                sphere[t[1] as usize],
                sphere[t[2] as usize],
            ) != 1
        });
        return err(
            Status::DidNotConverge,
            format!(
                "alexa: after {} relaxation sweeps ({}, anchors re-placed {} times), {flipped} faces flipped and {degenerate} degenerate of {}{}, covering degree {degree}",
                stats.iterations,
                if stats.converged {
                    "converged".to_string()
                } else {
                    format!(
                        "not converged, last displacement {:.3e}",
                        stats.last_movement
                    )
                },
                stats.replacements,
                tris.len(),
                first
                    .map(|f| format!(" (first: face {f})"))
                    .unwrap_or_default(),
            ),
        );
    }
    Ok((sphere, stats))
}

/// Flipped faces, degenerate faces (exact), and the covering degree.
fn check(sphere: &[DVec3], tris: &[[u32; 3]]) -> (usize, usize, i64) {
    let (mut flipped, mut degenerate) = (0, 0);
    for t in tris {
        match orient_origin(
            sphere[t[0] as usize],
            sphere[t[1] as usize],
            sphere[t[2] as usize],
        ) {
            1 => {}
            0 => degenerate += 1,
            _ => flipped += 1,
        }
    }
    (flipped, degenerate, covering_degree(sphere, tris).0)
}

/// Compressed neighbour lists (sorted, without repeats) from the triangles:
/// the rows' offsets and the neighbours.
fn adjacency(n: usize, tris: &[[u32; 3]]) -> (Vec<u32>, Vec<u32>) {
    let nb = Neighbours::new(&VertexFaces::new(n, tris), tris);
    (nb.offsets().to_vec(), nb.flat().to_vec())
}

/// Up to `count` vertices, one per signed axis in the order +x, -x, +y, -y,
/// +z, -z: the vertex with a neighbour, not excluded and not already chosen,
/// whose point lies farthest along that axis (ties to the lowest index).
fn choose_anchors(
    sphere: &[DVec3],
    offsets: &[u32],
    excluded: &[bool],
    count: usize,
) -> Vec<usize> {
    let dirs = [
        DVec3::X,
        -DVec3::X,
        DVec3::Y,
        -DVec3::Y,
        DVec3::Z,
        -DVec3::Z,
    ];
    let mut chosen: Vec<usize> = Vec::with_capacity(count);
    for d in dirs.iter().take(count) {
        let mut best: Option<(f64, usize)> = None;
        for (v, p) in sphere.iter().enumerate() {
            if excluded[v] || offsets[v + 1] == offsets[v] || chosen.contains(&v) {
                continue;
            }
            let s = p.dot(*d);
            if best.is_none_or(|(b, _)| s > b) {
                best = Some((s, v));
            }
        }
        if let Some((_, v)) = best {
            chosen.push(v);
        }
    }
    chosen
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::certify::certify;
    use crate::normalize::pca_normalize;
    use crate::shapes;

    fn normalized(s: &shapes::Shape) -> Vec<DVec3> {
        let mut p = s.positions.clone();
        pca_normalize(&mut p, None);
        p
    }

    #[test]
    fn blob_is_mapped_and_certified() {
        let s = shapes::noisy_blob(2);
        let p = normalized(&s);
        let (sphere, stats) =
            alexa_with_stats(&p, &s.triangles, &Options::default(), &mut Progress::none()).unwrap();
        certify(&sphere, &s.triangles).unwrap();
        assert!(stats.converged, "{stats:?}");
        assert!(stats.iterations > 1 && stats.iterations <= Options::default().alexa_iterations);
        // the anchored relaxation moved the free vertices off the projection
        let moved = sphere
            .iter()
            .zip(&p)
            .filter(|(q, o)| (**q - o.normalize()).length() > 1e-3)
            .count();
        assert!(moved > p.len() / 2, "{moved}");
    }

    #[test]
    fn starfish_is_mapped_validly_or_refused() {
        let s = shapes::twisted_starfish(3);
        let p = normalized(&s);
        match alexa(&p, &s.triangles, &Options::default(), &mut Progress::none()) {
            Ok(sphere) => {
                certify(&sphere, &s.triangles).unwrap();
            }
            Err(e) => {
                assert_eq!(e.status, Status::DidNotConverge);
                assert!(e.message.contains("faces flipped"), "{}", e.message);
            }
        }
    }

    #[test]
    fn a_small_budget_is_never_a_success_with_flips() {
        // Two sweeps cannot untangle the starfish's radial projection.
        let s = shapes::twisted_starfish(3);
        let p = normalized(&s);
        let opts = Options {
            alexa_iterations: 2,
            ..Options::default()
        };
        let e = alexa(&p, &s.triangles, &opts, &mut Progress::none()).unwrap_err();
        assert_eq!(e.status, Status::DidNotConverge);
        // the message names the exact counts on the final state
        let msg = &e.message;
        let num = |key: &str| -> usize {
            let i = msg.find(key).unwrap();
            msg[..i].split_whitespace().last().unwrap().parse().unwrap()
        };
        let (flipped, degenerate) = (num(" faces flipped"), num(" degenerate"));
        assert!(flipped + degenerate > 0, "{}", e.message);
    }

    #[test]
    fn cancellation_stops_promptly() {
        let s = shapes::noisy_blob(2);
        let p = normalized(&s);
        let mut calls = 0;
        let mut cb = |_f: f64, stage: Stage| {
            assert_eq!(stage, Stage::Baseline);
            calls += 1;
            calls > 1
        };
        let e = alexa(
            &p,
            &s.triangles,
            &Options::default(),
            &mut Progress::new(&mut cb),
        )
        .unwrap_err();
        assert_eq!(e.status, Status::Cancelled);
        assert_eq!(calls, 2);
    }

    #[test]
    fn anchors_are_extremal_and_distinct() {
        let (p, t) = shapes::icosphere(1);
        let (offsets, _) = adjacency(p.len(), &t);
        let a = choose_anchors(&p, &offsets, &vec![false; p.len()], ANCHORS);
        assert_eq!(a.len(), ANCHORS);
        let dirs = [
            DVec3::X,
            -DVec3::X,
            DVec3::Y,
            -DVec3::Y,
            DVec3::Z,
            -DVec3::Z,
        ];
        for (k, d) in dirs.iter().enumerate() {
            let best = (0..p.len())
                .filter(|u| !a[..k].contains(u))
                .map(|u| p[u].dot(*d))
                .fold(f64::MIN, f64::max);
            assert_eq!(p[a[k]].dot(*d), best, "anchor {k}");
        }
        let mut s = a.clone();
        s.sort();
        s.dedup();
        assert_eq!(s.len(), ANCHORS);
    }
}
