//! The distortion targets of issue 10 that the default options meet today,
//! on the real meshes of ../shared/meshes/valid (skipped, with a message,
//! when the folder is absent): a change that misses one fails here, not
//! only in a FAIL line of docs/results.md. The targets and the quoted
//! figures are those of `spherize-table` ([`spherize_cli::targets`]).
//!
//! Each mesh is mapped once per energy, as read (docs/results.md's "The
//! same input, turned" shows how far the figures move when the input is
//! only turned by a millionth of a radian: on the meshes listed here every
//! turned map met its target too). The targets still missed are printed.
//! Some margins are small (cactus' authalic log-area std 0.147 against
//! 0.15, blobby's balanced D_A mean 0.0712 against 0.073): a change
//! that only reorders a sum can move a figure by that much, and then
//! fails here although the maps are no worse; the turned maps of
//! docs/results.md say whether it did.

mod common;

use spherize::metrics::measure;
use spherize::{Energy, Options, Progress, spherize};
use spherize_cli::io::{ReadOptions, read_mesh};
use spherize_cli::targets::{AUTHALIC_LOG_AREA_STD, CONFORMAL_OVER_SCM, REFERENCES, authalic};

/// The meshes whose targets are met, per energy; a mesh missing here
/// would be an open gap of the issue (none is today; the conformal target
/// is judged only where an SCM figure is quoted). Balanced: all eight since
/// the rebalancing of maps with shrunk limbs (`options::REBALANCE_ABOVE`:
/// cactus, dino and homer).
const BALANCED_MET: [&str; 8] = [
    "blobby",
    "cactus",
    "cheburashka",
    "dino",
    "fandisk",
    "homer",
    "nefertiti",
    "spot",
];
/// Six, then dino (since the authalic energy's final phase takes three
/// iterations per sweep, `options::AUTHALIC_ITERATIONS_PER_SWEEP`, now
/// six), then cactus (since its steep iterations' angle weight,
/// `optimize::energy::STEEP_ANGLE`): all eight.
const AUTHALIC_MET: [&str; 8] = [
    "blobby",
    "cactus",
    "cheburashka",
    "dino",
    "fandisk",
    "homer",
    "nefertiti",
    "spot",
];
const CONFORMAL_MET: [&str; 3] = ["blobby", "fandisk", "spot"];

#[test]
fn the_targets_met_today_stay_met() {
    let Some(dir) = common::shared_meshes() else {
        return;
    };
    let mut missed = Vec::new();
    let mut open = Vec::new();
    for rf in &REFERENCES {
        let Some(file) = ["obj", "off"]
            .iter()
            .map(|ext| dir.join("valid").join(format!("{}.{ext}", rf.mesh)))
            .find(|p| p.exists())
        else {
            eprintln!(
                "skipped {}: no .obj or .off in {}/valid",
                rf.mesh,
                dir.display()
            );
            continue;
        };
        let m = read_mesh(&file, &ReadOptions::default()).unwrap_or_else(|e| panic!("{e}"));
        let figures = |energy: Energy| {
            let opts = Options {
                energy,
                ..Options::default()
            };
            let out = spherize(&m.positions, &m.triangles, &opts, &mut Progress::none())
                .unwrap_or_else(|e| panic!("{} {}: refused: {e}", rf.mesh, energy.name()));
            let d = measure(&m.positions, &out.sphere, &m.triangles);
            assert_eq!((d.flipped, d.degenerate), (0, 0), "{}", rf.mesh);
            (d.log_area_std, d.angle_mean)
        };
        let mut judge = |met: &[&str], ok: bool, what: String| match (met.contains(&rf.mesh), ok) {
            (true, false) => missed.push(what),
            (false, _) => open.push(format!("{} {what}", if ok { "now met:" } else { "open:" })),
            _ => {}
        };
        let (l, a) = figures(Energy::Balanced);
        judge(
            &BALANCED_MET,
            rf.balanced(l, a) == (true, true),
            format!(
                "{} balanced: log-area std {l:.3} (Praun-Hoppe {}), D_A mean {a:.4} ({})",
                rf.mesh, rf.praun_hoppe_log_area_std, rf.praun_hoppe_angle_mean
            ),
        );
        let (l, _) = figures(Energy::Authalic);
        judge(
            &AUTHALIC_MET,
            authalic(l),
            format!(
                "{} authalic: log-area std {l:.3} (at most {AUTHALIC_LOG_AREA_STD})",
                rf.mesh
            ),
        );
        if let (Some(scm), Some(bound)) = (rf.scm_angle_mean, rf.conformal_bound()) {
            let (_, a) = figures(Energy::Conformal);
            judge(
                &CONFORMAL_MET,
                a <= bound,
                format!(
                    "{} conformal: D_A mean {a:.4} (at most {CONFORMAL_OVER_SCM} x SCM {scm})",
                    rf.mesh
                ),
            );
        }
    }
    for line in &open {
        eprintln!("{line}");
    }
    assert!(
        missed.is_empty(),
        "targets met before are missed:\n{}",
        missed.join("\n")
    );
}
