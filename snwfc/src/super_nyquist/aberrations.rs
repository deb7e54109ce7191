//! The seeded aberrations of the super-Nyquist SCC experiment (paper section 3): the phase
//! screen of the PSD power law with its first Zernikes removed, the amplitude screen, the
//! segment phasing errors on a segmented pupil, and the split of each screen into the static
//! part the calibration knows and the residual (`control.calibration`).

use super::config::{CalibrationModel, SccConfig};
use super::physics::Setup;
use crate::error::Result;
use ndarray::Array2;
use optics_core::screens::PowerLawScreen;
use optics_core::weighted_rms;
use optics_core::zernike::ZernikeBasis;

/// The aberrated entrance amplitude `(1 + a)` and phase `phi` (radians), seeded.
pub fn aberrations(c: &SccConfig, s: &Setup) -> Result<(Array2<f64>, Array2<f64>)> {
    let a = aberration_parts(c, s)?;
    Ok((a.amplitude, a.phase))
}

/// The seed offset of the independent screens that split the aberrations into a static and a
/// residual part (`control.static_fraction`).
const SPLIT_SEED_OFFSET: u64 = 1_000_000;

/// The aberrations of a run: the target's, the part the calibration knows
/// (`control.calibration`), and the rms the target leaves in the DM band.
#[derive(Debug, Clone)]
pub struct Aberrations {
    /// Target amplitude error `a` (the entrance has `1 + a`).
    pub amplitude: Array2<f64>,
    /// Target phase, radians.
    pub phase: Array2<f64>,
    /// The calibrated (static) amplitude error: zeros for `unaberrated`, the target's for
    /// `full`, `f a + sqrt(f (1 - f)) n_a` for `static`.
    pub static_amplitude: Array2<f64>,
    /// The calibrated (static) phase, radians, split like the amplitude.
    pub static_phase: Array2<f64>,
    /// rms over the pupil of the target phase's DM-band part (below `N_act / 2` cycles per D,
    /// the band of the `40 nm`) after the same Zernikes are removed from it, nm of wavefront.
    pub band_rms_after_zernikes_nm: f64,
}

/// One seeded screen of `rms` (0: zeros) in the config's band, and its band-limited part.
fn screen(c: &SccConfig, s: &Setup, rms: f64, seed: u64) -> Result<(Array2<f64>, Array2<f64>)> {
    let a = &c.aberrations;
    if rms <= 0.0 {
        let z = Array2::zeros(s.pupil.dim());
        return Ok((z.clone(), z));
    }
    let parts = PowerLawScreen::new(a.exponent, rms)?
        .with_band(a.rms_band.band(c.n_actuators))?
        .generate_parts(s.model.grid(), &s.pupil, seed)?;
    Ok((parts.map, parts.band_limited))
}

/// The aberrations ([`Aberrations`]): the phase screen (seed `seed`, the first Zernikes
/// removed) and the amplitude screen (seed `seed + 1`), and their static parts.
pub fn aberration_parts(c: &SccConfig, s: &Setup) -> Result<Aberrations> {
    let grid = *s.model.grid();
    let a = &c.aberrations;
    let phase_rms = c.phase_rad(a.phase_rms_nm);
    // The Zernike basis and the screens (each with its own seed) are independent: made in
    // parallel, the same bytes.
    let amp_seed = a.seed.wrapping_add(1);
    let split_seed = a.seed.wrapping_add(SPLIT_SEED_OFFSET);
    let split = c.control.calibration == CalibrationModel::Static;
    let (basis, ((target_phase, target_amplitude), split_noise)) = rayon::join(
        || {
            (a.zernikes_removed > 0 && phase_rms > 0.0)
                .then(|| ZernikeBasis::new(&grid, a.zernikes_removed, 0.5))
                .transpose()
        },
        || {
            rayon::join(
                || {
                    rayon::join(
                        || screen(c, s, phase_rms, a.seed),
                        || screen(c, s, a.amplitude_rms, amp_seed),
                    )
                },
                || {
                    split.then(|| {
                        rayon::join(
                            || screen(c, s, phase_rms, split_seed),
                            || screen(c, s, a.amplitude_rms, split_seed.wrapping_add(1)),
                        )
                    })
                },
            )
        },
    );
    let basis = basis?;
    let unzern = |m: Array2<f64>| -> Result<Array2<f64>> {
        match &basis {
            Some(b) => Ok(b.remove(&m, &s.pupil, a.zernikes_removed)?.0),
            None => Ok(m),
        }
    };
    let (phase, band) = target_phase?;
    let phase = unzern(phase)?;
    // Segment phasing errors (segmented pupils only; none when the rms is 0): part of the
    // target phase, so the calibration model treats them as it treats the screen.
    let phase = match super::segment_phasing::segment_piston_phase(c, &grid)? {
        Some(p) => phase + p,
        None => phase,
    };
    let band = unzern(band)?;
    let nm = optics_core::units::nm_opd_per_radian(c.wavelength_m.get());
    let band_rms_after_zernikes_nm = weighted_rms(&band, &s.pupil) * nm;
    let amplitude = target_amplitude?.0;
    let (static_amplitude, static_phase) = match c.control.calibration {
        CalibrationModel::Unaberrated => {
            let z = Array2::zeros(s.pupil.dim());
            (z.clone(), z)
        }
        CalibrationModel::Full => (amplitude.clone(), phase.clone()),
        CalibrationModel::Static => {
            let f = c.control.static_fraction;
            let g = (f * (1.0 - f)).sqrt();
            let split = |target: &Array2<f64>, n: Array2<f64>| {
                ndarray::Zip::from(target)
                    .and(&n)
                    .map_collect(|t, n| f * t + g * n)
            };
            let (n_phase, n_amp) = split_noise.expect("drawn for the static model");
            let n_phase = unzern(n_phase?.0)?;
            let n_amp = n_amp?.0;
            (split(&amplitude, n_amp), split(&phase, n_phase))
        }
    };
    Ok(Aberrations {
        amplitude,
        phase,
        static_amplitude,
        static_phase,
        band_rms_after_zernikes_nm,
    })
}
