//! The SCC camera as an [`optics_core::Operator`]: the entrance field (entrance grid, pupil
//! amplitude included) -> the image-plane field `A` on the `N x N` image grid with the
//! reference hole open, and its adjoint, so Jacobians follow from the model:
//! `d I / d c = 2 Re(conj(A E0) A(i phi E0))` for a phase mode `phi`.
//!
//! Forward: the coronagraph's Lyot-plane field on the pupil window and the hole window
//! ([`SccModel::lyot_windows`]), then the zero-padded image transform ([`SccModel::focal_field`],
//! `A = (1/N) sum X_n s_n exp(-2 pi i k n / N)` with the centring phase `s_n`). Adjoint, in
//! reverse: `X' = conj(s) (1/N) sum A' exp(+2 pi i k n / N)` cut to the two windows, the stops,
//! then on the Babinet path the hole's back-propagation transposed onto the mask samples and
//! the kernel's adjoint ([`coronagraph::LyotKernel::adjoint_into`]), on the general path the
//! two windows embedded on the Lyot grid and the coronagraph's Lyot-plane adjoint
//! ([`coronagraph::Coronagraph::lyot_field_adjoint_into`]).

use crate::model::{scratch_mismatch, ImageScratch, LyotPath, PathScratch, SccModel};
use ndarray::linalg::general_mat_mul;
use ndarray::Array2;
use num_complex::Complex64;
use optics_core::{Grid, Operator, Scratch, Wavefront};
use std::sync::Arc;

/// Buffers of the [`SccModel`] operator.
pub struct SccOperatorScratch {
    /// The Lyot windows and the forward image transform.
    image: ImageScratch,
    /// `N x N` spectrum of the adjoint transform, row-major.
    spectrum: Vec<Complex64>,
    column: Vec<Complex64>,
    fft: Vec<Complex64>,
    /// `t (.) P'` on the pupil window.
    pupil: Array2<Complex64>,
    /// `t_h (.) H'` on the hole window.
    hole: Array2<Complex64>,
    /// `M x hs` product of the hole term.
    hole_tmp: Array2<Complex64>,
    /// The hole term on the mask samples (`M x M`).
    extra: Array2<Complex64>,
    /// `by^H` (`M x hs`) and `bx^H` (`hs x M`), made once with the scratch (the Babinet path's;
    /// `M = 0` on the general path).
    hole_by_h: Array2<Complex64>,
    hole_bx_h: Array2<Complex64>,
}

impl SccModel {
    /// Buffers for the operator calls.
    pub fn make_operator_scratch(&self) -> SccOperatorScratch {
        let (p, n, hs) = (self.window.n(), self.n, self.hole_side);
        let empty = || Array2::zeros((0, 0));
        let (m, hole_by_h, hole_bx_h) = match &self.path {
            LyotPath::Babinet(b) => (
                self.fpm_grid().n(),
                b.hole_by.t().mapv(|v| v.conj()),
                b.hole_bx_t.t().mapv(|v| v.conj()),
            ),
            LyotPath::General(_) => (0, empty(), empty()),
        };
        SccOperatorScratch {
            image: self.make_image_scratch(),
            spectrum: vec![Complex64::default(); n * n],
            column: vec![Complex64::default(); n],
            fft: vec![Complex64::default(); self.ifft.get_inplace_scratch_len()],
            pupil: Array2::zeros((p, p)),
            hole: Array2::zeros((hs, hs)),
            hole_tmp: Array2::zeros((m, hs)),
            extra: Array2::zeros((m, m)),
            hole_by_h,
            hole_bx_h,
        }
    }

    /// The adjoint of the camera (image-plane field -> entrance field), into `out` (entrance
    /// grid). Does not allocate.
    pub fn adjoint_with_scratch(
        &self,
        focal: &Wavefront,
        out: &mut Wavefront,
        s: &mut SccOperatorScratch,
    ) -> crate::Result<()> {
        self.adjoint_of_windows(focal, out, s, true)
    }

    /// The adjoint with the reference hole open or closed (`hole_open = false`: the science
    /// camera's, [`ScienceCamera`]; the hole window's term is zero).
    fn adjoint_of_windows(
        &self,
        focal: &Wavefront,
        out: &mut Wavefront,
        s: &mut SccOperatorScratch,
        hole_open: bool,
    ) -> crate::Result<()> {
        self.image_grid
            .check_same(focal.grid(), "SCC adjoint input")?;
        self.grid.check_same(out.grid(), "SCC adjoint output")?;
        let n = self.n;
        let inv = 1.0 / n as f64;
        // Unnormalised inverse DFT along rows, then along columns.
        s.spectrum.copy_from_slice(focal.as_slice());
        for row in s.spectrum.chunks_mut(n) {
            self.ifft.process_with_scratch(row, &mut s.fft);
        }
        for c in 0..n {
            for (r, v) in s.column.iter_mut().enumerate() {
                *v = s.spectrum[r * n + c];
            }
            self.ifft.process_with_scratch(&mut s.column, &mut s.fft);
            for (r, v) in s.column.iter().enumerate() {
                s.spectrum[r * n + c] = *v;
            }
        }
        let x = |r: usize, c: usize| {
            s.spectrum[r * n + c] * (self.shift[r] * self.shift[c]).conj() * inv
        };
        let o = self.offset;
        let stop = self.lyot_stop();
        for ((r, c), v) in s.pupil.indexed_iter_mut() {
            *v = x(o + r, o + c) * stop[[r, c]];
        }
        let (r0, c0) = self.hole_origin;
        let (hr, hc) = ((o as isize + r0) as usize, (o as isize + c0) as usize);
        for ((r, c), v) in s.hole.indexed_iter_mut() {
            *v = if hole_open {
                x(hr + r, hc + c) * self.hole_stop[[r, c]]
            } else {
                Complex64::default()
            };
        }
        let wavelength = focal.wavelength();
        let lyot = &mut s.image.lyot.path;
        match (&self.path, lyot) {
            (LyotPath::Babinet(b), PathScratch::Babinet { kernel, .. }) => {
                // extra = by^H (t_h H') bx^H (the forward's hole window is -(by F bx) t_h).
                let one = Complex64::new(1.0, 0.0);
                let zero = Complex64::default();
                general_mat_mul(one, &s.hole_by_h, &s.hole, zero, &mut s.hole_tmp);
                general_mat_mul(one, &s.hole_tmp, &s.hole_bx_h, zero, &mut s.extra);
                b.coronagraph.kernel().adjoint_into(
                    s.pupil.view(),
                    wavelength,
                    Some(s.extra.view()),
                    out.field_mut(),
                    kernel,
                )?;
            }
            (LyotPath::General(g), PathScratch::General(gs)) => {
                g.adjoint(&s.pupil, &s.hole, wavelength, out, gs)?;
            }
            _ => return Err(scratch_mismatch()),
        }
        Ok(())
    }
}

/// The SCC camera as an operator (module docs). `forward_into` and `backward_into` do not
/// allocate: every buffer, the image transform's included, is in the scratch.
impl Operator for SccModel {
    fn grids(&self) -> (&Grid, &Grid) {
        (&self.grid, &self.image_grid)
    }

    fn scratch_bytes(&self) -> usize {
        let (p, n, hs) = (self.window.n(), self.n, self.hole_side);
        let (m, general) = match &self.path {
            LyotPath::Babinet(_) => (self.fpm_grid().n(), 0),
            LyotPath::General(g) => (0, g.scratch_bytes()),
        };
        (n * n + 2 * n + 3 * p * p + 2 * hs * hs + 3 * m * hs + 3 * m * m)
            * std::mem::size_of::<Complex64>()
            + self.image_scratch_samples() * std::mem::size_of::<Complex64>()
            + general
    }

    fn make_scratch(&self) -> Scratch {
        Scratch::new(self.make_operator_scratch())
    }

    fn forward_into(&self, input: &Wavefront, out: &mut Wavefront, s: &mut Scratch) -> OpResult {
        self.grid.check_same(input.grid(), "SCC forward input")?;
        let s = &mut s.get_mut::<SccOperatorScratch>("SccModel")?.image;
        self.lyot_windows(input.field(), true, &mut s.lyot)?;
        out.retarget(self.image_grid, input.wavelength());
        let (lyot, hole) = (&s.lyot.pupil, Some(&s.lyot.hole));
        Ok(self.focal_field_into(lyot, hole, &mut s.transform, out.field_mut())?)
    }

    fn backward_into(&self, input: &Wavefront, out: &mut Wavefront, s: &mut Scratch) -> OpResult {
        out.retarget(self.grid, input.wavelength());
        let s = s.get_mut::<SccOperatorScratch>("SccModel")?;
        Ok(self.adjoint_with_scratch(input, out, s)?)
    }
}

/// The SCC's science camera as an [`Operator`]: the camera with the reference hole closed
/// (entrance field -> the science image's field on the `N x N` image grid, whose `|A|^2` is
/// [`SccModel::image`] with `hole_open = false`), and its adjoint, so that a model-based
/// estimator (pair-wise probing) and a controller (EFC on the field's Jacobian) see the SCC's
/// science pixels. It shares the model ([`Arc`]).
#[derive(Clone)]
pub struct ScienceCamera {
    model: Arc<SccModel>,
}

impl ScienceCamera {
    /// The science camera of `model`.
    pub fn new(model: Arc<SccModel>) -> Self {
        Self { model }
    }

    /// The SCC model.
    pub fn model(&self) -> &SccModel {
        &self.model
    }
}

impl Operator for ScienceCamera {
    fn grids(&self) -> (&Grid, &Grid) {
        (&self.model.grid, &self.model.image_grid)
    }

    fn scratch_bytes(&self) -> usize {
        Operator::scratch_bytes(&*self.model)
    }

    fn make_scratch(&self) -> Scratch {
        Scratch::new(self.model.make_operator_scratch())
    }

    fn forward_into(&self, input: &Wavefront, out: &mut Wavefront, s: &mut Scratch) -> OpResult {
        let model = &*self.model;
        model
            .grid
            .check_same(input.grid(), "SCC science forward input")?;
        let s = &mut s.get_mut::<SccOperatorScratch>("ScienceCamera")?.image;
        model.lyot_windows(input.field(), true, &mut s.lyot)?;
        out.retarget(model.image_grid, input.wavelength());
        Ok(model.focal_field_into(&s.lyot.pupil, None, &mut s.transform, out.field_mut())?)
    }

    fn backward_into(&self, input: &Wavefront, out: &mut Wavefront, s: &mut Scratch) -> OpResult {
        let model = &*self.model;
        out.retarget(model.grid, input.wavelength());
        let s = s.get_mut::<SccOperatorScratch>("ScienceCamera")?;
        Ok(model.adjoint_of_windows(input, out, s, false)?)
    }
}

/// The result of an operator call (optics-core's error type; the crate's errors convert).
type OpResult = optics_core::Result<()>;
