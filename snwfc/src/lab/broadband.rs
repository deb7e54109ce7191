//! The bench's science camera in broadband light (the paper's conclusion: "performance in
//! polychromatic light"), with a `[bandpass]` table ([`crate::null::BandpassConfig`]).
//!
//! The DM is an optical path: the loop writes a surface, and its phase `phi` on the camera
//! grid is radians at the band's centre `lambda_ref` (`wavelength_m`), so at `lambda_k` the
//! pupil field is `A exp(i phi s_k)` with `s_k = lambda_ref / lambda_k` (the DM is an OPD
//! element of the camera's instrument, [`crate::instrument::Instrument`], and the images go
//! through its band path, [`crate::instrument::Band`]). Each wavelength is
//! imaged onto one focal grid fixed in angle (`1 / beam_ratio` `lambda_ref/D` per pixel,
//! [`optics_core::Polychromatic`], each wavelength moved to its FFT's integer padding by at most
//! `1 / (2 M_k)`), and the camera's image is `I = sum_k w_k I_k` with `I_k` the energy per fixed
//! detector pixel. The scan's points (the axis, the point of interest, its pixel and the disc)
//! are fixed in angle too: at `lambda_k` they sit at `u s_k` `lambda_k/D`, where the exact
//! focal field ([`optics_core::FocalPoints`]) times `s_k^2 (du/dx)^2` is the same per-pixel
//! energy, evaluated at the *propagated* wavelengths so the points and the images agree. The
//! detector then sees the broadband image (one exposure: photon, read, dark and background noise
//! of the summed electrons).
//!
//! **The Shack-Hartmann stays as it is.** The loop's slopes are the mean phase gradient over each
//! subaperture (eq. 4, exact from the samples): the centroid of an *unwindowed* lenslet spot, which
//! for a pure optical path is `lambda / (2 pi) <grad phi> = <grad OPD>` in angle at every
//! wavelength (the centroid theorem), so the broadband centroid (the flux-weighted mean of the
//! monochromatic ones) is the monochromatic one, and the slopes in rad/D at `lambda_ref` do not
//! change. What changes with `lambda` is the spot's size (`lambda/d`) and so the wings a finite
//! centroid window cuts; the lab's sensor has no window (eq. 4 is exact, monochromatic or not), so
//! that effect is not modelled. Measured once with `wfs::LensletImager` (MFT spots, 8 pupil
//! samples per subaperture, the lab's three waves, a window of 4 `lambda_ref/d` fixed in angle):
//! at 0.9, 1.0 and 1.1 `lambda_ref` the broadband centroids differ from the monochromatic ones by
//! 3.0% of the slopes' rms (0.169 of 5.67 rad/D), against 2.2% (0.123 rad/D) between the
//! monochromatic windowed centroids and eq. 4 itself: a windowed sensor's error, of one order in
//! and out of band, and larger than the loop's residual (0.018 rad/D, README section 2.3).

use super::physics::Camera;
use crate::error::Result;
use ndarray::Array2;
use optics_core::{Bandpass, FftPropagator, FocalPoints, Grid, Operator, Polychromatic};

/// The camera's band: its propagated wavelengths and its focal points at each (module docs).
/// The images go through the camera's instrument ([`Camera::band_image`]).
pub(crate) struct BroadbandCamera {
    /// The band as requested.
    bandpass: Bandpass,
    /// The band actually imaged: the propagated wavelengths with the band's weights.
    propagated: Bandpass,
    /// `lambda_ref / lambda_k` of each propagated wavelength (exactly 1 at the centre).
    scales: Vec<f64>,
    /// The camera's points at each wavelength, in `lambda_k/D`.
    points: Vec<FocalPoints>,
}

impl BroadbandCamera {
    /// The propagated wavelengths of `band` from the camera's pupil `grid` onto its `n_image`
    /// focal grid (fixed in angle: [`optics_core::Polychromatic`]'s snapped plans, the ones
    /// the instrument's band path makes), and its `points` (`lambda_ref/D`) at each.
    pub(crate) fn new(
        grid: &Grid,
        n_image: usize,
        points: &[(f64, f64)],
        band: Bandpass,
    ) -> Result<Self> {
        let focal = *FftPropagator::new(grid, n_image)?.output_grid_ref();
        let centre = band.centre();
        let poly = Polychromatic::new(grid, &focal, band)?;
        let scales: Vec<f64> = poly
            .wavelengths()
            .iter()
            .map(|&l| if l == centre { 1.0 } else { centre / l })
            .collect();
        let points = scales
            .iter()
            .map(|&s| {
                let moved: Vec<(f64, f64)> = points.iter().map(|&(u, v)| (u * s, v * s)).collect();
                FocalPoints::new(grid, &moved)
            })
            .collect::<optics_core::Result<Vec<_>>>()?;
        Ok(Self {
            bandpass: poly.bandpass().clone(),
            propagated: poly.propagated_bandpass()?,
            scales,
            points,
        })
    }

    /// The band actually imaged (the propagated wavelengths with the band's weights).
    pub(crate) fn propagated_bandpass(&self) -> Result<Bandpass> {
        Ok(self.propagated.clone())
    }

    /// The requested band.
    pub(crate) fn bandpass(&self) -> &Bandpass {
        &self.bandpass
    }

    /// The broadband per-pixel energy at the camera's points (the order of
    /// [`Camera::new`]'s points): `sum_k w_k s_k^2 (du/dx)^2 |F_k(u s_k)|^2`.
    pub(crate) fn point_intensities(
        &self,
        camera: &Camera,
        phase: &Array2<f64>,
    ) -> Result<Vec<f64>> {
        let optics = camera.with_dm(phase)?.pupil_optics()?;
        let mut sum = vec![0.0; self.points[0].points().len()];
        let wavelengths = self.propagated.wavelengths();
        for (k, w) in self.bandpass.weights().iter().enumerate() {
            let s = self.scales[k];
            let flat = optics_core::Wavefront::flat(camera.grid, wavelengths[k])?;
            let f = self.points[k].field_of(optics.forward(&flat)?.field());
            for (acc, z) in sum.iter_mut().zip(&f) {
                *acc += w * s * s * camera.scale * z.norm_sqr();
            }
        }
        Ok(sum)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lab::LabConfig;
    use crate::null::{
        anti_speckle_geometry, bessel_amplitude, point_of_interest, BandpassConfig,
        BroadbandEngine, NullConfig, NullSetup,
    };
    use dm::{SineWave, SineWaveSet};
    use num_complex::Complex64;
    use std::f64::consts::PI;

    /// The paper's lab on a 64 px pupil (256^2 camera) with `band` (None: monochromatic).
    fn small(band: Option<BandpassConfig>) -> LabConfig {
        let mut c = LabConfig::paper();
        c.camera.pupil_pixels = 64;
        c.bandpass = band;
        c
    }

    /// The three waves of the lab (anti-speckle at amplitude `a`, phase `phi`) as a phase map
    /// on the camera grid, radians at the centre wavelength.
    fn three_wave_phase(cfg: &LabConfig, camera: &Camera, a: f64, phi: f64) -> Array2<f64> {
        let spot = cfg.spot.wave("spot").unwrap();
        let speckle = cfg.speckle.wave("speckle").unwrap();
        let (cpa, angle) = anti_speckle_geometry(&spot, &speckle);
        let anti = SineWave::new(a, angle, cpa, phi).unwrap();
        SineWaveSet::new(vec![spot, speckle, anti], cfg.origin.origin())
            .phase_map(&camera.grid)
            .unwrap()
    }

    /// Brute-force Fraunhofer sum `dx^2 sum E exp(-2 pi i (u x + v y))` at `(u, v)` lambda/D.
    fn naive_dft(grid: &Grid, field: &Array2<Complex64>, u: f64, v: f64) -> Complex64 {
        let c = grid.coords();
        let dx = grid.pixel_scale();
        let mut sum = Complex64::new(0.0, 0.0);
        for ((i, j), e) in field.indexed_iter() {
            sum += e * Complex64::from_polar(dx * dx, -2.0 * PI * (u * c[j] + v * c[i]));
        }
        sum
    }

    /// Physics check (brute force): the lab camera's broadband image (FFT per wavelength onto
    /// the grid fixed in angle) equals the weighted sum of monochromatic images computed by a
    /// naive DFT at the *propagated* wavelengths (pupil phase `phi lambda_ref / lambda_k`, the
    /// pixel at `u lambda_ref / lambda_k` lambda_k/D, energy per fixed pixel `s_k^2 (du/dx)^2
    /// |F|^2`), at the axis, the point of interest's pixel and two halo pixels, to 1e-10 of the
    /// peak; the scan's points give the same numbers.
    #[test]
    fn physics_broadband_image_is_the_weighted_sum_of_monochromatic_dfts() {
        let cfg = small(Some(BandpassConfig::uniform(0.2, 5)));
        let spot = cfg.spot.wave("spot").unwrap();
        let speckle = cfg.speckle.wave("speckle").unwrap();
        let poi = point_of_interest(&spot, &speckle);
        let camera = Camera::new(&cfg, poi).unwrap();
        let b = camera.broadband.as_ref().unwrap();
        let phase = three_wave_phase(&cfg, &camera, 0.9, 0.7);
        let img = camera.band_image(&phase).unwrap().0;
        let band = b.propagated_bandpass().unwrap();
        let centre = band.centre();
        assert!(
            band.wavelengths() != b.bandpass().wavelengths(),
            "the band moved"
        );
        let q = cfg.camera.beam_ratio as f64;
        let h = (camera.n_image / 2) as f64;
        let (pr, pc) = camera.pixel_index;
        let pixels = [(h as usize, h as usize), (pr, pc), (140, 100), (90, 170)];
        let peak = img[[h as usize, h as usize]];
        for (r, c) in pixels {
            let (u, v) = ((c as f64 - h) / q, (r as f64 - h) / q);
            let mut want = 0.0;
            for (l, w) in band.samples() {
                let s = optics_core::units::phase_scale(centre, l);
                let field = phase.mapv(|p| p * s);
                let e = Array2::from_shape_fn(field.dim(), |ij| {
                    Complex64::from_polar(camera.amplitude[ij], field[ij])
                });
                want +=
                    w * s * s * camera.scale * naive_dft(&camera.grid, &e, u * s, v * s).norm_sqr();
            }
            let d = (img[[r, c]] - want).abs() / peak;
            assert!(
                d < 1e-10,
                "pixel ({r}, {c}): {:e} vs {want:e} ({d:e})",
                img[[r, c]]
            );
        }
        let at_points = b.point_intensities(&camera, &phase).unwrap();
        for (k, (r, c)) in [(0, (h as usize, h as usize)), (2, (pr, pc))] {
            let d = (at_points[k] - img[[r, c]]).abs() / peak;
            assert!(d < 1e-10, "point {k}: {d:e}");
        }
    }

    /// The lab's Table 1 set-up at the camera's sampling ([`crate::null::NullSetup`]).
    fn null_setup(cfg: &LabConfig) -> NullSetup {
        let nc = NullConfig {
            image_size: cfg.camera.pupil_pixels * cfg.camera.beam_ratio,
            beam_ratio: cfg.camera.beam_ratio as f64,
            supersampling: crate::bounded::Int::new(cfg.camera.supersampling.get()).unwrap(),
            origin: cfg.origin,
            wavelength_m: crate::bounded::Real::new(cfg.wavelength_m.get()).unwrap(),
            ..NullConfig::airy_ring()
        };
        NullSetup::new(&nc).unwrap()
    }

    /// Physics check (an independent model): the lab camera's broadband contrast at the exact
    /// point of interest equals the Jacobi-Anger nulling engine summed over the same propagated
    /// band ([`crate::null::BroadbandEngine`]) to 1e-8; and the monochromatic null (found on
    /// the engine) fills in by the band integral of a field linear in `lambda`,
    /// `sum_k w_k |E(lambda_ref) + E' (lambda_k - lambda_ref)|^2` with `E'` from a central
    /// difference, to 1e-2 (the quadratic term of `E(lambda)`, a relative `O(dlambda/lambda)`
    /// correction, is what is left; 2% band).
    #[test]
    fn physics_the_null_fills_in_by_the_band_integral() {
        let mono = small(None);
        let setup = null_setup(&mono);
        // The monochromatic exact-point null: coordinate descent on (phase, amplitude).
        let (mut a, mut phi) = (setup.a_bessel, 0.0);
        let f = |a: f64, phi: f64| setup.engine.contrasts(a, phi).point;
        for round in 0..6 {
            let span = PI / 3f64.powi(round);
            let (ph, _) = (0..=400)
                .map(|i| phi - span + 2.0 * span * i as f64 / 400.0)
                .map(|p| (p, f(a, p)))
                .fold((phi, f64::INFINITY), |b, x| if x.1 < b.1 { x } else { b });
            phi = ph;
            let da = 0.3 * a / 3f64.powi(round);
            let (aa, _) = (0..=400)
                .map(|i| a - da + 2.0 * da * i as f64 / 400.0)
                .map(|x| (x, f(x, phi)))
                .fold((a, f64::INFINITY), |b, x| if x.1 < b.1 { x } else { b });
            a = aa;
        }
        let null = f(a, phi);
        assert!(null < 1e-9, "monochromatic null {null:e}");
        let cfg = small(Some(BandpassConfig::uniform(0.02, 11)));
        let camera = Camera::new(&cfg, setup.poi).unwrap();
        let b = camera.broadband.as_ref().unwrap();
        let band = b.propagated_bandpass().unwrap();
        let phase = three_wave_phase(&cfg, &camera, a, phi);
        let i = b.point_intensities(&camera, &phase).unwrap();
        let ours = i[1] / i[0];
        let engine = BroadbandEngine::new(&setup, band.clone(), a).unwrap();
        let theirs = engine.contrasts(a, phi).point;
        assert!(
            (ours - theirs).abs() < 1e-8 * theirs,
            "{ours:e} vs {theirs:e}"
        );
        assert!(ours > 1e3 * null, "the null fills in: {ours:e} vs {null:e}");
        // The field per fixed pixel at the point of interest at `lambda` (s E(u s)).
        let centre = band.centre();
        let field_at = |l: f64| {
            let s = centre / l;
            let pts = FocalPoints::new(
                &camera.grid,
                &[(0.0, 0.0), (setup.poi.0 * s, setup.poi.1 * s)],
            )
            .unwrap();
            let e = Array2::from_shape_fn(phase.dim(), |ij| {
                Complex64::from_polar(camera.amplitude[ij], phase[ij] * s)
            });
            let f = pts.field_of(&e);
            (f[0] * s, f[1] * s)
        };
        let h = 1e-4 * centre;
        let (_, e0) = field_at(centre);
        let de = (field_at(centre + h).1 - field_at(centre - h).1) / (2.0 * h);
        let (mut num, mut den) = (0.0, 0.0);
        for (l, w) in band.samples() {
            num += w * (e0 + de * (l - centre)).norm_sqr();
            den += w * field_at(l).0.norm_sqr();
        }
        let linear = num / den;
        let rel = (ours - linear).abs() / ours;
        assert!(
            rel < 1e-2,
            "band integral {linear:e}, camera {ours:e} ({rel:e})"
        );
    }

    /// A one-sample band at the centre is the monochromatic camera bit for bit (the
    /// propagators differ: the FFT of the monochromatic path, Polychromatic's plan here).
    #[test]
    fn a_one_sample_band_matches_the_monochromatic_points() {
        let mono = small(None);
        let spot = mono.spot.wave("spot").unwrap();
        let speckle = mono.speckle.wave("speckle").unwrap();
        let poi = point_of_interest(&spot, &speckle);
        let a = bessel_amplitude(spot.amplitude(), speckle.amplitude()).unwrap();
        let m = Camera::new(&mono, poi).unwrap();
        let one = Camera::new(&small(Some(BandpassConfig::uniform(0.0, 1))), poi).unwrap();
        let phase = three_wave_phase(&mono, &m, a, 0.3);
        let want: Vec<f64> = m
            .points
            .field_of(&m.field(&phase).unwrap())
            .iter()
            .map(|z| z.norm_sqr() * m.scale)
            .collect();
        let got = one
            .broadband
            .as_ref()
            .unwrap()
            .point_intensities(&one, &phase)
            .unwrap();
        assert_eq!(got, want);
    }
}
