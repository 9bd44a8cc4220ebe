//! The distortion targets of issue 10 and the figures they are judged
//! against, shared by `spherize-table` (which prints a PASS or FAIL line for
//! each, into docs/results.md) and `tests/targets.rs` (which fails when a
//! target met today is missed).
//!
//! The figures are quoted, not measured by this project's commands: Praun and
//! Hoppe's own SphereParam program as measured by us (log-area std, D_A
//! mean), and the D_A mean of Choi et al.'s spherical conformal map (SCM)
//! where it returns a valid map.

/// The quoted figures of one shared mesh (by file stem).
pub struct Reference {
    pub mesh: &'static str,
    pub praun_hoppe_log_area_std: f64,
    pub praun_hoppe_angle_mean: f64,
    pub scm_angle_mean: Option<f64>,
}

/// One per mesh of ../shared/meshes/valid.
pub const REFERENCES: [Reference; 8] = [
    reference("blobby", 0.225, 0.073, Some(0.0025)),
    reference("cactus", 0.639, 8.35, None),
    reference("cheburashka", 0.465, 1.63, None),
    reference("dino", 0.981, 13.7, None),
    reference("fandisk", 0.187, 0.140, Some(0.0019)),
    reference("homer", 0.574, 2.28, None),
    reference("nefertiti", 0.313, 0.617, None),
    reference("spot", 0.354, 0.723, Some(0.0072)),
];

const fn reference(mesh: &'static str, lstd: f64, da: f64, scm: Option<f64>) -> Reference {
    Reference {
        mesh,
        praun_hoppe_log_area_std: lstd,
        praun_hoppe_angle_mean: da,
        scm_angle_mean: scm,
    }
}

/// The balanced energy's target: log-area std and D_A mean both at or
/// below Praun-Hoppe's. The authalic energy's: log-area std at most this.
pub const AUTHALIC_LOG_AREA_STD: f64 = 0.15;
/// The conformal energy's target: D_A mean at most this multiple of SCM's.
pub const CONFORMAL_OVER_SCM: f64 = 2.0;

impl Reference {
    /// The balanced energy's target, per figure: whether the log-area std
    /// and the D_A mean are at or below Praun-Hoppe's (the target is met
    /// when both are).
    pub fn balanced(&self, log_area_std: f64, angle_mean: f64) -> (bool, bool) {
        (
            log_area_std <= self.praun_hoppe_log_area_std,
            angle_mean <= self.praun_hoppe_angle_mean,
        )
    }

    /// The conformal energy's bound on the D_A mean ([`CONFORMAL_OVER_SCM`]
    /// times SCM's), on the meshes with an SCM figure.
    pub fn conformal_bound(&self) -> Option<f64> {
        self.scm_angle_mean.map(|scm| CONFORMAL_OVER_SCM * scm)
    }
}

/// Whether an authalic map's log-area std meets its target.
pub fn authalic(log_area_std: f64) -> bool {
    log_area_std <= AUTHALIC_LOG_AREA_STD
}

/// The reference of a mesh file name (`spot.obj`: `spot`).
pub fn reference_of(name: &str) -> Option<&'static Reference> {
    let stem = name.split('.').next().unwrap_or(name);
    REFERENCES.iter().find(|r| r.mesh == stem)
}
