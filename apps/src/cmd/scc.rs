//! `snwfc scc`: super-Nyquist wavefront control with the self-coherent camera (paper section
//! 3, Fig. 6). Writes `summary.json`, `before.fits` / `after.fits` (contrast, reference hole
//! closed) and their PNGs on one colour scale with the dark hole outlined, `dark_hole_zoom.png`
//! (before and after, cropped to the dark hole, on that scale), `dark_hole.fits` / `dark_hole.png` (control
//! region 1, scored region 2), `dm_phase.fits`, `contrast.csv` / `contrast.png` (per
//! iteration), and `sweep.csv` when a sweep is configured; every FITS has its `.npy` twin.
//! Complex fields (complex128 `.npy`, no FITS twin): `i_minus_before.npy` / `i_minus_after.npy`,
//! the SCC estimate `I-` (eq. 1-3) of the first frame and of one frame after the last
//! iteration on the control dark hole (contrast units, zero elsewhere; with pair-wise probing,
//! `field_estimate_before.npy` / `field_estimate_after.npy`, its estimate of the science field
//! over the square root of the peak, whose `|E|^2` is contrast), and `after_field.npy`,
//! the true science field after correction (`|E|^2` is `after.fits`). The calibration is cached in
//! `<out>/cache` (or `cache.dir`) keyed by a BLAKE3 of the configuration and the calibration
//! format version.

use crate::experiment::{Checked, Experiment, MemoryEstimate, Report, RunContext};
use crate::output::{
    self, mask_outline, Artefact, Curve, FocalView, Header, HeaderCard, ImagePlot, LinePlot,
    Marker, Quantity, Scale,
};
use anyhow::{Context, Result};
use ndarray::ArcArray2;
use optics_core::Grid;
use pupil::gpi;
use snwfc::super_nyquist::{
    run as run_scc, run_with_fields_from, setup, FieldEstimator, SccConfig, SccRun,
};
use snwfc::{NoProgress, Progress};

/// The super-Nyquist SCC experiment.
pub struct Scc;

impl Experiment for Scc {
    type Config = SccConfig;
    const NAME: &'static str = "scc";
    const BOUNDS: &'static [&'static [snwfc::bounds::Bound]] = snwfc::super_nyquist::BOUNDS;
    const REDUCE: &'static str = "n_actuators, pupil_pixels, image_size";

    // The memory check comes before the setup, whose apodizer design takes seconds at large
    // sizes (the sweeps reuse the same arrays one run at a time).
    fn peak_memory(config: &SccConfig) -> Result<Vec<MemoryEstimate>> {
        let mut estimates = vec![MemoryEstimate::new(
            config.checked_peak_memory()?,
            Self::REDUCE,
        )];
        for (i, f) in config.sweep.cpa_factors.iter().enumerate() {
            let mut c = config.clone();
            c.phase_plate.cpa_factor = *f;
            estimates.push(MemoryEstimate::new(
                c.peak_memory_bytes()?,
                &format!("sweep.cpa_factors[{i}], {}", Self::REDUCE),
            ));
        }
        Ok(estimates)
    }

    fn run(mut config: SccConfig, ctx: RunContext, progress: &dyn Progress) -> Result<Report> {
        if config.cache.enabled && config.cache.dir.is_none() {
            config.cache.dir = Some(ctx.out.join("cache"));
        }
        // Full validation (geometry included) before anything is written; the monochromatic
        // run reuses it.
        let validated = setup(&config)?;
        if let Some(band) =
            snwfc::null::optional_bandpass(&config.bandpass, config.wavelength_m.get())?
        {
            drop(snwfc::super_nyquist::broadband::broadband_setup(
                &config, &band,
            )?);
        }
        for (i, f) in config.sweep.cpa_factors.iter().enumerate() {
            let mut c = config.clone();
            c.phase_plate.cpa_factor = *f;
            setup_check(&c, "sweep.cpa_factors", i)?;
        }
        for (i, d) in config.sweep.hole_diameters_d.iter().enumerate() {
            let mut c = config.clone();
            c.reference_hole.diameter_d = Some(*d);
            setup_check(&c, "sweep.hole_diameters_d", i)?;
        }
        ctx.create_out_dir()?;
        if config.bandpass.is_some() {
            return broadband(&config, progress);
        }
        // The CLI writes the complex fields too (`i_minus_*.npy`, `after_field.npy`).
        let result = run_with_fields_from(&config, validated, progress)?;
        let s = &result.summary;
        let mut warnings = s.warnings.clone();
        if let Some(why) = s.cache.strip_prefix("computed: ") {
            if !why.contains("not found") {
                warnings.push(format!("calibration cache rejected: {why}"));
            }
        }
        let summary = format!(
            "SCC {}: contrast {:.3e} -> {:.3e} (gain {:.2}; against the raw without the plate \
             {:.2}, the paper's reading; {:.2}x the paper's 1.6e-7; {} estimator, {} \
             normalisation, {} calibration), {} modes ({} kept), \
             {} dark-hole pixels; calibration {:.2} s ({}), correction {:.3} s, total {:.2} s",
            s.dark_hole.kind,
            s.raw_contrast,
            s.corrected_contrast,
            s.gain,
            s.gain_without_plate,
            s.corrected_over_paper,
            s.contrast_estimator,
            s.normalisation.kind,
            s.calibration.model,
            s.modes,
            s.modes_kept,
            s.dark_hole.pixels,
            s.calibration_s,
            s.cache,
            s.correction_s,
            s.runtime_s,
        );
        let mut artefacts = artefacts(&config, result)?;
        let mut details = Vec::new();
        if !config.sweep.cpa_factors.is_empty() || !config.sweep.hole_diameters_d.is_empty() {
            let (table, sweep) = sweep(&config)?;
            details = table;
            artefacts.push(sweep);
        }
        Ok(Report {
            artefacts,
            summary,
            details,
            warnings,
        })
    }
}

/// A run with a `[bandpass]` table (`snwfc::super_nyquist::broadband`): `summary.json` and
/// the one-line summary (the camera and its separation condition were checked before).
fn broadband(config: &SccConfig, progress: &dyn Progress) -> Result<Report> {
    let s = snwfc::super_nyquist::broadband::run_broadband(config, progress)?;
    let last = |v: &[f64]| v.last().copied().unwrap_or(f64::NAN);
    let summary = format!(
        "SCC broadband ({:.1}% band, {} wavelengths, hole at {:.3} D >= {:.3} D): raw {:.3e}, \
         corrected {:.3e} (monochromatic calibration) / {:.3e} (broadband calibration); spot \
         smear {:.3} lambda/D (expected {:.3}); fringe visibility {:.3}; calibrations {:.2} s \
         / {:.2} s, total {:.2} s",
        100.0 * s.fractional_width,
        s.wavelengths_m.len(),
        s.separation_d,
        s.minimum_separation_d,
        s.raw_contrast,
        last(&s.corrected_monochromatic_calibration),
        last(&s.corrected_broadband_calibration),
        s.spot.smear_lambda_d,
        s.spot.expected_smear_lambda_d,
        s.fringe.visibility,
        s.monochromatic_calibration_s,
        s.broadband_calibration_s,
        s.runtime_s,
    );
    Ok(Report {
        artefacts: vec![Artefact::json("summary.json", &s)?],
        summary,
        details: Vec::new(),
        warnings: Vec::new(),
    })
}

fn setup_check(c: &SccConfig, field: &str, i: usize) -> Result<()> {
    // Context, not a new error: the parameter error's type (bad input, exit code 2) stays.
    setup(c).map(drop).with_context(|| format!("{field}[{i}]"))
}

/// The sweep's runs (one iteration each): the table printed after the summary and
/// `sweep.csv`.
fn sweep(config: &SccConfig) -> Result<(Vec<String>, Artefact)> {
    let mut rows = Vec::new();
    let mut base = config.clone();
    base.control.iterations = 1;
    base.sweep = Default::default();
    let mut table = vec![format!(
        "{:>12} {:>12} {:>12} {:>12} {:>8}",
        "cpa/N_act", "hole D_R", "raw", "corrected", "gain"
    )];
    let mut cases: Vec<(f64, Option<f64>)> = config
        .sweep
        .cpa_factors
        .iter()
        .map(|f| (*f, base.reference_hole.diameter_d))
        .collect();
    cases.extend(
        config
            .sweep
            .hole_diameters_d
            .iter()
            .map(|d| (base.phase_plate.cpa_factor, Some(*d))),
    );
    for (f, d) in cases {
        let mut c = base.clone();
        c.phase_plate.cpa_factor = f;
        c.reference_hole.diameter_d = d;
        let s = run_scc(&c, &NoProgress)?.summary;
        table.push(format!(
            "{:>12.3} {:>12.4} {:>12.3e} {:>12.3e} {:>8.2}",
            f, s.reference_hole.diameter_d, s.raw_contrast, s.corrected_contrast, s.gain
        ));
        rows.push(vec![
            f,
            s.reference_hole.diameter_d,
            s.raw_contrast,
            s.corrected_contrast,
            s.gain,
        ]);
    }
    let csv = Artefact::csv(
        "sweep.csv",
        &[
            "cpa_factor",
            "hole_diameter_d",
            "raw_contrast",
            "corrected_contrast",
            "gain",
        ],
        rows,
    );
    Ok((table, csv))
}

/// The outlines of the control region and of the scored region (the dark hole) on an image
/// plot of `extent`.
fn dark_hole_outline(
    control: &ndarray::Array2<f64>,
    score: &ndarray::Array2<f64>,
    extent: (f64, f64),
) -> Vec<Marker> {
    vec![
        mask_outline(control, |v| v > 0.5, extent),
        mask_outline(score, |v| v > 0.5, extent),
    ]
}

/// `dark_hole_zoom.png` (Fig. 6): the images before and after correction cropped to the dark
/// hole (plus 1 lambda/D), side by side on the full-field colour `scale`, with its outline.
fn dark_hole_zoom(
    r: &SccRun,
    mask: &ndarray::Array2<f64>,
    scale: Scale,
    iterations: usize,
) -> Result<Artefact> {
    let c = Grid::focal(mask.nrows(), 1.0 / r.beam_ratio)?.origin();
    let reach = mask
        .indexed_iter()
        .filter(|(_, v)| **v > 0.0)
        .map(|((i, j), _)| (i as f64 - c).abs().max((j as f64 - c).abs()))
        .fold(0.0, f64::max);
    let half_width = reach / r.beam_ratio + 1.0;
    let crop = |img| output::crop_focal(img, r.beam_ratio, half_width);
    let (control, half) = crop(&r.control_mask)?;
    let (score, _) = crop(&r.score_mask)?;
    let view = FocalView {
        beam_ratio: r.beam_ratio,
        half_width,
        scale,
        markers: dark_hole_outline(&control, &score, (-half, half)),
    };
    let panel = |img, title: String| -> Result<_> {
        let (view, plot) = view.plot(img, title)?;
        Ok((view.into_shared(), plot))
    };
    Ok(Artefact::panels(
        "dark_hole_zoom.png",
        vec![
            panel(&r.before, "dark hole before SCC (raw)".into())?,
            panel(
                &r.after,
                format!("dark hole after {iterations} SCC iteration(s)"),
            )?,
        ],
    ))
}

fn artefacts(config: &SccConfig, r: SccRun) -> Result<Vec<Artefact>> {
    let s = &r.summary;
    let d_m = gpi::PRIMARY_DIAMETER_M;
    let n = r.before.nrows();
    let focal = Header::focal(
        &Grid::focal(n, 1.0 / r.beam_ratio)?,
        config.wavelength_m.get(),
        Some(d_m),
    );
    let contrast = focal
        .clone()
        .quantity(Quantity::Dimensionless(
            "contrast: intensity / non-coronagraphic peak",
        ))
        .with([
            HeaderCard::float("RAWCON", s.raw_contrast, "raw half-dark-hole contrast"),
            HeaderCard::float("CORCON", s.corrected_contrast, "after one SCC iteration"),
            HeaderCard::float("PLATECPA", s.plate_cpa, "phase plate cycles per aperture"),
            HeaderCard::logical("SLWRAP", s.sidelobe_wraps, "SCC side lobe wraps"),
            HeaderCard::text(
                "ESTIM",
                s.contrast_estimator.clone(),
                "robust std estimator",
            ),
        ]);
    let mask = &r.control_mask + &r.score_mask;
    // The mask image carries the focal-plane coordinates only (it is not a contrast).
    let mask_header = focal.quantity(Quantity::Dimensionless(
        "dark hole: 1 = control region, 2 = scored region",
    ));
    let dm_grid = Grid::pupil(r.dm_phase.nrows(), 1.0 / config.pupil_pixels as f64)?;
    let dm_header =
        Header::pupil(&dm_grid, Some(d_m)).quantity(Quantity::Unit("rad", "DM wavefront phase"));
    // Fig. 6: the same colour scale on both images, from the raw image's dark hole.
    let scale = Scale::Log {
        lo: s.corrected_contrast.min(s.raw_contrast) * 0.1,
        hi: s.raw_contrast * 1e3,
    };
    let half = 0.5 * n as f64 / r.beam_ratio;
    let extent = (-half, half - 1.0 / r.beam_ratio);
    let zoom = dark_hole_zoom(&r, &mask, scale, s.iterations.len() - 1)?;
    let outline = dark_hole_outline(&r.control_mask, &r.score_mask, extent);
    let (before, after, mask) = (
        r.before.into_shared(),
        r.after.into_shared(),
        mask.into_shared(),
    );
    let image = |name: &str, data: &ArcArray2<f64>, title: String, scale| {
        Artefact::image_shared(
            name,
            data.clone(),
            ImagePlot {
                title,
                bar_label: "contrast".into(),
                axis_label: "lambda/D".into(),
                extent,
                scale,
                markers: Vec::new(),
                fixed_scale: false,
            },
        )
    };
    let mut out = vec![
        image("before.png", &before, "before SCC (raw)".into(), scale),
        image(
            "after.png",
            &after,
            format!("after {} SCC iteration(s)", s.iterations.len() - 1),
            scale,
        ),
    ];
    for a in &mut out {
        if let Artefact::Image { plot, .. } = a {
            plot.markers = outline.clone();
        }
    }
    out.push(zoom);
    let mut mask_png = image(
        "dark_hole.png",
        &mask,
        "dark hole: control (1), scored (2)".into(),
        Scale::Linear { lo: 0.0, hi: 2.0 },
    );
    if let Artefact::Image { plot, .. } = &mut mask_png {
        plot.bar_label = "region".into();
        plot.fixed_scale = true;
    }
    out.push(mask_png);
    let rows = s
        .iterations
        .iter()
        .map(|i| vec![i.iteration as f64, i.contrast])
        .collect();
    out.push(Artefact::csv(
        "contrast.csv",
        &["iteration", "contrast"],
        rows,
    ));
    out.push(Artefact::lines(
        "contrast.png",
        vec![Curve {
            label: "half dark hole".into(),
            points: s
                .iterations
                .iter()
                .map(|i| (i.iteration as f64, i.contrast))
                .collect(),
        }],
        LinePlot {
            title: "SCC contrast per iteration".into(),
            x_label: "iteration".into(),
            y_label: "robust std contrast".into(),
            log_y: true,
        },
    ));
    out.push(Artefact::json("summary.json", s)?);
    let mut all = vec![
        Artefact::fits_shared("before", before, contrast.clone()),
        Artefact::fits_shared("after", after, contrast),
        Artefact::fits_shared("dark_hole", mask, mask_header),
        Artefact::fits("dm_phase", r.dm_phase, dm_header),
    ];
    all.extend(out);
    // Pair-wise probing estimates the field itself (over the square root of the peak).
    let estimate = match config.field_estimator {
        FieldEstimator::Pwp => "field_estimate",
        FieldEstimator::Scc | FieldEstimator::Perfect => "i_minus",
    };
    if let Some(f) = r.fields {
        all.extend([
            Artefact::complex_npy(&format!("{estimate}_before"), f.estimate_before),
            Artefact::complex_npy(&format!("{estimate}_after"), f.estimate_after),
            Artefact::complex_npy("after_field", f.field_after),
        ]);
    }
    Ok(all)
}
