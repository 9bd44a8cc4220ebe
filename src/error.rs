//! Status codes and the error type shared by every stage and the C boundary.
//!
//! The numeric values of [`Status`] are part of the stable C ABI: they are
//! explicit, never reordered and never reused. New kinds of failure get new
//! numbers at the end.

use std::fmt;

/// Result of every exported call. `SPHERIZE_OK` is zero; every other value is
/// one kind of failure, with a detailed message available through
/// `spherize_last_error_message`.
#[repr(u32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Status {
    /// Success.
    Ok = 0,
    /// A required pointer argument was NULL.
    NullArgument = 1,
    /// An option is out of its documented range, or the options struct is too small.
    InvalidOption = 2,
    /// A face uses a vertex index that is not below the vertex count.
    IndexOutOfRange = 3,
    /// A vertex coordinate is NaN or infinite.
    NonFiniteCoordinate = 4,
    /// A face repeats a vertex or has zero area (its corners are collinear).
    DegenerateFace = 5,
    /// Two faces use the same three vertices.
    DuplicateFace = 6,
    /// An edge is shared by more than two faces.
    NonManifoldEdge = 7,
    /// A vertex is pinched: the faces around it form more than one fan.
    NonManifoldVertex = 8,
    /// An edge is used by only one face: the surface has a hole.
    OpenBoundary = 9,
    /// Two faces sharing an edge traverse it in the same direction.
    InconsistentOrientation = 10,
    /// The faces form more than one connected component.
    MultipleComponents = 11,
    /// The closed surface has a genus other than zero.
    GenusNotZero = 12,
    /// Fewer than 4 vertices or 4 faces: no closed triangulated surface.
    TooFewVertices = 13,
    /// A vertex is used by no face (see `SPHERIZE_FLAG_IGNORE_UNREFERENCED`).
    UnreferencedVertex = 14,
    /// The method did not reach a valid map (for example Alexa's relaxation ended with flips).
    DidNotConverge = 15,
    /// The progress callback asked to stop.
    Cancelled = 16,
    /// The memory the call needs cannot be allocated (it is estimated and reserved before
    /// the call allocates for the mesh; the message says how much).
    OutOfMemory = 17,
    /// A bug: a panic inside the library was caught at the C boundary.
    Panic = 18,
    /// A caller-provided buffer is too small.
    BufferTooSmall = 19,
    /// Radial projection was asked for a mesh that is not star-shaped from its centroid.
    NotStarShaped = 20,
    /// The enclosed volume is exactly zero, so the orientation of the surface is undefined.
    ZeroVolume = 21,
    /// The final certificate of the map failed (a bug, reported instead of a wrong map).
    CertificationFailed = 22,
}

impl Status {
    /// Stable name of the status, as spelled in the C header.
    pub fn name(self) -> &'static str {
        match self {
            Status::Ok => "SPHERIZE_OK",
            Status::NullArgument => "SPHERIZE_NULL_ARGUMENT",
            Status::InvalidOption => "SPHERIZE_INVALID_OPTION",
            Status::IndexOutOfRange => "SPHERIZE_INDEX_OUT_OF_RANGE",
            Status::NonFiniteCoordinate => "SPHERIZE_NON_FINITE_COORDINATE",
            Status::DegenerateFace => "SPHERIZE_DEGENERATE_FACE",
            Status::DuplicateFace => "SPHERIZE_DUPLICATE_FACE",
            Status::NonManifoldEdge => "SPHERIZE_NON_MANIFOLD_EDGE",
            Status::NonManifoldVertex => "SPHERIZE_NON_MANIFOLD_VERTEX",
            Status::OpenBoundary => "SPHERIZE_OPEN_BOUNDARY",
            Status::InconsistentOrientation => "SPHERIZE_INCONSISTENT_ORIENTATION",
            Status::MultipleComponents => "SPHERIZE_MULTIPLE_COMPONENTS",
            Status::GenusNotZero => "SPHERIZE_GENUS_NOT_ZERO",
            Status::TooFewVertices => "SPHERIZE_TOO_FEW_VERTICES",
            Status::UnreferencedVertex => "SPHERIZE_UNREFERENCED_VERTEX",
            Status::DidNotConverge => "SPHERIZE_DID_NOT_CONVERGE",
            Status::Cancelled => "SPHERIZE_CANCELLED",
            Status::OutOfMemory => "SPHERIZE_OUT_OF_MEMORY",
            Status::Panic => "SPHERIZE_PANIC",
            Status::BufferTooSmall => "SPHERIZE_BUFFER_TOO_SMALL",
            Status::NotStarShaped => "SPHERIZE_NOT_STAR_SHAPED",
            Status::ZeroVolume => "SPHERIZE_ZERO_VOLUME",
            Status::CertificationFailed => "SPHERIZE_CERTIFICATION_FAILED",
        }
    }

    /// Every status, in numeric order (for tests and bindings).
    pub const ALL: [Status; 23] = [
        Status::Ok,
        Status::NullArgument,
        Status::InvalidOption,
        Status::IndexOutOfRange,
        Status::NonFiniteCoordinate,
        Status::DegenerateFace,
        Status::DuplicateFace,
        Status::NonManifoldEdge,
        Status::NonManifoldVertex,
        Status::OpenBoundary,
        Status::InconsistentOrientation,
        Status::MultipleComponents,
        Status::GenusNotZero,
        Status::TooFewVertices,
        Status::UnreferencedVertex,
        Status::DidNotConverge,
        Status::Cancelled,
        Status::OutOfMemory,
        Status::Panic,
        Status::BufferTooSmall,
        Status::NotStarShaped,
        Status::ZeroVolume,
        Status::CertificationFailed,
    ];
}

/// A failure: its kind and a message that names the offending element and numbers.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Error {
    pub status: Status,
    pub message: String,
}

impl Error {
    pub fn new(status: Status, message: impl Into<String>) -> Self {
        Error {
            status,
            message: message.into(),
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.status.name(), self.message)
    }
}

impl std::error::Error for Error {}

pub type Result<T> = std::result::Result<T, Error>;

/// Shorthand used across the crate: `err(Status::X, format!(...))`.
pub fn err<T>(status: Status, message: impl Into<String>) -> Result<T> {
    Err(Error::new(status, message))
}

/// Runs `body`, turning a panic inside it into `Status::Panic` with the
/// panic's message ("internal error (a bug in spherize, please report it):
/// ..."). The one boundary the C ABI (`ffi::guard`) and the command both use:
/// a panic never unwinds into the caller. The payload is dropped here; a
/// payload whose destructor panics aborts (Rust's rule); ours are strings.
pub fn catch_panic<T>(body: impl FnOnce() -> Result<T>) -> Result<T> {
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(body)) {
        Ok(r) => r,
        Err(payload) => {
            let what = if let Some(s) = payload.downcast_ref::<&str>() {
                (*s).to_string()
            } else if let Some(s) = payload.downcast_ref::<String>() {
                s.clone()
            } else {
                "a panic without a message".to_string()
            };
            drop(payload);
            err(
                Status::Panic,
                format!("internal error (a bug in spherize, please report it): {what}"),
            )
        }
    }
}

/// Bytes per face and per vertex, and a fixed amount, that a call is
/// estimated to need at its peak (see [`probe_memory`]). Not part of the C API.
///
/// cbindgen:ignore
#[derive(Clone, Copy, Debug)]
pub struct MemoryEstimate {
    pub per_face: usize,
    pub per_vertex: usize,
    pub fixed: usize,
}

/// cbindgen:ignore
impl MemoryEstimate {
    /// Validation ([`crate::mesh::Mesh::new`]): the half-edges out of each
    /// vertex, the twins, the fans and the components (`bench_pipeline
    /// --stage-memory` at 799,506 vertices: 100 MB, about 65 bytes per
    /// face), or, on a mesh with a defective edge, the edge keys and their
    /// sort as well (about 150 bytes per face when it was the only path).
    pub const VALIDATE: MemoryEstimate = MemoryEstimate {
        per_face: 320,
        per_vertex: 96,
        fixed: 1 << 20,
    };
    /// A whole map (steps 1 to 5, the optimizer and the certificate), or the
    /// simplification alone: twice the peak heap measured with heaptrack on
    /// the CLI (about 500 bytes per face, file reading included, on meshes of
    /// 8 thousand to 330 thousand faces), and 64 MiB for the optimizer's
    /// threads (their stacks) and the allocator's own reservations: with less,
    /// a sweep of address-space limits found runs that passed the probe and
    /// then failed an allocation.
    pub const MAP: MemoryEstimate = MemoryEstimate {
        per_face: 1024,
        per_vertex: 256,
        fixed: 64 << 20,
    };
    /// A whole map with the Newton final phase (`Options::newton`): `MAP`
    /// and twice what the Newton step keeps (per face its Hessian, energy
    /// and gradient, about 250 bytes; per vertex its basis, gradient, CG
    /// vectors and the assembled blocks of its row, about 500 bytes).
    pub const MAP_NEWTON: MemoryEstimate = MemoryEstimate {
        per_face: 1024 + 512,
        per_vertex: 256 + 1024,
        fixed: 64 << 20,
    };
    /// The estimate of a map with these options (`MAP` or `MAP_NEWTON`).
    pub fn map(opts: &crate::Options) -> MemoryEstimate {
        if opts.final_newton() && opts.relax_sweeps > 0 {
            MemoryEstimate::MAP_NEWTON
        } else {
            MemoryEstimate::MAP
        }
    }
    /// The distortion metrics.
    pub const MEASURE: MemoryEstimate = MemoryEstimate {
        per_face: 128,
        per_vertex: 128,
        fixed: 1 << 20,
    };

    /// The estimate for a mesh, in bytes (None when it does not fit in a `usize`).
    pub fn bytes(&self, vertices: usize, faces: usize) -> Option<usize> {
        faces
            .checked_mul(self.per_face)?
            .checked_add(vertices.checked_mul(self.per_vertex)?)?
            .checked_add(self.fixed)
    }
}

/// Checks, before any allocation whose size comes from the input, that the
/// memory a call is estimated to need can be had: reserves it in one
/// fallible allocation (address space only, never touched) and frees it at
/// once. `OutOfMemory` with a message when it cannot, so that the caller gets
/// a status instead of the abort with which Rust answers a failed
/// allocation. `what` names the call ("mapping", "validating").
pub fn probe_memory(
    estimate: MemoryEstimate,
    vertices: usize,
    faces: usize,
    what: &str,
) -> Result<()> {
    let fail = |bytes: Option<usize>| {
        let need = match bytes {
            Some(b) => format!("about {} MiB", b.div_ceil(1 << 20)),
            None => "more than the address space".to_string(),
        };
        Error::new(
            Status::OutOfMemory,
            format!(
                "out of memory: {what} a mesh of {vertices} vertices and {faces} faces needs {need}, which cannot be allocated"
            ),
        )
    };
    let bytes = estimate.bytes(vertices, faces);
    let Some(b) = bytes.filter(|&b| b <= isize::MAX as usize) else {
        return Err(fail(bytes));
    };
    let mut probe: Vec<u8> = Vec::new();
    if probe.try_reserve_exact(b).is_err() {
        return Err(fail(bytes));
    }
    // Keeps the reservation from being optimized away.
    std::hint::black_box(&mut probe);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_estimate_beyond_the_address_space_is_out_of_memory() {
        let e = probe_memory(
            MemoryEstimate::MAP,
            usize::MAX / 4,
            usize::MAX / 4,
            "mapping",
        )
        .unwrap_err();
        assert_eq!(e.status, Status::OutOfMemory);
        assert!(
            e.message.starts_with("out of memory: mapping a mesh of"),
            "{e}"
        );
        assert!(e.message.contains("more than the address space"), "{e}");
        // 2^62 bytes fit in a usize but no machine has them
        let e = probe_memory(MemoryEstimate::MAP, 0, 1 << 52, "mapping").unwrap_err();
        assert_eq!(e.status, Status::OutOfMemory, "{e}");
        assert!(e.message.contains("MiB, which cannot be allocated"), "{e}");
        probe_memory(MemoryEstimate::MAP, 1000, 2000, "mapping").unwrap();
    }

    #[test]
    fn the_newton_final_phase_is_estimated_larger() {
        let (n, f) = (100_000, 200_000);
        let plain = MemoryEstimate::map(&crate::Options::default()).bytes(n, f);
        let newton = crate::Options {
            newton: true,
            ..crate::Options::default()
        };
        assert!(MemoryEstimate::map(&newton).bytes(n, f) > plain);
        // Without a final phase there is no Newton step to hold.
        let none = crate::Options {
            relax_sweeps: 0,
            ..newton
        };
        assert_eq!(MemoryEstimate::map(&none).bytes(n, f), plain);
    }
}
