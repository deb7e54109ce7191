//! Why the iterations of section 3 diverge (error-budget term 4): the loop of
//! [`super::run`] (calibration around what `control.calibration` knows plus the current DM,
//! `I-` or the true field, `-gain S y`, DM command), instrumented per iteration with the terms
//! that separate the estimator from the controller:
//!
//! - the SCC estimate's error against the truth at the dark-hole pixels,
//!   `sum |I- - A_S conj(A_R)|^2 / sum |A_S conj(A_R)|^2` (paper eq. 1-3: `I-` is `A_S conj(A_R)`
//!   when the side lobe holds the cross term alone), `A_S` the true science field
//!   ([`scc::TrueField`]) and `A_R` the reference field of the *current* entrance field;
//! - the least squares' own prediction, `|y + R c|^2 / |y|^2`, against what the next
//!   measurement is, `|y'|^2 / |y|^2` (`y` the measurement, `R` the interaction matrix, `c` the
//!   coefficients);
//! - the change `dy = y' - y` split into its first-order part around the *true* current field,
//!   `dy_lin = (y(E (1 + i d)) - y(E (1 - i d))) / 2` (exact: `y` is quadratic in `E` for `I-`,
//!   linear for the true field), whose distance to `dy` is the **nonlinearity** of the step
//!   (`exp(i d) != 1 + i d`), and the interaction matrix's prediction `R c`, whose distance to
//!   `dy_lin` is the error of the **linearisation point** (the calibration's field is not the
//!   true one: the uncalibrated residual of the aberrations);
//! - what the step leaves of the true science field at the dark-hole pixels, unweighted,
//!   `sum |A_S'|^2 / sum |A_S|^2`, and how it changes the reference's power there,
//!   `sum |A_R'|^2 / sum |A_R|^2` (the SCC's `I-` falls when either does);
//! - the command: `|c|` (units of the reference amplitude), the increment's and the total DM's
//!   rms surface (nm), and the share of `|c|^2` on the eigenvectors of `R^T R` whose eigenvalue
//!   is below `alpha lambda_max` (the modes the Tikhonov parameter damps) and below
//!   `10 alpha lambda_max`.
//!
//! What it measured (README, section 3, error budget): recalibrated, the SCC loop cancels `I-`
//! by dimming the reference (the exact response holds the DM's change of `A_R`), so `I-` falls
//! while the true field grows; with `control.reference_response = "frozen"`
//! ([`scc::LinearResponse::with_frozen_reference`]) it converges like the perfect estimator.
//!
//! Frames are noise-free (photon noise is not drawn). The example
//! `cargo run --release -p snwfc --example iteration_divergence` prints these tables.

use super::calibration::{command_synthesis, interaction_matrix, solve};
use super::config::{FieldEstimator, SccConfig};
use super::optics::Aberrated;
use super::physics::{dm_stroke_nm_surface, science_image_with, setup};
use crate::error::Result;
use crate::progress::Progress;
use faer::{Accum, Mat, MatRef, Par, Side};
use ndarray::Array2;
use num_complex::Complex64;
use scc::{contrast, Calibration, InteractionMatrix, TrueField};
use serde::Serialize;

/// One iteration's terms (module docs).
#[derive(Debug, Clone, Serialize)]
pub struct IterationDiagnosis {
    /// The iteration, from 1.
    pub iteration: usize,
    /// Scored contrast before the iteration's command.
    pub contrast_before: f64,
    /// Relative error of `I-` against `A_S conj(A_R)` at the dark-hole pixels (0 for the
    /// perfect estimator).
    pub estimate_error: f64,
    /// `|y + R c|^2 / |y|^2`: what the least squares expects to leave of the measurement.
    pub predicted_residual: f64,
    /// `|y'|^2 / |y|^2`: what it leaves.
    pub actual_residual: f64,
    /// `sum |A_S'|^2 / sum |A_S|^2` at the dark-hole pixels: what the step leaves of the true
    /// science field, unweighted (the quantity the contrast follows; `actual_residual` is it
    /// weighted by `|A_R|^2`, for the SCC).
    pub field_residual: f64,
    /// `sum |A_R'|^2 / sum |A_R|^2` at the dark-hole pixels: how much the step changes the
    /// reference's power.
    pub reference_change: f64,
    /// `|dy - dy_lin| / |dy|`: the step's nonlinearity.
    pub nonlinearity: f64,
    /// `|dy_lin - R c| / |dy|`: the error of the interaction matrix's linearisation point.
    pub linearisation_point_error: f64,
    /// `|c|`, units of the reference amplitude.
    pub coefficient_norm: f64,
    /// Share of `|c|^2` on eigenvectors of `R^T R` with eigenvalue below `alpha lambda_max`.
    pub damped_share: f64,
    /// Share of `|c|^2` on eigenvectors with eigenvalue below `10 alpha lambda_max`.
    pub weak_share: f64,
    /// rms surface of the increment over the pupil, nm.
    pub increment_rms_nm: f64,
    /// rms surface of the whole DM command after the iteration, nm.
    pub dm_rms_nm: f64,
    /// Scored contrast after the iteration's command.
    pub contrast_after: f64,
    /// Contrast of the sub-Nyquist region after the iteration's command.
    pub sub_nyquist_after: f64,
}

/// The eigenvalues (ascending) and eigenvectors of `R^T R`.
fn gram_eigen(im: &InteractionMatrix) -> Result<(Vec<f64>, Mat<f64>)> {
    let (rows, cols) = (im.measurements(), im.modes());
    let r = MatRef::from_column_major_slice(im.data(), rows, cols);
    let mut g = Mat::<f64>::zeros(cols, cols);
    faer::linalg::matmul::matmul(&mut g, Accum::Replace, r.transpose(), r, 1.0, Par::rayon(0));
    let evd = g
        .self_adjoint_eigen(Side::Lower)
        .map_err(|e| scc::Error::Geometry {
            context: "iteration diagnosis",
            reason: format!("eigendecomposition of R^T R: {e:?}"),
        })?;
    let lambda = evd.S().column_vector().iter().copied().collect();
    Ok((lambda, evd.U().to_owned()))
}

/// Shares of `|c|^2` on the eigenvectors below `alpha lambda_max` and `10 alpha lambda_max`.
fn damped_shares(lambda: &[f64], u: &Mat<f64>, c: &[f64], alpha: f64) -> (f64, f64) {
    let lmax = lambda.iter().copied().fold(0.0, f64::max);
    let (mut below, mut weak, mut total) = (0.0, 0.0, 0.0);
    for (k, &l) in lambda.iter().enumerate() {
        let p: f64 = (0..c.len()).map(|i| u[(i, k)] * c[i]).sum();
        let p2 = p * p;
        total += p2;
        if l < alpha * lmax {
            below += p2;
        }
        if l < 10.0 * alpha * lmax {
            weak += p2;
        }
    }
    let t = total.max(f64::MIN_POSITIVE);
    (below / t, weak / t)
}

fn norm2(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum()
}

fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f64>()
        .sqrt()
}

/// `(y(E (1 + i d)) - y(E (1 - i d))) / 2`: the first-order change of the measurement `y` of
/// `E exp(i d)` in the DM phase `d`, exact for a sensor at most quadratic in the field (the
/// SCC's `I-`, the true field); `y(E exp(i d)) - y(E)` minus it is second order in `d`.
fn first_order_change(
    measure: &mut dyn FnMut(&Array2<Complex64>) -> Result<Vec<f64>>,
    e: &Array2<Complex64>,
    delta: &Array2<f64>,
) -> Result<Vec<f64>> {
    let first_order = |sign: f64| {
        ndarray::Zip::from(e)
            .and(delta)
            .map_collect(|e, d| e * Complex64::new(1.0, sign * d))
    };
    let plus = measure(&first_order(1.0))?;
    let minus = measure(&first_order(-1.0))?;
    Ok(plus
        .iter()
        .zip(&minus)
        .map(|(p, m)| 0.5 * (p - m))
        .collect())
}

/// Runs `c`'s loop (`control.iterations`, `control.recalibrate`, `control.gain`,
/// `field_estimator`, `control.reference_response`) noise-free and returns each iteration's
/// terms (module docs).
pub fn diagnose(c: &SccConfig, progress: &dyn Progress) -> Result<Vec<IterationDiagnosis>> {
    if c.field_estimator == FieldEstimator::Pwp {
        return Err(crate::error::config_error(
            "field_estimator",
            "pwp",
            "\"scc\" or \"perfect\" (the diagnosis splits the SCC's least-squares step)",
        ));
    }
    let s = setup(c)?;
    let ex = s.model.extractor(&s.control)?;
    let plate = c.phase_plate.enabled;
    let est = c.estimator();
    let truth = TrueField::new(&s.model, ex.pixels())?;
    let mut truth_scratch = truth.make_scratch(&s.model);
    let mut estimate_scratch = truth.make_scratch(&s.model);
    let mut measure_scratch = ex.make_measure_scratch();
    let mut images = s.model.make_image_scratch();
    let n = s.model.image_size();
    let mut frame = Array2::zeros((n, n));
    let npix = ex.pixels().len();
    let mut measure = |e: &Array2<Complex64>| -> Result<Vec<f64>> {
        let mut y = vec![0.0; 2 * npix];
        match c.field_estimator {
            // Pair-wise probing is refused above.
            FieldEstimator::Scc | FieldEstimator::Pwp => {
                s.model
                    .image_with_scratch(e, true, &mut images, &mut frame)?;
                ex.measure(&frame, &mut measure_scratch, &mut y)?;
            }
            FieldEstimator::Perfect => truth.measure(&s.model, e, &mut truth_scratch, &mut y)?,
        }
        Ok(y)
    };
    let mut science_images = s.model.make_image_scratch();
    let mut contrasts = |e: &Array2<Complex64>| -> Result<(f64, f64)> {
        let image = science_image_with(&s, e, &mut science_images)?;
        Ok((
            contrast(&image, &s.score, 1.0, est),
            contrast(&image, &s.sub_nyquist, 1.0, est),
        ))
    };
    let settings = c.calibration_settings();
    let amplitude_rad = settings.amplitude_rad;
    let synthesis = command_synthesis(settings.dm, amplitude_rad, &s)?;
    let mut synthesis_scratch = synthesis.make_scratch();
    let mut delta = Array2::zeros(s.pupil.dim());
    let mut dm = Array2::<f64>::zeros(s.pupil.dim());
    let mut calibrated = None;
    let mut out = Vec::with_capacity(c.control.iterations);
    for it in 1..=c.control.iterations {
        if it == 1 || c.control.recalibrate {
            let e0 = s.optics.entrance(Aberrated::Known, plate, &dm)?;
            let (im, _) = interaction_matrix(&settings, &s, &ex, &e0, progress)?;
            let solution = solve(&settings, &s, &ex, &e0, &im)?;
            let eigen = gram_eigen(&im)?;
            let ctrl = Calibration {
                modes: s.modes.clone(),
                amplitude_rad,
                solution,
            };
            calibrated = Some((im, ctrl, eigen));
        }
        let Some((im, ctrl, (lambda, u))) = &calibrated else {
            unreachable!("calibrated at the first iteration");
        };
        let e = s.optics.entrance(Aberrated::Truth, plate, &dm)?;
        let (contrast_before, _) = contrasts(&e)?;
        let y = measure(&e)?;
        let mut a_s = vec![0.0; 2 * npix];
        truth.measure(&s.model, &e, &mut estimate_scratch, &mut a_s)?;
        let a_r = s.model.reference_field(&e, ex.pixels())?;
        let estimate_error = match c.field_estimator {
            FieldEstimator::Perfect => 0.0,
            FieldEstimator::Scc | FieldEstimator::Pwp => {
                let (mut signal, mut error) = (0.0, 0.0);
                for (i, r) in a_r.iter().enumerate() {
                    let cross = Complex64::new(a_s[i], a_s[npix + i]) * r.conj();
                    signal += cross.norm_sqr();
                    error += (Complex64::new(y[i], y[npix + i]) - cross).norm_sqr();
                }
                error / signal.max(f64::MIN_POSITIVE)
            }
        };
        let coefficients = ctrl.coefficients(&y, c.control.gain)?;
        synthesis.phase_into(&coefficients, &mut synthesis_scratch, &mut delta)?;
        let predicted_change = im.apply(&coefficients).map_err(scc::Error::from)?;
        let dy_lin = first_order_change(&mut measure, &e, &delta)?;
        dm += &delta;
        let e_next = s.optics.entrance(Aberrated::Truth, plate, &dm)?;
        let y_next = measure(&e_next)?;
        let mut a_s_next = vec![0.0; 2 * npix];
        truth.measure(&s.model, &e_next, &mut estimate_scratch, &mut a_s_next)?;
        let a_r_next = s.model.reference_field(&e_next, ex.pixels())?;
        let power = |a: &[Complex64]| a.iter().map(|z| z.norm_sqr()).sum::<f64>();
        let dy: Vec<f64> = y_next.iter().zip(&y).map(|(a, b)| a - b).collect();
        let dy_norm = norm2(&dy).sqrt().max(f64::MIN_POSITIVE);
        let predicted: Vec<f64> = y
            .iter()
            .zip(&predicted_change)
            .map(|(a, b)| a + b)
            .collect();
        let (damped_share, weak_share) =
            damped_shares(lambda, u, &coefficients, c.control.regularisation_parameter);
        let (contrast_after, sub_nyquist_after) = contrasts(&e_next)?;
        out.push(IterationDiagnosis {
            iteration: it,
            contrast_before,
            estimate_error,
            predicted_residual: norm2(&predicted) / norm2(&y),
            actual_residual: norm2(&y_next) / norm2(&y),
            field_residual: norm2(&a_s_next) / norm2(&a_s),
            reference_change: power(&a_r_next) / power(&a_r),
            nonlinearity: distance(&dy, &dy_lin) / dy_norm,
            linearisation_point_error: distance(&dy_lin, &predicted_change) / dy_norm,
            coefficient_norm: norm2(&coefficients).sqrt(),
            damped_share,
            weak_share,
            increment_rms_nm: dm_stroke_nm_surface(&s, &delta).0,
            dm_rms_nm: dm_stroke_nm_surface(&s, &dm).0,
            contrast_after,
            sub_nyquist_after,
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Physics check: the step's nonlinearity `y(E exp(i d)) - y(E) - dy_lin` of the SCC's
    /// `I-` is second order in the DM phase `d` (`exp(i d) - 1 - i d = -d^2/2 + O(d^3)`, and
    /// `I-`'s own quadratic term), so halving the step quarters it, while `dy_lin` halves.
    #[test]
    fn the_nonlinearity_of_a_step_is_second_order() {
        let mut c = SccConfig::small();
        c.cache.enabled = false;
        let s = setup(&c).unwrap();
        let ex = s.model.extractor(&s.control).unwrap();
        let zero = Array2::zeros(s.pupil.dim());
        let e = s
            .optics
            .entrance(Aberrated::Truth, c.phase_plate.enabled, &zero)
            .unwrap();
        let mut images = s.model.make_image_scratch();
        let n = s.model.image_size();
        let mut frame = Array2::zeros((n, n));
        let mut scratch = ex.make_measure_scratch();
        let mut measure = |e: &Array2<Complex64>| -> Result<Vec<f64>> {
            let mut y = vec![0.0; 2 * ex.pixels().len()];
            s.model
                .image_with_scratch(e, true, &mut images, &mut frame)?;
            ex.measure(&frame, &mut scratch, &mut y)?;
            Ok(y)
        };
        let y = measure(&e).unwrap();
        // A DM phase of a few modes, 0.2 rad peak at the larger step.
        let grid = *s.model.grid();
        let mut phi = Array2::<f64>::zeros(s.pupil.dim());
        for (k, m) in s.modes.modes().iter().step_by(7).take(5).enumerate() {
            phi.scaled_add(if k % 2 == 0 { 1.0 } else { -1.0 }, &m.phase_map(&grid));
        }
        let peak = phi.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let remainder =
            |h: f64, measure: &mut dyn FnMut(&Array2<Complex64>) -> Result<Vec<f64>>| {
                let d = phi.mapv(|v| v * h / peak);
                let lin = first_order_change(measure, &e, &d).unwrap();
                let stepped = ndarray::Zip::from(&e)
                    .and(&d)
                    .map_collect(|e, d| e * Complex64::from_polar(1.0, *d));
                let dy: Vec<f64> = measure(&stepped)
                    .unwrap()
                    .iter()
                    .zip(&y)
                    .map(|(a, b)| a - b)
                    .collect();
                (distance(&dy, &lin), norm2(&lin).sqrt())
            };
        let (r1, l1) = remainder(0.2, &mut measure);
        let (r2, l2) = remainder(0.1, &mut measure);
        let (r4, _) = remainder(0.05, &mut measure);
        assert!(
            (l1 / l2 - 2.0).abs() < 1e-9,
            "first-order part: {l1} / {l2}"
        );
        // Third-order terms shift the ratio by O(h): within 10% at these steps.
        for (a, b) in [(r1, r2), (r2, r4)] {
            assert!((a / b - 4.0).abs() < 0.4, "{a} / {b} = {}", a / b);
        }
        assert!(
            r2 < 0.2 * l2,
            "the remainder is small at 0.1 rad: {r2} vs {l2}"
        );
    }
}
