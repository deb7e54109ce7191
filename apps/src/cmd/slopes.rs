//! `snwfc slopes`: the expected Shack-Hartmann slopes (eq. 4) of any set of sine waves (eq. 5),
//! for lab users preparing a closed loop. Writes `slopes.csv` (columns `subaperture, x_centre,
//! y_centre, x_slope_closed, y_slope_closed, x_slope_numeric, y_slope_numeric`; centres in the
//! footnote's corner coordinates, units of D; slopes in radians of phase per D),
//! `x_slopes.png` / `y_slopes.png` (closed-form maps over the subaperture array, unused
//! subapertures at 0) and `summary.json`.

use crate::output::{self, ImagePlot, Scale};
use crate::RunArgs;
use anyhow::Result;
use ndarray::Array2;
use serde::Serialize;
use snwfc::null::OriginChoice;
use snwfc::slopes::{SlopesConfig, SlopesSetup};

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

/// Runs the subcommand.
pub fn run(args: &RunArgs) -> Result<()> {
    let config: SlopesConfig = crate::config::load(args)?;
    let SlopesSetup {
        sensor,
        lattice,
        waves: set,
    } = config.setup().map_err(crate::failure::bad_input)?;
    crate::memory::check(
        args.max_memory,
        config.peak_memory_bytes(),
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
        waves: set.waves.len(),
        closed_form_rms_rad_per_d: closed.rms(),
        max_abs_closed_minus_numeric: diff,
        slope_units: "radians of phase per pupil diameter D",
        coordinates: "units of D; (0,0) = lower-left corner of the lower-left subaperture, y up",
        peak_memory_estimate_bytes: config.peak_memory_bytes(),
    };
    output::write_json(&args.out.join("summary.json"), &summary)?;
    if !args.quiet {
        println!(
            "slopes: {} used subapertures of {n}x{n}, {} wave(s), rms {:.4e} rad/D, closed vs numeric max |diff| {:.2e}; outputs in {}",
            sensor.n_used(),
            set.waves.len(),
            closed.rms(),
            diff,
            args.out.display()
        );
    }
    Ok(())
}
