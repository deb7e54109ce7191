//! Matrix Fourier transform (Soummer et al. 2007, Opt. Express 15, 15935): the focal field on
//! any sampling and field of view, as two matrix products `F = A E A^T`, with
//! `A[k][j] = sqrt(dx du) exp(-2 pi i u_k x_j)`. Same convention as [`crate::propagator`], so
//! the MFT equals the zero-padded FFT wherever both apply. Costs `O(M P^2 + M^2 P)`: cheap for
//! the small focal-plane masks of a Lyot coronagraph.

use crate::error::{Error, Result};
use crate::grid::{Grid, Plane};
use crate::operator::{Operator, Scratch};
use crate::wavefront::Wavefront;
use ndarray::linalg::general_mat_mul;
use ndarray::Array2;
use num_complex::Complex64;
use std::f64::consts::PI;

/// MFT propagator between a pupil grid and a focal grid of any size and sampling.
pub struct MftPropagator {
    input: Grid,
    output: Grid,
    /// `M x P` forward matrix.
    a: Array2<Complex64>,
    /// `A^T`, `P x M`.
    a_t: Array2<Complex64>,
    /// `A^H`, `P x M`.
    a_h: Array2<Complex64>,
    /// `conj(A)`, `M x P`.
    a_conj: Array2<Complex64>,
}

/// Intermediate buffers for the MFT products.
pub struct MftScratch {
    forward: Array2<Complex64>,
    backward: Array2<Complex64>,
}

impl MftPropagator {
    /// An MFT from `pupil` (a pupil-plane grid) to `focal` (a focal-plane grid).
    pub fn new(pupil: &Grid, focal: &Grid) -> Result<Self> {
        if pupil.plane() != Plane::Pupil || focal.plane() != Plane::Focal {
            return Err(Error::GridMismatch {
                context: "MftPropagator::new",
                expected: "a pupil grid then a focal grid".into(),
                found: format!("{pupil:?} then {focal:?}"),
            });
        }
        let (p, m) = (pupil.n(), focal.n());
        let scale = (pupil.pixel_scale() * focal.pixel_scale()).sqrt();
        let a = Array2::from_shape_fn((m, p), |(k, j)| {
            Complex64::from_polar(scale, -2.0 * PI * focal.coord(k) * pupil.coord(j))
        });
        Ok(Self {
            input: *pupil,
            output: *focal,
            a_t: a.t().to_owned(),
            a_h: a.t().mapv(|c| c.conj()),
            a_conj: a.mapv(|c| c.conj()),
            a,
        })
    }

    /// Buffers for [`MftPropagator::forward_with_scratch`] / `backward_with_scratch`.
    pub fn make_scratch(&self) -> MftScratch {
        let (p, m) = (self.input.n(), self.output.n());
        MftScratch {
            forward: Array2::zeros((m, p)),
            backward: Array2::zeros((p, m)),
        }
    }

    /// `forward` into a wavefront already on the output grid, without allocating.
    pub fn forward_with_scratch(
        &self,
        from: &Wavefront,
        to: &mut Wavefront,
        s: &mut MftScratch,
    ) -> Result<()> {
        self.input
            .check_same(from.grid(), "MftPropagator::forward input")?;
        self.output
            .check_same(to.grid(), "MftPropagator::forward output")?;
        sandwich(&self.a, from, &self.a_t, &mut s.forward, to);
        Ok(())
    }

    /// `backward` (adjoint) into a wavefront already on the input grid, without allocating.
    pub fn backward_with_scratch(
        &self,
        from: &Wavefront,
        to: &mut Wavefront,
        s: &mut MftScratch,
    ) -> Result<()> {
        self.output
            .check_same(from.grid(), "MftPropagator::backward input")?;
        self.input
            .check_same(to.grid(), "MftPropagator::backward output")?;
        sandwich(&self.a_h, from, &self.a_conj, &mut s.backward, to);
        Ok(())
    }
}

/// `to = left from right`, the left product into `mid` (both directions' two matrix products).
fn sandwich(
    left: &Array2<Complex64>,
    from: &Wavefront,
    right: &Array2<Complex64>,
    mid: &mut Array2<Complex64>,
    to: &mut Wavefront,
) {
    let one = Complex64::new(1.0, 0.0);
    let zero = Complex64::new(0.0, 0.0);
    general_mat_mul(one, left, from.field(), zero, mid);
    general_mat_mul(one, mid, right, zero, &mut to.field_mut());
}

impl Operator for MftPropagator {
    fn grids(&self) -> (&Grid, &Grid) {
        (&self.input, &self.output)
    }
    fn scratch_bytes(&self) -> usize {
        2 * self.input.n() * self.output.n() * std::mem::size_of::<Complex64>()
    }
    fn make_scratch(&self) -> Scratch {
        Scratch::new(MftPropagator::make_scratch(self))
    }
    fn forward_into(&self, from: &Wavefront, to: &mut Wavefront, s: &mut Scratch) -> Result<()> {
        to.retarget(self.output, from.wavelength());
        self.forward_with_scratch(from, to, s.get_mut("MftPropagator")?)
    }
    fn backward_into(&self, from: &Wavefront, to: &mut Wavefront, s: &mut Scratch) -> Result<()> {
        to.retarget(self.input, from.wavelength());
        self.backward_with_scratch(from, to, s.get_mut("MftPropagator")?)
    }
}
