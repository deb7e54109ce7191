//! `snwfc slopes`: the expected Shack-Hartmann slopes (eq. 4) of any set of sine waves (eq. 5),
//! for lab users preparing a closed loop. Writes `slopes.csv` (columns `subaperture, x_centre,
//! y_centre, x_slope_closed, y_slope_closed, x_slope_numeric, y_slope_numeric`; centres in the
//! footnote's corner coordinates, units of D; slopes in radians of phase per D),
//! `x_slopes.png` / `y_slopes.png` (closed-form maps over the subaperture array, unused
//! subapertures at 0) with their FITS and `.npy` twins `x_slopes.fits` / `y_slopes.fits`
//! (one pixel per subaperture, WCS in D from the lower-left corner) and `summary.json`.

use crate::experiment::{Checked, Experiment, Report, RunContext};
use crate::output::{Artefact, Header, ImagePlot, Quantity, Scale};
use anyhow::Result;
use ndarray::Array2;
use optics_core::{Grid, Plane};
use serde::Serialize;
use snwfc::null::OriginChoice;
use snwfc::slopes::{SlopesConfig, SlopesSetup};
use snwfc::Progress;

// Its validation is the sensor's setup.
impl Checked for SlopesConfig {
    fn checked_peak_memory(&self) -> Result<u64> {
        self.setup().map_err(crate::failure::bad_input)?;
        Ok(self.peak_memory_bytes())
    }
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

/// The Shack-Hartmann slopes experiment.
pub struct Slopes;

impl Experiment for Slopes {
    type Config = SlopesConfig;
    const NAME: &'static str = "slopes";
    const BOUNDS: &'static [&'static [snwfc::bounds::Bound]] = &[snwfc::slopes::BOUNDS];
    const REDUCE: &'static str = "subapertures_across, lattice_intervals";
    // Signed slopes.
    const LOG_IMAGES: bool = false;

    fn run(config: SlopesConfig, _: RunContext, _: &dyn Progress) -> Result<Report> {
        let SlopesSetup {
            sensor,
            lattice,
            waves: set,
        } = config.setup().map_err(crate::failure::bad_input)?;
        let closed = sensor.closed_form_slopes(&set);
        let numeric = sensor.numeric_slopes(&lattice, &sensor.sample_sine_set(&lattice, &set))?;
        let rows = (0..sensor.n_used())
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
        let mut artefacts = vec![Artefact::csv(
            "slopes.csv",
            &[
                "subaperture",
                "x_centre",
                "y_centre",
                "x_slope_closed",
                "y_slope_closed",
                "x_slope_numeric",
                "y_slope_numeric",
            ],
            rows,
        )];
        let n = sensor.n_across();
        let max = closed
            .to_vector()
            .iter()
            .fold(0.0f64, |m, v| m.max(v.abs()))
            .max(1e-12);
        let d = sensor.subaperture_side();
        // Subaperture j's centre is (j + 1/2) d from the lower-left corner (corner origin).
        let grid = Grid::new(n, d, -0.5, Plane::Pupil)?;
        for (stem, name, values, title) in [
            (
                "x_slopes",
                "x_slopes.png",
                &closed.x,
                "x slopes (closed form, rad/D)",
            ),
            (
                "y_slopes",
                "y_slopes.png",
                &closed.y,
                "y slopes (closed form, rad/D)",
            ),
        ] {
            let mut map = Array2::zeros((n, n));
            for (i, v) in values.iter().enumerate() {
                map[sensor.index(i)] = *v;
            }
            artefacts.push(Artefact::fits(
                stem,
                map.clone(),
                Header::pupil(&grid, None).quantity(Quantity::Unit(
                    "rad",
                    "closed-form slope: radians of phase per pupil diameter D",
                )),
            ));
            let plot = ImagePlot {
                title: title.into(),
                bar_label: "rad / D".into(),
                axis_label: "D (corner origin)".into(),
                extent: (0.5 * d, 1.0 - 0.5 * d),
                scale: Scale::Linear { lo: -max, hi: max },
                markers: Vec::new(),
                fixed_scale: false,
            };
            artefacts.push(Artefact::image(name, map, plot));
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
            coordinates:
                "units of D; (0,0) = lower-left corner of the lower-left subaperture, y up",
            peak_memory_estimate_bytes: config.peak_memory_bytes(),
        };
        artefacts.push(Artefact::json("summary.json", &summary)?);
        Ok(Report {
            artefacts,
            summary: format!(
                "slopes: {} used subapertures of {n}x{n}, {} wave(s), rms {:.4e} rad/D, closed vs numeric max |diff| {:.2e}",
                sensor.n_used(),
                set.waves().len(),
                closed.rms(),
                diff,
            ),
            ..Report::default()
        })
    }
}
