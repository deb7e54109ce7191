//! `snwfc scc`: super-Nyquist wavefront control with the self-coherent camera (paper section
//! 3, Fig. 6). Writes `summary.json`, `before.fits` / `after.fits` (contrast, reference hole
//! closed) and their PNGs on one colour scale, `dark_hole.fits` / `dark_hole.png` (control
//! region 1, scored region 2), `dm_phase.fits`, `contrast.csv` / `contrast.png` (per
//! iteration), and `sweep.csv` when a sweep is configured. The calibration is cached in
//! `<out>/cache` (or `cache.dir`) keyed by a BLAKE3 of the configuration and the calibration
//! format version.

use crate::output::{self, Curve, HeaderCard, ImagePlot, LinePlot, Scale};
use crate::RunArgs;
use anyhow::{Context, Result};
use indicatif::ProgressBar;
use snwfc::super_nyquist::{run as run_scc, setup, Progress, SccConfig, SccRun};

struct Bar(ProgressBar);

impl Progress for Bar {
    fn start(&self, modes: usize) {
        self.0.set_length(modes as u64);
        self.0.set_position(0);
    }
    fn tick(&self) {
        self.0.inc(1);
    }
}

/// Runs the subcommand.
pub fn run(args: &RunArgs) -> Result<()> {
    let mut config: SccConfig = crate::config::load(args)?;
    config.validate()?;
    // The memory check comes before the setup, whose apodizer design takes seconds at large
    // sizes (the sweeps reuse the same arrays one run at a time).
    crate::memory::check(
        args.max_memory,
        config.peak_memory_bytes()?,
        "n_actuators, pupil_pixels, image_size",
    )?;
    for (i, f) in config.sweep.cpa_factors.iter().enumerate() {
        let mut c = config.clone();
        c.phase_plate.cpa_factor = *f;
        crate::memory::check(
            args.max_memory,
            c.peak_memory_bytes()?,
            &format!("sweep.cpa_factors[{i}], n_actuators, pupil_pixels, image_size"),
        )?;
    }
    // Full validation (geometry included) before anything is written.
    drop(setup(&config)?);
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
    super::create_out_dir(&args.out)?;
    if config.cache.enabled && config.cache.dir.is_none() {
        config.cache.dir = Some(args.out.join("cache"));
    }
    let pb = crate::progress::bar(1, "calibration", args.quiet);
    let result = run_scc(&config, &Bar(pb.clone()))?;
    pb.finish_and_clear();
    write_outputs(args, &config, &result)?;
    let s = &result.summary;
    if !args.quiet {
        for w in &s.warnings {
            eprintln!("snwfc: warning: {w}");
        }
        if s.cache.starts_with("computed: ") && !s.cache.contains("not found") {
            eprintln!("snwfc: calibration cache rejected: {}", &s.cache[10..]);
        }
        println!(
            "SCC {}: contrast {:.3e} -> {:.3e} (gain {:.2}, {} estimator), {} modes ({} kept), \
             {} dark-hole pixels; calibration {:.2} s ({}), correction {:.3} s, total {:.2} s; \
             outputs in {}",
            s.dark_hole.kind,
            s.raw_contrast,
            s.corrected_contrast,
            s.gain,
            s.contrast_estimator,
            s.modes,
            s.modes_kept,
            s.dark_hole.pixels,
            s.calibration_s,
            s.cache,
            s.correction_s,
            s.runtime_s,
            args.out.display()
        );
    }
    if !config.sweep.cpa_factors.is_empty() || !config.sweep.hole_diameters_d.is_empty() {
        sweep(args, &config)?;
    }
    Ok(())
}

fn setup_check(c: &SccConfig, field: &str, i: usize) -> Result<()> {
    // Context, not a new error: the parameter error's type (bad input, exit code 2) stays.
    setup(c).map(drop).with_context(|| format!("{field}[{i}]"))
}

fn sweep(args: &RunArgs, config: &SccConfig) -> Result<()> {
    let mut rows = Vec::new();
    let mut base = config.clone();
    base.control.iterations = 1;
    base.sweep = Default::default();
    if !args.quiet {
        println!(
            "{:>12} {:>12} {:>12} {:>12} {:>8}",
            "cpa/N_act", "hole D_R", "raw", "corrected", "gain"
        );
    }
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
        let r = run_scc(&c, &snwfc::super_nyquist::NoProgress)?;
        let s = &r.summary;
        if !args.quiet {
            println!(
                "{:>12.3} {:>12.4} {:>12.3e} {:>12.3e} {:>8.2}",
                f, s.reference_hole.diameter_d, s.raw_contrast, s.corrected_contrast, s.gain
            );
        }
        rows.push(vec![
            f,
            s.reference_hole.diameter_d,
            s.raw_contrast,
            s.corrected_contrast,
            s.gain,
        ]);
    }
    output::write_csv(
        &args.out.join("sweep.csv"),
        &[
            "cpa_factor",
            "hole_diameter_d",
            "raw_contrast",
            "corrected_contrast",
            "gain",
        ],
        &rows,
    )
}

fn write_outputs(args: &RunArgs, config: &SccConfig, r: &SccRun) -> Result<()> {
    let s = &r.summary;
    let mut cards = output::focal_plane_cards(r.before.nrows(), r.beam_ratio, config.wavelength_m)?;
    cards.extend([
        HeaderCard::text("BUNIT", "contrast", "intensity / non-coronagraphic peak"),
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
    let out = &args.out;
    output::write_fits(&out.join("before.fits"), &r.before, &cards)?;
    output::write_fits(&out.join("after.fits"), &r.after, &cards)?;
    let mask = &r.control_mask + &r.score_mask;
    // The mask image carries the focal-plane cards only (it is not a contrast).
    output::write_fits(&out.join("dark_hole.fits"), &mask, &cards[..10])?;
    output::write_fits(
        &out.join("dm_phase.fits"),
        &r.dm_phase,
        &[HeaderCard::text("BUNIT", "rad", "DM wavefront phase")],
    )?;
    // Fig. 6: the same colour scale on both images, from the raw image's dark hole.
    let hi = s.raw_contrast * 1e3;
    let scale = Scale::Log {
        lo: s.corrected_contrast.min(s.raw_contrast) * 0.1,
        hi,
    };
    let half = 0.5 * r.before.nrows() as f64 / r.beam_ratio;
    for (name, img, title) in [
        ("before.png", &r.before, "before SCC (raw)".to_string()),
        (
            "after.png",
            &r.after,
            format!("after {} SCC iteration(s)", s.iterations.len() - 1),
        ),
    ] {
        output::write_image_png(
            &out.join(name),
            img,
            &ImagePlot {
                title: &title,
                bar_label: "contrast",
                axis_label: "lambda/D",
                extent: (-half, half - 1.0 / r.beam_ratio),
                scale,
            },
        )?;
    }
    output::write_image_png(
        &out.join("dark_hole.png"),
        &mask,
        &ImagePlot {
            title: "dark hole: control (1), scored (2)",
            bar_label: "region",
            axis_label: "lambda/D",
            extent: (-half, half - 1.0 / r.beam_ratio),
            scale: Scale::Linear { lo: 0.0, hi: 2.0 },
        },
    )?;
    let rows: Vec<Vec<f64>> = s
        .iterations
        .iter()
        .map(|i| vec![i.iteration as f64, i.contrast])
        .collect();
    output::write_csv(&out.join("contrast.csv"), &["iteration", "contrast"], &rows)?;
    output::write_line_png(
        &out.join("contrast.png"),
        &[Curve {
            label: "half dark hole",
            points: s
                .iterations
                .iter()
                .map(|i| (i.iteration as f64, i.contrast))
                .collect(),
        }],
        &LinePlot {
            title: "SCC contrast per iteration",
            x_label: "iteration",
            y_label: "robust std contrast",
            log_y: true,
        },
    )?;
    output::write_json(&out.join("summary.json"), s)?;
    Ok(())
}
