//! Progress reporting and cancellation, shared by every stage.

use crate::error::{Error, Result, Status};

/// Stage of a run, as reported to the progress callback. Values are stable (C ABI).
#[repr(u32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stage {
    /// Validation of the input and construction of its connectivity.
    Validate = 0,
    /// Step 1: PCA pose and size normalization.
    Normalize = 1,
    /// Step 2: quadric simplification bounded by the Hausdorff distance `err`.
    Simplify = 2,
    /// Step 3: curvature-driven flattening rounds (fraction: rounds done / `max_rounds`).
    Flatten = 3,
    /// Step 4: visibility check, projection onto the sphere, fallback.
    Project = 4,
    /// Step 5: reinsertion of the removed vertices by vertex splits.
    Reinsert = 5,
    /// The optimizer's final phase on the full mesh, after step 5 (its levels run inside `Reinsert`).
    Relax = 6,
    /// The final certificate (every face positive, covering degree 1) and the distortion.
    Certify = 7,
    /// A baseline method (Alexa or radial projection) instead of steps 2 to 5.
    Baseline = 8,
}

/// Wraps an optional callback `(fraction in [0,1], stage) -> stop?`.
/// Stages call [`Progress::report`] at a bounded rate; when the callback
/// returns true the stage returns `Status::Cancelled` promptly.
pub struct Progress<'a> {
    callback: Option<&'a mut dyn FnMut(f64, Stage) -> bool>,
    /// The part of the stage that the fractions reported stand for
    /// ([`Progress::within`]): `lo + (hi - lo) * fraction` reaches the callback.
    span: (f64, f64),
}

impl<'a> Progress<'a> {
    pub fn none() -> Progress<'static> {
        Progress {
            callback: None,
            span: (0.0, 1.0),
        }
    }

    pub fn new(callback: &'a mut dyn FnMut(f64, Stage) -> bool) -> Self {
        Progress {
            callback: Some(callback),
            span: (0.0, 1.0),
        }
    }

    /// Runs `f` with the fractions it reports standing for `[lo, hi]` of
    /// the stage (two runs of one stage, one after the other, report one
    /// rising fraction).
    pub fn within<R>(&mut self, lo: f64, hi: f64, f: impl FnOnce(&mut Self) -> R) -> R {
        let outer = self.span;
        let (a, b) = outer;
        self.span = (a + (b - a) * lo, a + (b - a) * hi);
        let r = f(self);
        self.span = outer;
        r
    }

    /// Reports progress; returns `Err(Cancelled)` when the callback asks to stop.
    pub fn report(&mut self, stage: Stage, fraction: f64) -> Result<()> {
        if let Some(cb) = self.callback.as_mut() {
            let (lo, hi) = self.span;
            if cb(lo + (hi - lo) * fraction.clamp(0.0, 1.0), stage) {
                return Err(Error::new(
                    Status::Cancelled,
                    format!("cancelled by the progress callback during stage {stage:?}"),
                ));
            }
        }
        Ok(())
    }
}
