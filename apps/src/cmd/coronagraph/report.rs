//! The outputs of `snwfc coronagraph` (the list in [`super`]'s module docs): the pupil-plane
//! maps and the two contrast images as FITS (with `.npy` twins) and PNG, the contrast curves
//! (`contrast_curve.csv` / `.png`, the APLC's beside the vortex's with `compare_aplc`),
//! `summary.json`, the per-wavelength cubes of a `[bandpass]` run and the complex focal fields,
//! from the [`Results`] computed before any file is written.

use super::Results;
use crate::experiment::Report;
use crate::output::{
    Artefact, Curve, FocalView, Header, HeaderCard, ImagePlot, LinePlot, Quantity, Scale,
};
use anyhow::Result;
use coronagraph::RadialBin;
use ndarray::Array2;
use optics_core::Grid;
use snwfc::coronagraph::CoronagraphConfig;

/// The report of one run: its artefacts and its one-line summary.
pub(super) fn report(config: &CoronagraphConfig, r: Results) -> Result<Report> {
    let s = &r.summary;
    let d_m = config.coronagraph.pupil.diameter_m();
    let name = match s.vortex_charge {
        Some(l) => format!("vortex (charge {l})"),
        None => "APLC".to_string(),
    };
    let pupil_scale = 1.0 / config.pupil_pixels as f64;
    let transmission = Quantity::Dimensionless("amplitude transmission");
    let mut artefacts = Vec::new();
    for (stem, map, quantity) in [
        ("pupil", &r.pupil, transmission),
        ("apodizer", &r.apodizer, transmission),
        ("lyot_stop", &r.lyot_stop, transmission),
        (
            "phase_screen",
            &r.phase,
            Quantity::Unit("rad", "phase after the Zernike removal"),
        ),
    ] {
        let grid = Grid::pupil(map.nrows(), pupil_scale)?;
        let header = Header::pupil(&grid, Some(d_m)).quantity(quantity);
        artefacts.push(Artefact::fits(stem, map.clone(), header));
    }
    let image_header = Header::focal(&r.image_grid, s.wavelength_m, Some(d_m))
        .quantity(Quantity::Dimensionless(
            "contrast: intensity / peak without the focal mask",
        ))
        .with([
            HeaderCard::float(
                "FPMDIAM",
                s.focal_mask_diameter_lambda_d,
                "focal mask (lambda/D)",
            ),
            HeaderCard::text("PUPIL", s.pupil.kind.name(), "entrance pupil"),
            HeaderCard::text("LYOT", s.lyot_stop.name(), "Lyot stop"),
        ]);
    let half_d = |m: &Array2<f64>| 0.5 * (m.nrows() as f64 - 1.0) * pupil_scale;
    for (name, map, title) in [
        ("apodizer.png", &r.apodizer, "APLC apodizer (amplitude)"),
        ("lyot_stop.png", &r.lyot_stop, "Lyot stop"),
    ] {
        let lo = map.iter().cloned().fold(0.0, f64::min);
        let plot = ImagePlot {
            title: title.into(),
            bar_label: "transmission".into(),
            axis_label: "D".into(),
            extent: (-half_d(map), half_d(map)),
            scale: Scale::Linear { lo, hi: 1.0 },
            markers: Vec::new(),
            fixed_scale: true,
        };
        artefacts.push(Artefact::image(name, map.clone(), plot));
    }
    let view = FocalView {
        beam_ratio: s.beam_ratio,
        half_width: config.contrast.max_radius_lambda_d,
        scale: Scale::Log {
            lo: 1e-11,
            hi: 1e-2,
        },
        markers: Vec::new(),
    };
    artefacts.push(view.image("image.png", &r.image, format!("{name}, no aberrations"))?);
    artefacts.push(view.image(
        "image_aberrated.png",
        &r.image_aberrated,
        format!("{name} with section 3 aberrations"),
    )?);
    let mut columns = vec![
        "r_lambda_d",
        "mean",
        "robust_std",
        "mean_aberrated",
        "robust_std_aberrated",
    ];
    let rows = match &r.aplc_curves {
        None => r
            .curve
            .iter()
            .zip(r.curve_aberrated.iter())
            .map(|(a, b)| vec![a.r_lambda_d, a.mean, a.robust_std, b.mean, b.robust_std])
            .collect(),
        Some((ca, cb)) => {
            columns.extend(["aplc_mean", "aplc_mean_aberrated"]);
            r.curve
                .iter()
                .zip(r.curve_aberrated.iter())
                .zip(ca.iter().zip(cb))
                .map(|((a, b), (x, y))| {
                    vec![
                        a.r_lambda_d,
                        a.mean,
                        a.robust_std,
                        b.mean,
                        b.robust_std,
                        x.mean,
                        y.mean,
                    ]
                })
                .collect()
        }
    };
    artefacts.push(Artefact::csv("contrast_curve.csv", &columns, rows));
    let pts = |bins: &[RadialBin], f: fn(&RadialBin) -> f64| {
        bins.iter()
            .map(|b| (b.r_lambda_d, f(b)))
            .filter(|(_, v)| v.is_finite() && *v > 0.0)
            .collect::<Vec<_>>()
    };
    let curve = |label: &str, bins: &[RadialBin], f: fn(&RadialBin) -> f64| Curve {
        label: label.into(),
        points: pts(bins, f),
    };
    let mut curves = vec![
        curve("mean, no aberrations", &r.curve, |b| b.mean),
        curve("robust std, no aberrations", &r.curve, |b| b.robust_std),
        curve("mean, aberrated", &r.curve_aberrated, |b| b.mean),
        curve("robust std, aberrated", &r.curve_aberrated, |b| {
            b.robust_std
        }),
    ];
    if let Some((ca, cb)) = &r.aplc_curves {
        curves.push(curve("APLC mean, no aberrations", ca, |b| b.mean));
        curves.push(curve("APLC mean, aberrated", cb, |b| b.mean));
    }
    let title = match &r.aplc_curves {
        Some(_) => format!("{name} and APLC azimuthal contrast"),
        None => format!("{name} azimuthal contrast"),
    };
    artefacts.push(Artefact::lines(
        "contrast_curve.png",
        curves,
        LinePlot {
            title,
            x_label: "separation (lambda/D)".into(),
            y_label: "contrast".into(),
            log_y: true,
        },
    ));
    artefacts.push(Artefact::json("summary.json", s)?);
    let summary = match s.vortex_charge {
        None => format!(
            "APLC: eigenvalue {:.6}, throughput {:.4} (peak {:.4}), apodizer minimum \
             {:.3e}; mean contrast {}",
            s.apodizer.eigenvalue,
            s.apodizer.throughput,
            s.apodizer.peak_throughput,
            s.apodizer.minimum,
            s.contrast.means_line(),
        ),
        Some(l) => format!(
            "vortex charge {l}: mean contrast {}{}",
            s.contrast.means_line(),
            s.aplc_comparison
                .as_ref()
                .map_or(String::new(), |a| format!(
                    "; APLC {}",
                    a.contrast.means_line()
                )),
        ),
    };
    let Results {
        image,
        image_aberrated,
        field,
        field_aberrated,
        cubes,
        ..
    } = r;
    if let Some((cube, cube_aberrated, band)) = cubes {
        for (stem, planes) in [
            ("image_cube", cube),
            ("image_aberrated_cube", cube_aberrated),
        ] {
            artefacts.push(Artefact::wavelength_cube(
                stem,
                &planes,
                &band,
                image_header.clone(),
                Quantity::Dimensionless(
                    "contrast per wavelength over the broadband peak, unweighted",
                ),
            ));
        }
    }
    artefacts.push(Artefact::complex_npy("image_field", field));
    artefacts.push(Artefact::complex_npy(
        "image_aberrated_field",
        field_aberrated,
    ));
    artefacts.insert(4, Artefact::fits("image", image, image_header.clone()));
    artefacts.insert(
        5,
        Artefact::fits("image_aberrated", image_aberrated, image_header),
    );
    Ok(Report {
        artefacts,
        summary,
        ..Report::default()
    })
}
