//! How the steps are chained. Each step lives in the module named after it:
//!
//! | step | module |
//! |---|---|
//! | validation and connectivity | [`crate::mesh`] |
//! | 1. PCA pose/size normalization | [`crate::normalize`] |
//! | large meshes (from 131,072 vertices): steps 2 to 5 and the final phase in a spatial order | [`crate::order`] |
//! | 2. quadric simplification bounded by Hausdorff `Err` | [`crate::simplify`] (collapses recorded in [`crate::progressive`]) |
//! | 3. curvature-driven flattening, `It` iterations, PCA again | [`crate::flatten`], [`crate::normalize`] |
//! | 4. visibility check, projection (eq. 4), fallback | [`crate::visibility`] |
//! | 5. reinsertion by vertex splits | [`crate::reinsert`] |
//! | beyond the paper: optimization of the embedding, at each level of step 5 and on the full mesh | [`crate::optimize`] |
//! | certificate of the result | [`crate::certify`] |
//! | distortion of the result | [`crate::metrics`] |
//!
//! The baselines ([`crate::baselines`]) share steps 1 and the certificate.

use std::time::Instant;

use glam::DVec3;

use crate::baselines;
use crate::certify::certify;
use crate::error::{MemoryEstimate, Result, Status, probe_memory};
use crate::flatten::{FlattenOptions, flatten};
use crate::mesh::{Mesh, ValidateOptions};
use crate::metrics;
use crate::normalize::{Pose, pca_normalize};
use crate::optimize::{OptimizeOptions, Threads, optimize};
use crate::options::{Method, Options, REBALANCE_ABOVE, REBALANCE_AREA_WEIGHT, RESPREAD_ABOVE};
use crate::order::SpatialOrder;
use crate::predicates::scale_pow2;
use crate::progress::{Progress, Stage};
use crate::reinsert::{
    ReinsertOptions, SPREAD_AREA_WEIGHT, SPREAD_LEVEL_AREA_WEIGHT, coarse_area_weight,
    reinsert_with, retry_coarse_area_weight,
};
use crate::report::{Path, Report};
use crate::simplify::{Simplified, SimplifyOptions, simplify};
use crate::visibility::{covering_degree, fallback, invisible_faces, kernel_point, project};

/// The result of a run: one unit vector per input vertex, and the report.
#[derive(Clone, Debug)]
pub struct Output {
    pub sphere: Vec<DVec3>,
    pub report: Report,
}

/// Validates the arrays and maps them: the simple entry point.
pub fn spherize(
    positions: &[DVec3],
    triangles: &[[u32; 3]],
    opts: &Options,
    progress: &mut Progress,
) -> Result<Output> {
    // Before the copies below: they are part of the estimate.
    admit(opts, positions.len(), triangles.len())?;
    validate_and_map(positions.to_vec(), triangles.to_vec(), opts, progress)
}

/// As [`spherize`], taking the arrays over instead of copying them (the C
/// ABI's entry point, which has converted the caller's arrays already:
/// one copy fewer, 24 bytes per vertex and 12 per face).
pub fn spherize_owned(
    positions: Vec<DVec3>,
    triangles: Vec<[u32; 3]>,
    opts: &Options,
    progress: &mut Progress,
) -> Result<Output> {
    admit(opts, positions.len(), triangles.len())?;
    validate_and_map(positions, triangles, opts, progress)
}

/// The options checked, and the memory of validation and the map (`n`
/// vertices, `m` faces) reserved and given back ([`probe_memory`]).
fn admit(opts: &Options, n: usize, m: usize) -> Result<()> {
    opts.validate()?;
    probe_memory(MemoryEstimate::map(opts), n, m, "mapping")
}

/// Validation, then the map ([`map_mesh`]), of arrays that [`admit`] has
/// let through, both on one pool of the call's threads made after that
/// memory probe: worker threads reserve address space of their own
/// (glibc's per-thread arenas), and under an address-space limit (`ulimit
/// -v`) a probe after them refused a small mesh that fits (the memory
/// test of the command), so the map does not probe again here.
fn validate_and_map(
    positions: Vec<DVec3>,
    triangles: Vec<[u32; 3]>,
    opts: &Options,
    progress: &mut Progress,
) -> Result<Output> {
    let threads = Threads::new(opts.threads)?;
    let t = Instant::now();
    progress.report(Stage::Validate, 0.0)?;
    // Its checks and sorts are parallel.
    let mut mesh = threads.run(|| {
        Mesh::new(
            positions,
            triangles,
            &ValidateOptions {
                ignore_unreferenced: opts.ignore_unreferenced,
            },
        )
    })?;
    // The map does not walk the mesh: the twins were for validation.
    mesh.forget_twins();
    let validate_time = t.elapsed().as_secs_f64();
    let mut out = map_mesh(&mesh, opts, &threads, progress)?;
    out.report.time_validate = validate_time;
    out.report.time_total += validate_time;
    Ok(out)
}

/// Maps an already validated mesh.
pub fn spherize_mesh(mesh: &Mesh, opts: &Options, progress: &mut Progress) -> Result<Output> {
    admit(opts, mesh.vertex_count(), mesh.face_count())?;
    let threads = Threads::new(opts.threads)?;
    map_mesh(mesh, opts, &threads, progress)
}

/// The map of a validated mesh that [`admit`] has let through, on `threads`.
fn map_mesh(
    mesh: &Mesh,
    opts: &Options,
    threads: &Threads,
    progress: &mut Progress,
) -> Result<Output> {
    let start = Instant::now();
    let mut report = Report {
        input_vertices: mesh.vertex_count() as u64,
        input_faces: mesh.face_count() as u64,
        unreferenced_vertices: mesh.unreferenced().len() as u64,
        ..Report::default()
    };
    let tris = mesh.outward_triangles();
    let referenced: Vec<u32> = (0..mesh.vertex_count() as u32)
        .filter(|&v| mesh.is_referenced(v))
        .collect();

    // Step 1.
    let t = Instant::now();
    progress.report(Stage::Normalize, 0.0)?;
    // Exactly rescaled by a power of two first: the map does not depend on
    // the input's units (see `Mesh::unit_positions`).
    let mut normalized = mesh.unit_positions();
    let pose = pca_normalize(&mut normalized, Some(&referenced));
    report.time_normalize = t.elapsed().as_secs_f64();

    // Vertices used by no face: the radial projection of their normalized position.
    let unreferenced: Vec<(u32, DVec3)> = mesh
        .unreferenced()
        .iter()
        .map(|&v| {
            let p = normalized[v as usize];
            let on = if p.length_squared() > 0.0 {
                p.normalize()
            } else {
                DVec3::Z
            };
            (v, on)
        })
        .collect();
    let mut sphere = match opts.method {
        // Large meshes in a spatial order (the map put back in the input's).
        Method::Curvature => match SpatialOrder::of(&normalized, &tris, threads) {
            None => curvature_method(
                mesh,
                &normalized,
                &tris,
                &pose,
                opts,
                threads,
                progress,
                &mut report,
            )?,
            Some(mut order) => {
                let (p, t) = (order.positions(&normalized), order.triangles(&tris));
                // The copy is what the stages read; the original positions
                // were only needed for it (the unreferenced are placed).
                drop(normalized);
                order.forget_rank();
                let s = curvature_method(mesh, &p, &t, &pose, opts, threads, progress, &mut report)
                    .map_err(|e| order.rename(e))?;
                order.restore(&s)
            }
        },
        Method::Alexa => {
            progress.report(Stage::Baseline, 0.0)?;
            baselines::alexa::alexa(&normalized, &tris, opts, progress)?
        }
        Method::Radial => {
            progress.report(Stage::Baseline, 0.0)?;
            baselines::radial::radial(&normalized, &tris)?
        }
    };
    for &(v, p) in &unreferenced {
        sphere[v as usize] = p;
    }

    let t = Instant::now();
    progress.report(Stage::Certify, 0.0)?;
    let d = threads.run(|| {
        certify(&sphere, &tris)?;
        metrics::try_measure(mesh.positions(), &sphere, mesh.triangles())
    })?;
    report.set_distortion(&d);
    report.time_certify = t.elapsed().as_secs_f64();
    progress.report(Stage::Certify, 1.0)?;
    report.time_total = start.elapsed().as_secs_f64();
    Ok(Output { sphere, report })
}

/// Bounding-box diagonal of the referenced input vertices, in normalized
/// units (`pose` is the pose of the mesh's unit positions).
fn normalized_diagonal(mesh: &Mesh, pose: &Pose) -> f64 {
    let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
    for (v, p) in mesh.unit_positions().iter().enumerate() {
        if mesh.is_referenced(v as u32) {
            lo = lo.min(*p);
            hi = hi.max(*p);
        }
    }
    (hi - lo).length() * pose.scale
}

/// The simplified mesh of step 2, in the input's terms.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Coarse {
    /// The input vertex each coarse vertex is.
    pub vertices: Vec<u32>,
    /// Their positions in the input's coordinates (the pose of step 1 and
    /// the exact rescaling undone; optimal placement may have moved them).
    pub positions: Vec<DVec3>,
    /// Triangles over the coarse vertices (indices into `vertices`), wound
    /// as the input is (inward when the input is).
    pub triangles: Vec<[u32; 3]>,
}

/// Step 2 alone (what `spherize_simplify` returns): the simplified mesh of
/// `mesh` under `opts`, in the input's coordinates and winding.
pub fn simplify_mesh(mesh: &Mesh, opts: &Options, progress: &mut Progress) -> Result<Coarse> {
    let threads = Threads::new(opts.threads)?;
    let (s, pose, _diag) = simplify_normalized(mesh, opts, &threads, progress)?;
    let sub = s.pm.extract();
    let k = -mesh.unit_exponent();
    let positions = sub
        .vertices
        .iter()
        .map(|&v| {
            pose.invert(s.positions[v as usize])
                .map(|x| scale_pow2(x, k))
        })
        .collect();
    let inward = mesh.orientation() < 0;
    let triangles = sub
        .tris
        .iter()
        .map(|t| if inward { [t[0], t[2], t[1]] } else { *t })
        .collect();
    Ok(Coarse {
        vertices: sub.vertices,
        positions,
        triangles,
    })
}

/// Step 2 on the normalized mesh: the simplified mesh, the pose of step 1
/// (of the mesh's unit positions) and the normalized bounding-box diagonal.
fn simplify_normalized(
    mesh: &Mesh,
    opts: &Options,
    threads: &Threads,
    progress: &mut Progress,
) -> Result<(Simplified, Pose, f64)> {
    probe_memory(
        MemoryEstimate::MAP,
        mesh.vertex_count(),
        mesh.face_count(),
        "simplifying",
    )?;
    let referenced: Vec<u32> = (0..mesh.vertex_count() as u32)
        .filter(|&v| mesh.is_referenced(v))
        .collect();
    let mut normalized = mesh.unit_positions();
    let pose = pca_normalize(&mut normalized, Some(&referenced));
    let diag = normalized_diagonal(mesh, &pose);
    let s = simplify(
        &normalized,
        &mesh.outward_triangles(),
        &SimplifyOptions {
            max_distance: opts.err * diag,
        },
        threads,
        progress,
    )?;
    Ok((s, pose, diag))
}

/// Steps 2 to 5 and the optimizer's final phase.
///
/// When step 5 cannot place a split (`DidNotConverge`: the kernel of a
/// ring thinner than the rounding of a unit vector, where a long thin part
/// was crushed while the mesh was coarse), steps 2 to 5 run again, with
/// the options of the earlier releases ([`ReinsertOptions::previous`]),
/// then with more area and more iterations at the coarse levels
/// ([`ReinsertOptions::retry`]), and last with the levels at the authalic
/// weight ([`ReinsertOptions::spread`]); a map that succeeds the first time is
/// the same as without the later attempts. Steps 2 to 4 are
/// deterministic, so they give the same coarse mesh again; they are rerun
/// rather than kept, so that an attempt's buffers are freed before the
/// next starts. The progress callback sees the stages of each attempt
/// after those of the one before; the report is the last attempt's, its
/// reinsertion time including the attempts before it.
#[allow(clippy::too_many_arguments)]
fn curvature_method(
    mesh: &Mesh,
    normalized: &[DVec3],
    tris: &[[u32; 3]],
    pose: &Pose,
    opts: &Options,
    threads: &Threads,
    progress: &mut Progress,
    report: &mut Report,
) -> Result<Vec<DVec3>> {
    let start = report.clone();
    let t = Instant::now();
    let w = opts.effective_area_weight();
    let mut attempts: Vec<(ReinsertOptions, String)> = Vec::new();
    for (reinsert, what) in [
        (
            ReinsertOptions::for_area_weight(w),
            format!(
                "with the square of the angle term and area weight {} at the coarse levels",
                coarse_area_weight(w)
            ),
        ),
        (
            ReinsertOptions::previous(w),
            "as in earlier releases".to_string(),
        ),
        (
            ReinsertOptions::retry(w),
            format!(
                "with area weight {} and more iterations at the coarse levels",
                retry_coarse_area_weight(w)
            ),
        ),
        (
            ReinsertOptions::spread(w),
            format!(
                "with area weight {} at every level",
                SPREAD_LEVEL_AREA_WEIGHT.max(w)
            ),
        ),
    ] {
        // An attempt with the options of an earlier one would fail the
        // same way (authalic maps: the fourth is the first).
        if attempts.iter().all(|(r, _)| *r != reinsert) {
            attempts.push((reinsert, what));
        }
    }
    let mut failures: Vec<String> = Vec::new();
    let mut positions = None;
    let mut failed = 0.0;
    for (reinsert, _) in &attempts {
        *report = start.clone();
        failed = t.elapsed().as_secs_f64();
        match coarse_to_fine(
            mesh, normalized, tris, pose, opts, reinsert, threads, progress, report,
        ) {
            Ok(p) => {
                positions = Some(p);
                break;
            }
            Err(e) if e.status == Status::DidNotConverge => failures.push(e.message),
            Err(e) => return Err(e),
        }
    }
    let Some(mut positions) = positions else {
        let what: Vec<&str> = attempts.iter().map(|(_, w)| w.as_str()).collect();
        return crate::error::err(Status::DidNotConverge, refusal(&what, failures));
    };
    // The reinsertion time includes the attempts that failed.
    report.time_reinsert += failed;

    // Beyond the paper: the optimizer's final phase on the full mesh.
    let t = Instant::now();
    progress.report(Stage::Relax, 0.0)?;
    // With a rebalancing to come, the first run reports the first half.
    let first = if opts.rebalance_iterations() > 0 {
        0.5
    } else {
        1.0
    };
    let ostats = progress.within(0.0, first, |progress| {
        optimize(
            &mut positions,
            normalized,
            tris,
            &OptimizeOptions {
                area_weight: opts.effective_area_weight(),
                iterations: opts.final_iterations(),
                newton: opts.final_newton(),
                steep_iterations: opts.steep_iterations(),
                ..OptimizeOptions::default()
            },
            threads,
            progress,
        )
    })?;
    report.relax_moves = ostats.moves;
    report.optimize_iterations = ostats.iterations;
    // Steps 2 to 5 again with the levels spread, for the rebalancing's second run.
    let mut scratch = report.clone();
    let spread = ReinsertOptions::spread(w);
    let again = |progress: &mut Progress| {
        coarse_to_fine(
            mesh,
            normalized,
            tris,
            pose,
            opts,
            &spread,
            threads,
            progress,
            &mut scratch,
        )
    };
    rebalance(
        normalized,
        tris,
        opts,
        threads,
        progress,
        report,
        &mut positions,
        again,
    )?;
    // The end of the stage, whichever runs the rebalancing took.
    progress.report(Stage::Relax, 1.0)?;
    report.time_relax = t.elapsed().as_secs_f64();
    Ok(positions)
}

/// The balanced energy's rebalancing (see [`REBALANCE_ABOVE`]) of the map
/// `positions` that its final phase left, in up to two runs.
///
/// 1. Where that map's log-area std is above [`REBALANCE_ABOVE`], the
///    final phase goes on from it at the area weight
///    [`REBALANCE_AREA_WEIGHT`] (projected Newton steps,
///    [`Options::rebalance_iterations`]). Limbs shrunk by the final phase
///    grow back (cactus, dino, homer).
/// 2. Where run 1 leaves it above [`RESPREAD_ABOVE`], the map is crushed,
///    not shrunk: a long tube crushed already in step 5, at the levels,
///    beyond what a final phase can undo (its slices' shares of the sphere
///    fall off exponentially along it). Steps 2 to 5 run again (`again`:
///    the caller runs them with the levels spread,
///    [`ReinsertOptions::spread`], the area weight [`SPREAD_AREA_WEIGHT`]
///    at every level), then the iterations of run 1 at that same weight;
///    of the two maps the one with the lower log-area std is kept. When
///    this run cannot place a split or runs out of memory, the map of run
///    1 stays.
///
/// The progress callback sees the final phase's fraction rise from 0.5 to
/// 0.75 in run 1 and on to 1 in run 2, and the stages of steps 2 to 5 of
/// run 2 between them (as it sees those of a second attempt). The report's
/// figures of steps 2 to 5 are those of the first pass, and run 2's time
/// counts in `time_relax`.
#[allow(clippy::too_many_arguments)]
fn rebalance(
    normalized: &[DVec3],
    tris: &[[u32; 3]],
    opts: &Options,
    threads: &Threads,
    progress: &mut Progress,
    report: &mut Report,
    positions: &mut Vec<DVec3>,
    again: impl FnOnce(&mut Progress) -> Result<Vec<DVec3>>,
) -> Result<()> {
    let iterations = opts.rebalance_iterations();
    if iterations == 0 {
        return Ok(());
    }
    // NaN (no measurable face) is above neither threshold.
    let before = metrics::log_area_std(normalized, positions, tris);
    if before.is_nan() || before <= REBALANCE_ABOVE {
        return Ok(());
    }
    let phase = OptimizeOptions {
        area_weight: REBALANCE_AREA_WEIGHT,
        iterations,
        newton: true,
        ..OptimizeOptions::default()
    };
    // Run 1.
    let more = progress.within(0.5, 0.75, |progress| {
        optimize(positions, normalized, tris, &phase, threads, progress)
    })?;
    report.relax_moves += more.moves;
    report.rebalance_iterations = more.iterations;
    let first = metrics::log_area_std(normalized, positions, tris);
    if first.is_nan() || first <= RESPREAD_ABOVE {
        return Ok(());
    }
    // Run 2.
    let mut second = match again(progress) {
        Ok(p) => p,
        Err(e) if matches!(e.status, Status::DidNotConverge | Status::OutOfMemory) => {
            return Ok(());
        }
        Err(e) => return Err(e),
    };
    progress.report(Stage::Relax, 0.75)?;
    let spread = OptimizeOptions {
        area_weight: SPREAD_AREA_WEIGHT,
        ..phase
    };
    let more = progress.within(0.75, 1.0, |progress| {
        optimize(&mut second, normalized, tris, &spread, threads, progress)
    })?;
    report.relax_moves += more.moves;
    report.rebalance_iterations += more.iterations;
    if metrics::log_area_std(normalized, &second, tris) < first {
        *positions = second;
    }
    Ok(())
}

/// The message of step 5's refusal after every attempt failed: the last
/// attempt's reason first, then each attempt (`what` it did) with its
/// reason (the last one's: "the reason above").
fn refusal(what: &[&str], mut failures: Vec<String>) -> String {
    let last = failures.pop().unwrap_or_default();
    let each: Vec<String> = what
        .iter()
        .enumerate()
        .map(|(i, what)| match failures.get(i) {
            Some(m) => format!("attempt {} {what}: {m}", i + 1),
            None => format!("attempt {} {what}: the reason above", i + 1),
        })
        .collect();
    format!(
        "{last} (after {} attempts at steps 2 to 5; {})",
        what.len(),
        each.join("; ")
    )
}

/// Steps 2 to 5: the embedding of the full mesh before the final phase,
/// step 5 with the options `reinsert` (one of the attempts of
/// [`curvature_method`]).
#[allow(clippy::too_many_arguments)]
fn coarse_to_fine(
    mesh: &Mesh,
    normalized: &[DVec3],
    tris: &[[u32; 3]],
    pose: &Pose,
    opts: &Options,
    reinsert: &ReinsertOptions,
    threads: &Threads,
    progress: &mut Progress,
    report: &mut Report,
) -> Result<Vec<DVec3>> {
    // Step 2.
    let t = Instant::now();
    progress.report(Stage::Simplify, 0.0)?;
    let diag = normalized_diagonal(mesh, pose);
    let Simplified {
        mut pm,
        positions,
        distance_input_to_simplified,
        distance_simplified_to_input,
    } = simplify(
        normalized,
        tris,
        &SimplifyOptions {
            max_distance: opts.err * diag,
        },
        threads,
        progress,
    )?;
    let mut positions = positions;
    report.collapses = pm.collapses().len() as u64;
    report.simplified_vertices = pm.alive_vertices() as u64;
    report.simplified_faces = pm.alive_faces() as u64;
    report.hausdorff_input_to_simplified = distance_input_to_simplified / diag;
    report.hausdorff_simplified_to_input = distance_simplified_to_input / diag;
    report.hausdorff = report
        .hausdorff_input_to_simplified
        .max(report.hausdorff_simplified_to_input);
    report.time_simplify = t.elapsed().as_secs_f64();

    // Steps 3 and 4: flatten in rounds of It iterations until the coarse mesh
    // is visible. Two choices beyond the paper, both because flattening can
    // only lose a property it already has: visibility is checked before the
    // first round too (the paper's flattening turns a visible tetrahedron or
    // cube into a non-visible one), and when the centroid does not see every
    // face, a point that does (`kernel_point`) becomes the centre.
    let t = Instant::now();
    let fopts = FlattenOptions {
        iterations: opts.iterations,
        dist: opts.dist,
        curvature: opts.curvature,
        ..FlattenOptions::default()
    };
    let sub = pm.extract();
    let mut local: Vec<DVec3> = sub
        .vertices
        .iter()
        .map(|&v| positions[v as usize])
        .collect();
    let mut invisible;
    let mut round = 0;
    loop {
        invisible = invisible_faces(&local, &sub.tris).len();
        if invisible == 0 && projects_validly(&local, &sub.tris) {
            break;
        }
        if let Some(c) = kernel_point(&local, &sub.tris) {
            local.iter_mut().for_each(|p| *p -= c);
            if invisible_faces(&local, &sub.tris).is_empty() && projects_validly(&local, &sub.tris)
            {
                invisible = 0;
                break;
            }
        }
        if round == opts.max_rounds {
            break;
        }
        progress.report(Stage::Flatten, round as f64 / opts.max_rounds as f64)?;
        let stats = flatten(&mut local, &sub.tris, &fopts);
        pca_normalize(&mut local, None);
        report.flatten_moves += stats.moves;
        report.flatten_rounds += 1;
        round += 1;
    }
    report.invisible_faces_after_flatten = invisible as u64;
    for (i, &v) in sub.vertices.iter().enumerate() {
        positions[v as usize] = local[i];
    }
    report.time_flatten = t.elapsed().as_secs_f64();

    // Step 4: projection, with the fallback collapses when visibility still fails.
    let t = Instant::now();
    progress.report(Stage::Project, 0.0)?;
    let extra = fallback(&mut pm, &mut positions);
    report.fallback_collapses = extra as u64;
    report.path = if extra == 0 && invisible == 0 {
        Path::Normal
    } else {
        Path::Fallback
    };
    report.base_vertices = pm.alive_vertices() as u64;
    report.time_project = t.elapsed().as_secs_f64();

    // Step 5.
    let t = Instant::now();
    progress.report(Stage::Reinsert, 0.0)?;
    let stats = reinsert_with(
        &mut pm,
        &mut positions,
        normalized,
        reinsert,
        threads,
        progress,
    )?;
    report.splits = stats.splits;
    report.optimize_levels = stats.levels;
    report.area_weight = reinsert.area_weight;
    report.time_reinsert = t.elapsed().as_secs_f64();
    debug_assert_eq!(pm.collapses().len(), 0);
    Ok(positions)
}

/// Whether the radial projection of `local` (every face already visible) is a
/// valid embedding once rounded to unit vectors.
fn projects_validly(local: &[DVec3], tris: &[[u32; 3]]) -> bool {
    let mut projected = local.to_vec();
    project(&mut projected, None);
    invisible_faces(&projected, tris).is_empty() && covering_degree(&projected, tris).0 == 1
}

#[cfg(test)]
mod tests {
    use super::refusal;
    use crate::{Options, Progress, shapes, spherize, spherize_owned};

    /// The C ABI's entry point (the arrays taken over, the twins freed
    /// after validation) maps as the copying one does, bit for bit, and
    /// refuses the same input with the same message.
    #[test]
    fn taking_the_arrays_over_gives_the_same_map() {
        let m = shapes::twisted_starfish(2);
        let opts = Options::default();
        let a = spherize(&m.positions, &m.triangles, &opts, &mut Progress::none()).unwrap();
        let b = spherize_owned(
            m.positions.clone(),
            m.triangles.clone(),
            &opts,
            &mut Progress::none(),
        )
        .unwrap();
        let bits = |s: &[glam::DVec3]| -> Vec<[u64; 3]> {
            s.iter().map(|q| q.to_array().map(f64::to_bits)).collect()
        };
        assert_eq!(bits(&a.sphere), bits(&b.sphere));
        let mut open = m.triangles.clone();
        open.pop();
        let ea = spherize(&m.positions, &open, &opts, &mut Progress::none()).unwrap_err();
        let eb =
            spherize_owned(m.positions.clone(), open, &opts, &mut Progress::none()).unwrap_err();
        assert_eq!((ea.status, ea.message), (eb.status, eb.message));
    }

    #[test]
    fn a_refusal_names_every_attempt_and_its_reason() {
        let m = refusal(
            &["as before", "with more area"],
            vec!["split 7 failed".into(), "split 9 failed".into()],
        );
        assert_eq!(
            m,
            "split 9 failed (after 2 attempts at steps 2 to 5; attempt 1 as before: \
             split 7 failed; attempt 2 with more area: the reason above)"
        );
    }
}
