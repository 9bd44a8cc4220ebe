//! What a run measured. Mirrored field for field by the C `spherize_report`.

use crate::metrics::Distortion;

/// Which path step 4 took.
#[repr(u32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Path {
    /// Flattening reached visibility on its own.
    #[default]
    Normal = 0,
    /// Faces still failing visibility after `max_rounds` were removed by extra collapses.
    Fallback = 1,
}

#[derive(Clone, Debug, Default, PartialEq)]
pub struct Report {
    // counts per stage
    pub input_vertices: u64,
    pub input_faces: u64,
    /// Vertices used by no face and accepted because of `ignore_unreferenced`.
    pub unreferenced_vertices: u64,
    pub simplified_vertices: u64,
    pub simplified_faces: u64,
    /// Collapses of step 2 (quadric error, bounded by Err).
    pub collapses: u64,
    /// Extra collapses of the visibility fallback (step 4).
    pub fallback_collapses: u64,
    /// Vertices of the base mesh that is projected (after the fallback).
    pub base_vertices: u64,
    /// Vertex moves performed by the flattening (step 3), over all rounds.
    pub flatten_moves: u64,
    /// Flattening rounds of `It` iterations each.
    pub flatten_rounds: u64,
    /// Faces failing visibility after the last flattening round.
    pub invisible_faces_after_flatten: u64,
    /// Vertex splits replayed in step 5.
    pub splits: u64,
    /// Moves accepted by the optimizer (`crate::optimize`) in its final phase on the full
    /// mesh. (The name is that of the relaxation the optimizer replaced, kept for source
    /// and ABI stability, like `Stage::Relax`.)
    pub relax_moves: u64,
    pub path: Path,
    // geometry of step 2, relative to the bounding-box diagonal
    pub hausdorff: f64,
    pub hausdorff_input_to_simplified: f64,
    pub hausdorff_simplified_to_input: f64,
    // distortion of the final map
    pub angle_distortion_sum: f64,
    pub angle_distortion_mean: f64,
    pub area_distortion: f64,
    pub flipped_faces: u64,
    pub degenerate_faces: u64,
    // time per stage, seconds
    pub time_validate: f64,
    pub time_normalize: f64,
    pub time_simplify: f64,
    pub time_flatten: f64,
    pub time_project: f64,
    pub time_reinsert: f64,
    /// Seconds in the optimizer's final phase on the full mesh (the name is the old
    /// relaxation's, kept for stability).
    pub time_relax: f64,
    pub time_certify: f64,
    pub time_total: f64,
    // added after the first release (appended to the C struct in this order)
    /// [`Distortion::stretch_efficiency`] of the final map.
    pub stretch_efficiency: f64,
    /// [`Distortion::area_ratio_std`] of the final map.
    pub area_ratio_std: f64,
    /// [`Distortion::log_area_std`] of the final map.
    pub log_area_std: f64,
    /// The weight of area against angles that the optimizer used, in [0, 1]
    /// ([`crate::Options::effective_area_weight`]); 0 when no optimizer ran.
    pub area_weight: f64,
    /// Levels of step 5 (reinsertion) at which the optimizer ran.
    pub optimize_levels: u64,
    /// Iterations of the optimizer's final, global phase on the full mesh.
    pub optimize_iterations: u64,
    /// Iterations of the balanced energy's rebalancing after the final
    /// phase, at a higher area weight ([`crate::options::REBALANCE_ABOVE`]):
    /// 0 when the final phase left the area close enough to the input's.
    pub rebalance_iterations: u64,
}

impl Report {
    /// Copies the distortion figures of the final map into the report.
    pub fn set_distortion(&mut self, d: &Distortion) {
        self.angle_distortion_sum = d.angle_sum;
        self.angle_distortion_mean = d.angle_mean;
        self.area_distortion = d.area;
        self.flipped_faces = d.flipped;
        self.degenerate_faces = d.degenerate;
        self.stretch_efficiency = d.stretch_efficiency;
        self.area_ratio_std = d.area_ratio_std;
        self.log_area_std = d.log_area_std;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn set_distortion_copies_every_distortion_field_of_the_report() {
        let d = Distortion {
            angle_sum: 1.0,
            angle_mean: 2.0,
            area: 3.0,
            flipped: 4,
            degenerate: 5,
            log_area_std: 6.0,
            stretch_efficiency: 0.7,
            area_ratio_std: 8.0,
            ..Distortion::default()
        };
        let mut r = Report::default();
        r.set_distortion(&d);
        assert_eq!(
            (
                r.angle_distortion_sum,
                r.angle_distortion_mean,
                r.area_distortion
            ),
            (1.0, 2.0, 3.0)
        );
        assert_eq!((r.flipped_faces, r.degenerate_faces), (4, 5));
        assert_eq!(
            (r.log_area_std, r.stretch_efficiency, r.area_ratio_std),
            (6.0, 0.7, 8.0)
        );
    }
}
