//! The C boundary: every `extern "C"` function of `include/spherize.h`.
//!
//! The header is generated from this file (and the enums of `error.rs`,
//! `progress.rs`, `report.rs`) by cbindgen; `tests/header.rs` fails when the
//! committed header differs. Doc comments here are the C documentation.
//!
//! Rules every function here follows:
//! - the body runs inside [`guard`]: a panic becomes `SPHERIZE_PANIC`, never
//!   an unwind into C;
//! - inputs are copied into Rust buffers and validated first; results are
//!   computed into Rust buffers and copied to the caller's memory only at
//!   the very end, so nothing is written on failure;
//! - a failure stores its message in a thread-local (the only mutable state
//!   of the library), read with `spherize_last_error_message`.

#![allow(non_camel_case_types)]

use std::cell::RefCell;
use std::ffi::{c_char, c_int, c_void};
use std::mem::{offset_of, size_of};
use std::panic::catch_unwind;
use std::ptr;

use glam::DVec3;

use crate::error::{Error, Result, Status, err};
use crate::mesh::{Mesh, NONE, ValidateOptions};
use crate::metrics::{self, Distortion};
use crate::options::{Curvature, Energy, Method, Options};
use crate::pipeline;
use crate::progress::{Progress, Stage};
use crate::report::Report;

/// Major version of the library this header belongs to (semantic versioning).
pub const SPHERIZE_VERSION_MAJOR: u32 = 0;
/// Minor version of the library this header belongs to.
pub const SPHERIZE_VERSION_MINOR: u32 = 1;
/// Patch version of the library this header belongs to.
pub const SPHERIZE_VERSION_PATCH: u32 = 0;

/// `spherize_options.method`: the default method (`SPHERIZE_METHOD_CURVATURE`).
pub const SPHERIZE_METHOD_DEFAULT: u32 = 0;
/// `spherize_options.method`: the paper's curvature-driven method (steps 1 to 5), always bijective.
pub const SPHERIZE_METHOD_CURVATURE: u32 = 1;
/// `spherize_options.method`: Alexa's spherical relaxation (baseline); fails with
/// `SPHERIZE_DID_NOT_CONVERGE` rather than return a map with flipped faces.
pub const SPHERIZE_METHOD_ALEXA: u32 = 2;
/// `spherize_options.method`: radial projection from the centroid (baseline); fails with
/// `SPHERIZE_NOT_STAR_SHAPED` when the mesh is not star-shaped from its centroid.
pub const SPHERIZE_METHOD_RADIAL: u32 = 3;

/// `spherize_options.curvature`: the default curvature (`SPHERIZE_CURVATURE_KS`).
pub const SPHERIZE_CURVATURE_DEFAULT: u32 = 0;
/// `spherize_options.curvature`: eq. (3) of the paper, angle defect over (mean face area +
/// one third of the 1-ring area).
pub const SPHERIZE_CURVATURE_KS: u32 = 1;
/// `spherize_options.curvature`: eq. (1) of the paper, 3 x angle defect over the 1-ring area.
pub const SPHERIZE_CURVATURE_K: u32 = 2;

/// `spherize_options.energy`: the default energy (`SPHERIZE_ENERGY_BALANCED`).
pub const SPHERIZE_ENERGY_DEFAULT: u32 = 0;
/// `spherize_options.energy`: the optimizer of the sphere embedding (after each level of
/// step 5 and on the full mesh) minimizes angle and area distortion together (area weight 0.77).
/// Where the final phase leaves a map whose log-area std is above 0.5 (a typical face off its
/// share of the area by a factor of 1.65: limbs shrunk), it goes on with projected Newton
/// iterations at the area weight 0.9; where the map is then above 2 (a long tube crushed while
/// the mesh was coarse), steps 2 to 5 run again with every level weighing area 0.97, then as
/// many iterations at 0.97, and the map with the lower log-area std is returned
/// (`spherize_report.rebalance_iterations`). With an `area_weight` of the caller's, that
/// weight is kept throughout and there is no rebalancing.
pub const SPHERIZE_ENERGY_BALANCED: u32 = 1;
/// `spherize_options.energy`: the optimizer minimizes angle distortion only (area weight 0):
/// a map as conformal as bijectivity allows. Its final phase takes projected Newton steps
/// (as with `SPHERIZE_FLAG_NEWTON`, which it implies).
pub const SPHERIZE_ENERGY_CONFORMAL: u32 = 2;
/// `spherize_options.energy`: the optimizer preserves area (area weight 0.99; the small
/// angle term left, logarithmic in each triangle's stretch, keeps triangles from
/// degenerating). Its final phase takes projected Newton steps (as with
/// `SPHERIZE_FLAG_NEWTON`, which it implies), six per sweep of `relax_sweeps`, then two
/// per sweep with its area term raised to the third power (which weighs the most crushed
/// and most blown-up triangles more) and a tenth of the angle term's weight.
pub const SPHERIZE_ENERGY_AUTHALIC: u32 = 3;

/// `spherize_options.flags`: accept vertices used by no face instead of failing with
/// `SPHERIZE_UNREFERENCED_VERTEX`. They are mapped to the radial projection of their
/// PCA-normalized position (the unit vector from the centroid of the referenced vertices,
/// in the principal-axes frame; (0, 0, 1) if they sit exactly at the centroid) and counted in
/// `spherize_report.unreferenced_vertices`.
pub const SPHERIZE_FLAG_IGNORE_UNREFERENCED: u32 = 1;
/// `spherize_options.flags`: no quadric simplification in step 2 (`err` = 0 exactly; only
/// the collapses the step-4 fallback needs are made). `spherize_options.err` is then ignored.
pub const SPHERIZE_FLAG_NO_SIMPLIFY: u32 = 2;
/// `spherize_options.flags`: no final phase of the optimizer on the full mesh after step 5
/// (`relax_sweeps` = 0 exactly; the levels of step 5 are still optimized).
/// `spherize_options.relax_sweeps` is then ignored.
pub const SPHERIZE_FLAG_NO_RELAX: u32 = 4;
/// `spherize_options.flags`: the final phase of the optimizer takes projected Newton steps of
/// all vertices instead of preconditioned gradient steps: lower distortion for the same
/// `relax_sweeps` (most of all on meshes with long limbs), each iteration several times
/// dearer. Every step keeps the map bijective, as without the flag.
pub const SPHERIZE_FLAG_NEWTON: u32 = 8;

/// Largest `spherize_options.threads` accepted.
pub const SPHERIZE_MAX_THREADS: u32 = 1024;

const KNOWN_FLAGS: u32 = SPHERIZE_FLAG_IGNORE_UNREFERENCED
    | SPHERIZE_FLAG_NO_SIMPLIFY
    | SPHERIZE_FLAG_NO_RELAX
    | SPHERIZE_FLAG_NEWTON;

/// Progress callback. Called on the thread that made the call, at a bounded rate, with the
/// fraction done of the current stage (in [0, 1]) and the stage (a `spherize_stage` value).
/// Return 0 to continue, non-zero to cancel: the call then returns `SPHERIZE_CANCELLED`
/// promptly and writes nothing. The callback must not unwind (throw a C++ exception or
/// longjmp) through the library, and must not call back into the library with the same
/// output buffers.
pub type spherize_progress_fn =
    Option<unsafe extern "C" fn(fraction: f64, stage: u32, user_data: *mut c_void) -> c_int>;

/// Options of a run. Initialize with `spherize_options_init(&o, sizeof o)`, then change
/// fields. A field left at zero means its default, so a zeroed struct with `struct_size` set
/// is valid too. Fields are only ever added at the end: a binary built against an older
/// (smaller) struct keeps working, its missing fields taking their defaults.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct spherize_options {
    /// `sizeof(spherize_options)` as the caller compiled it (set by `spherize_options_init`).
    /// A value smaller than `sizeof(size_t)` or larger than the library's struct is refused
    /// with `SPHERIZE_INVALID_OPTION`.
    pub struct_size: usize,
    /// A `SPHERIZE_METHOD_*` value. 0: `SPHERIZE_METHOD_CURVATURE`.
    pub method: u32,
    /// Step 3: a `SPHERIZE_CURVATURE_*` value. 0: `SPHERIZE_CURVATURE_KS`.
    pub curvature: u32,
    /// Step 2: largest Hausdorff distance between the input and the simplified mesh, as a
    /// fraction of the bounding-box diagonal, in (0, 1]. 0: the default 0.05 (the paper's 5%).
    /// For no simplification set `SPHERIZE_FLAG_NO_SIMPLIFY`.
    pub err: f64,
    /// Step 3: a vertex moves only when its barycenter is farther than this, in
    /// PCA-normalized units (the farthest vertex at distance 1); >= 0. 0: the default 1e-4.
    pub dist: f64,
    /// Step 3: flattening iterations per round (the paper's `It`). 0: the default 1000.
    pub iterations: u32,
    /// Steps 3-4: flattening rounds before the fallback collapses the vertices of faces that
    /// still fail visibility. 0: the default 20.
    pub max_rounds: u32,
    /// After step 5: sweeps of the optimizer's final phase on the full mesh, each one
    /// iteration (a global step over all vertices, then a local sweep), six and two steep
    /// ones with `SPHERIZE_ENERGY_AUTHALIC`, until the energy gains less than 1e-4 of itself; then
    /// local sweeps around crushed faces; every move keeps the map bijective. 0: the default
    /// 4. For none set `SPHERIZE_FLAG_NO_RELAX` (the levels of step 5 are still optimized).
    /// The name is that of the relaxation the optimizer replaced.
    pub relax_sweeps: u32,
    /// `SPHERIZE_METHOD_ALEXA`: maximum iterations. 0: the default 10000.
    pub alexa_iterations: u32,
    /// Bitwise OR of `SPHERIZE_FLAG_*` values. Unknown bits are refused with
    /// `SPHERIZE_INVALID_OPTION`. 0: none.
    pub flags: u32,
    /// Optional progress callback (NULL: none).
    pub progress: spherize_progress_fn,
    /// Passed unchanged to `progress`.
    pub user_data: *mut c_void,
    /// What the optimizer minimizes: a `SPHERIZE_ENERGY_*` value. 0: `SPHERIZE_ENERGY_BALANCED`.
    /// Other values are refused with `SPHERIZE_INVALID_OPTION`. A struct from an older header,
    /// which ends before this field, gets the default.
    pub energy: u32,
    /// Weight of area against angles in the optimizer's energy, overriding the energy's own:
    /// in (0, 1] (1: area only, still with a small angle term that keeps triangles healthy).
    /// 0: the weight of `energy` (0.77 balanced, 0 conformal, 0.99 authalic); for exactly 0
    /// choose `SPHERIZE_ENERGY_CONFORMAL`. Negative, larger than 1 or NaN: refused with
    /// `SPHERIZE_INVALID_OPTION`. The weight used is in `spherize_report.area_weight`.
    pub area_weight: f64,
    /// Threads of the optimizer (step 5 and after); 0: one per core (the default). The map is
    /// the same, bit for bit, for any number. At most `SPHERIZE_MAX_THREADS` (1024); more is
    /// refused with `SPHERIZE_INVALID_OPTION`. A struct from an older header, which ends
    /// before this field, gets the default.
    pub threads: u32,
}

/// What a run of `spherize_map` measured. Set `struct_size = sizeof(spherize_report)` before
/// the call; the library writes only the fields that fit in `struct_size` (an older, smaller
/// struct is filled field by field) and refuses a larger one with `SPHERIZE_INVALID_OPTION`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct spherize_report {
    /// Set by the caller: `sizeof(spherize_report)`. Never written by the library.
    pub struct_size: usize,
    /// Vertices of the input (including unreferenced ones).
    pub input_vertices: u64,
    /// Faces of the input.
    pub input_faces: u64,
    /// Vertices used by no face and accepted because of `SPHERIZE_FLAG_IGNORE_UNREFERENCED`.
    pub unreferenced_vertices: u64,
    /// Vertices left after step 2 (quadric simplification).
    pub simplified_vertices: u64,
    /// Faces left after step 2.
    pub simplified_faces: u64,
    /// Half-edge collapses of step 2 (quadric error, bounded by `err`).
    pub collapses: u64,
    /// Extra collapses of the visibility fallback (step 4).
    pub fallback_collapses: u64,
    /// Vertices of the base mesh that is projected (after the fallback).
    pub base_vertices: u64,
    /// Vertex moves performed by the flattening (step 3), over all rounds.
    pub flatten_moves: u64,
    /// Flattening rounds of `iterations` iterations each.
    pub flatten_rounds: u64,
    /// Faces failing visibility after the last flattening round.
    pub invisible_faces_after_flatten: u64,
    /// Vertex splits replayed in step 5.
    pub splits: u64,
    /// Moves accepted by the optimizer in its final phase on the full mesh (the name is that of
    /// the relaxation the optimizer replaced).
    pub relax_moves: u64,
    /// Which path step 4 took: a `spherize_path` value.
    pub path: u32,
    /// Step 2: symmetric Hausdorff distance between input and simplified mesh, as a fraction of
    /// the bounding-box diagonal: max(`hausdorff_input_to_simplified`,
    /// `hausdorff_simplified_to_input`).
    pub hausdorff: f64,
    /// Step 2: one-sided distance from the input to the simplified mesh (fraction of the diagonal).
    pub hausdorff_input_to_simplified: f64,
    /// Step 2: one-sided distance from the simplified mesh to the input (fraction of the diagonal).
    pub hausdorff_simplified_to_input: f64,
    /// Angle distortion of the final map, eq. (5) summed over all 3T angles (see
    /// `spherize_distortion.angle_sum`).
    pub angle_distortion_sum: f64,
    /// Eq. (5) divided by 3T (see `spherize_distortion.angle_mean`).
    pub angle_distortion_mean: f64,
    /// Area distortion of the final map, eq. (6) (see `spherize_distortion.area`).
    pub area_distortion: f64,
    /// Faces of the final map flipped against the origin (0 for every successful run).
    pub flipped_faces: u64,
    /// Faces of the final map degenerate against the origin (0 for every successful run).
    pub degenerate_faces: u64,
    /// Seconds spent validating the input.
    pub time_validate: f64,
    /// Seconds spent in step 1 (PCA normalization).
    pub time_normalize: f64,
    /// Seconds spent in step 2 (simplification).
    pub time_simplify: f64,
    /// Seconds spent in step 3 (flattening rounds).
    pub time_flatten: f64,
    /// Seconds spent in step 4 (projection and fallback).
    pub time_project: f64,
    /// Seconds spent in step 5 (reinsertion).
    pub time_reinsert: f64,
    /// Seconds spent in the optimizer's final phase on the full mesh.
    pub time_relax: f64,
    /// Seconds spent certifying the result and measuring its distortion.
    pub time_certify: f64,
    /// Seconds of the whole call.
    pub time_total: f64,
    /// L2 stretch efficiency of the final map, in (0, 1] (see
    /// `spherize_distortion.stretch_efficiency`).
    pub stretch_efficiency: f64,
    /// Standard deviation of the normalized area ratio of the final map (see
    /// `spherize_distortion.area_ratio_std`).
    pub area_ratio_std: f64,
    /// Standard deviation of the log of the normalized area ratio of the final map (see
    /// `spherize_distortion.log_area_std`).
    pub log_area_std: f64,
    /// The weight of area against angles the optimizer used, in [0, 1]: `options.area_weight`
    /// when set, else the weight of `options.energy`; 0 when no optimizer ran.
    pub area_weight: f64,
    /// Levels of step 5 (reinsertion) at which the optimizer ran.
    pub optimize_levels: u64,
    /// Iterations of the optimizer's final, global phase on the full mesh.
    pub optimize_iterations: u64,
    /// Iterations of the balanced energy's rebalancing after the final phase: projected
    /// Newton iterations at the area weight 0.9, and 0.97 in a second run for a crushed map (up
    /// to 3 per sweep of `relax_sweeps` in each run), only when the final phase left a map whose `log_area_std` is above
    /// 0.5 (limbs shrunk; see `SPHERIZE_ENERGY_BALANCED`); 0 otherwise, and always with
    /// another energy or an `area_weight` of the caller's. Their moves count in
    /// `relax_moves`, their time (and that of the second run's steps 2 to 5) in `time_relax`.
    pub rebalance_iterations: u64,
}

/// Distortion of a map from a mesh M to the sphere S, as computed by `spherize_measure`.
/// Angles and areas of S are those of its planar triangles. T is the number of faces; a_M and
/// a_S are corresponding corner angles, A_M and A_S face areas, A_M,total and A_S,total their
/// sums. Set `struct_size = sizeof(spherize_distortion)` before the call (same rules as
/// `spherize_report`).
///
/// Orientation: the sign s of the input's signed volume decides which faces are flipped (for
/// an inward-wound input a valid map has every face NEGATIVE against the origin).
/// Measurable faces are those whose original and sphere triangles both have nonzero area and
/// three nonzero angles; the angle terms, the angle error, the (log) area ratio, the conformal
/// distortion and the stretch are taken over them only (M of them; normally M = T), while
/// `area` (eq. 6) takes every face. NaN appears only for a mean over M = 0 faces, or for
/// `area`, `log_area_*`, `area_ratio_std` and `stretch_efficiency` when a total area is zero.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct spherize_distortion {
    /// Set by the caller: `sizeof(spherize_distortion)`. Never written by the library.
    pub struct_size: usize,
    /// Eq. (5), summed over all 3T angles: sum ((a_M - a_S) / a_S)^2.
    pub angle_sum: f64,
    /// Eq. (5) per angle: `angle_sum / (3 M)`, the mean of ((a_M - a_S) / a_S)^2.
    pub angle_mean: f64,
    /// Eq. (6): sum over faces of (A_M / A_M,total - A_S / A_S,total)^2.
    pub area: f64,
    /// Faces negatively oriented against the origin (exact predicate), counted in the input's
    /// orientation (for an inward-wound input, a face is flipped when it winds outward on S).
    pub flipped: u64,
    /// Faces whose corners on S are coplanar with the origin (exact predicate).
    pub degenerate: u64,
    /// Sum of the signed spherical areas of the faces of S divided by 4 pi, rounded, times the
    /// orientation sign s: 1 for a bijective map of an outward- or inward-wound input.
    pub covering_degree: i64,
    /// Mean over faces of log((A_S / A_S,total) / (A_M / A_M,total)).
    pub log_area_mean: f64,
    /// Standard deviation over faces of log((A_S / A_S,total) / (A_M / A_M,total)).
    pub log_area_std: f64,
    /// Mean of |a_M - a_S| over all 3T angles, in degrees.
    pub angle_error_mean_deg: f64,
    /// Area-weighted mean over faces of sigma_max / sigma_min, the ratio of the singular values
    /// of the face's linear map from M to S (1 for a similarity).
    pub conformal_mean: f64,
    /// Maximum over faces of sigma_max / sigma_min.
    pub conformal_max: f64,
    /// L2 stretch efficiency 1 / L2^2 (Sander et al. 2001; Praun and Hoppe 2003), in (0, 1],
    /// 1 only for an isometry up to scale. Per face, J is the linear map from the sphere
    /// triangle to the original one and L2(f)^2 = |J|_F^2 / 2 = (sigma_1^2 + sigma_2^2) / 2;
    /// L2^2 = (sum A_M L2(f)^2 / sum A_M) * (sum A_S / sum A_M), sums over the M faces.
    pub stretch_efficiency: f64,
    /// Population standard deviation over faces of (A_S / A_S,total) / (A_M / A_M,total)
    /// (0 when every face keeps its share of the area).
    pub area_ratio_std: f64,
}

// ---------------------------------------------------------------------------
// Last error and the panic boundary.

thread_local! {
    static LAST_ERROR: RefCell<String> = const { RefCell::new(String::new()) };
}

fn set_last_error(message: String) {
    LAST_ERROR.with(|e| *e.borrow_mut() = message);
}

/// Runs `body` inside the panic boundary, stores the message of a failure
/// in the thread-local last error and returns the status.
fn guard(body: impl FnOnce() -> Result<()>) -> Status {
    match crate::error::catch_panic(body) {
        Ok(()) => Status::Ok,
        Err(e) => {
            set_last_error(e.message);
            e.status
        }
    }
}

fn null(name: &str) -> Error {
    Error::new(Status::NullArgument, format!("{name} is NULL"))
}

// ---------------------------------------------------------------------------
// Reading the caller's arrays and structs.

/// Copies `count` points of 3 doubles, `stride` bytes apart (0: 24), from `base`.
///
/// # Safety
/// `base` must point to `count` such points (checked for NULL only).
unsafe fn read_points(
    base: *const f64,
    stride: usize,
    count: usize,
    name: &str,
) -> Result<Vec<DVec3>> {
    if base.is_null() {
        return Err(null(name));
    }
    let stride = if stride == 0 {
        3 * size_of::<f64>()
    } else {
        stride
    };
    if stride < 3 * size_of::<f64>() {
        return err(
            Status::InvalidOption,
            format!("the stride of {name} is {stride} bytes but must be 0 (packed) or at least 24"),
        );
    }
    if count >= NONE as usize {
        return err(
            Status::InvalidOption,
            format!(
                "{count} vertices are too many (at most {})",
                NONE as usize - 1
            ),
        );
    }
    if count
        .checked_mul(stride)
        .is_none_or(|b| b > isize::MAX as usize)
    {
        return err(
            Status::InvalidOption,
            format!("{count} points {stride} bytes apart exceed the address space"),
        );
    }
    let mut out = Vec::new();
    out.try_reserve_exact(count).map_err(|_| {
        Error::new(
            Status::OutOfMemory,
            format!("cannot allocate a copy of {count} points"),
        )
    })?;
    let bytes = base as *const u8;
    for i in 0..count {
        // SAFETY: the caller promises `count` points `stride` bytes apart;
        // unaligned reads allow any stride.
        let p = unsafe { bytes.add(i * stride) } as *const f64;
        let (x, y, z) = unsafe {
            (
                p.read_unaligned(),
                p.add(1).read_unaligned(),
                p.add(2).read_unaligned(),
            )
        };
        out.push(DVec3::new(x, y, z));
    }
    Ok(out)
}

/// Copies `count` triangles of 3 `uint32_t` from `base`.
///
/// # Safety
/// `base` must point to `3 * count` values (checked for NULL only).
unsafe fn read_triangles(base: *const u32, count: usize) -> Result<Vec<[u32; 3]>> {
    if base.is_null() {
        return Err(null("triangles"));
    }
    if count.checked_mul(3).is_none_or(|h| h >= NONE as usize) {
        return err(
            Status::InvalidOption,
            format!(
                "{count} triangles are too many (at most {})",
                (NONE as usize - 1) / 3
            ),
        );
    }
    let mut out = Vec::new();
    out.try_reserve_exact(count).map_err(|_| {
        Error::new(
            Status::OutOfMemory,
            format!("cannot allocate a copy of {count} triangles"),
        )
    })?;
    for f in 0..count {
        // SAFETY: the caller promises 3 * count values.
        let t = unsafe { base.add(3 * f) };
        out.push(unsafe {
            [
                t.read_unaligned(),
                t.add(1).read_unaligned(),
                t.add(2).read_unaligned(),
            ]
        });
    }
    Ok(out)
}

/// The options of a C call and its progress callback.
struct Run {
    options: Options,
    progress: spherize_progress_fn,
    user_data: *mut c_void,
}

impl Run {
    /// Calls `f` with a [`Progress`] that forwards to the C callback.
    fn with_progress<T>(&self, f: impl FnOnce(&Options, &mut Progress) -> Result<T>) -> Result<T> {
        match self.progress {
            None => f(&self.options, &mut Progress::none()),
            Some(cb) => {
                let user_data = self.user_data;
                let mut forward = move |fraction: f64, stage: Stage| -> bool {
                    // SAFETY: the caller provided the callback and its user data.
                    unsafe { cb(fraction, stage as u32, user_data) != 0 }
                };
                f(&self.options, &mut Progress::new(&mut forward))
            }
        }
    }
}

/// Reads a struct's `struct_size` and checks it against the library's size.
///
/// # Safety
/// `p` must be non-NULL and point to at least a `size_t`.
unsafe fn struct_size_of(p: *const usize, ours: usize, name: &str) -> Result<usize> {
    // SAFETY: the caller promises at least the first field.
    let size = unsafe { p.read_unaligned() };
    if size < size_of::<usize>() {
        return err(
            Status::InvalidOption,
            format!(
                "{name}.struct_size is {size}; set it to sizeof({name}) (the library's is {ours})"
            ),
        );
    }
    if size > ours {
        return err(
            Status::InvalidOption,
            format!(
                "{name}.struct_size is {size} but this library's {name} has {ours} bytes: \
                 the program was built against a newer spherize.h than the library it runs with"
            ),
        );
    }
    Ok(size)
}

/// Size of field `$f` of struct `$ty`.
macro_rules! size_of_field {
    ($ty:ty, $f:ident) => {{
        const fn size_of_pointee<T>(_: *const T) -> usize {
            size_of::<T>()
        }
        let u = std::mem::MaybeUninit::<$ty>::uninit();
        // SAFETY: only the address of the field is computed, nothing is read.
        size_of_pointee(unsafe { ptr::addr_of!((*u.as_ptr()).$f) })
    }};
}

/// Reads field `$f` of the struct at `$p` when it lies within `$size` bytes.
macro_rules! read_field {
    ($p:expr, $ty:ty, $size:expr, $f:ident) => {{
        let end = offset_of!($ty, $f) + size_of_field!($ty, $f);
        if end <= $size {
            // SAFETY: the field lies within the caller's struct_size bytes.
            Some(unsafe { ptr::addr_of!((*$p).$f).read_unaligned() })
        } else {
            None
        }
    }};
}

/// Writes field `$f` of the struct at `$p` when it lies within `$size` bytes.
macro_rules! write_field {
    ($p:expr, $ty:ty, $size:expr, $f:ident, $v:expr) => {{
        let end = offset_of!($ty, $f) + size_of_field!($ty, $f);
        if end <= $size {
            // SAFETY: the field lies within the caller's struct_size bytes.
            unsafe { ptr::addr_of_mut!((*$p).$f).write_unaligned($v) }
        }
    }};
}

/// Converts the caller's options (NULL: defaults) into a [`Run`].
///
/// # Safety
/// `p` must be NULL or point to `struct_size` readable bytes.
unsafe fn read_options(p: *const spherize_options) -> Result<Run> {
    let mut run = Run {
        options: Options::default(),
        progress: None,
        user_data: ptr::null_mut(),
    };
    if p.is_null() {
        return Ok(run);
    }
    let size = unsafe {
        struct_size_of(
            p as *const usize,
            size_of::<spherize_options>(),
            "spherize_options",
        )?
    };
    type O = spherize_options;
    let d = Options::default();
    let o = &mut run.options;
    let flags = read_field!(p, O, size, flags).unwrap_or(0);
    if flags & !KNOWN_FLAGS != 0 {
        return err(
            Status::InvalidOption,
            format!(
                "flags has unknown bits 0x{:x} (known: 0x{KNOWN_FLAGS:x})",
                flags & !KNOWN_FLAGS
            ),
        );
    }
    o.method = match read_field!(p, O, size, method).unwrap_or(0) {
        SPHERIZE_METHOD_DEFAULT | SPHERIZE_METHOD_CURVATURE => Method::Curvature,
        SPHERIZE_METHOD_ALEXA => Method::Alexa,
        SPHERIZE_METHOD_RADIAL => Method::Radial,
        m => {
            return err(
                Status::InvalidOption,
                format!(
                    "method is {m} but must be 0 (default), 1 (SPHERIZE_METHOD_CURVATURE), \
                     2 (SPHERIZE_METHOD_ALEXA) or 3 (SPHERIZE_METHOD_RADIAL)"
                ),
            );
        }
    };
    o.curvature = match read_field!(p, O, size, curvature).unwrap_or(0) {
        SPHERIZE_CURVATURE_DEFAULT | SPHERIZE_CURVATURE_KS => Curvature::Ks,
        SPHERIZE_CURVATURE_K => Curvature::K,
        c => {
            return err(
                Status::InvalidOption,
                format!(
                    "curvature is {c} but must be 0 (default), 1 (SPHERIZE_CURVATURE_KS) \
                     or 2 (SPHERIZE_CURVATURE_K)"
                ),
            );
        }
    };
    let or_default_f = |v: Option<f64>, default: f64| match v {
        Some(x) if x != 0.0 => x,
        _ => default,
    };
    let or_default_u = |v: Option<u32>, default: u32| match v {
        None | Some(0) => default,
        Some(x) => x,
    };
    o.err = if flags & SPHERIZE_FLAG_NO_SIMPLIFY != 0 {
        0.0
    } else {
        or_default_f(read_field!(p, O, size, err), d.err)
    };
    o.dist = or_default_f(read_field!(p, O, size, dist), d.dist);
    o.iterations = or_default_u(read_field!(p, O, size, iterations), d.iterations);
    o.max_rounds = or_default_u(read_field!(p, O, size, max_rounds), d.max_rounds);
    o.relax_sweeps = if flags & SPHERIZE_FLAG_NO_RELAX != 0 {
        0
    } else {
        or_default_u(read_field!(p, O, size, relax_sweeps), d.relax_sweeps)
    };
    o.alexa_iterations = or_default_u(
        read_field!(p, O, size, alexa_iterations),
        d.alexa_iterations,
    );
    o.energy = match read_field!(p, O, size, energy).unwrap_or(0) {
        SPHERIZE_ENERGY_DEFAULT | SPHERIZE_ENERGY_BALANCED => Energy::Balanced,
        SPHERIZE_ENERGY_CONFORMAL => Energy::Conformal,
        SPHERIZE_ENERGY_AUTHALIC => Energy::Authalic,
        e => {
            return err(
                Status::InvalidOption,
                format!(
                    "energy is {e} but must be 0 (default), 1 (SPHERIZE_ENERGY_BALANCED), \
                     2 (SPHERIZE_ENERGY_CONFORMAL) or 3 (SPHERIZE_ENERGY_AUTHALIC)"
                ),
            );
        }
    };
    o.area_weight = match read_field!(p, O, size, area_weight).unwrap_or(0.0) {
        0.0 => None,
        w if w > 0.0 && w <= 1.0 => Some(w),
        w => {
            return err(
                Status::InvalidOption,
                format!("area_weight is {w} but must be 0 (the energy's own weight) or in (0, 1]"),
            );
        }
    };
    o.threads = read_field!(p, O, size, threads).unwrap_or(0);
    if o.threads > SPHERIZE_MAX_THREADS {
        return err(
            Status::InvalidOption,
            format!(
                "threads is {} but must be at most {SPHERIZE_MAX_THREADS} (0: one per core)",
                o.threads
            ),
        );
    }
    o.ignore_unreferenced = flags & SPHERIZE_FLAG_IGNORE_UNREFERENCED != 0;
    o.newton = flags & SPHERIZE_FLAG_NEWTON != 0;
    o.validate()?;
    run.progress = read_field!(p, O, size, progress).unwrap_or(None);
    run.user_data = read_field!(p, O, size, user_data).unwrap_or(ptr::null_mut());
    Ok(run)
}

/// Checks an optional output struct's `struct_size` before any work (NULL: not wanted).
///
/// # Safety
/// `p` must be NULL or point to at least a `size_t`.
unsafe fn out_struct_size<T>(p: *mut T, name: &str) -> Result<usize> {
    if p.is_null() {
        return Ok(0);
    }
    unsafe { struct_size_of(p as *const usize, size_of::<T>(), name) }
}

/// Validates the mesh arrays: the common first part of most calls.
///
/// # Safety
/// The pointers must be NULL or point to the documented number of values.
unsafe fn read_mesh(
    positions: *const f64,
    position_stride: usize,
    vertex_count: usize,
    triangles: *const u32,
    triangle_count: usize,
    ignore_unreferenced: bool,
) -> Result<Mesh> {
    let points = unsafe { read_points(positions, position_stride, vertex_count, "positions")? };
    let tris = unsafe { read_triangles(triangles, triangle_count)? };
    Mesh::new(
        points,
        tris,
        &ValidateOptions {
            ignore_unreferenced,
        },
    )
}

/// Copies points into a caller's packed `double[3 * n]`.
///
/// # Safety
/// `out` must point to `3 * points.len()` writable doubles.
unsafe fn write_points(out: *mut f64, points: &[DVec3]) {
    for (i, p) in points.iter().enumerate() {
        // SAFETY: the caller promises room for every point.
        unsafe {
            out.add(3 * i).write_unaligned(p.x);
            out.add(3 * i + 1).write_unaligned(p.y);
            out.add(3 * i + 2).write_unaligned(p.z);
        }
    }
}

/// # Safety
/// `out` must point to `size` writable bytes of a `spherize_report` (size checked before).
unsafe fn write_report(out: *mut spherize_report, size: usize, r: &Report) {
    type R = spherize_report;
    macro_rules! put {
        ($($f:ident = $v:expr),* $(,)?) => { $( write_field!(out, R, size, $f, $v); )* };
    }
    // Every field by name, without `..`: a field added to the report that is
    // not written here does not compile.
    let &Report {
        input_vertices,
        input_faces,
        unreferenced_vertices,
        simplified_vertices,
        simplified_faces,
        collapses,
        fallback_collapses,
        base_vertices,
        flatten_moves,
        flatten_rounds,
        invisible_faces_after_flatten,
        splits,
        relax_moves,
        path,
        hausdorff,
        hausdorff_input_to_simplified,
        hausdorff_simplified_to_input,
        angle_distortion_sum,
        angle_distortion_mean,
        area_distortion,
        flipped_faces,
        degenerate_faces,
        time_validate,
        time_normalize,
        time_simplify,
        time_flatten,
        time_project,
        time_reinsert,
        time_relax,
        time_certify,
        time_total,
        stretch_efficiency,
        area_ratio_std,
        log_area_std,
        area_weight,
        optimize_levels,
        optimize_iterations,
        rebalance_iterations,
    } = r;
    put!(
        input_vertices = input_vertices,
        input_faces = input_faces,
        unreferenced_vertices = unreferenced_vertices,
        simplified_vertices = simplified_vertices,
        simplified_faces = simplified_faces,
        collapses = collapses,
        fallback_collapses = fallback_collapses,
        base_vertices = base_vertices,
        flatten_moves = flatten_moves,
        flatten_rounds = flatten_rounds,
        invisible_faces_after_flatten = invisible_faces_after_flatten,
        splits = splits,
        relax_moves = relax_moves,
        path = path as u32,
        hausdorff = hausdorff,
        hausdorff_input_to_simplified = hausdorff_input_to_simplified,
        hausdorff_simplified_to_input = hausdorff_simplified_to_input,
        angle_distortion_sum = angle_distortion_sum,
        angle_distortion_mean = angle_distortion_mean,
        area_distortion = area_distortion,
        flipped_faces = flipped_faces,
        degenerate_faces = degenerate_faces,
        time_validate = time_validate,
        time_normalize = time_normalize,
        time_simplify = time_simplify,
        time_flatten = time_flatten,
        time_project = time_project,
        time_reinsert = time_reinsert,
        time_relax = time_relax,
        time_certify = time_certify,
        time_total = time_total,
        stretch_efficiency = stretch_efficiency,
        area_ratio_std = area_ratio_std,
        log_area_std = log_area_std,
        area_weight = area_weight,
        optimize_levels = optimize_levels,
        optimize_iterations = optimize_iterations,
        rebalance_iterations = rebalance_iterations,
    );
}

/// # Safety
/// `out` must point to `size` writable bytes of a `spherize_distortion` (size checked before).
unsafe fn write_distortion(out: *mut spherize_distortion, size: usize, d: &Distortion) {
    type D = spherize_distortion;
    macro_rules! put {
        ($($f:ident = $v:expr),* $(,)?) => { $( write_field!(out, D, size, $f, $v); )* };
    }
    put!(
        angle_sum = d.angle_sum,
        angle_mean = d.angle_mean,
        area = d.area,
        flipped = d.flipped,
        degenerate = d.degenerate,
        covering_degree = d.covering_degree,
        log_area_mean = d.log_area_mean,
        log_area_std = d.log_area_std,
        angle_error_mean_deg = d.angle_error_mean_deg,
        conformal_mean = d.conformal_mean,
        conformal_max = d.conformal_max,
        stretch_efficiency = d.stretch_efficiency,
        area_ratio_std = d.area_ratio_std,
    );
}

// ---------------------------------------------------------------------------
// The exported functions.

/// Fills `options` with the defaults, field by field for the first `struct_size` bytes, and
/// sets `options->struct_size = struct_size`. Pass `sizeof *options`. The defaults: method
/// `SPHERIZE_METHOD_CURVATURE`, curvature `SPHERIZE_CURVATURE_KS`, err 0.05, dist 1e-4,
/// iterations 1000, max_rounds 20, relax_sweeps 4, alexa_iterations 10000, flags 0, no
/// progress callback, energy `SPHERIZE_ENERGY_BALANCED`, area_weight 0 (the energy's own),
/// threads 0 (one per core).
///
/// Returns `SPHERIZE_NULL_ARGUMENT` when `options` is NULL, `SPHERIZE_INVALID_OPTION` when
/// `struct_size` is smaller than `sizeof(size_t)` or larger than the library's struct (a
/// program built against a newer header); nothing is written then.
///
/// # Safety
/// `options` must be NULL or point to `struct_size` writable bytes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn spherize_options_init(
    options: *mut spherize_options,
    struct_size: usize,
) -> Status {
    guard(|| {
        if options.is_null() {
            return Err(null("options"));
        }
        let ours = size_of::<spherize_options>();
        if struct_size < size_of::<usize>() || struct_size > ours {
            return err(
                Status::InvalidOption,
                format!(
                    "struct_size is {struct_size} but must be between {} and {ours} \
                     (sizeof(spherize_options) of this library)",
                    size_of::<usize>()
                ),
            );
        }
        let d = Options::default();
        type O = spherize_options;
        let p = options;
        let size = struct_size;
        write_field!(p, O, size, struct_size, struct_size);
        write_field!(p, O, size, method, SPHERIZE_METHOD_CURVATURE);
        write_field!(p, O, size, curvature, SPHERIZE_CURVATURE_KS);
        write_field!(p, O, size, err, d.err);
        write_field!(p, O, size, dist, d.dist);
        write_field!(p, O, size, iterations, d.iterations);
        write_field!(p, O, size, max_rounds, d.max_rounds);
        write_field!(p, O, size, relax_sweeps, d.relax_sweeps);
        write_field!(p, O, size, alexa_iterations, d.alexa_iterations);
        write_field!(p, O, size, flags, 0);
        write_field!(p, O, size, progress, None);
        write_field!(p, O, size, user_data, ptr::null_mut());
        write_field!(p, O, size, energy, SPHERIZE_ENERGY_BALANCED);
        write_field!(p, O, size, area_weight, 0.0);
        write_field!(p, O, size, threads, 0);
        Ok(())
    })
}

/// Maps a closed, connected, manifold, genus-0 triangle mesh one-to-one onto the unit sphere.
///
/// - `positions`: `vertex_count` points of 3 doubles (x, y, z), `position_stride` bytes apart
///   (0: packed, 24 bytes); any stride >= 24 is accepted, so interleaved vertex buffers pass
///   without a copy.
/// - `triangles`: `triangle_count` triples of 0-based vertex indices, wound consistently
///   (outward or inward: the map keeps the input's orientation).
/// - `options`: NULL for the defaults.
/// - `out_sphere` (required): room for `3 * vertex_count` doubles; receives one unit vector
///   per vertex, packed. Every face (in the input's winding) is then strictly positively
///   oriented seen from the centre for an outward-wound input (negatively for an inward one),
///   and the faces cover the sphere exactly once.
/// - `out_report` (optional, may be NULL): receives what the run measured.
///
/// Returns `SPHERIZE_OK`, or the status of the first failure; on failure nothing is written
/// and `spherize_last_error_message` names the offending element (face, vertex, edge, genus).
///
/// Any units: the mesh is rescaled exactly by a power of two before any computation, so a
/// mesh and the same mesh scaled by 2^k (from 2^-1000 to 2^1000, and beyond while no
/// coordinate leaves the normal range) get the same map, bit for bit; every decision is
/// exact at any scale. Memory: the memory the run is estimated to need (about 1 KiB per
/// face and 64 MiB) is reserved before it starts; when that fails the result is
/// `SPHERIZE_OUT_OF_MEMORY` with a message, and the process is unaffected.
///
/// # Safety
/// Pointers must be NULL or point to the documented number of elements.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn spherize_map(
    positions: *const f64,
    position_stride: usize,
    vertex_count: usize,
    triangles: *const u32,
    triangle_count: usize,
    options: *const spherize_options,
    out_sphere: *mut f64,
    out_report: *mut spherize_report,
) -> Status {
    guard(|| {
        if out_sphere.is_null() {
            return Err(null("out_sphere"));
        }
        let run = unsafe { read_options(options)? };
        let report_size = unsafe { out_struct_size(out_report, "spherize_report")? };
        let points = unsafe { read_points(positions, position_stride, vertex_count, "positions")? };
        let tris = unsafe { read_triangles(triangles, triangle_count)? };
        let out = run.with_progress(|o, p| pipeline::spherize_owned(points, tris, o, p))?;
        if out.sphere.len() != vertex_count {
            return err(
                Status::Panic,
                format!(
                    "the pipeline returned {} points for {vertex_count} vertices",
                    out.sphere.len()
                ),
            );
        }
        // Success: only now is the caller's memory written.
        unsafe {
            write_points(out_sphere, &out.sphere);
            if !out_report.is_null() {
                write_report(out_report, report_size, &out.report);
            }
        }
        Ok(())
    })
}

/// Validates a mesh without mapping it: the same checks, in the same order and with the same
/// statuses and messages as `spherize_map`. Only `SPHERIZE_FLAG_IGNORE_UNREFERENCED` of
/// `options` matters (NULL: defaults), but every field is checked.
///
/// - `out_orientation` (optional): +1 when the faces wind outward (positive enclosed volume),
///   -1 when they wind inward.
/// - `out_unreferenced_count` (optional): vertices used by no face (0 unless the flag is set).
///
/// Runs in O(n log n). Nothing is written on failure.
///
/// # Safety
/// Pointers must be NULL or point to the documented number of elements.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn spherize_validate(
    positions: *const f64,
    position_stride: usize,
    vertex_count: usize,
    triangles: *const u32,
    triangle_count: usize,
    options: *const spherize_options,
    out_orientation: *mut i32,
    out_unreferenced_count: *mut usize,
) -> Status {
    guard(|| {
        let run = unsafe { read_options(options)? };
        let mesh = unsafe {
            read_mesh(
                positions,
                position_stride,
                vertex_count,
                triangles,
                triangle_count,
                run.options.ignore_unreferenced,
            )?
        };
        unsafe {
            if !out_orientation.is_null() {
                out_orientation.write_unaligned(mesh.orientation());
            }
            if !out_unreferenced_count.is_null() {
                out_unreferenced_count.write_unaligned(mesh.unreferenced().len());
            }
        }
        Ok(())
    })
}

/// Diagnostic: step 2 alone. Validates the mesh, runs the quadric simplification that
/// `spherize_map` would run with these `options`, and returns the simplified mesh in the
/// INPUT's coordinates (the PCA normalization of step 1 undone) and winding.
///
/// Two-call pattern: call once with `out_positions`, `out_vertex_ids` and `out_triangles`
/// all NULL to get the counts in `*out_vertex_count` and `*out_triangle_count`; allocate;
/// call again with the buffers and their capacities (the simplification is deterministic, so
/// the counts are the same; it is computed again).
///
/// - `vertex_capacity`: room in `out_positions` (in points of 3 doubles) and in
///   `out_vertex_ids` (in values); ignored for NULL buffers.
/// - `triangle_capacity`: room in `out_triangles`, in triangles of 3 values.
/// - `out_vertex_count`, `out_triangle_count` (required): the counts of the simplified mesh.
/// - `out_positions` (optional): packed points of the simplified mesh.
/// - `out_vertex_ids` (optional): for each simplified vertex, its index in the input.
/// - `out_triangles` (optional): faces of the simplified mesh, indexing its own vertices
///   (0 .. *out_vertex_count - 1), wound like the input.
///
/// Returns `SPHERIZE_BUFFER_TOO_SMALL` (writing nothing) when a non-NULL buffer's capacity
/// is below the count; the message says how much is needed.
///
/// # Safety
/// Pointers must be NULL or point to the documented number of elements.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn spherize_simplify(
    positions: *const f64,
    position_stride: usize,
    vertex_count: usize,
    triangles: *const u32,
    triangle_count: usize,
    options: *const spherize_options,
    vertex_capacity: usize,
    triangle_capacity: usize,
    out_vertex_count: *mut usize,
    out_triangle_count: *mut usize,
    out_positions: *mut f64,
    out_vertex_ids: *mut u32,
    out_triangles: *mut u32,
) -> Status {
    guard(|| {
        if out_vertex_count.is_null() {
            return Err(null("out_vertex_count"));
        }
        if out_triangle_count.is_null() {
            return Err(null("out_triangle_count"));
        }
        let run = unsafe { read_options(options)? };
        let mesh = unsafe {
            read_mesh(
                positions,
                position_stride,
                vertex_count,
                triangles,
                triangle_count,
                run.options.ignore_unreferenced,
            )?
        };
        let coarse = run.with_progress(|o, p| pipeline::simplify_mesh(&mesh, o, p))?;
        let (nv, nt) = (coarse.vertices.len(), coarse.triangles.len());
        if (!out_positions.is_null() || !out_vertex_ids.is_null()) && vertex_capacity < nv {
            return err(
                Status::BufferTooSmall,
                format!(
                    "the simplified mesh has {nv} vertices but vertex_capacity is {vertex_capacity}"
                ),
            );
        }
        if !out_triangles.is_null() && triangle_capacity < nt {
            return err(
                Status::BufferTooSmall,
                format!(
                    "the simplified mesh has {nt} triangles but triangle_capacity is {triangle_capacity}"
                ),
            );
        }
        unsafe {
            out_vertex_count.write_unaligned(nv);
            out_triangle_count.write_unaligned(nt);
            if !out_positions.is_null() {
                write_points(out_positions, &coarse.positions);
            }
            if !out_vertex_ids.is_null() {
                for (i, &v) in coarse.vertices.iter().enumerate() {
                    out_vertex_ids.add(i).write_unaligned(v);
                }
            }
            if !out_triangles.is_null() {
                for (f, t) in coarse.triangles.iter().enumerate() {
                    for (k, &v) in t.iter().enumerate() {
                        out_triangles.add(3 * f + k).write_unaligned(v);
                    }
                }
            }
        }
        Ok(())
    })
}

/// Measures the distortion of a map of a mesh onto the sphere (the result of `spherize_map`,
/// or of any other tool): see `spherize_distortion` for the formula of each field.
///
/// The mesh (`positions`, `triangles`) must pass `spherize_validate` with
/// `SPHERIZE_FLAG_IGNORE_UNREFERENCED` (same statuses otherwise). `sphere` holds one point
/// per vertex, `sphere_stride` bytes apart (0: packed), all finite; they need not be unit
/// vectors nor a valid map (flipped and degenerate faces are counted, not refused).
/// `out_distortion` is required; nothing is written on failure. The measurement runs on
/// one thread per core (started for the call); its figures do not depend on the count.
///
/// # Safety
/// Pointers must be NULL or point to the documented number of elements.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn spherize_measure(
    positions: *const f64,
    position_stride: usize,
    vertex_count: usize,
    triangles: *const u32,
    triangle_count: usize,
    sphere: *const f64,
    sphere_stride: usize,
    out_distortion: *mut spherize_distortion,
) -> Status {
    guard(|| {
        if out_distortion.is_null() {
            return Err(null("out_distortion"));
        }
        let size = unsafe { out_struct_size(out_distortion, "spherize_distortion")? };
        let mesh = unsafe {
            read_mesh(
                positions,
                position_stride,
                vertex_count,
                triangles,
                triangle_count,
                true,
            )?
        };
        let sphere = unsafe { read_points(sphere, sphere_stride, vertex_count, "sphere")? };
        for (v, p) in sphere.iter().enumerate() {
            for (axis, c) in ["x", "y", "z"].iter().zip(p.to_array()) {
                if !c.is_finite() {
                    return err(
                        Status::NonFiniteCoordinate,
                        format!("sphere point {v} has a non-finite coordinate ({axis} = {c})"),
                    );
                }
            }
        }
        // On a pool of one thread per core, started for the call (not rayon's
        // global pool, whose threads would outlive it in the caller's process).
        let threads = crate::optimize::Threads::new(0)?;
        let d =
            threads.run(|| metrics::try_measure(mesh.positions(), &sphere, mesh.triangles()))?;
        unsafe { write_distortion(out_distortion, size, &d) };
        Ok(())
    })
}

/// Copies the message of the last failure of a call made on the calling thread (empty
/// before any failure; a successful call does not change it) into `buffer`, truncated to
/// `buffer_size - 1` bytes and always NUL-terminated when `buffer_size > 0`. A NULL `buffer`
/// is treated as `buffer_size == 0`.
///
/// Returns the length of the whole message in bytes, without the NUL: the message was
/// truncated when the result is >= `buffer_size`. Call with (NULL, 0) to size a buffer.
///
/// # Safety
/// `buffer` must be NULL or point to `buffer_size` writable bytes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn spherize_last_error_message(
    buffer: *mut c_char,
    buffer_size: usize,
) -> usize {
    catch_unwind(|| {
        LAST_ERROR.with(|e| {
            let e = e.borrow();
            let bytes = e.as_bytes();
            if !buffer.is_null() && buffer_size > 0 {
                let mut n = bytes.len().min(buffer_size - 1);
                while !e.is_char_boundary(n) {
                    n -= 1;
                }
                // SAFETY: the caller promises buffer_size writable bytes; n < buffer_size.
                unsafe {
                    ptr::copy_nonoverlapping(bytes.as_ptr(), buffer as *mut u8, n);
                    *buffer.add(n) = 0;
                }
            }
            bytes.len()
        })
    })
    .unwrap_or(0)
}

/// The name of a status as spelled in this header ("SPHERIZE_OK", "SPHERIZE_GENUS_NOT_ZERO",
/// ...), or "SPHERIZE_UNKNOWN_STATUS" for a value this library does not know. The string is
/// static: never free it.
#[unsafe(no_mangle)]
pub extern "C" fn spherize_status_name(status: u32) -> *const c_char {
    catch_unwind(|| status_name(status).as_ptr()).unwrap_or(c"SPHERIZE_UNKNOWN_STATUS".as_ptr())
}

fn status_name(status: u32) -> &'static std::ffi::CStr {
    let Some(s) = Status::ALL.iter().find(|s| **s as u32 == status) else {
        return c"SPHERIZE_UNKNOWN_STATUS";
    };
    match s {
        Status::Ok => c"SPHERIZE_OK",
        Status::NullArgument => c"SPHERIZE_NULL_ARGUMENT",
        Status::InvalidOption => c"SPHERIZE_INVALID_OPTION",
        Status::IndexOutOfRange => c"SPHERIZE_INDEX_OUT_OF_RANGE",
        Status::NonFiniteCoordinate => c"SPHERIZE_NON_FINITE_COORDINATE",
        Status::DegenerateFace => c"SPHERIZE_DEGENERATE_FACE",
        Status::DuplicateFace => c"SPHERIZE_DUPLICATE_FACE",
        Status::NonManifoldEdge => c"SPHERIZE_NON_MANIFOLD_EDGE",
        Status::NonManifoldVertex => c"SPHERIZE_NON_MANIFOLD_VERTEX",
        Status::OpenBoundary => c"SPHERIZE_OPEN_BOUNDARY",
        Status::InconsistentOrientation => c"SPHERIZE_INCONSISTENT_ORIENTATION",
        Status::MultipleComponents => c"SPHERIZE_MULTIPLE_COMPONENTS",
        Status::GenusNotZero => c"SPHERIZE_GENUS_NOT_ZERO",
        Status::TooFewVertices => c"SPHERIZE_TOO_FEW_VERTICES",
        Status::UnreferencedVertex => c"SPHERIZE_UNREFERENCED_VERTEX",
        Status::DidNotConverge => c"SPHERIZE_DID_NOT_CONVERGE",
        Status::Cancelled => c"SPHERIZE_CANCELLED",
        Status::OutOfMemory => c"SPHERIZE_OUT_OF_MEMORY",
        Status::Panic => c"SPHERIZE_PANIC",
        Status::BufferTooSmall => c"SPHERIZE_BUFFER_TOO_SMALL",
        Status::NotStarShaped => c"SPHERIZE_NOT_STAR_SHAPED",
        Status::ZeroVolume => c"SPHERIZE_ZERO_VOLUME",
        Status::CertificationFailed => c"SPHERIZE_CERTIFICATION_FAILED",
    }
}

/// The version of the library that is running, "MAJOR.MINOR.PATCH" (static: never free it).
/// Each of `major`, `minor`, `patch` is optional (may be NULL) and receives its number;
/// compare with `SPHERIZE_VERSION_MAJOR` etc. to check the header against the library.
///
/// # Safety
/// Each pointer must be NULL or point to a writable `uint32_t`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn spherize_version(
    major: *mut u32,
    minor: *mut u32,
    patch: *mut u32,
) -> *const c_char {
    catch_unwind(|| {
        let parts = [
            (major, env!("CARGO_PKG_VERSION_MAJOR")),
            (minor, env!("CARGO_PKG_VERSION_MINOR")),
            (patch, env!("CARGO_PKG_VERSION_PATCH")),
        ];
        for (p, v) in parts {
            if !p.is_null() {
                // SAFETY: the caller promises a writable uint32_t.
                unsafe { p.write_unaligned(v.parse().unwrap_or(0)) };
            }
        }
        concat!(env!("CARGO_PKG_VERSION"), "\0").as_ptr() as *const c_char
    })
    .unwrap_or(ptr::null())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn last_error() -> String {
        let n = unsafe { spherize_last_error_message(ptr::null_mut(), 0) };
        let mut buf = vec![0u8; n + 1];
        let m = unsafe { spherize_last_error_message(buf.as_mut_ptr() as *mut c_char, buf.len()) };
        assert_eq!(m, n);
        String::from_utf8(buf[..n].to_vec()).unwrap()
    }

    /// Every field of `spherize_report` is written by a successful map: the
    /// struct starts filled with a sentinel byte, and no field may still hold
    /// it. The destructuring has no `..`, so a field added to the C struct
    /// must be listed here too.
    #[test]
    fn a_map_writes_every_field_of_the_report() {
        const SENTINEL: u8 = 0xAB;
        fn unwritten<T: Copy>(x: T) -> bool {
            let bytes = unsafe {
                std::slice::from_raw_parts(&x as *const T as *const u8, std::mem::size_of::<T>())
            };
            bytes.iter().all(|&b| b == SENTINEL)
        }
        let s = crate::shapes::noisy_blob(1);
        let pos: Vec<f64> = s.positions.iter().flat_map(|p| p.to_array()).collect();
        let tris: Vec<u32> = s.triangles.iter().flatten().copied().collect();
        let mut sphere = vec![0.0f64; pos.len()];
        let mut rep = std::mem::MaybeUninit::<spherize_report>::uninit();
        let rep = unsafe {
            ptr::write_bytes(
                rep.as_mut_ptr() as *mut u8,
                SENTINEL,
                std::mem::size_of::<spherize_report>(),
            );
            let mut rep = rep.assume_init();
            rep.struct_size = std::mem::size_of::<spherize_report>();
            let status = spherize_map(
                pos.as_ptr(),
                0,
                s.positions.len(),
                tris.as_ptr(),
                s.triangles.len(),
                ptr::null(),
                sphere.as_mut_ptr(),
                &mut rep,
            );
            assert_eq!(status, Status::Ok, "{}", last_error());
            rep
        };
        let spherize_report {
            struct_size: _,
            input_vertices,
            input_faces,
            unreferenced_vertices,
            simplified_vertices,
            simplified_faces,
            collapses,
            fallback_collapses,
            base_vertices,
            flatten_moves,
            flatten_rounds,
            invisible_faces_after_flatten,
            splits,
            relax_moves,
            path,
            hausdorff,
            hausdorff_input_to_simplified,
            hausdorff_simplified_to_input,
            angle_distortion_sum,
            angle_distortion_mean,
            area_distortion,
            flipped_faces,
            degenerate_faces,
            time_validate,
            time_normalize,
            time_simplify,
            time_flatten,
            time_project,
            time_reinsert,
            time_relax,
            time_certify,
            time_total,
            stretch_efficiency,
            area_ratio_std,
            log_area_std,
            area_weight,
            optimize_levels,
            optimize_iterations,
            rebalance_iterations,
        } = rep;
        let mut missing = Vec::new();
        if unwritten(input_vertices) {
            missing.push("input_vertices");
        }
        if unwritten(input_faces) {
            missing.push("input_faces");
        }
        if unwritten(unreferenced_vertices) {
            missing.push("unreferenced_vertices");
        }
        if unwritten(simplified_vertices) {
            missing.push("simplified_vertices");
        }
        if unwritten(simplified_faces) {
            missing.push("simplified_faces");
        }
        if unwritten(collapses) {
            missing.push("collapses");
        }
        if unwritten(fallback_collapses) {
            missing.push("fallback_collapses");
        }
        if unwritten(base_vertices) {
            missing.push("base_vertices");
        }
        if unwritten(flatten_moves) {
            missing.push("flatten_moves");
        }
        if unwritten(flatten_rounds) {
            missing.push("flatten_rounds");
        }
        if unwritten(invisible_faces_after_flatten) {
            missing.push("invisible_faces_after_flatten");
        }
        if unwritten(splits) {
            missing.push("splits");
        }
        if unwritten(relax_moves) {
            missing.push("relax_moves");
        }
        if unwritten(path) {
            missing.push("path");
        }
        if unwritten(hausdorff) {
            missing.push("hausdorff");
        }
        if unwritten(hausdorff_input_to_simplified) {
            missing.push("hausdorff_input_to_simplified");
        }
        if unwritten(hausdorff_simplified_to_input) {
            missing.push("hausdorff_simplified_to_input");
        }
        if unwritten(angle_distortion_sum) {
            missing.push("angle_distortion_sum");
        }
        if unwritten(angle_distortion_mean) {
            missing.push("angle_distortion_mean");
        }
        if unwritten(area_distortion) {
            missing.push("area_distortion");
        }
        if unwritten(flipped_faces) {
            missing.push("flipped_faces");
        }
        if unwritten(degenerate_faces) {
            missing.push("degenerate_faces");
        }
        if unwritten(time_validate) {
            missing.push("time_validate");
        }
        if unwritten(time_normalize) {
            missing.push("time_normalize");
        }
        if unwritten(time_simplify) {
            missing.push("time_simplify");
        }
        if unwritten(time_flatten) {
            missing.push("time_flatten");
        }
        if unwritten(time_project) {
            missing.push("time_project");
        }
        if unwritten(time_reinsert) {
            missing.push("time_reinsert");
        }
        if unwritten(time_relax) {
            missing.push("time_relax");
        }
        if unwritten(time_certify) {
            missing.push("time_certify");
        }
        if unwritten(time_total) {
            missing.push("time_total");
        }
        if unwritten(stretch_efficiency) {
            missing.push("stretch_efficiency");
        }
        if unwritten(area_ratio_std) {
            missing.push("area_ratio_std");
        }
        if unwritten(log_area_std) {
            missing.push("log_area_std");
        }
        if unwritten(area_weight) {
            missing.push("area_weight");
        }
        if unwritten(optimize_levels) {
            missing.push("optimize_levels");
        }
        if unwritten(optimize_iterations) {
            missing.push("optimize_iterations");
        }
        if unwritten(rebalance_iterations) {
            missing.push("rebalance_iterations");
        }
        assert!(missing.is_empty(), "fields not written: {missing:?}");
    }

    #[test]
    fn a_panic_becomes_the_panic_status_with_its_message() {
        let status = guard(|| panic!("boom {}", 7));
        assert_eq!(status, Status::Panic);
        assert!(last_error().ends_with("boom 7"), "{}", last_error());
        let status = guard(|| std::panic::panic_any(42u8));
        assert_eq!(status, Status::Panic);
        assert!(last_error().ends_with("a panic without a message"));
    }

    #[test]
    fn the_last_error_is_per_thread() {
        let tetra = crate::shapes::tetrahedron();
        let pos: Vec<f64> = tetra.positions.iter().flat_map(|p| p.to_array()).collect();
        let mut tris: Vec<u32> = tetra.triangles.iter().flatten().copied().collect();
        tris[7] = 7;
        let status = unsafe {
            spherize_validate(
                pos.as_ptr(),
                0,
                4,
                tris.as_ptr(),
                4,
                ptr::null(),
                ptr::null_mut(),
                ptr::null_mut(),
            )
        };
        assert_eq!(status, Status::IndexOutOfRange);
        assert_eq!(
            last_error(),
            "face 2 uses vertex 7 but there are 4 vertices"
        );
        let other = std::thread::spawn(|| {
            let before = last_error();
            let status = unsafe { spherize_options_init(ptr::null_mut(), 8) };
            (before, status, last_error())
        })
        .join()
        .unwrap();
        assert_eq!(
            other,
            (
                String::new(),
                Status::NullArgument,
                "options is NULL".to_string()
            )
        );
        assert_eq!(
            last_error(),
            "face 2 uses vertex 7 but there are 4 vertices"
        );
    }

    #[test]
    fn version_constants_agree_with_cargo() {
        assert_eq!(
            SPHERIZE_VERSION_MAJOR.to_string(),
            env!("CARGO_PKG_VERSION_MAJOR")
        );
        assert_eq!(
            SPHERIZE_VERSION_MINOR.to_string(),
            env!("CARGO_PKG_VERSION_MINOR")
        );
        assert_eq!(
            SPHERIZE_VERSION_PATCH.to_string(),
            env!("CARGO_PKG_VERSION_PATCH")
        );
        let (mut a, mut b, mut c) = (9, 9, 9);
        let s = unsafe { spherize_version(&mut a, &mut b, &mut c) };
        let s = unsafe { std::ffi::CStr::from_ptr(s) }.to_str().unwrap();
        assert_eq!(
            s,
            format!("{SPHERIZE_VERSION_MAJOR}.{SPHERIZE_VERSION_MINOR}.{SPHERIZE_VERSION_PATCH}")
        );
        assert_eq!(
            (a, b, c),
            (
                SPHERIZE_VERSION_MAJOR,
                SPHERIZE_VERSION_MINOR,
                SPHERIZE_VERSION_PATCH
            )
        );
    }

    #[test]
    fn status_names_match_the_rust_names() {
        for s in Status::ALL {
            let c = unsafe { std::ffi::CStr::from_ptr(spherize_status_name(s as u32)) };
            assert_eq!(c.to_str().unwrap(), s.name());
        }
        let c = unsafe { std::ffi::CStr::from_ptr(spherize_status_name(9999)) };
        assert_eq!(c.to_str().unwrap(), "SPHERIZE_UNKNOWN_STATUS");
    }

    #[test]
    fn an_older_smaller_options_struct_is_read_field_by_field() {
        // An "older" struct that ends after `err`: the later fields take their defaults
        // even though the memory after it holds garbage.
        let mut o = spherize_options {
            struct_size: 0,
            method: 0,
            curvature: 0,
            err: 0.0,
            dist: 0.0,
            iterations: 0,
            max_rounds: 0,
            relax_sweeps: 0,
            alexa_iterations: 0,
            flags: 0,
            progress: None,
            user_data: ptr::null_mut(),
            energy: 0,
            area_weight: 0.0,
            threads: 0,
        };
        let old = offset_of!(spherize_options, err) + size_of::<f64>();
        assert_eq!(unsafe { spherize_options_init(&mut o, old) }, Status::Ok);
        assert_eq!(o.struct_size, old);
        assert_eq!(o.err, 0.05);
        assert_eq!(o.dist, 0.0, "init wrote past the caller's struct_size");
        o.err = 0.2;
        o.dist = -1.0; // beyond struct_size: must not be read
        o.flags = 0xffff;
        let run = unsafe { read_options(&o) }.unwrap();
        assert_eq!(run.options.err, 0.2);
        assert_eq!(run.options.dist, Options::default().dist);
        assert!(!run.options.ignore_unreferenced);
        // The same struct with its full size refuses the bad later fields.
        o.struct_size = size_of::<spherize_options>();
        assert_eq!(
            unsafe { read_options(&o) }.err().unwrap().status,
            Status::InvalidOption
        );
        o.struct_size = size_of::<spherize_options>() + 8;
        let e = unsafe { read_options(&o) }.err().unwrap();
        assert_eq!(e.status, Status::InvalidOption);
        assert!(e.message.contains("newer spherize.h"), "{}", e.message);
    }

    fn init_options() -> spherize_options {
        let mut o = std::mem::MaybeUninit::<spherize_options>::zeroed();
        let status =
            unsafe { spherize_options_init(o.as_mut_ptr(), size_of::<spherize_options>()) };
        assert_eq!(status, Status::Ok);
        unsafe { o.assume_init() }
    }

    #[test]
    fn energy_and_area_weight_are_read_and_checked() {
        let mut o = init_options();
        assert_eq!((o.energy, o.area_weight), (SPHERIZE_ENERGY_BALANCED, 0.0));
        for (value, energy) in [
            (SPHERIZE_ENERGY_DEFAULT, Energy::Balanced),
            (SPHERIZE_ENERGY_BALANCED, Energy::Balanced),
            (SPHERIZE_ENERGY_CONFORMAL, Energy::Conformal),
            (SPHERIZE_ENERGY_AUTHALIC, Energy::Authalic),
        ] {
            o.energy = value;
            let run = unsafe { read_options(&o) }.unwrap();
            assert_eq!(
                (run.options.energy, run.options.area_weight),
                (energy, None)
            );
        }
        o.energy = 4;
        let e = unsafe { read_options(&o) }.err().unwrap();
        assert_eq!(e.status, Status::InvalidOption);
        assert!(
            e.message
                .starts_with("energy is 4 but must be 0 (default), 1 (SPHERIZE_ENERGY_BALANCED)"),
            "{}",
            e.message
        );
        o.energy = SPHERIZE_ENERGY_CONFORMAL;
        for w in [1e-9, 0.25, 1.0] {
            o.area_weight = w;
            let run = unsafe { read_options(&o) }.unwrap();
            assert_eq!(run.options.area_weight, Some(w));
            assert_eq!(run.options.effective_area_weight(), w);
        }
        o.area_weight = -0.0;
        assert_eq!(
            unsafe { read_options(&o) }.unwrap().options.area_weight,
            None
        );
        for (w, text) in [
            (-0.5, "-0.5"),
            (1.5, "1.5"),
            (f64::NAN, "NaN"),
            (f64::INFINITY, "inf"),
        ] {
            o.area_weight = w;
            let e = unsafe { read_options(&o) }.err().unwrap();
            assert_eq!(e.status, Status::InvalidOption);
            assert_eq!(
                e.message,
                format!(
                    "area_weight is {text} but must be 0 (the energy's own weight) or in (0, 1]"
                )
            );
        }
        // A struct that ends before `energy`: both new fields take their defaults, the
        // (bad) values beyond its size are not read.
        o.energy = 99;
        o.area_weight = f64::NAN;
        o.struct_size = offset_of!(spherize_options, energy);
        let run = unsafe { read_options(&o) }.unwrap();
        assert_eq!(
            (run.options.energy, run.options.area_weight),
            (Energy::Balanced, None)
        );
        // ... and one that ends after `energy`, before `area_weight`.
        o.energy = SPHERIZE_ENERGY_AUTHALIC;
        o.struct_size = offset_of!(spherize_options, energy) + size_of::<u32>();
        let run = unsafe { read_options(&o) }.unwrap();
        assert_eq!(
            (run.options.energy, run.options.area_weight),
            (Energy::Authalic, None)
        );
    }

    #[test]
    fn threads_is_read_and_bounded() {
        let mut o = init_options();
        assert_eq!(o.threads, 0);
        for n in [0, 1, 2, 7, SPHERIZE_MAX_THREADS] {
            o.threads = n;
            assert_eq!(unsafe { read_options(&o) }.unwrap().options.threads, n);
        }
        for n in [SPHERIZE_MAX_THREADS + 1, 5000, u32::MAX] {
            o.threads = n;
            let e = unsafe { read_options(&o) }.err().unwrap();
            assert_eq!(e.status, Status::InvalidOption);
            assert_eq!(
                e.message,
                format!("threads is {n} but must be at most 1024 (0: one per core)")
            );
        }
        // A struct that ends before `threads` (the size of the previous header): the default,
        // the (bad) value beyond its size is not read.
        o.threads = 5000;
        o.struct_size = offset_of!(spherize_options, threads);
        assert_eq!(unsafe { read_options(&o) }.unwrap().options.threads, 0);
        // init of such a struct leaves `threads` unwritten.
        let mut small = init_options();
        small.threads = 77;
        let before = offset_of!(spherize_options, threads);
        assert_eq!(
            unsafe { spherize_options_init(&mut small, before) },
            Status::Ok
        );
        assert_eq!((small.struct_size, small.threads), (before, 77));
        // `threads` is the last field: the struct ends with it (up to padding).
        assert_eq!(
            size_of::<spherize_options>(),
            (before + size_of::<u32>()).next_multiple_of(align_of::<spherize_options>())
        );
    }
}
