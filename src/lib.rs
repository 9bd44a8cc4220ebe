//! spherize: one-to-one maps of closed, genus-0, manifold triangle meshes
//! onto the unit sphere, after "Direct spherical parameterization based on
//! surface curvature" (curvature-driven flattening + progressive mesh), with
//! its baselines, distortion metrics and a stable C ABI (`ffi`).
//!
//! Start at [`pipeline`]: it shows how the steps are chained, each in the
//! module named after it.

// ---------------------------------------------------------------------------
// The supported Rust API: what the re-exports below name, and these modules.
// Their items follow semantic versioning with the C ABI's rules (fields of
// options and reports are only added, status values never reused).
//
// - `spherize(positions, triangles, &Options, &mut Progress)` and
//   `spherize_mesh(&Mesh, ...)` map; `Output` holds the sphere and the `Report`.
// - `Mesh::new` validates once and returns a typed `Error` naming the element.
// - `Options` (with `Method`, `Curvature`, `Energy`), `Progress` and `Stage`.
// - `metrics::measure` (the paper's D_A and D_S and the area figures) and
//   `certify` (the exact check of a map), on any map.
// - `predicates::orient_origin`, the exact orientation test the certificate uses.
// - `shapes`: the generated meshes the tests use (hard, non-star-shaped forms
//   and long tubes), for users who want to test their own pipeline.
// - `ffi`: the C ABI itself (`include/spherize.h`); Rust callers use the above.

pub mod certify;
pub mod error;
pub mod ffi;
pub mod mesh;
pub mod metrics;
pub mod options;
pub mod pipeline;
pub mod predicates;
pub mod progress;
pub mod report;
pub mod shapes;

// ---------------------------------------------------------------------------
// Internal: the steps of the method and their research knobs (the options of
// the simplifier, the flattening, the reinsertion and the optimizer, the
// alternative movers). Public only so that the workspace's studies,
// benchmarks and tests can reach them; hidden from the documentation, with
// no stability promise. `pipeline` shows how they are chained.

#[doc(hidden)]
pub mod adjacency;
#[doc(hidden)]
pub mod baselines;
#[doc(hidden)]
pub mod flatten;
#[doc(hidden)]
pub mod normalize;
#[doc(hidden)]
pub mod optimize;
#[doc(hidden)]
pub mod order;
#[doc(hidden)]
pub mod progressive;
/// Random meshes and corruptions of the campaigns (`tests/campaign.rs`).
#[doc(hidden)]
pub mod random;
#[doc(hidden)]
pub mod reinsert;
#[doc(hidden)]
pub mod simplify;
#[doc(hidden)]
pub mod visibility;

pub use error::{Error, Result, Status};
pub use mesh::{Mesh, ValidateOptions};
pub use options::{Curvature, Energy, Method, Options};
pub use pipeline::{Output, spherize, spherize_mesh, spherize_owned};
pub use progress::{Progress, Stage};
pub use report::{Path, Report};
