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
    /// Moves accepted by the validity-guarded relaxation.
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
    pub time_relax: f64,
    pub time_certify: f64,
    pub time_total: f64,
}

impl Report {
    /// Copies the distortion figures of the final map into the report.
    pub fn set_distortion(&mut self, d: &Distortion) {
        self.angle_distortion_sum = d.angle_sum;
        self.angle_distortion_mean = d.angle_mean;
        self.area_distortion = d.area;
        self.flipped_faces = d.flipped;
        self.degenerate_faces = d.degenerate;
    }
}
