//! The one Lyot kernel: the semi-analytic (Babinet) propagation of Soummer et al. 2007 (Opt.
//! Express 15, 15935, eq. 6-8) from the entrance pupil to the Lyot plane, behind the
//! [`FocalMask`] trait so that a new focal-plane mask is one file.
//!
//! With `a` the apodizer, `B` the MFT from the entrance grid onto the mask's samples and `m`
//! the part of the focal field the mask removes (`1 - t`; the blocked fraction `b` of an
//! occulting disk), the Lyot-plane field before the stop is
//!
//! `E_Lyot = W[a E] - B_L^H[ m B[a E] ]`,
//!
//! with `W` the embedding of the entrance grid into the (possibly larger, centred) Lyot grid
//! and `B_L` the MFT from the Lyot grid onto the mask's samples (`B_L = B` when the grids are
//! equal). Two small MFTs instead of two full-size FFTs. The adjoint is
//! `E' = a ( W^T L - B^H[ m^* B_L L ] )` ([`LyotKernel`] implements [`Operator`]).
//!
//! `apd-lyot` coronagraphs ([`crate::Aplc`]) and the SCC camera (crate `scc`) both call
//! [`LyotKernel::propagate_mask`] and [`LyotKernel::lyot_field_into`]; the SCC also reads the
//! masked focal field ([`LyotKernelScratch::masked_focal`]) to back-propagate it onto its
//! reference hole.

use crate::aplc::check_lyot_grid;
use crate::apodizer::Apodizer;
use crate::error::Result;
use ndarray::{s, Array2, ArrayView2, ArrayViewMut2, Zip};
use num_complex::Complex64;
use optics_core::{Grid, MftPropagator, MftScratch, Operator, Scratch, Wavefront};

/// A focal-plane mask seen by the Babinet kernel: the map `m = 1 - t` (what the mask removes)
/// on its own small focal grid. An occulting disk ([`crate::FocalPlaneMask`]) is real
/// (`m = b`, the blocked fraction); a phase mask would be complex. Implement this trait (one
/// file) to add a mask.
pub trait FocalMask: Send + Sync {
    /// The focal grid of the mask's samples (lambda/D), where the kernel's MFTs go.
    fn grid(&self) -> &Grid;

    /// Largest extent of the mask in lambda/D (it must fit the image's field of view).
    fn diameter(&self) -> f64;

    /// `focal <- m focal` on the mask grid.
    fn remove(&self, focal: ArrayViewMut2<'_, Complex64>);

    /// `focal <- m^* focal` (the adjoint of [`FocalMask::remove`]).
    fn remove_adjoint(&self, focal: ArrayViewMut2<'_, Complex64>);
}

/// The semi-analytic propagation entrance pupil -> Lyot plane (module docs).
pub struct LyotKernel<M: FocalMask> {
    entrance: Grid,
    lyot: Grid,
    apodizer: Apodizer,
    mask: M,
    /// Entrance grid -> mask samples.
    mft_pupil: MftPropagator,
    /// Lyot grid -> mask samples; `None` when the Lyot grid is the entrance grid.
    mft_lyot: Option<MftPropagator>,
}

/// Buffers of [`LyotKernel`]; its calls do not allocate.
pub struct LyotKernelScratch {
    apodized: Wavefront,
    focal: Wavefront,
    back: Wavefront,
    adjoint_pupil: Wavefront,
    mft_pupil: MftScratch,
    mft_lyot: Option<MftScratch>,
}

impl LyotKernelScratch {
    /// The masked focal field `m B[a E]` of the last [`LyotKernel::propagate_mask`].
    pub fn masked_focal(&self) -> &Wavefront {
        &self.focal
    }

    /// The apodized entrance field `a E` of the last [`LyotKernel::propagate_mask`].
    pub fn apodized(&self) -> &Wavefront {
        &self.apodized
    }
}

impl<M: FocalMask> LyotKernel<M> {
    /// The kernel for an apodizer on the `entrance` grid, a focal mask and a `lyot` grid (a
    /// centred pupil grid with the entrance pixel scale and at least as many pixels).
    pub fn new(entrance: Grid, apodizer: Apodizer, mask: M, lyot: Grid) -> Result<Self> {
        entrance.check_same(apodizer.grid(), "Lyot kernel apodizer")?;
        check_lyot_grid(&entrance, &lyot)?;
        let mft_pupil = MftPropagator::new(&entrance, mask.grid())?;
        let mft_lyot = if lyot.n() == entrance.n() {
            None
        } else {
            Some(MftPropagator::new(&lyot, mask.grid())?)
        };
        Ok(Self {
            entrance,
            lyot,
            apodizer,
            mask,
            mft_pupil,
            mft_lyot,
        })
    }

    /// The entrance grid.
    pub fn entrance_grid(&self) -> &Grid {
        &self.entrance
    }

    /// The Lyot grid.
    pub fn lyot_grid(&self) -> &Grid {
        &self.lyot
    }

    /// The apodizer on the entrance grid.
    pub fn apodizer(&self) -> &Apodizer {
        &self.apodizer
    }

    /// The focal-plane mask.
    pub fn mask(&self) -> &M {
        &self.mask
    }

    /// Takes the apodizer and the mask back.
    pub fn into_parts(self) -> (Apodizer, M) {
        (self.apodizer, self.mask)
    }

    /// Buffers for the kernel's calls, labelled `wavelength` (re-labelled by each call).
    pub fn make_kernel_scratch(&self, wavelength: f64) -> Result<LyotKernelScratch> {
        Ok(LyotKernelScratch {
            apodized: Wavefront::zeros(self.entrance, wavelength)?,
            focal: Wavefront::zeros(*self.mask.grid(), wavelength)?,
            back: Wavefront::zeros(self.lyot, wavelength)?,
            adjoint_pupil: Wavefront::zeros(self.entrance, wavelength)?,
            mft_pupil: self.mft_pupil.make_scratch(),
            mft_lyot: self.mft_lyot.as_ref().map(|m| m.make_scratch()),
        })
    }

    /// Step 1: `a E` into the scratch and, with the mask, `m B[a E]` and its back-propagation
    /// `B_L^H[m B[a E]]` onto the Lyot grid. `entrance` is on the entrance grid. No allocation.
    pub fn propagate_mask(
        &self,
        entrance: ArrayView2<'_, Complex64>,
        wavelength: f64,
        with_mask: bool,
        s: &mut LyotKernelScratch,
    ) -> Result<()> {
        let p = self.entrance.n();
        if entrance.dim() != (p, p) {
            return Err(crate::Error::Geometry {
                context: "Lyot kernel entrance field",
                reason: format!("expected {p}x{p}, found {:?}", entrance.dim()),
            });
        }
        optics_core::error::check_positive("wavelength", wavelength)?;
        s.apodized.retarget(self.entrance, wavelength);
        s.focal.retarget(*self.mask.grid(), wavelength);
        s.back.retarget(self.lyot, wavelength);
        Zip::from(s.apodized.field_mut())
            .and(entrance)
            .and(self.apodizer.transmission())
            .for_each(|o, &e, &a| *o = e * a);
        if !with_mask {
            return Ok(());
        }
        self.mft_pupil
            .forward_with_scratch(&s.apodized, &mut s.focal, &mut s.mft_pupil)?;
        self.mask.remove(s.focal.field_mut());
        match (&self.mft_lyot, &mut s.mft_lyot) {
            (Some(m), Some(ms)) => m.backward_with_scratch(&s.focal, &mut s.back, ms)?,
            _ => self
                .mft_pupil
                .backward_with_scratch(&s.focal, &mut s.back, &mut s.mft_pupil)?,
        }
        Ok(())
    }

    /// Step 2: the Lyot-plane field `W[a E] - B_L^H[m B[a E]]` of the last
    /// [`LyotKernel::propagate_mask`] (`W[a E]` alone without the mask), times `stop` when
    /// given (a map on the Lyot grid), into `out` (Lyot grid). No allocation.
    pub fn lyot_field_into(
        &self,
        s: &LyotKernelScratch,
        with_mask: bool,
        stop: Option<&Array2<f64>>,
        mut out: ArrayViewMut2<'_, Complex64>,
    ) -> Result<()> {
        let (p, l) = (self.entrance.n(), self.lyot.n());
        if out.dim() != (l, l) || stop.is_some_and(|t| t.dim() != (l, l)) {
            return Err(crate::Error::Geometry {
                context: "Lyot kernel output",
                reason: format!("the Lyot field and stop must be {l}x{l}"),
            });
        }
        let off = (l - p) / 2;
        let apod = s.apodized.field();
        // `e - b` equals the former `(-b) + e` bit for bit (IEEE addition is exact in sign).
        match (with_mask, stop) {
            (true, Some(t)) => {
                if l == p {
                    Zip::from(&mut out)
                        .and(apod)
                        .and(s.back.field())
                        .and(t)
                        .for_each(|o, &e, &b, &t| *o = (e - b) * t);
                } else {
                    Zip::from(&mut out)
                        .and(s.back.field())
                        .and(t)
                        .for_each(|o, &b, &t| *o = -b * t);
                    let mut w = out.slice_mut(s![off..off + p, off..off + p]);
                    Zip::from(&mut w)
                        .and(apod)
                        .and(s.back.field().slice(s![off..off + p, off..off + p]))
                        .and(t.slice(s![off..off + p, off..off + p]))
                        .for_each(|o, &e, &b, &t| *o = (e - b) * t);
                }
            }
            (true, None) => {
                if l == p {
                    Zip::from(&mut out)
                        .and(apod)
                        .and(s.back.field())
                        .for_each(|o, &e, &b| *o = e - b);
                } else {
                    Zip::from(&mut out)
                        .and(s.back.field())
                        .for_each(|o, &b| *o = -b);
                    let mut w = out.slice_mut(s![off..off + p, off..off + p]);
                    Zip::from(&mut w).and(apod).for_each(|o, &e| *o = e + *o);
                }
            }
            (false, stop) => {
                out.fill(Complex64::default());
                let mut w = out.slice_mut(s![off..off + p, off..off + p]);
                match stop {
                    Some(t) => Zip::from(&mut w)
                        .and(apod)
                        .and(t.slice(s![off..off + p, off..off + p]))
                        .for_each(|o, &e, &t| *o = e * t),
                    None => w.assign(apod),
                }
            }
        }
        Ok(())
    }

    /// The adjoint of the kernel (with the mask, no stop): `lyot` (Lyot grid) -> `out`
    /// (entrance grid), `a (W^T L - B^H[m^* B_L L])`; `extra_focal`, when given, is added to
    /// `m^* B_L L`'s argument before the mask (the SCC's hole term, already on the mask grid).
    /// No allocation.
    pub fn adjoint_into(
        &self,
        lyot: ArrayView2<'_, Complex64>,
        wavelength: f64,
        extra_focal: Option<ArrayView2<'_, Complex64>>,
        mut out: ArrayViewMut2<'_, Complex64>,
        s: &mut LyotKernelScratch,
    ) -> Result<()> {
        let (p, l) = (self.entrance.n(), self.lyot.n());
        if lyot.dim() != (l, l) || out.dim() != (p, p) {
            return Err(crate::Error::Geometry {
                context: "Lyot kernel adjoint",
                reason: format!("expected a {l}x{l} Lyot field and a {p}x{p} output"),
            });
        }
        optics_core::error::check_positive("wavelength", wavelength)?;
        s.back.retarget(self.lyot, wavelength);
        s.focal.retarget(*self.mask.grid(), wavelength);
        s.adjoint_pupil.retarget(self.entrance, wavelength);
        s.back.field_mut().assign(&lyot);
        match (&self.mft_lyot, &mut s.mft_lyot) {
            (Some(m), Some(ms)) => m.forward_with_scratch(&s.back, &mut s.focal, ms)?,
            _ => self
                .mft_pupil
                .forward_with_scratch(&s.back, &mut s.focal, &mut s.mft_pupil)?,
        }
        if let Some(extra) = extra_focal {
            let mut f = s.focal.field_mut();
            f += &extra;
        }
        self.mask.remove_adjoint(s.focal.field_mut());
        self.mft_pupil
            .backward_with_scratch(&s.focal, &mut s.adjoint_pupil, &mut s.mft_pupil)?;
        let off = (l - p) / 2;
        Zip::from(&mut out)
            .and(lyot.slice(s![off..off + p, off..off + p]))
            .and(s.adjoint_pupil.field())
            .and(self.apodizer.transmission())
            .for_each(|o, &w, &b, &a| *o = (w - b) * a);
        Ok(())
    }
}

impl<M: FocalMask> Operator for LyotKernel<M> {
    fn grids(&self) -> (&Grid, &Grid) {
        (&self.entrance, &self.lyot)
    }

    fn scratch_bytes(&self) -> usize {
        let (p, l, m) = (self.entrance.n(), self.lyot.n(), self.mask.grid().n());
        let mft = 2 * m * (p + self.mft_lyot.as_ref().map_or(0, |_| l));
        (2 * p * p + m * m + l * l + mft) * std::mem::size_of::<Complex64>()
    }

    fn make_scratch(&self) -> Scratch {
        Scratch::new(
            self.make_kernel_scratch(1.0)
                .expect("a positive wavelength is valid"),
        )
    }

    fn forward_into(&self, input: &Wavefront, out: &mut Wavefront, s: &mut Scratch) -> OpResult {
        self.entrance
            .check_same(input.grid(), "LyotKernel::forward input")?;
        out.retarget(self.lyot, input.wavelength());
        let s = s.get_mut::<LyotKernelScratch>("LyotKernel")?;
        self.propagate_mask(input.field().view(), input.wavelength(), true, s)?;
        Ok(self.lyot_field_into(s, true, None, out.field_mut())?)
    }

    fn backward_into(&self, input: &Wavefront, out: &mut Wavefront, s: &mut Scratch) -> OpResult {
        self.lyot
            .check_same(input.grid(), "LyotKernel::backward input")?;
        out.retarget(self.entrance, input.wavelength());
        let s = s.get_mut::<LyotKernelScratch>("LyotKernel")?;
        let (lyot, wavelength) = (input.field().view(), input.wavelength());
        Ok(self.adjoint_into(lyot, wavelength, None, out.field_mut(), s)?)
    }
}

/// The result of an operator call (optics-core's error type; the crate's errors convert).
pub(crate) type OpResult = optics_core::Result<()>;
