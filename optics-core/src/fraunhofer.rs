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
//! [`FraunhoferPropagator::snapped`] (what [`crate::Polychromatic`] plans) first moves the
//! wavelength to the nearest one whose sampling is an integer padding `M = 1 / (du dx)` of the
//! pupil (`M = round(N_ref lambda / lambda_ref)`, `N_ref = 1 / (du_ref dx)`; the wavelength
//! moves by at most `1 / (2 M)` relative, and not at all where `M` is already an integer) and
//! plans the `M`-point FFT kept on the focal grid ([`WindowedFft`]: a crop, or the periodic
//! continuation where the grid is wider than `M`), exact at the moved wavelength; the MFT at
//! the requested wavelength where it costs less (a focal grid much smaller than `M`), by the
//! operation counts of `plan_cost` and `mft_cost`.
//!
//! [`FraunhoferPropagator::snapped`] (what [`crate::Polychromatic`] plans) first moves the
//! wavelength to the nearest one whose sampling is an integer padding `M = 1 / (du dx)` of the
//! pupil (`M = round(N_ref lambda / lambda_ref)`, `N_ref = 1 / (du_ref dx)`; the wavelength
//! moves by at most `1 / (2 M)` relative, and not at all where `M` is already an integer) and
//! plans the `M`-point FFT kept on the focal grid ([`WindowedFft`]: a crop, or the periodic
//! continuation where the grid is wider than `M`), exact at the moved wavelength; the MFT at
//! the requested wavelength where it costs less (a focal grid much smaller than `M`), by the
//! operation counts of `plan_cost`.
//!
//! Plans are built once per (grid, wavelength) and held explicitly, no hidden cache: a
//! polychromatic run makes one propagator per wavelength ([`FraunhoferPropagator::for_band`])
//! and a wavefront at another wavelength is an error, not a silent re-plan.

use crate::error::{check_positive, Error, Result};
use crate::fft::{FftPropagator, FftScratch, WindowedFft};
use crate::grid::{Grid, Plane};
use crate::mft::MftPropagator;
use crate::operator::{Operator, Scratch};
use crate::wavefront::Wavefront;

/// The transform a [`FraunhoferPropagator`] chose for its wavelength.
enum Plan {
    /// Integer padding: the zero-padded FFT.
    Fft(FftPropagator),
    /// An integer padding `M` other than the focal side: the `M`-point FFT on a window.
    Window(WindowedFft),
    /// Any other sampling: the matrix Fourier transform.
    Mft(MftPropagator),
}

impl Plan {
    fn operator(&self) -> &dyn Operator {
        match self {
            Plan::Fft(p) => p,
            Plan::Window(p) => p,
            Plan::Mft(p) => p,
        }
    }
}

/// Relative cost per point and `log2` of a RustFFT of size `m`, by its largest prime factor
/// (measured on this project's 2-core machine at sizes near 2048, f64, 512 transforms: 7-smooth
/// 0.85-1.06 ns, 13 1.6 ns, 41 2.3 ns, larger primes 2.7-5.3 ns per point and `log2`).
fn fft_rate(m: usize) -> f64 {
    let mut rest = m;
    let mut largest = 1;
    let mut f = 2;
    while f * f <= rest {
        while rest % f == 0 {
            rest /= f;
            largest = f;
        }
        f += 1;
    }
    largest = largest.max(rest);
    match largest {
        0..=7 => 1.0,
        8..=13 => 1.8,
        14..=47 => 2.6,
        _ => 5.0,
    }
}

/// Operation count of the windowed `m`-point FFT of a `p`-pixel pupil onto an `n`-pixel side:
/// `p` column and `n` row transforms, 5 flops per point and `log2` (radix-2 count) times
/// [`fft_rate`].
fn plan_cost(m: usize, p: usize, n: usize) -> f64 {
    let mf = m as f64;
    5.0 * (p + n) as f64 * mf * mf.log2() * fft_rate(m)
}

/// Operation count of the MFT of a `p`-pixel pupil onto an `n`-pixel side: two complex matrix
/// products, `p n (p + n)` multiply-adds of 8 flops.
fn mft_cost(p: usize, n: usize) -> f64 {
    8.0 * (p * n) as f64 * (p + n) as f64
}

/// A pupil-to-focal propagator for one wavelength onto a focal grid fixed in angle (module
/// docs). Its output grid is the fixed-angle grid; its scratch is that of the chosen plan.
pub struct FraunhoferPropagator {
    pupil: Grid,
    focal: Grid,
    wavelength: f64,
    requested: f64,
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
            requested: wavelength,
            plan,
        })
    }

    /// Plans the propagation at the wavelength nearest `wavelength` whose sampling is an
    /// integer padding of the pupil (module docs): the FFT there, or [`FraunhoferPropagator::new`]
    /// at `wavelength` itself where that is cheaper or no such plan exists (a focal grid without
    /// a reference wavelength, an axis between pixels, a padding below the pupil's side).
    /// [`FraunhoferPropagator::wavelength`] is the one planned (wavefronts must be at it),
    /// [`FraunhoferPropagator::requested_wavelength`] the one asked for.
    pub fn snapped(pupil: &Grid, focal: &Grid, wavelength: f64) -> Result<Self> {
        Self::snapped_within(pupil, focal, wavelength, 0.0)
    }

    /// [`FraunhoferPropagator::snapped`], choosing among the integer paddings within
    /// `tolerance` (relative, in `[0, 0.05]`) of the exact one the cheapest FFT size (sizes
    /// with prime factors above 7 cost 2 to 5 times more per point in RustFFT, measured), the
    /// nearest on ties; 0 takes the nearest integer.
    pub fn snapped_within(
        pupil: &Grid,
        focal: &Grid,
        wavelength: f64,
        tolerance: f64,
    ) -> Result<Self> {
        check_positive("wavelength", wavelength)?;
        crate::error::check_range("fft size tolerance", tolerance, 0.0, 0.05)?;
        let exact = Self::new(pupil, focal, wavelength)?;
        if exact.uses_fft() || focal.reference_wavelength().is_none() {
            return Ok(exact);
        }
        let sampled = focal.at_wavelength(wavelength)?;
        let padding = 1.0 / (sampled.pixel_scale() * pupil.pixel_scale());
        let (n, p) = (focal.n(), pupil.n());
        let origin = focal.origin();
        let lo = (padding * (1.0 - tolerance)).ceil().max(p.max(2) as f64) as usize;
        let hi = (padding * (1.0 + tolerance)).floor() as usize;
        let nearest = padding.round() as usize;
        let candidates = (lo..=hi)
            .chain(std::iter::once(nearest))
            .filter(|&m| m >= p.max(2) && m <= crate::grid::MAX_GRID_SIZE);
        let best = candidates.min_by(|&a, &b| {
            let key = |m: usize| (plan_cost(m, p, n), (m as f64 - padding).abs());
            key(a).partial_cmp(&key(b)).expect("finite costs")
        });
        let m = match best {
            Some(m) if origin.fract() == 0.0 && origin < n as f64 => m,
            _ => return Ok(exact),
        };
        if plan_cost(m, p, n) >= mft_cost(p, n) {
            return Ok(exact);
        }
        let moved = wavelength * m as f64 / padding;
        let mut prop = if m == n && origin == (n / 2) as f64 {
            Self::new(pupil, focal, moved)?
        } else {
            let window = WindowedFft::new(pupil, m, n, origin as usize)?;
            window
                .focal_grid()
                .check_same(&focal.at_wavelength(moved)?, "FraunhoferPropagator window")?;
            Self {
                pupil: *pupil,
                focal: *focal,
                wavelength: moved,
                requested: wavelength,
                plan: Plan::Window(window),
            }
        };
        prop.requested = wavelength;
        Ok(prop)
    }

    /// One [`FraunhoferPropagator::snapped_within`] per wavelength of a band.
    pub fn for_band_snapped(
        pupil: &Grid,
        focal: &Grid,
        wavelengths: &[f64],
        tolerance: f64,
    ) -> Result<Vec<Self>> {
        wavelengths
            .iter()
            .map(|&l| Self::snapped_within(pupil, focal, l, tolerance))
            .collect()
    }

    /// The wavelength asked for (metres): [`FraunhoferPropagator::wavelength`] unless the
    /// plan was [`FraunhoferPropagator::snapped`].
    pub fn requested_wavelength(&self) -> f64 {
        self.requested
    }

    /// The FFT size of the plan (`None` for the MFT).
    pub fn fft_size(&self) -> Option<usize> {
        match &self.plan {
            Plan::Fft(_) => Some(self.focal.n()),
            Plan::Window(w) => Some(w.fft_size()),
            Plan::Mft(_) => None,
        }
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

    /// True when the plan is the zero-padded FFT (of the focal side or on a window), false for
    /// the MFT.
    pub fn uses_fft(&self) -> bool {
        matches!(self.plan, Plan::Fft(_) | Plan::Window(_))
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
            Plan::Window(w) => w.intensity(wf),
            Plan::Mft(mft) => Ok(mft.forward(wf)?.intensity()),
        }
    }

    /// Buffers for [`FraunhoferPropagator::add_intensity_with_scratch`].
    pub fn make_intensity_scratch(&self) -> Scratch {
        match &self.plan {
            Plan::Fft(fft) => Scratch::new(fft.make_scratch()),
            Plan::Window(w) => Scratch::new(w.make_intensity_scratch()),
            Plan::Mft(_) => Scratch::none(),
        }
    }

    /// `out += weight |F|^2` on the fixed-angle focal grid (`out` its side squared): the
    /// FFT plans fuse the modulus and the weight into their last pass and do not allocate
    /// (the MFT computes the field first).
    pub fn add_intensity_with_scratch(
        &self,
        wf: &Wavefront,
        weight: f64,
        out: &mut ndarray::Array2<f64>,
        scratch: &mut Scratch,
    ) -> Result<()> {
        self.check_wavelength(wf)?;
        let context = "FraunhoferPropagator intensity scratch";
        match &self.plan {
            Plan::Fft(fft) => fft.add_intensity_with_scratch(
                wf,
                weight,
                out,
                scratch.get_mut::<FftScratch>(context)?,
            ),
            Plan::Window(w) => w.add_intensity_with_scratch(
                wf,
                weight,
                out,
                scratch.get_mut::<FftScratch>(context)?,
            ),
            Plan::Mft(mft) => {
                let f = mft.forward(wf)?;
                if out.dim() != f.field().dim() {
                    return Err(Error::GridMismatch {
                        context: "FraunhoferPropagator::add_intensity output",
                        expected: format!("{:?}", f.field().dim()),
                        found: format!("{:?}", out.dim()),
                    });
                }
                out.zip_mut_with(f.field(), |o, z| *o += weight * z.norm_sqr());
                Ok(())
            }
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
            .field("requested", &self.requested)
            .field("fft_size", &self.fft_size())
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
