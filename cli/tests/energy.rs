//! `--energy` and `--area-weight`: accepted values reach the library, refused ones are usage
//! errors that write nothing, and the summary and the JSON report carry the energy, the
//! area weight and the stretch and area-ratio figures of the map.

mod common;

use common::*;
use spherize_cli::io::{ReadOptions, read_mesh};

fn report(dir: &std::path::Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("r.json")).unwrap()).unwrap()
}

#[test]
fn energies_and_area_weights_are_accepted_and_reported() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (p, t) = small_mesh();
    std::fs::write(d.join("m.off"), off(&p, &t)).unwrap();
    let input = read_mesh(&d.join("m.off"), &ReadOptions::default()).unwrap();
    for (args, energy, weight) in [
        (&[][..], "balanced", None),
        (&["--energy", "balanced"][..], "balanced", None),
        (&["--energy", "conformal"][..], "conformal", None),
        (&["--energy", "authalic"][..], "authalic", None),
        (&["--area-weight", "0"][..], "balanced", Some(0.0)),
        (
            &["--energy", "conformal", "--area-weight", "0.25"][..],
            "conformal",
            Some(0.25),
        ),
        (
            &["--energy", "authalic", "--area-weight", "1"][..],
            "authalic",
            Some(1.0),
        ),
    ] {
        let what = format!("spherize m.off {}", args.join(" "));
        let mut all = vec!["m.off", "-o", "s.obj", "--report", "r.json"];
        all.extend_from_slice(args);
        let o = run(d, &all);
        assert_code(&o, 0, &what);
        let out = stdout(&o);
        let map_line = out.lines().find(|l| l.starts_with("map")).unwrap();
        assert!(
            map_line.contains(&format!("curvature method, {energy} energy (area weight ")),
            "{what}: {map_line}"
        );
        let line = out.lines().find(|l| l.starts_with("distortion")).unwrap();
        for label in ["stretch efficiency ", "area ratio std ", "log-area std "] {
            assert!(line.contains(label), "{what}: {line}");
        }

        let r = report(d);
        assert_eq!(r["ok"], true, "{what}");
        assert_eq!(r["options"]["energy"], energy, "{what}");
        match weight {
            None => assert!(r["options"]["area_weight"].is_null(), "{what}: {r}"),
            Some(w) => assert_eq!(r["options"]["area_weight"], w, "{what}"),
        }
        let rep = &r["report"];
        let efficiency = rep["stretch_efficiency"].as_f64().unwrap();
        let ratio_std = rep["area_ratio_std"].as_f64().unwrap();
        let log_std = rep["log_area_std"].as_f64().unwrap();
        let used = rep["area_weight"].as_f64().unwrap();
        // the weight the optimizer used: the one asked for, else the energy's preset
        let preset = match energy {
            "balanced" => 0.77,
            "conformal" => 0.0,
            "authalic" => 0.99,
            _ => unreachable!(),
        };
        assert_eq!(used, weight.unwrap_or(preset), "{what}");
        assert!(
            efficiency > 0.0 && efficiency <= 1.0,
            "{what}: {efficiency}"
        );
        assert!(ratio_std >= 0.0 && log_std >= 0.0, "{what}: {rep}");
        assert!(
            rep["optimize_levels"].is_u64() && rep["optimize_iterations"].is_u64(),
            "{what}: {rep}"
        );
        // the default relax_sweeps (4) bounds the iterations of the final
        // phase: one per sweep, six and two steep ones with the authalic energy
        let iterations = rep["optimize_iterations"].as_u64().unwrap();
        let per_sweep = if energy == "authalic" {
            let e = spherize::Energy::Authalic;
            u64::from(e.iterations_per_sweep() + e.steep_iterations_per_sweep())
        } else {
            1
        };
        assert!(
            iterations <= per_sweep * u64::from(spherize::Options::default().relax_sweeps),
            "{what}: {iterations}"
        );
        assert_eq!(r["options"]["relax_sweeps"], 4, "{what}");
        // the summary prints the report's figures
        assert!(
            line.contains(&format!("stretch efficiency {efficiency:.4}")),
            "{what}: {line}"
        );
        assert!(
            map_line.contains(&format!("(area weight {used})")),
            "{what}: {map_line}"
        );
        // and they are those of the map written (17 significant digits read back)
        let sphere = read_mesh(&d.join("s.obj"), &ReadOptions::default()).unwrap();
        let m = spherize::metrics::measure(&input.positions, &sphere.positions, &input.triangles);
        for (name, ours, theirs) in [
            ("stretch_efficiency", efficiency, m.stretch_efficiency),
            ("area_ratio_std", ratio_std, m.area_ratio_std),
            ("log_area_std", log_std, m.log_area_std),
        ] {
            assert!(
                (ours - theirs).abs() <= 1e-9 * (1.0 + theirs.abs()),
                "{what}: {name} {ours} in the report, {theirs} measured"
            );
        }
    }
}

#[test]
fn refused_area_weights_and_energies_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (p, t) = small_mesh();
    std::fs::write(d.join("m.off"), off(&p, &t)).unwrap();
    for (args, expected) in [
        (
            &["--area-weight", "1.0001"][..],
            "area_weight is 1.0001 but must be in [0, 1]",
        ),
        (
            &["--area-weight", "-0.5"][..],
            "area_weight is -0.5 but must be in [0, 1]",
        ),
        (&["--area-weight", "nan"][..], "area_weight is NaN"),
        (
            &["--energy", "Conformal!"][..],
            "invalid value 'Conformal!'",
        ),
        (&["--energy"][..], "--energy"),
    ] {
        let mut all = vec!["m.off", "-o", "s.obj", "--report", "r.json"];
        all.extend_from_slice(args);
        let o = run(d, &all);
        assert_code(&o, 2, &args.join(" "));
        assert!(stderr(&o).contains(expected), "{args:?}: {}", stderr(&o));
        assert!(stdout(&o).is_empty(), "{args:?}: {}", stdout(&o));
        assert!(
            !d.join("s.obj").exists() && !d.join("r.json").exists(),
            "{args:?}"
        );
    }
}
