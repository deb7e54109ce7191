//! The metrics a sweep spec may name: the scalar numbers of each experiment's `summary.json`
//! (nested keys dotted, the wall-clock fields left out: the columns [`super::table`] makes),
//! declared here so that a spec is checked before any case runs. The lists are the union over
//! the experiment's summary variants (a `[bandpass]`, a vortex, a segmented pupil...);
//! `apps/tests/summary_keys.rs` runs each variant at a tiny size and checks that its
//! `summary.json` has no number missing here and that every key here is in one of them, so the
//! lists cannot drift from the summaries.

use super::spec::Spec;
use crate::failure::BadInput;
use anyhow::Result;
use std::path::Path;

/// The summary numbers of `experiment` (one of [`super::spec::EXPERIMENTS`]; empty for any
/// other name).
pub fn summary_keys(experiment: &str) -> &'static [&'static str] {
    match experiment {
        "null" => NULL,
        "psf" => PSF,
        "lab" => LAB,
        "slopes" => SLOPES,
        "coronagraph" => CORONAGRAPH,
        "scc" => SCC,
        _ => &[],
    }
}

/// Checks every entry of the spec's `metrics` against [`summary_keys`]: bad input naming the
/// entry, the closest key and every valid one. A summary key that is also a swept parameter's
/// key is the column `summary.<key>` (the table's rule).
pub fn check(spec: &Spec, path: &Path) -> Result<()> {
    let keys = summary_keys(&spec.experiment);
    let swept = |k: &str| spec.axes.iter().any(|a| a.key == k);
    let valid: Vec<String> = keys
        .iter()
        .map(|k| {
            if swept(k) {
                format!("summary.{k}")
            } else {
                k.to_string()
            }
        })
        .collect();
    for (i, m) in spec.metrics.iter().enumerate() {
        if valid.contains(m) {
            continue;
        }
        let why = if keys.contains(&m.as_str()) {
            format!("names a swept parameter: its summary column is \"summary.{m}\"")
        } else {
            let closest = valid
                .iter()
                .min_by_key(|k| edit_distance(m, k))
                .map_or(String::new(), |k| format!("closest \"{k}\"; "));
            format!(
                "is not a number of the {} summary: {closest}allowed {}",
                spec.experiment,
                valid.join(", ")
            )
        };
        return Err(BadInput(format!(
            "sweep spec {}: metrics[{i}] = \"{m}\" {why}",
            path.display()
        ))
        .into());
    }
    Ok(())
}

/// The Levenshtein distance of `a` and `b` (characters inserted, removed or replaced).
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, x) in a.chars().enumerate() {
        let mut diagonal = row[0];
        row[0] = i + 1;
        for (j, y) in b.iter().enumerate() {
            let next = (diagonal + usize::from(x != *y))
                .min(row[j] + 1)
                .min(row[j + 1] + 1);
            diagonal = row[j + 1];
            row[j + 1] = next;
        }
    }
    row[b.len()]
}

const NULL: &[&str] = &[
    "anti_speckle.amplitude_rad",
    "anti_speckle.angle_deg",
    "anti_speckle.cpa",
    "anti_speckle.paper_amplitude_rad",
    "anti_speckle.paper_angle_deg",
    "anti_speckle.paper_cpa",
    "anti_speckle.paper_phase_rad",
    "anti_speckle.phase_rad",
    "beam_ratio",
    "disc_radius_lambda_d",
    "evaluations",
    "final_contrast.disc",
    "final_contrast.pixel",
    "final_contrast.point",
    "fudge_factor",
    "image_size",
    "initial_amplitude_bessel_rad",
    "initial_amplitude_eq1_rad",
    "initial_contrast.disc",
    "initial_contrast.pixel",
    "initial_contrast.point",
    "peak_memory_estimate_bytes",
    "point_geometry.nearest_bright_ring_lambda_d",
    "point_geometry.nearest_dark_ring_lambda_d",
    "point_geometry.r_spot_lambda_d",
    "point_geometry.r_star_lambda_d",
    "point_geometry.star_contrast",
    "pupil_pixels",
    "single_pass.contrast.disc",
    "single_pass.contrast.pixel",
    "single_pass.contrast.point",
    "single_pass.fudge_factor",
    "single_pass.pass",
    "single_pass.phase_rad",
    "supersampling",
];

const PSF: &[&str] = &[
    "image_size",
    "lambda_d_per_pixel",
    "peak",
    "peak_memory_estimate_bytes",
    "pupil_pixels",
    "sine_waves",
    "total_power",
];

const LAB: &[&str] = &[
    "anti_speckle.amplitude_nm",
    "anti_speckle.amplitude_rad",
    "anti_speckle.amplitude_surface_nm",
    "anti_speckle.angle_deg",
    "anti_speckle.cpa",
    "anti_speckle.paper_amplitude_nm",
    "anti_speckle.paper_phase_rad",
    "anti_speckle.phase_rad",
    "final_contrast.disc",
    "final_contrast.pixel",
    "final_contrast.point",
    "final_contrast_noiseless.disc",
    "final_contrast_noiseless.pixel",
    "final_contrast_noiseless.point",
    "fudge_factor",
    "fudge_iterations",
    "initial_contrast.disc",
    "initial_contrast.pixel",
    "initial_contrast.point",
    "loop.achieved_amplitude_nm.anti_speckle",
    "loop.achieved_amplitude_nm.speckle",
    "loop.achieved_amplitude_nm.spot",
    "loop.achieved_amplitude_rad.anti_speckle",
    "loop.achieved_amplitude_rad.speckle",
    "loop.achieved_amplitude_rad.spot",
    "loop.achieved_phase_rad.anti_speckle",
    "loop.achieved_phase_rad.speckle",
    "loop.achieved_phase_rad.spot",
    "loop.actuators",
    "loop.clipped",
    "loop.iterations",
    "loop.modes_kept",
    "loop.requested_amplitude_nm.anti_speckle",
    "loop.requested_amplitude_nm.speckle",
    "loop.requested_amplitude_nm.spot",
    "loop.requested_phase_rad.anti_speckle",
    "loop.requested_phase_rad.speckle",
    "loop.requested_phase_rad.spot",
    "loop.subapertures",
    "noise_floor_contrast",
    "noise_floor_disc_contrast",
    "noise_floor_measured_contrast",
    "paper_final_contrast",
    "peak_electrons",
    "peak_memory_estimate_bytes",
    "phase_iterations",
    "scan_evaluations",
    "seed",
    "two_wave_loop.achieved_amplitude_nm.speckle",
    "two_wave_loop.achieved_amplitude_nm.spot",
    "two_wave_loop.achieved_amplitude_rad.speckle",
    "two_wave_loop.achieved_amplitude_rad.spot",
    "two_wave_loop.achieved_phase_rad.speckle",
    "two_wave_loop.achieved_phase_rad.spot",
    "two_wave_loop.actuators",
    "two_wave_loop.clipped",
    "two_wave_loop.iterations",
    "two_wave_loop.modes_kept",
    "two_wave_loop.requested_amplitude_nm.speckle",
    "two_wave_loop.requested_amplitude_nm.spot",
    "two_wave_loop.requested_phase_rad.speckle",
    "two_wave_loop.requested_phase_rad.spot",
    "two_wave_loop.subapertures",
    "wavelength_m",
];

const SLOPES: &[&str] = &[
    "closed_form_rms_rad_per_d",
    "lattice_intervals",
    "max_abs_closed_minus_numeric",
    "peak_memory_estimate_bytes",
    "subapertures_across",
    "used_subapertures",
    "waves",
];

const CORONAGRAPH: &[&str] = &[
    "aberrations.amplitude_rms",
    "aberrations.exponent",
    "aberrations.phase_rms_after_zernike_removal_nm",
    "aberrations.phase_rms_nm",
    "aberrations.phase_rms_total_before_removal_nm",
    "aberrations.rms_band_cutoff_cpa",
    "aberrations.seed",
    "aberrations.zernikes_removed",
    "aplc_comparison.apodizer_eigenvalue",
    "aplc_comparison.mean_contrast_19_51",
    "aplc_comparison.mean_contrast_19_51_aberrated",
    "aplc_comparison.mean_contrast_5_15",
    "aplc_comparison.mean_contrast_5_15_aberrated",
    "apodizer.eigen_residual",
    "apodizer.eigenvalue",
    "apodizer.mask_samples",
    "apodizer.minimum",
    "apodizer.peak_throughput",
    "apodizer.throughput",
    "bandpass.centre_m",
    "bandpass.fractional_width",
    "bandpass.reference_peak",
    "beam_ratio",
    "focal_mask_diameter_lambda_d",
    "focal_mask_samples_per_lambda_d",
    "image_size",
    "mean_contrast_19_51",
    "mean_contrast_19_51_aberrated",
    "mean_contrast_5_15",
    "mean_contrast_5_15_aberrated",
    "peak_memory_estimate_bytes",
    "pupil.analytic_area_m2",
    "pupil.area_m2",
    "pupil.area_relative_error",
    "pupil.diameter_m",
    "pupil.obscuration_ratio",
    "pupil.pixels",
    "pupil_pixels",
    "vortex_charge",
    "wavelength_m",
];

const SCC: &[&str] = &[
    "apodizer_eigenvalue",
    "calibration.static_fraction",
    "calibration.static_phase_rms_nm",
    "calibration.target_phase_rms_nm",
    "corrected_contrast",
    "corrected_over_paper",
    "cost.aberration_band_rms_nm",
    "cost.dm_stroke_peak_nm_surface",
    "cost.dm_stroke_rms_nm_surface",
    "cost.sub_nyquist_after",
    "cost.sub_nyquist_before",
    "dark_hole.pixels",
    "dark_hole.scored_pixels",
    "fractional_width",
    "fringe.sidelobe_energy",
    "fringe.visibility",
    "gain",
    "gain_without_plate",
    "minimum_separation_d",
    "modes",
    "modes_kept",
    "normalisation.initial_over_unaberrated",
    "peak_memory_estimate_bytes",
    "plate_cpa",
    "raw_contrast",
    "raw_contrast_without_plate",
    "reference_hole.angle_deg",
    "reference_hole.diameter_d",
    "reference_hole.separation_d",
    "separation_d",
    "sideband.limit_d",
    "sideband.lobe_radius_d",
    "sideband.mask_radius_d",
    "sideband.reach_d",
    "spot.expected_smear_lambda_d",
    "spot.smear_lambda_d",
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn edit_distances() {
        assert_eq!(edit_distance("peak", "peak"), 0);
        assert_eq!(edit_distance("paek", "peak"), 2);
        assert_eq!(edit_distance("gain", "gains"), 1);
        assert_eq!(edit_distance("", "abc"), 3);
    }

    #[test]
    fn every_experiment_declares_its_keys() {
        for e in super::super::spec::EXPERIMENTS {
            assert!(
                summary_keys(e).contains(&"peak_memory_estimate_bytes"),
                "{e}"
            );
        }
    }
}
