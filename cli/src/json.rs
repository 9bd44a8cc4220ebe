//! JSON forms of the library's report, options and certificate (the library
//! itself has no serde). Field names are those of the Rust structs.

use serde_json::{Value, json};
use spherize::certify::Certificate;
use spherize::{Curvature, Method, Options, Path, Report, Status};

pub fn method_name(m: Method) -> &'static str {
    match m {
        Method::Curvature => "curvature",
        Method::Alexa => "alexa",
        Method::Radial => "radial",
    }
}

pub fn curvature_name(c: Curvature) -> &'static str {
    match c {
        Curvature::K => "k",
        Curvature::Ks => "ks",
    }
}

pub fn path_name(p: Path) -> &'static str {
    match p {
        Path::Normal => "normal",
        Path::Fallback => "fallback",
    }
}

pub fn options_json(o: &Options) -> Value {
    json!({
        "method": method_name(o.method),
        "err": o.err,
        "iterations": o.iterations,
        "dist": o.dist,
        "curvature": curvature_name(o.curvature),
        "max_rounds": o.max_rounds,
        "energy": o.energy.name(),
        "area_weight": o.area_weight,
        "threads": o.threads,
        "relax_sweeps": o.relax_sweeps,
        "alexa_iterations": o.alexa_iterations,
        "ignore_unreferenced": o.ignore_unreferenced,
    })
}

/// Every field of [`Report`], under its own name.
pub fn report_json(r: &Report) -> Value {
    json!({
        "input_vertices": r.input_vertices,
        "input_faces": r.input_faces,
        "unreferenced_vertices": r.unreferenced_vertices,
        "simplified_vertices": r.simplified_vertices,
        "simplified_faces": r.simplified_faces,
        "collapses": r.collapses,
        "fallback_collapses": r.fallback_collapses,
        "base_vertices": r.base_vertices,
        "flatten_moves": r.flatten_moves,
        "flatten_rounds": r.flatten_rounds,
        "invisible_faces_after_flatten": r.invisible_faces_after_flatten,
        "splits": r.splits,
        "relax_moves": r.relax_moves,
        "path": path_name(r.path),
        "hausdorff": r.hausdorff,
        "hausdorff_input_to_simplified": r.hausdorff_input_to_simplified,
        "hausdorff_simplified_to_input": r.hausdorff_simplified_to_input,
        "angle_distortion_sum": r.angle_distortion_sum,
        "angle_distortion_mean": r.angle_distortion_mean,
        "area_distortion": r.area_distortion,
        "flipped_faces": r.flipped_faces,
        "degenerate_faces": r.degenerate_faces,
        "time_validate": r.time_validate,
        "time_normalize": r.time_normalize,
        "time_simplify": r.time_simplify,
        "time_flatten": r.time_flatten,
        "time_project": r.time_project,
        "time_reinsert": r.time_reinsert,
        "time_relax": r.time_relax,
        "time_certify": r.time_certify,
        "time_total": r.time_total,
        "stretch_efficiency": r.stretch_efficiency,
        "area_ratio_std": r.area_ratio_std,
        "log_area_std": r.log_area_std,
        "area_weight": r.area_weight,
        "optimize_levels": r.optimize_levels,
        "optimize_iterations": r.optimize_iterations,
    })
}

pub fn certificate_json(c: &Certificate) -> Value {
    json!({
        "valid": c.is_valid(),
        "flipped_faces": c.flipped.len(),
        "degenerate_faces": c.degenerate.len(),
        "off_sphere_vertices": c.off_sphere.len(),
        "covering_degree": c.degree,
        "spherical_area_sum": c.area_sum,
    })
}

pub fn error_json(status: Status, message: &str) -> Value {
    json!({
        "status": status.name(),
        "code": status as u32,
        "message": message,
    })
}
