//! `snwfc slopes`: the expected Shack-Hartmann slopes (eq. 4) of any set of sine waves (eq. 5),
//! for lab users preparing a closed loop. Writes `slopes.csv` (columns `subaperture, x_centre,
//! y_centre, x_slope_closed, y_slope_closed, x_slope_numeric, y_slope_numeric`; centres in the
//! footnote's corner coordinates, units of D; slopes in radians of phase per D),
//! `x_slopes.png` / `y_slopes.png` (closed-form maps over the subaperture array, unused
//! subapertures at 0) and `summary.json`.

use crate::output::{self, ImagePlot, Scale};
use crate::RunArgs;
use anyhow::{bail, Result};
use dm::{SineWave, SineWaveSet};
use ndarray::Array2;
use serde::{Deserialize, Serialize};
use snwfc::null::{OriginChoice, SineSpec};
use wfs::{EdgeLattice, EdgeRule, ShackHartmann, UsedCriterion};

/// Which subapertures are used.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Used {
    /// At least half the subaperture inside the pupil.
    HalfIlluminated,
    /// The centre inside the pupil.
    CentreInside,
}

fn default_n() -> usize {
    29
}
fn default_used() -> Used {
    Used::HalfIlluminated
}
fn default_intervals() -> usize {
    16
}
fn default_origin() -> OriginChoice {
    OriginChoice::Corner
}

/// Config of `snwfc slopes`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SlopesConfig {
    /// Subapertures across D.
    #[serde(default = "default_n")]
    pub subapertures_across: usize,
    /// Used-subaperture rule.
    #[serde(default = "default_used")]
    pub used: Used,
    /// Edge-lattice intervals per subaperture side for the numeric slopes (even, Simpson).
    #[serde(default = "default_intervals")]
    pub lattice_intervals: usize,
    /// Origin of eq. 5.
    #[serde(default = "default_origin")]
    pub origin: OriginChoice,
    /// If set, every wave must also be below this DM's Nyquist frequency (actuators / 2).
    #[serde(default)]
    pub dm_actuators_across: Option<usize>,
    /// The sine waves.
    pub waves: Vec<SineSpec>,
}

#[derive(Serialize)]
struct Summary {
    subapertures_across: usize,
    used_subapertures: usize,
    origin: OriginChoice,
    lattice_intervals: usize,
    waves: usize,
    closed_form_rms_rad_per_d: f64,
    max_abs_closed_minus_numeric: f64,
    slope_units: &'static str,
    coordinates: &'static str,
    peak_memory_estimate_bytes: u64,
}

/// Peak memory of `snwfc slopes`, bytes: the phase sampled on the edge lattice (`(n i + 1)^2`
/// f64 for `n` subapertures of `i` intervals; the numeric slopes read it in place), the two
/// PNG maps and the process baseline. The closed-form slopes are two values per subaperture.
fn peak_memory_bytes(c: &SlopesConfig) -> u64 {
    let len = (c.subapertures_across * c.lattice_intervals + 1) as u64;
    let n = c.subapertures_across as u64;
    snwfc::memory::PROCESS_BASELINE_BYTES + 8 * len * len + 2 * 8 * n * n
}

fn validate(c: &SlopesConfig) -> Result<(ShackHartmann, EdgeLattice, SineWaveSet)> {
    if !(2..=256).contains(&c.subapertures_across) {
        bail!(
            "subapertures_across = {} is out of range: allowed an integer in [2, 256]",
            c.subapertures_across
        );
    }
    if !(2..=64).contains(&c.lattice_intervals) || c.lattice_intervals % 2 == 1 {
        bail!(
            "lattice_intervals = {} is out of range: allowed an even integer in [2, 64]",
            c.lattice_intervals
        );
    }
    if c.waves.is_empty() || c.waves.len() > 64 {
        bail!(
            "waves has {} entries: allowed 1 to 64 [[waves]] tables",
            c.waves.len()
        );
    }
    let nyquist = c.subapertures_across as f64 / 2.0;
    let mut waves: Vec<SineWave> = Vec::new();
    for (i, spec) in c.waves.iter().enumerate() {
        let w = spec.wave(&format!("waves[{i}]"))?;
        if w.cpa() >= nyquist {
            bail!(
                "waves[{i}].cpa = {} is out of range: allowed < {nyquist} (the Nyquist frequency of {} subapertures across)",
                w.cpa(),
                c.subapertures_across
            );
        }
        if let Some(n) = c.dm_actuators_across {
            if n == 0 || n > 128 {
                bail!("dm_actuators_across = {n} is out of range: allowed an integer in [1, 128]");
            }
            let dm_nyquist = n as f64 / 2.0;
            if w.cpa() >= dm_nyquist {
                bail!(
                    "waves[{i}].cpa = {} is out of range: allowed < {dm_nyquist} (the Nyquist frequency of the {n}x{n}-actuator DM)",
                    w.cpa()
                );
            }
        }
        waves.push(w);
    }
    let criterion = match c.used {
        Used::HalfIlluminated => UsedCriterion::IlluminatedFraction(0.5),
        Used::CentreInside => UsedCriterion::CentreInside,
    };
    let sensor = ShackHartmann::new(c.subapertures_across, criterion)?;
    let lattice = EdgeLattice::new(c.lattice_intervals, EdgeRule::Simpson)?;
    Ok((sensor, lattice, SineWaveSet::new(waves, c.origin.origin())))
}

/// Runs the subcommand.
pub fn run(args: &RunArgs) -> Result<()> {
    let config: SlopesConfig = crate::config::load(&args.config)?;
    let (sensor, lattice, set) = validate(&config).map_err(crate::failure::bad_input)?;
    crate::memory::check(
        args.max_memory,
        peak_memory_bytes(&config),
        "subapertures_across, lattice_intervals",
    )?;
    let closed = sensor.closed_form_slopes(&set);
    let numeric = sensor.numeric_slopes(&lattice, &sensor.sample_sine_set(&lattice, &set))?;
    super::create_out_dir(&args.out)?;
    let rows: Vec<Vec<f64>> = (0..sensor.n_used())
        .map(|i| {
            let (x, y) = sensor.centre(i);
            vec![
                i as f64,
                x,
                y,
                closed.x[i],
                closed.y[i],
                numeric.x[i],
                numeric.y[i],
            ]
        })
        .collect();
    output::write_csv(
        &args.out.join("slopes.csv"),
        &[
            "subaperture",
            "x_centre",
            "y_centre",
            "x_slope_closed",
            "y_slope_closed",
            "x_slope_numeric",
            "y_slope_numeric",
        ],
        &rows,
    )?;
    let n = sensor.n_across();
    let max = closed
        .to_vector()
        .iter()
        .fold(0.0f64, |m, v| m.max(v.abs()))
        .max(1e-12);
    let d = sensor.subaperture_side();
    for (name, values, title) in [
        ("x_slopes.png", &closed.x, "x slopes (closed form, rad/D)"),
        ("y_slopes.png", &closed.y, "y slopes (closed form, rad/D)"),
    ] {
        let mut map = Array2::zeros((n, n));
        for (i, v) in values.iter().enumerate() {
            map[sensor.index(i)] = *v;
        }
        output::write_image_png(
            &args.out.join(name),
            &map,
            &ImagePlot {
                title,
                bar_label: "rad / D",
                axis_label: "D (corner origin)",
                extent: (0.5 * d, 1.0 - 0.5 * d),
                scale: Scale::Linear { lo: -max, hi: max },
            },
        )?;
    }
    let diff = closed
        .to_vector()
        .iter()
        .zip(numeric.to_vector())
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    let summary = Summary {
        subapertures_across: n,
        used_subapertures: sensor.n_used(),
        origin: config.origin,
        lattice_intervals: config.lattice_intervals,
        waves: set.waves().len(),
        closed_form_rms_rad_per_d: closed.rms(),
        max_abs_closed_minus_numeric: diff,
        slope_units: "radians of phase per pupil diameter D",
        coordinates: "units of D; (0,0) = lower-left corner of the lower-left subaperture, y up",
        peak_memory_estimate_bytes: peak_memory_bytes(&config),
    };
    output::write_json(&args.out.join("summary.json"), &summary)?;
    if !args.quiet {
        println!(
            "slopes: {} used subapertures of {n}x{n}, {} wave(s), rms {:.4e} rad/D, closed vs numeric max |diff| {:.2e}; outputs in {}",
            sensor.n_used(),
            set.waves().len(),
            closed.rms(),
            diff,
            args.out.display()
        );
    }
    Ok(())
}
