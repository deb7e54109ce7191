//! Nulling in broadband (paper section 2.1-2.2 and its conclusion): the point-of-interest
//! contrasts of [`super::NullEngine`] summed over a [`Bandpass`].
//!
//! The sine waves are radians at the band's centre `lambda_ref`, so at `lambda` every amplitude
//! is scaled by `s = lambda_ref / lambda` (the anti-speckle's phase, a shift of its pattern, is
//! not); the evaluation points are fixed in angle (`lambda_ref/D`), i.e. at `u s` in
//! `lambda/D`: the spot's and the anti-speckle's copies move radially as `lambda / lambda_ref`
//! while the point of interest stays, which is what limits a monochromatic null in a band. The
//! intensity per fixed solid angle at `lambda` is `s^2 |F(u s)|^2` ([`optics_core::FocalPoints`]'
//! field is the Fraunhofer integral in `lambda/D`), so each point's broadband intensity is
//! `sum_k w_k s_k^2 |F_k|^2`, and the contrast is over the broadband on-axis intensity.

use super::physics::{Contrasts, NullEngine, NullSetup};
use crate::error::Result;
use dm::SineWave;
use optics_core::{Bandpass, Operator, Wavefront};

/// One [`NullEngine`] per wavelength of a band (module docs).
pub struct BroadbandEngine {
    bandpass: Bandpass,
    engines: Vec<NullEngine>,
    /// `lambda_ref / lambda_k`.
    scales: Vec<f64>,
}

impl BroadbandEngine {
    /// The engines of `setup`'s experiment at every wavelength of `bandpass` (centred on
    /// `setup`'s wavelength), for anti-speckle amplitudes up to `a_max` radians at the centre.
    pub fn new(setup: &NullSetup, bandpass: Bandpass, a_max: f64) -> Result<Self> {
        let origin = setup.config.origin.origin();
        let mut engines = Vec::with_capacity(bandpass.len());
        let mut scales = Vec::with_capacity(bandpass.len());
        let centre = bandpass.centre();
        for &lambda in bandpass.wavelengths() {
            let s = optics_core::units::phase_scale(centre, lambda);
            let scaled = |w: &SineWave| w.with_amplitude(w.amplitude() * s);
            let waves = vec![scaled(&setup.spot)?, scaled(&setup.speckle)?];
            let base = super::physics::pupil_optics(&setup.grid, &setup.amplitude, waves, origin)?
                .forward(&Wavefront::flat(setup.grid, lambda)?)?
                .into_field();
            let points = setup
                .engine
                .points()
                .iter()
                .map(|&(u, v)| (u * s, v * s))
                .collect();
            let n_max = super::physics::jacobi_anger_order(a_max * s);
            engines.push(NullEngine::new(
                &setup.grid,
                &base,
                &setup.anti,
                origin,
                points,
                n_max + 2,
            )?);
            scales.push(s);
        }
        Ok(Self {
            bandpass,
            engines,
            scales,
        })
    }

    /// The band.
    pub fn bandpass(&self) -> &Bandpass {
        &self.bandpass
    }

    /// The broadband intensity at every evaluation point (module docs) for the anti-speckle
    /// amplitude `a` (radians at the centre) and phase `phi`.
    pub fn intensities(&self, a: f64, phi: f64) -> Vec<f64> {
        let mut sum = vec![0.0; self.engines[0].points().len()];
        for ((engine, &s), &w) in self
            .engines
            .iter()
            .zip(&self.scales)
            .zip(self.bandpass.weights())
        {
            for (acc, f) in sum.iter_mut().zip(engine.fields(a * s, phi)) {
                *acc += w * s * s * f.norm_sqr();
            }
        }
        sum
    }

    /// The three contrasts in broadband, over the broadband on-axis intensity.
    pub fn contrasts(&self, a: f64, phi: f64) -> Contrasts {
        Contrasts::of_intensities(&self.intensities(a, phi))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::null::NullConfig;
    use optics_core::{FftPropagator, Polychromatic};

    /// The Airy-ring case at 512^2 (pupil 128 px), fast enough for a debug build.
    fn small() -> NullSetup {
        let mut c = NullConfig::airy_ring();
        c.image_size = 512;
        NullSetup::new(&c).unwrap()
    }

    #[test]
    fn a_one_sample_band_is_the_monochromatic_engine_bit_for_bit() {
        let setup = small();
        let band = Bandpass::monochromatic(setup.config.wavelength_m.get()).unwrap();
        let a_max = setup.a0 * setup.config.scan.fudge_max;
        let b = BroadbandEngine::new(&setup, band, a_max).unwrap();
        for (a, phi) in [(0.0, 0.0), (1.1, 0.8), (1.6, -2.0)] {
            assert_eq!(
                b.contrasts(a, phi).pixel,
                setup.engine.contrasts(a, phi).pixel
            );
            assert_eq!(
                b.contrasts(a, phi).disc,
                setup.engine.contrasts(a, phi).disc
            );
        }
    }

    #[test]
    fn physics_broadband_engine_equals_the_broadband_image_at_the_pixel() {
        // Independent computations of the same broadband contrast: Jacobi-Anger with a direct
        // DFT at a few points per wavelength (the engine) against whole images by FFT onto the
        // fixed-angle grid (the instrument's band path), at the point of interest's nearest
        // pixel.
        let setup = small();
        let band = Bandpass::uniform(setup.config.wavelength_m.get(), 0.2, 3).unwrap();
        let (a, phi) = (1.2, 0.7);
        let fft = FftPropagator::new(&setup.grid, setup.config.image_size).unwrap();
        let poly = Polychromatic::new(&setup.grid, fft.output_grid_ref(), band).unwrap();
        // The engine at the wavelengths the images propagate (each moved to its FFT's integer
        // padding by at most 1/(2 M) = 1e-3 relative here, which alone moves the contrast by
        // more than the 1e-8 asked).
        let engine =
            BroadbandEngine::new(&setup, poly.propagated_bandpass().unwrap(), 2.0).unwrap();
        let img = setup
            .band_image(poly.focal_grid(), poly.bandpass(), Some((a, phi)))
            .unwrap();
        let (u, v) = setup.engine.points()[2];
        let q = setup.config.beam_ratio;
        let o = poly.focal_grid().origin();
        let (r, c) = ((o + v * q).round() as usize, (o + u * q).round() as usize);
        let ours = engine.contrasts(a, phi).pixel;
        let rel = (img[[r, c]] - ours).abs() / ours;
        // Both are exact to rounding (the Jacobi-Anger truncation is below 1e-17).
        assert!(
            rel < 1e-8,
            "engine {ours:e}, image {:e} ({rel:e})",
            img[[r, c]]
        );
        // And the band changes it: the monochromatic value differs.
        let mono = setup.engine.contrasts(a, phi).pixel;
        assert!((mono - ours).abs() > 1e-3 * mono);
    }
}
