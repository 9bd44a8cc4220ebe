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
        "newton": o.newton,
        "alexa_iterations": o.alexa_iterations,
        "ignore_unreferenced": o.ignore_unreferenced,
    })
}

/// Every field of [`Report`], under its own name.
pub fn report_json(r: &Report) -> Value {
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
    json!({
        "input_vertices": input_vertices,
        "input_faces": input_faces,
        "unreferenced_vertices": unreferenced_vertices,
        "simplified_vertices": simplified_vertices,
        "simplified_faces": simplified_faces,
        "collapses": collapses,
        "fallback_collapses": fallback_collapses,
        "base_vertices": base_vertices,
        "flatten_moves": flatten_moves,
        "flatten_rounds": flatten_rounds,
        "invisible_faces_after_flatten": invisible_faces_after_flatten,
        "splits": splits,
        "relax_moves": relax_moves,
        "path": path_name(path),
        "hausdorff": hausdorff,
        "hausdorff_input_to_simplified": hausdorff_input_to_simplified,
        "hausdorff_simplified_to_input": hausdorff_simplified_to_input,
        "angle_distortion_sum": angle_distortion_sum,
        "angle_distortion_mean": angle_distortion_mean,
        "area_distortion": area_distortion,
        "flipped_faces": flipped_faces,
        "degenerate_faces": degenerate_faces,
        "time_validate": time_validate,
        "time_normalize": time_normalize,
        "time_simplify": time_simplify,
        "time_flatten": time_flatten,
        "time_project": time_project,
        "time_reinsert": time_reinsert,
        "time_relax": time_relax,
        "time_certify": time_certify,
        "time_total": time_total,
        "stretch_efficiency": stretch_efficiency,
        "area_ratio_std": area_ratio_std,
        "log_area_std": log_area_std,
        "area_weight": area_weight,
        "optimize_levels": optimize_levels,
        "optimize_iterations": optimize_iterations,
        "rebalance_iterations": rebalance_iterations,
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

#[cfg(test)]
mod float_tests {
    /// The reports and batch summaries are read back (resume keeps a row's
    /// numbers from its report): every double must survive the trip exactly,
    /// which serde_json guarantees only with its `float_roundtrip` feature.
    #[test]
    fn doubles_read_back_bit_for_bit() {
        let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
        let mut values = vec![1.1265115940000001f64, 0.1, 1e-300, 5e-324, f64::MAX];
        for _ in 0..100_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let v = f64::from_bits(x);
            if v.is_finite() {
                values.push(v);
            }
            values.push((x >> 11) as f64 / (1u64 << 53) as f64 * 10.0);
        }
        for v in values {
            let text = serde_json::to_string(&v).unwrap();
            let back: f64 = serde_json::from_str(&text).unwrap();
            assert_eq!(v.to_bits(), back.to_bits(), "{text}");
        }
    }
}
