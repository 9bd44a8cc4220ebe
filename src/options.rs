//! Options of a run, in Rust form. The C struct `spherize_options` (see
//! `ffi.rs`) converts into this; zero fields there mean "default".

use crate::error::{Result, Status, err};

/// Which parameterization method runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// The paper's curvature-driven method (steps 1 to 5). Default.
    Curvature,
    /// Alexa's spherical relaxation (baseline).
    Alexa,
    /// Plain radial projection from the centroid (Kent et al.; baseline, star-shaped inputs only).
    Radial,
}

/// Which curvature drives the flattening of step 3.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Curvature {
    /// Eq. (3): angle defect over (mean face area + one third of the 1-ring area). Default.
    Ks,
    /// Eq. (1): 3 * angle defect over the 1-ring area.
    K,
}

/// The area weight of the default energy, [`Energy::Balanced`].
///
/// Chosen with `energy_study --weight 0.75 --weight 0.76 --weight 0.77
/// --weight 0.78 --weight 0.85` on the eight shared meshes (the angle
/// term's square is 1 from 0.75 to 0.85, see
/// [`crate::optimize::energy::angle_square`]; the coarse levels weigh area
/// 0.95 at all of these, [`crate::reinsert::coarse_area_weight`]): at 0.77
/// six of the eight meshes have both figures at or below Praun-Hoppe's,
/// five at 0.85 (the default until e27ccde) and at 0.75, 0.76 and 0.78.
/// The window is narrow: blobby's D_A mean needs at most about 0.77
/// (0.0709 at 0.76, 0.0726 at 0.77, 0.0747 at 0.78, 0.0882 at 0.85,
/// against 0.073) and fandisk's log-area std at least 0.77 (0.191 at
/// 0.76, 0.185 at 0.77, against 0.187). From 0.85 to 0.77 the log-area
/// std rises on every mesh (blobby 0.133 to 0.198, spot 0.270 to 0.302,
/// nefertiti 0.242 to 0.251) and the D_A mean falls on every mesh
/// (nefertiti 0.6158 to 0.6065, spot 0.685 to 0.639); both stay at or
/// below Praun-Hoppe's on the six. Cactus and dino miss their log-area std
/// at any weight up to 0.9 (the authalic energy meets it on six of eight);
/// the rebalancing of [`REBALANCE_ABOVE`] meets it for them.
///
/// Those are the figures of each mesh as read; turned by 1 to 4 millionths
/// of a radian (`energy_study --rotate 4`: the PCA normalization turns it
/// back, so the same map up to rounding) four of the meshes move by more
/// than the margins above, because a near-tie in step 2's collapse order
/// or in a line search goes the other way and the hierarchy or the path
/// of the optimizer differs (nefertiti's turned maps had 30 or 32 levels).
/// Least, median and largest of the five maps at 0.77: nefertiti's D_A
/// mean 0.603 / 0.638 / 0.855 (Praun-Hoppe 0.617), spot's log-area std
/// 0.249 / 0.282 / 0.374 (0.354), homer's 0.539 / 0.552 / 0.586 (0.574),
/// cheburashka's D_A 0.818 / 0.908 / 1.027; blobby, fandisk (and the
/// margins that fix the window) do not move. By the medians five meshes
/// meet both figures at 0.77 (nefertiti's D_A misses), four at 0.74,
/// 0.76, 0.78 and 0.8: 0.77 stays, and the sixth mesh of the table is met
/// by the chance of the unturned input. A change that moves a figure by
/// less than that spread is not measured by one map.
///
/// All of the above weighted both terms of a face by its share. Since the
/// angle term weighs each face the same and the area term the square
/// root of its share ([`crate::optimize::energy::term_weights`]), by the
/// medians of the same five maps six meshes meet both figures at 0.75 and
/// 0.77 and five at 0.79 (blobby's D_A mean 0.0685, 0.0712 and 0.0741
/// against 0.073), and at 0.75 and 0.77 every one of the five maps of the
/// six does. 0.77 stays, with the wider margins of the turned maps: the
/// largest log-area std of homer 0.535 against 0.566 at 0.75 (0.574),
/// of cheburashka 0.461 against 0.460 (0.465); nefertiti's largest D_A
/// mean 0.576 and 0.574 (0.617).
pub const BALANCED_AREA_WEIGHT: f64 = 0.77;

/// What the optimizer of the sphere embedding ([`crate::optimize`]) minimizes.
/// Each is a preset of the weight between area and angle distortion
/// ([`Energy::area_weight`]); [`Options::area_weight`] overrides it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Energy {
    /// Area and angles together (area weight [`BALANCED_AREA_WEIGHT`], 0.77),
    /// and at the area weight [`REBALANCE_AREA_WEIGHT`] after the final
    /// phase where that leaves the area far from the input's
    /// ([`REBALANCE_ABOVE`]). Default.
    Balanced,
    /// Angles only (area weight 0): a conformal map, as far as bijectivity
    /// allows. Its final phase takes projected Newton steps, as with
    /// [`Options::newton`]: the angle energy alone is too ill-conditioned
    /// for the gradient steps (on fandisk 4 Newton iterations reach a D_A
    /// mean of 0.0013 where gradient steps stop at 0.0080).
    Conformal,
    /// Area-preserving (area weight 0.99): the angle term that is left, a
    /// logarithmic barrier ([`crate::optimize::energy::angle_log`]), keeps
    /// triangles from degenerating (pure area would let slivers cost
    /// nothing) while letting them stretch where the map must. Its final
    /// phase takes projected Newton steps too: measured with `energy_study
    /// --weight 0.99 --rotate 4` with and without `--newton` (medians of
    /// five maps, default iterations), the log-area std of cactus 0.213
    /// against 0.278, dino 0.345 against 0.473, cheburashka 0.069 against
    /// 0.092, homer 0.054 against 0.088, nefertiti 0.032 against 0.058,
    /// spot 0.042 against 0.065 (blobby and fandisk 0.014 and 0.021 against
    /// 0.020 and 0.024); the D_A mean 5 to 30% higher (homer 11.3 against
    /// 9.8), and nefertiti's map takes about 0.7 s longer. (Measured at
    /// d0ce15c; the sweep that now starts a Newton phase lowered dino's
    /// median to 0.261: `optimize_embedding`.)
    Authalic,
}

impl Energy {
    /// Every energy, in the order of their C values.
    pub const ALL: [Energy; 3] = [Energy::Balanced, Energy::Conformal, Energy::Authalic];

    /// The weight of the area term of this energy, in [0, 1].
    pub fn area_weight(self) -> f64 {
        match self {
            Energy::Balanced => BALANCED_AREA_WEIGHT,
            Energy::Conformal => 0.0,
            Energy::Authalic => 0.99,
        }
    }

    /// Iterations of the final phase per sweep of [`Options::relax_sweeps`]:
    /// [`AUTHALIC_ITERATIONS_PER_SWEEP`] for the authalic energy, 1 for the others.
    pub fn iterations_per_sweep(self) -> u32 {
        match self {
            Energy::Authalic => AUTHALIC_ITERATIONS_PER_SWEEP,
            Energy::Balanced | Energy::Conformal => 1,
        }
    }

    /// Steep iterations of the final phase per sweep of
    /// [`Options::relax_sweeps`] ([`crate::optimize::energy::STEEP_POWER`]):
    /// [`AUTHALIC_STEEP_ITERATIONS_PER_SWEEP`] for the authalic energy, 0
    /// for the others.
    pub fn steep_iterations_per_sweep(self) -> u32 {
        match self {
            Energy::Authalic => AUTHALIC_STEEP_ITERATIONS_PER_SWEEP,
            Energy::Balanced | Energy::Conformal => 0,
        }
    }

    /// Lower-case name, as the command line and the bindings spell it.
    pub fn name(self) -> &'static str {
        match self {
            Energy::Balanced => "balanced",
            Energy::Conformal => "conformal",
            Energy::Authalic => "authalic",
        }
    }
}

/// The final phase's iterations per sweep with [`Energy::Authalic`]: its
/// area term, held by an angle barrier of weight 0.01, takes more Newton
/// iterations to spread the area of long parts than the other energies
/// take to converge.
///
/// Measured with `energy_study --weight 0.99 --newton --rotate 4 --iterations N`
/// (medians of five maps; the largest of the five in brackets), at 4, 8
/// and 12 iterations: the log-area std of dino 0.260 (0.339), 0.130
/// (0.169) and 0.117 (0.135), cactus 0.205, 0.190 and 0.182, cheburashka
/// 0.062, 0.055 and 0.054, homer 0.051, 0.048 and 0.047 (blobby, fandisk,
/// nefertiti and spot within 0.001: their final phase converges before 8).
/// The D_A mean rises (homer 12.5, 16.9 and 18.8; cheburashka 8.5, 11.5
/// and 12.4), and nefertiti's map took 2.85 s against 2.51 s at 4.
///
/// Six since three (12 iterations at the default 4 sweeps): at 24, by the
/// same command, only cactus and dino change (medians 0.161 and 0.105
/// against 0.182 and 0.117; largest 0.187 and 0.118 against 0.187 and
/// 0.135); the six others stop on the tolerance before 12 and keep their
/// maps bit for bit, and their time. The long thin parts are what the
/// extra iterations are for: `tube_study --only NAME --weight 0.99
/// --newton --iterations N` gives the small 10^3 tube a least slice ratio
/// of 0.110 at 12, 0.371 at 20, 0.902 at 24 and 0.921 at 30, the small
/// spiral 0.377, 0.840, 0.914 and 0.929 (`tests/tubes.rs` asks for 1/3).
/// Cactus converges by 24 (at 48 and 96, with a tolerance of 1e-7, 0.165):
/// its 0.15 is not a matter of iterations. The large tubes do not move
/// at all with more (the 10^3 one stays at 0.090 after 100 iterations):
/// their Newton steps are stopped by the orientation bound of a few
/// nearly degenerate faces at 1e-6 to 1e-3 of the full step, and freed of
/// those faces (their vertices frozen, as the gradient step does) the
/// steps are taken whole but the conjugate gradients, not converged after
/// 3000 iterations, carry nothing of the tube-long imbalance.
pub const AUTHALIC_ITERATIONS_PER_SWEEP: u32 = 6;

/// The authalic energy's steep iterations per sweep: after its
/// [`AUTHALIC_ITERATIONS_PER_SWEEP`], its final phase goes on with the area
/// term raised to the power [`crate::optimize::energy::STEEP_POWER`], which
/// weighs the most crushed and most blown-up faces more (8 iterations at the
/// default 4 sweeps).
///
/// Measured (before their angle weight was lowered,
/// [`crate::optimize::energy::STEEP_ANGLE`], whose notes give the figures
/// since) with `energy_study --weight authalic --rotate 4` against
/// `energy_study --weight 0.99 --newton --iterations 24 --rotate 4` (the
/// same map without them; medians of five maps, the largest in brackets):
/// the log-area std of cactus 0.143 (0.153) against 0.161 (0.187), dino
/// 0.093 (0.103) against 0.105 (0.118), cheburashka 0.045 against 0.054,
/// homer 0.043 against 0.047, spot 0.036 against 0.039, nefertiti 0.023
/// against 0.025, blobby and fandisk the same (0.014, 0.021). The D_A mean
/// rises: cheburashka 16.3 against 12.4, homer 25.9 against 18.8, dino 117
/// against 113, spot 2.80 against 2.45. In the experiment before this
/// constant, 16 steep iterations instead of 8 changed cactus' and dino's
/// medians by less than 0.001 (not rerunnable without a code change). The small tubes are spread further (`tube_study
/// --weight authalic` against `--weight 0.99 --newton --iterations 24`,
/// least slice ratios): the 10^3 tube 0.930 against 0.902, the helix 0.902
/// against 0.800, the spiral 0.937 against 0.914, the 10^2 and bent ones
/// 0.966 and 0.965 against 0.963 and 0.964. Nefertiti's final phase took
/// 2.85 and 3.11 s against 2.19 and 2.66 s (`energy_study nefertiti.obj
/// --weight 0.99 --newton --iterations 24 --weight authalic`, twice).
pub const AUTHALIC_STEEP_ITERATIONS_PER_SWEEP: u32 = 2;

/// The balanced energy's rebalancing: when its final phase leaves a map
/// whose log-area std ([`crate::metrics::log_area_std`]) is above
/// `REBALANCE_ABOVE`, the final phase goes on from that map with
/// [`REBALANCE_ITERATIONS_PER_SWEEP`] projected Newton iterations per
/// sweep of [`Options::relax_sweeps`] at the area weight
/// [`REBALANCE_AREA_WEIGHT`] ([`Options::rebalance_iterations`]); where
/// the map is then above [`RESPREAD_ABOVE`] (crushed), steps 2 to 5 run
/// again with every level spread, then as many iterations at the levels'
/// weight, and the map with the lower figure is kept (`pipeline::rebalance`).
///
/// One weight cannot serve every shape. At 0.77 the maps of compact shapes
/// keep their angles (blobby's D_A mean needs at most about 0.77 to stay
/// at Praun and Hoppe's 0.073), but on shapes with long limbs the limbs
/// shrink: cactus and dino keep a log-area std of 0.815 and 1.428 (Praun
/// and Hoppe's maps 0.639 and 0.981), and more gradient iterations at 0.77
/// leave them above (dino 1.256 after 12, cactus 0.839). Where the area is
/// that far off, the angles have room to give: cactus' and dino's D_A
/// means are 2.25 and 3.55 against Praun and Hoppe's 8.35 and 13.7.
/// A log-area std of 0.5 is a typical face off its share by a factor of
/// 1.65; the compact shapes stay far below it (blobby 0.121, fandisk
/// 0.173, nefertiti 0.235), and so keep their maps and their time.
///
/// Measured with `energy_study --weight balanced --rotate 4` (five maps
/// per mesh, the input turned by 0 to 4 millionths of a radian; medians,
/// Praun and Hoppe's figures in brackets): every one of the forty maps
/// meets both figures. Rebalanced: cactus 0.588 / D_A mean 3.64 (0.639 /
/// 8.35), dino 0.735 / 6.09 (0.981 / 13.7), homer (0.51 before, just
/// above the threshold) 0.332 / 0.957 (0.574 / 2.28). The others are
/// unchanged: cheburashka 0.442 / 0.869, spot 0.262 / 0.604, nefertiti
/// 0.228 / 0.568. Without it, at 0.77 alone, cactus' and dino's medians
/// were 0.804 and 1.476 (six of the eight meshes). The weight 0.9 with 12
/// Newton iterations from step 5's map, on every mesh (`energy_study
/// --weight 0.9 --newton --iterations 12`), would miss blobby's and
/// fandisk's D_A means (0.0923 and 0.1489 against 0.073 and 0.14): hence
/// a rebalancing of the maps that need it, not another weight. The
/// rebalanced maps take longer (homer 0.82 s against about 0.5 s, one run
/// each).
///
/// The second run is for long tubes, which step 5 already crushes at its
/// levels: the first run leaves the small tubes of `tests/tubes.rs`
/// crushed (least slice ratios 1.3e-2 to 7e-5, against the bound 0.25);
/// see [`RESPREAD_ABOVE`]. No shared mesh is crushed: none runs it. Steps
/// 2 to 5 with the levels at the authalic weight 0.99 instead of spread
/// (and the final iterations at 0.9) spread the bent and helix tubes only.
pub const REBALANCE_ABOVE: f64 = 0.5;

/// The balanced energy's rebalancing runs steps 2 to 5 again with the
/// levels spread (`pipeline::rebalance`, run 2) where its first run leaves
/// the map's log-area std above this: a typical face off its share by a
/// factor of 7.4, a long tube crushed at the levels of step 5, not a limb
/// shrunk by the final phase.
///
/// Measured with `cargo test --release --test tubes -- --include-ignored
/// --nocapture _balanced`: after run 1 the small 10^3 tube had 11.2 and the
/// large bent tube 6.5, where cactus and dino, the shared meshes that stay
/// above [`REBALANCE_ABOVE`] after run 1, had 0.590 and 0.735. With run 2's
/// final iterations at the levels' weight 0.97 (`reinsert::SPREAD_AREA_WEIGHT`)
/// the five small balanced tubes are spread: least slice ratios straight
/// 10^2 0.945, straight 10^3 0.467, bent 0.831, helix 0.659, spiral 0.916
/// (bound 0.25). The large tubes stay crushed (bent 0.179, straight 10^3
/// 0.029, 10^4 0.027, spiral 4.8e-10). Run 2 on cactus and dino as well
/// (at the threshold 0.5) picked run 2's maps by their log-area std, whose
/// D_A means at 0.97 (42.8 and 117.7) are far above Praun and Hoppe's (8.35
/// and 13.7); at 0.9 it spread only four of the small tubes (straight
/// 10^3: 0.162).
pub const RESPREAD_ABOVE: f64 = 2.0;

/// The area weight of the balanced energy's rebalancing ([`REBALANCE_ABOVE`]).
pub const REBALANCE_AREA_WEIGHT: f64 = 0.9;

/// The rebalancing's Newton iterations per sweep of [`Options::relax_sweeps`]
/// ([`REBALANCE_ABOVE`]).
pub const REBALANCE_ITERATIONS_PER_SWEEP: u32 = 3;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Options {
    /// Method to run. Default: `Method::Curvature`.
    pub method: Method,
    /// Step 2: largest Hausdorff distance between input and simplified mesh,
    /// as a fraction of the bounding-box diagonal. Default 0.05 (the paper's 5%).
    /// 0 disables simplification beyond what the fallback needs.
    pub err: f64,
    /// Step 3: flattening iterations per round (`It`). Default 1000.
    pub iterations: u32,
    /// Step 3: a vertex moves only when its barycenter is farther than this
    /// (in PCA-normalized units). Default 1e-4.
    pub dist: f64,
    /// Step 3: curvature used to pick vertices. Default `Curvature::Ks`.
    pub curvature: Curvature,
    /// Steps 3-4: rounds of flattening tried before the fallback collapses
    /// the vertices of the faces that still fail visibility. Default 20.
    pub max_rounds: u32,
    /// Step 5 and after: what the optimizer minimizes. Default `Energy::Balanced`.
    pub energy: Energy,
    /// Overrides the energy's weight of area against angles: `None` takes
    /// `energy.area_weight()`; `Some(w)` with `w` in [0, 1] (0: angles only,
    /// 1: area only, still with a small angle term that keeps triangles healthy).
    pub area_weight: Option<f64>,
    /// After step 5: sweeps of the optimizer's final phase on the full mesh,
    /// each one iteration (a global step over all vertices, then a local
    /// sweep), six and then two steep ones with `Energy::Authalic`
    /// ([`AUTHALIC_ITERATIONS_PER_SWEEP`], [`AUTHALIC_STEEP_ITERATIONS_PER_SWEEP`]), until the energy gains less than
    /// 1e-4 of itself; then local sweeps around crushed faces. Default 4;
    /// 0: no final phase (the levels of step 5 are still optimized).
    pub relax_sweeps: u32,
    /// The final phase takes projected Newton steps of all vertices
    /// ([`crate::optimize::newton`]) instead of preconditioned gradient
    /// steps: lower distortion for the same `relax_sweeps`, each iteration
    /// several times dearer. Default false; `Energy::Conformal` and
    /// `Energy::Authalic` take them whatever this says ([`Options::final_newton`]).
    pub newton: bool,
    /// Threads of the optimizer (step 5 and after); 0: one per core. The
    /// map is the same, bit for bit, for any number. Default 0.
    pub threads: u32,
    /// Alexa baseline: maximum iterations. Default 10000.
    pub alexa_iterations: u32,
    /// Accept vertices used by no face (mapped to the radial projection of
    /// their normalized position) instead of refusing the mesh. Default false.
    pub ignore_unreferenced: bool,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            method: Method::Curvature,
            err: 0.05,
            iterations: 1000,
            dist: 1e-4,
            curvature: Curvature::Ks,
            max_rounds: 20,
            energy: Energy::Balanced,
            area_weight: None,
            relax_sweeps: 4,
            newton: false,
            threads: 0,
            alexa_iterations: 10000,
            ignore_unreferenced: false,
        }
    }
}

impl Options {
    /// The weight of area against angles that the optimizer uses.
    pub fn effective_area_weight(&self) -> f64 {
        self.area_weight.unwrap_or(self.energy.area_weight())
    }

    /// The iterations of the final phase: `relax_sweeps` times the energy's
    /// [`Energy::iterations_per_sweep`].
    pub fn final_iterations(&self) -> u32 {
        self.relax_sweeps
            .saturating_mul(self.energy.iterations_per_sweep())
    }

    /// The steep iterations that end the final phase: `relax_sweeps` times
    /// the energy's [`Energy::steep_iterations_per_sweep`].
    pub fn steep_iterations(&self) -> u32 {
        self.relax_sweeps
            .saturating_mul(self.energy.steep_iterations_per_sweep())
    }

    /// The iterations of the balanced energy's rebalancing ([`REBALANCE_ABOVE`]):
    /// `relax_sweeps` times [`REBALANCE_ITERATIONS_PER_SWEEP`] with
    /// [`Energy::Balanced`] at its own weight; 0 (no rebalancing) with
    /// another energy or an `area_weight` of the caller's, which is kept
    /// as given.
    pub fn rebalance_iterations(&self) -> u32 {
        if self.energy == Energy::Balanced && self.area_weight.is_none() {
            self.relax_sweeps
                .saturating_mul(REBALANCE_ITERATIONS_PER_SWEEP)
        } else {
            0
        }
    }

    /// Whether the final phase takes projected Newton steps: with `newton`,
    /// and always with the conformal and authalic energies.
    pub fn final_newton(&self) -> bool {
        self.newton || matches!(self.energy, Energy::Conformal | Energy::Authalic)
    }
    /// Checks every field and names the first one out of range.
    pub fn validate(&self) -> Result<()> {
        if !(self.err.is_finite() && self.err >= 0.0 && self.err <= 1.0) {
            return err(
                Status::InvalidOption,
                format!(
                    "err is {} but must be in [0, 1] (a fraction of the bounding-box diagonal)",
                    self.err
                ),
            );
        }
        if !(self.dist.is_finite() && self.dist >= 0.0) {
            return err(
                Status::InvalidOption,
                format!("dist is {} but must be finite and >= 0", self.dist),
            );
        }
        if let Some(w) = self.area_weight
            && !(w.is_finite() && (0.0..=1.0).contains(&w))
        {
            return err(
                Status::InvalidOption,
                format!("area_weight is {w} but must be in [0, 1] (0: angles only, 1: area only)"),
            );
        }
        if self.threads > 1024 {
            return err(
                Status::InvalidOption,
                format!(
                    "threads is {} but must be at most 1024 (0: one per core)",
                    self.threads
                ),
            );
        }
        if self.max_rounds == 0 {
            return err(Status::InvalidOption, "max_rounds must be at least 1");
        }
        Ok(())
    }
}
