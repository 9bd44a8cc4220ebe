//! The options that `spherize` and `spherize batch` share, declared once:
//! how each mesh is read and mapped. [`MapArgs::apply`] turns them into the
//! library's [`Options`]; [`MapArgs::to_args`] writes them back as the
//! flags of the single-file command (the batch's children get exactly the
//! options the batch was given).

use clap::{Args, ValueEnum};
use spherize::{Energy, Method, Options};

/// `--method`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum MethodArg {
    Curvature,
    Alexa,
    Radial,
}

/// `--energy`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum EnergyArg {
    Balanced,
    Conformal,
    Authalic,
}

impl MethodArg {
    pub fn method(self) -> Method {
        match self {
            MethodArg::Curvature => Method::Curvature,
            MethodArg::Alexa => Method::Alexa,
            MethodArg::Radial => Method::Radial,
        }
    }
}

impl EnergyArg {
    pub fn energy(self) -> Energy {
        match self {
            EnergyArg::Balanced => Energy::Balanced,
            EnergyArg::Conformal => Energy::Conformal,
            EnergyArg::Authalic => Energy::Authalic,
        }
    }
}

/// A study's `--weight` (`energy_study`, `tube_study`): an energy's name
/// (`--energy`'s spelling), that energy as the library runs it; or an area
/// weight, set on the default (balanced) energy. `None` for anything else.
pub fn energy_or_weight(s: &str) -> Option<(Energy, Option<f64>)> {
    match EnergyArg::from_str(s, false) {
        Ok(e) => Some((e.energy(), None)),
        Err(_) => s.parse().ok().map(|w| (Energy::Balanced, Some(w))),
    }
}

/// How each mesh is read and mapped, for both commands.
#[derive(Args, Clone, Debug, PartialEq)]
pub struct MapArgs {
    /// Method: the paper's curvature-driven one, or a baseline
    #[arg(long, value_enum, default_value_t = MethodArg::Curvature)]
    pub method: MethodArg,

    /// Step 2: largest Hausdorff distance of the simplification, as a fraction of the
    /// bounding-box diagonal (0 to 1)
    #[arg(long, value_name = "F", default_value_t = Options::default().err)]
    pub err: f64,

    /// Step 5 and after: what the optimizer of the sphere embedding minimizes: angle and area
    /// distortion together (area weight 0.77; 0.9 with Newton steps after the final phase when
    /// that leaves a log-area std above 0.5), angles only (0, with --newton implied), or area
    /// (0.99, with --newton implied)
    #[arg(long, value_enum, default_value_t = EnergyArg::Balanced)]
    pub energy: EnergyArg,

    /// Weight of area against angles in the optimizer's energy, from 0 (angles only) to 1
    /// (area only), overriding the energy's own and kept throughout [default: the energy's]
    #[arg(long, value_name = "W", allow_negative_numbers = true)]
    pub area_weight: Option<f64>,

    /// After step 5: sweeps of the optimizer's final phase on the full mesh, each one iteration
    /// (six and two steep ones with --energy authalic); 0: none
    #[arg(long, value_name = "N", default_value_t = Options::default().relax_sweeps)]
    pub relax_sweeps: u32,

    /// The final phase takes projected Newton steps: lower distortion for the same
    /// --relax-sweeps (most of all on long limbs), each iteration several times slower
    /// (always on with --energy conformal and --energy authalic)
    #[arg(long)]
    pub newton: bool,

    /// Merge vertices with identical positions in every format (STL always is welded)
    #[arg(long)]
    pub weld: bool,

    /// Accept vertices used by no face (mapped radially) instead of refusing the mesh
    #[arg(long)]
    pub ignore_unreferenced: bool,
}

impl MapArgs {
    /// Sets the fields of `o` that these arguments choose (every other field is left as it is).
    pub fn apply(&self, o: &mut Options) {
        // Every field by name, without `..`: an argument added here and not
        // used below does not compile.
        let &MapArgs {
            method,
            err,
            energy,
            area_weight,
            relax_sweeps,
            newton,
            weld: _, // a reading option (ReadOptions), not the library's
            ignore_unreferenced,
        } = self;
        o.method = method.method();
        o.err = err;
        o.energy = energy.energy();
        o.area_weight = area_weight;
        o.relax_sweeps = relax_sweeps;
        o.newton = newton;
        o.ignore_unreferenced = ignore_unreferenced;
    }

    /// The flags of the single-file command that give these arguments.
    pub fn to_args(&self) -> Vec<String> {
        let &MapArgs {
            method,
            err,
            energy,
            area_weight,
            relax_sweeps,
            newton,
            weld,
            ignore_unreferenced,
        } = self;
        let name = |v: clap::builder::PossibleValue| v.get_name().to_string();
        let mut a = vec![
            "--method".to_string(),
            name(method.to_possible_value().expect("no hidden methods")),
            "--err".to_string(),
            format!("{err:?}"),
            "--energy".to_string(),
            name(energy.to_possible_value().expect("no hidden energies")),
            "--relax-sweeps".to_string(),
            relax_sweeps.to_string(),
        ];
        if let Some(w) = area_weight {
            a.push("--area-weight".into());
            a.push(format!("{w:?}"));
        }
        for (on, flag) in [
            (newton, "--newton"),
            (weld, "--weld"),
            (ignore_unreferenced, "--ignore-unreferenced"),
        ] {
            if on {
                a.push(flag.into());
            }
        }
        a
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser, Debug)]
    struct Cmd {
        #[command(flatten)]
        map: MapArgs,
    }

    #[test]
    fn the_flags_written_back_parse_to_the_same_arguments() {
        for given in [
            vec![],
            vec!["--method", "alexa", "--err", "0.1", "--newton"],
            vec![
                "--energy",
                "authalic",
                "--area-weight",
                "0.3",
                "--relax-sweeps",
                "0",
                "--weld",
                "--ignore-unreferenced",
            ],
        ] {
            let first = Cmd::parse_from(std::iter::once("x").chain(given.iter().copied())).map;
            let flags = first.to_args();
            let again = Cmd::parse_from(std::iter::once("x".to_string()).chain(flags)).map;
            assert_eq!(first, again, "{given:?}");
        }
    }

    #[test]
    fn defaults_are_the_libraries() {
        let a = Cmd::parse_from(["x"]).map;
        let mut o = Options {
            newton: true,
            ..Options::default()
        };
        a.apply(&mut o);
        assert_eq!(format!("{o:?}"), format!("{:?}", Options::default()));
    }
}
