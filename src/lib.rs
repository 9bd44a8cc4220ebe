//! spherize: one-to-one maps of closed, genus-0, manifold triangle meshes
//! onto the unit sphere, after "Direct spherical parameterization based on
//! surface curvature" (curvature-driven flattening + progressive mesh), with
//! its baselines, distortion metrics and a stable C ABI (`ffi`).
//!
//! Start at [`pipeline`]: it shows how the steps are chained, each in the
//! module named after it.

pub mod error;
pub mod mesh;
pub mod options;
pub mod predicates;
pub mod progress;
pub mod progressive;
pub mod random;
pub mod report;
pub mod shapes;

pub mod baselines;
pub mod certify;
pub mod flatten;
pub mod metrics;
pub mod normalize;
pub mod optimize;
pub mod reinsert;
pub mod simplify;
pub mod visibility;

pub mod pipeline;

pub mod ffi;

pub use error::{Error, Result, Status};
pub use mesh::{Mesh, ValidateOptions};
pub use options::{Curvature, Energy, Method, Options};
pub use pipeline::{Output, spherize, spherize_mesh};
pub use progress::{Progress, Stage};
pub use report::{Path, Report};
