//! The Fraunhofer propagator of a broadband run: a pupil
//! grid to a focal grid fixed in angle ([`Grid::with_reference_wavelength`]), planned for one
//! wavelength.
//!
//! At wavelength `lambda` a focal pixel of `du_ref` `lambda_ref/D` is `du = du_ref lambda_ref /
//! lambda` `lambda/D` ([`Grid::at_wavelength`]); the field is [`crate::propagator`]'s
//! convention on that sampling, `F = dx du sum E exp(-2 pi i (u x + v y))`. The plan is chosen
//! once, when the propagator is built:
//! - the zero-padded [`FftPropagator`] where the sampling is an integer padding of the pupil,
//!   `N = 1 / (du dx)` an integer (within 1e-9) equal to the focal side with the optical axis at
//!   index `N / 2` (the FFT's own output grid): at `lambda = lambda_ref` this is exactly the
//!   `FftPropagator` of a monochromatic run, bit for bit;
//! - the [`MftPropagator`] (Soummer et al. 2007) on the rescaled sampling otherwise.
//!
//! Plans are built once per (grid, wavelength) and held explicitly, no hidden cache: a
//! polychromatic run makes one propagator per wavelength ([`FraunhoferPropagator::for_band`])
//! and a wavefront at another wavelength is an error, not a silent re-plan.

use crate::error::{check_positive, Error, Result};
use crate::fft::FftPropagator;
use crate::grid::{Grid, Plane};
use crate::mft::MftPropagator;
use crate::operator::{Operator, Scratch};
use crate::wavefront::Wavefront;

/// The transform a [`FraunhoferPropagator`] chose for its wavelength.
enum Plan {
    /// Integer padding: the zero-padded FFT.
    Fft(FftPropagator),
    /// Any other sampling: the matrix Fourier transform.
    Mft(MftPropagator),
}

impl Plan {
    fn operator(&self) -> &dyn Operator {
        match self {
            Plan::Fft(p) => p,
            Plan::Mft(p) => p,
        }
    }
}

/// A pupil-to-focal propagator for one wavelength onto a focal grid fixed in angle (module
/// docs). Its output grid is the fixed-angle grid; its scratch is that of the chosen plan.
pub struct FraunhoferPropagator {
    pupil: Grid,
    focal: Grid,
    wavelength: f64,
    plan: Plan,
}

impl FraunhoferPropagator {
    /// Plans the propagation from `pupil` to `focal` at `wavelength` (metres). A `focal` grid
    /// without a reference wavelength is taken in `lambda/D` of `wavelength` itself.
    pub fn new(pupil: &Grid, focal: &Grid, wavelength: f64) -> Result<Self> {
        check_positive("wavelength", wavelength)?;
        if pupil.plane() != Plane::Pupil || focal.plane() != Plane::Focal {
            return Err(Error::GridMismatch {
                context: "FraunhoferPropagator::new",
                expected: "a pupil grid then a focal grid".into(),
                found: format!("{pupil:?} then {focal:?}"),
            });
        }
        let sampled = focal.at_wavelength(wavelength)?;
        let padding = 1.0 / (sampled.pixel_scale() * pupil.pixel_scale());
        let n = focal.n();
        let integer_padding = (padding - padding.round()).abs() <= 1e-9 * padding
            && padding.round() as usize == n
            && n >= pupil.n().max(2)
            && sampled.origin() == (n / 2) as f64;
        let plan = if integer_padding {
            let fft = FftPropagator::new(pupil, n)?;
            fft.output_grid_ref()
                .check_same(&sampled, "FraunhoferPropagator FFT plan")?;
            Plan::Fft(fft)
        } else {
            Plan::Mft(MftPropagator::new(pupil, &sampled)?)
        };
        Ok(Self {
            pupil: *pupil,
            focal: *focal,
            wavelength,
            plan,
        })
    }

    /// One propagator per wavelength of a band (the explicit per-wavelength plans of a
    /// polychromatic run).
    pub fn for_band(pupil: &Grid, focal: &Grid, wavelengths: &[f64]) -> Result<Vec<Self>> {
        wavelengths
            .iter()
            .map(|&l| Self::new(pupil, focal, l))
            .collect()
    }

    /// The wavelength (metres) this propagator was planned for.
    pub fn wavelength(&self) -> f64 {
        self.wavelength
    }

    /// True when the plan is the zero-padded FFT, false for the MFT.
    pub fn uses_fft(&self) -> bool {
        matches!(self.plan, Plan::Fft(_))
    }

    /// The focal sampling in `lambda/D` of this wavelength that the plan computes.
    pub fn sampled_grid(&self) -> &Grid {
        self.plan.operator().output_grid()
    }

    /// The intensity `|F|^2` on the fixed-angle focal grid (the FFT plan fuses it into its
    /// last pass: the monochromatic [`FftPropagator::intensity`]'s bytes at the centre).
    pub fn intensity(&self, wf: &Wavefront) -> Result<ndarray::Array2<f64>> {
        self.check_wavelength(wf)?;
        match &self.plan {
            Plan::Fft(fft) => fft.intensity(wf),
            Plan::Mft(mft) => Ok(mft.forward(wf)?.intensity()),
        }
    }

    fn check_wavelength(&self, wf: &Wavefront) -> Result<()> {
        let l = wf.wavelength();
        if (l - self.wavelength).abs() <= 1e-12 * self.wavelength {
            Ok(())
        } else {
            Err(crate::ParamError::new(
                "wavefront wavelength (m)",
                l,
                format!(
                    "{} m, the wavelength this propagator was planned for (make one per \
                     wavelength)",
                    self.wavelength
                ),
            )
            .into())
        }
    }
}

impl std::fmt::Debug for FraunhoferPropagator {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FraunhoferPropagator")
            .field("pupil", &self.pupil)
            .field("focal", &self.focal)
            .field("wavelength", &self.wavelength)
            .field("plan", &if self.uses_fft() { "fft" } else { "mft" })
            .finish()
    }
}

/// A [`FraunhoferPropagator`]'s scratch: the plan's own, and the adjoint's input on the
/// plan's sampling (a copy, so the caller's focal wavefront keeps its fixed-angle grid).
struct FraunhoferScratch {
    plan: Scratch,
    sampled: Wavefront,
}

impl Operator for FraunhoferPropagator {
    fn grids(&self) -> (&Grid, &Grid) {
        (&self.pupil, &self.focal)
    }
    fn scratch_bytes(&self) -> usize {
        let n = self.focal.n();
        self.plan.operator().scratch_bytes() + n * n * std::mem::size_of::<crate::Complex64>()
    }
    fn make_scratch(&self) -> Scratch {
        Scratch::new(FraunhoferScratch {
            plan: self.plan.operator().make_scratch(),
            sampled: Wavefront::zeros(*self.sampled_grid(), self.wavelength)
                .expect("the wavelength was checked when planning"),
        })
    }
    fn forward_into(&self, from: &Wavefront, to: &mut Wavefront, s: &mut Scratch) -> Result<()> {
        self.check_wavelength(from)?;
        let s = s.get_mut::<FraunhoferScratch>("FraunhoferPropagator")?;
        self.plan.operator().forward_into(from, to, &mut s.plan)?;
        // Same side: re-labelling the samples with the fixed-angle grid moves nothing.
        to.retarget(self.focal, self.wavelength);
        Ok(())
    }
    fn backward_into(&self, from: &Wavefront, to: &mut Wavefront, s: &mut Scratch) -> Result<()> {
        self.check_wavelength(from)?;
        self.focal
            .check_same(from.grid(), "FraunhoferPropagator::backward input")?;
        let s = s.get_mut::<FraunhoferScratch>("FraunhoferPropagator")?;
        s.sampled.retarget(*self.sampled_grid(), self.wavelength);
        s.sampled.as_mut_slice().copy_from_slice(from.as_slice());
        self.plan
            .operator()
            .backward_into(&s.sampled, to, &mut s.plan)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testkit::{assert_adjoint, assert_field_close, naive_dft, random_wavefront};
    use ndarray::Array2;
    use num_complex::Complex64;

    const LAMBDA_REF: f64 = 1.6e-6;

    /// A focal grid of `n` pixels of `pixel_scale` lambda_ref/D, planned at [`LAMBDA_REF`].
    fn focal_at_ref(n: usize, pixel_scale: f64) -> Grid {
        Grid::focal(n, pixel_scale)
            .unwrap()
            .with_reference_wavelength(LAMBDA_REF)
            .unwrap()
    }

    /// A grey disc filling the pupil grid (8 x 8 sub-pixels per pixel).
    fn disc(g: &Grid) -> Array2<f64> {
        let s = 8;
        Array2::from_shape_fn((g.n(), g.n()), |(r, c)| {
            let mut inside = 0;
            for i in 0..s {
                for j in 0..s {
                    let sub = |k: usize| (k as f64 + 0.5) / s as f64 - 0.5;
                    let x = g.coord(c) + sub(j) * g.pixel_scale();
                    let y = g.coord(r) + sub(i) * g.pixel_scale();
                    inside += usize::from(x * x + y * y < 0.25);
                }
            }
            inside as f64 / (s * s) as f64
        })
    }

    #[test]
    fn at_the_reference_wavelength_it_is_the_fft_propagator_bit_for_bit() {
        let pupil = Grid::pupil_across(24).unwrap();
        let fft = FftPropagator::new(&pupil, 96).unwrap();
        let focal = fft
            .output_grid_ref()
            .with_reference_wavelength(LAMBDA_REF)
            .unwrap();
        let prop = FraunhoferPropagator::new(&pupil, &focal, LAMBDA_REF).unwrap();
        assert!(prop.uses_fft());
        let x = random_wavefront(pupil, LAMBDA_REF, 21);
        let (a, b) = (prop.forward(&x).unwrap(), fft.forward(&x).unwrap());
        assert_eq!(a.field(), b.field());
        assert_eq!(a.grid(), &focal);
        let y = random_wavefront(focal, LAMBDA_REF, 22);
        let y_plain = Wavefront::from_field(y.field().clone(), *fft.output_grid_ref(), LAMBDA_REF);
        assert_eq!(
            prop.backward(&y).unwrap().field(),
            fft.backward(&y_plain.unwrap()).unwrap().field()
        );
        assert_adjoint(&prop, LAMBDA_REF, 23, 1e-12);
    }

    #[test]
    fn at_another_wavelength_it_is_the_naive_dft_on_the_rescaled_sampling() {
        let pupil = Grid::pupil_across(20).unwrap();
        let focal = focal_at_ref(40, 0.3);
        for lambda in [1.37e-6, 2.0 * LAMBDA_REF] {
            let prop = FraunhoferPropagator::new(&pupil, &focal, lambda).unwrap();
            assert!(!prop.uses_fft());
            let sampled = focal.at_wavelength(lambda).unwrap();
            assert!((sampled.pixel_scale() - 0.3 * LAMBDA_REF / lambda).abs() < 1e-15);
            let x = random_wavefront(pupil, lambda, 5);
            let out = prop.forward(&x).unwrap();
            assert_field_close(out.field(), &naive_dft(&x, &sampled), 1e-11);
            assert_adjoint(&prop, lambda, 6, 1e-12);
        }
        // A wavefront at a wavelength it was not planned for is refused.
        let prop = FraunhoferPropagator::new(&pupil, &focal, 1.37e-6).unwrap();
        assert!(prop.forward(&random_wavefront(pupil, 1.5e-6, 1)).is_err());
    }

    #[test]
    fn integer_padding_at_another_wavelength_takes_the_fft() {
        // 16 px pupil, focal pixel 1/4 lambda_ref/D on 32 px: at lambda = lambda_ref / 2 a pixel
        // is half a lambda/D, a padding of exactly 32 = the focal side.
        let pupil = Grid::pupil_across(16).unwrap();
        let focal = focal_at_ref(32, 0.25);
        let prop = FraunhoferPropagator::new(&pupil, &focal, 0.5 * LAMBDA_REF).unwrap();
        assert!(prop.uses_fft());
        let x = random_wavefront(pupil, 0.5 * LAMBDA_REF, 8);
        let sampled = focal.at_wavelength(0.5 * LAMBDA_REF).unwrap();
        assert_field_close(
            prop.forward(&x).unwrap().field(),
            &naive_dft(&x, &sampled),
            1e-12,
        );
    }

    /// Radius (lambda_ref/D) of the first minimum of `intensity` along +x from the axis
    /// (row and column `origin`), refined by a parabola through the three samples around it.
    fn first_dark_ring(intensity: &Array2<f64>, grid: &Grid) -> f64 {
        let row = grid.origin() as usize;
        let profile: Vec<f64> = (row..grid.n()).map(|c| intensity[[row, c]]).collect();
        let k = (1..profile.len() - 1)
            .find(|&k| profile[k] < profile[k - 1] && profile[k] <= profile[k + 1])
            .expect("a minimum along the axis");
        let (a, b, c) = (profile[k - 1], profile[k], profile[k + 1]);
        let shift = 0.5 * (a - c) / (a - 2.0 * b + c);
        (k as f64 + shift) * grid.pixel_scale()
    }

    #[test]
    fn physics_polychromatic_airy_rings_scale_with_the_wavelength() {
        // A circular pupil seen at three wavelengths on one detector grid fixed in angle: the
        // first dark ring of each monochromatic PSF sits at 1.2197 lambda/D (the first zero of
        // J_1(pi r) / (pi r)), i.e. at 1.2197 lambda / lambda_ref in the detector's
        // lambda_ref/D pixels.
        let pupil = Grid::pupil_across(64).unwrap();
        let amplitude = disc(&pupil);
        let focal = focal_at_ref(96, 1.0 / 32.0);
        let band = [1.4e-6, LAMBDA_REF, 1.8e-6];
        let props = FraunhoferPropagator::for_band(&pupil, &focal, &band).unwrap();
        let mut broadband = Array2::<f64>::zeros((96, 96));
        for prop in &props {
            let lambda = prop.wavelength();
            let field = amplitude.mapv(|a| Complex64::new(a, 0.0));
            let wf = Wavefront::from_field(field, pupil, lambda).unwrap();
            let psf = prop.forward(&wf).unwrap().intensity();
            let ring = first_dark_ring(&psf, &focal);
            let expected = 1.2197 * lambda / LAMBDA_REF;
            assert!(
                (ring - expected).abs() < 2e-3 * expected,
                "lambda {lambda}: first dark ring at {ring} lambda_ref/D, expected {expected}"
            );
            broadband += &psf;
        }
        // A 96 px detector of 1/32 lambda_ref/D is no integer padding of the 64 px pupil at any
        // of the three (it would need 2048 px at lambda_ref): every plan is an MFT.
        assert!(props.iter().all(|p| !p.uses_fft()));
        // The sum blurs the rings: no zero left near the reference ring.
        let ring_ref = (1.2197_f64 * 32.0).round() as usize + 48;
        assert!(broadband[[48, ring_ref]] > 1e-3 * broadband[[48, 48]]);
    }
}
