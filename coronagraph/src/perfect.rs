//! The perfect coronagraph (Cavarroc et al. 2006): it removes exactly the projection of the
//! entrance field onto the unaberrated pupil mode, `E - <P, E> / <P, P> P`, and so cancels a
//! perfect star completely while passing every aberration orthogonal to it. A reference for
//! what any real coronagraph can reach.

use crate::error::Result;
use crate::interface::Coronagraph;
use crate::kernel::OpResult;
use crate::lyot::LyotStop;
use ndarray::Array2;
use num_complex::Complex64;
use optics_core::{AmplitudeMask, FftPropagator, FftScratch, Grid, Operator, Scratch, Wavefront};

/// The ideal coronagraph for a given entrance pupil.
pub struct PerfectCoronagraph {
    pupil: AmplitudeMask,
    fft: FftPropagator,
    norm: f64,
}

impl PerfectCoronagraph {
    /// For `pupil`, imaging onto an `image_size` square image (at least the pupil grid side).
    pub fn new(pupil: AmplitudeMask, image_size: usize) -> Result<Self> {
        let fft = FftPropagator::new(pupil.grid(), image_size)?;
        let norm = pupil.power();
        Ok(Self { pupil, fft, norm })
    }

    /// The image grid.
    pub fn image_grid(&self) -> &Grid {
        self.fft.output_grid_ref()
    }

    /// The field after the coronagraph (pupil plane): the entrance field minus its projection
    /// on the pupil mode.
    pub fn lyot_field(&self, entrance: &Wavefront) -> Result<Wavefront> {
        self.pupil
            .grid()
            .check_same(entrance.grid(), "PerfectCoronagraph entrance")?;
        let mut out = entrance.clone();
        self.project_out(&mut out);
        Ok(out)
    }

    /// `E <- E - <P, E> / <P, P> P` in place: an orthogonal projection (self-adjoint, since
    /// `P` is real).
    fn project_out(&self, wf: &mut Wavefront) {
        let t = self.pupil.transmission();
        let proj: Complex64 = wf
            .field()
            .iter()
            .zip(t.iter())
            .map(|(e, p)| e * *p)
            .sum::<Complex64>()
            / self.norm.max(1e-300);
        ndarray::Zip::from(wf.field_mut())
            .and(t)
            .for_each(|e, &p| *e -= proj * p);
    }

    /// The coronagraphic image intensity.
    pub fn image(&self, entrance: &Wavefront) -> Result<Array2<f64>> {
        Ok(self.fft.intensity(&self.lyot_field(entrance)?)?)
    }

    /// The normalisation: the peak of the image of the unaberrated pupil without coronagraph.
    pub fn reference_peak(&self, wavelength: f64) -> Result<f64> {
        let wf = Wavefront::from_field(
            self.pupil.transmission().mapv(|t| Complex64::new(t, 0.0)),
            *self.pupil.grid(),
            wavelength,
        )?;
        Ok(self
            .fft
            .intensity(&wf)?
            .iter()
            .fold(0.0, |a: f64, v| a.max(*v)))
    }
}

/// Buffers of the [`PerfectCoronagraph`] operator.
struct PerfectScratch {
    lyot: Wavefront,
    fft: FftScratch<f64>,
}

/// The perfect coronagraph as an operator: entrance field -> focal field on the image grid
/// (projection, then the image FFT); the adjoint is the FFT's adjoint, then the projection.
impl Operator for PerfectCoronagraph {
    fn grids(&self) -> (&Grid, &Grid) {
        (self.pupil.grid(), self.fft.output_grid_ref())
    }

    fn scratch_bytes(&self) -> usize {
        let p = self.pupil.grid().n();
        p * p * std::mem::size_of::<Complex64>() + Operator::scratch_bytes(&self.fft)
    }

    fn make_scratch(&self) -> Scratch {
        Scratch::new(PerfectScratch {
            lyot: Wavefront::zeros(*self.pupil.grid(), 1.0).expect("valid grid"),
            fft: self.fft.make_scratch(),
        })
    }

    fn forward_into(&self, input: &Wavefront, out: &mut Wavefront, s: &mut Scratch) -> OpResult {
        self.pupil
            .grid()
            .check_same(input.grid(), "PerfectCoronagraph::forward input")?;
        let s = s.get_mut::<PerfectScratch>("PerfectCoronagraph")?;
        s.lyot.assign_from(input);
        self.project_out(&mut s.lyot);
        out.retarget(*self.fft.output_grid_ref(), input.wavelength());
        self.fft.forward_with_scratch(&s.lyot, out, &mut s.fft)
    }

    fn backward_into(&self, input: &Wavefront, out: &mut Wavefront, s: &mut Scratch) -> OpResult {
        let s = s.get_mut::<PerfectScratch>("PerfectCoronagraph")?;
        out.retarget(*self.pupil.grid(), input.wavelength());
        self.fft.backward_with_scratch(input, out, &mut s.fft)?;
        self.project_out(out);
        Ok(())
    }
}

/// The perfect coronagraph as a [`Coronagraph`] (kind `"perfect"`): no Lyot stop, its Lyot
/// grid is the entrance grid and the Lyot-plane field is the projected one
/// ([`PerfectCoronagraph::lyot_field`]); the projection is self-adjoint, so the adjoint is the
/// same projection.
impl Coronagraph for PerfectCoronagraph {
    fn kind(&self) -> &'static str {
        "perfect"
    }

    fn pupil(&self) -> &AmplitudeMask {
        &self.pupil
    }

    fn lyot_grid(&self) -> &Grid {
        self.pupil.grid()
    }

    fn lyot_stop(&self) -> Option<&LyotStop> {
        None
    }

    fn reference_peak(&self, wavelength: f64) -> Result<f64> {
        PerfectCoronagraph::reference_peak(self, wavelength)
    }

    fn image(&self, entrance: &Wavefront) -> Result<Array2<f64>> {
        PerfectCoronagraph::image(self, entrance)
    }

    /// Without the projection: the entrance field's own image.
    fn image_without_mask(&self, entrance: &Wavefront) -> Result<Array2<f64>> {
        self.pupil
            .grid()
            .check_same(entrance.grid(), "PerfectCoronagraph entrance")?;
        Ok(self.fft.intensity(entrance)?)
    }

    fn lyot_field_into(
        &self,
        entrance: &Wavefront,
        lyot: &mut Wavefront,
        scratch: &mut Scratch,
    ) -> Result<()> {
        scratch.get_mut::<PerfectScratch>("PerfectCoronagraph")?;
        self.pupil
            .grid()
            .check_same(entrance.grid(), "PerfectCoronagraph entrance")?;
        lyot.assign_from(entrance);
        self.project_out(lyot);
        Ok(())
    }

    fn lyot_field_adjoint_into(
        &self,
        lyot: &Wavefront,
        entrance: &mut Wavefront,
        scratch: &mut Scratch,
    ) -> Result<()> {
        scratch.get_mut::<PerfectScratch>("PerfectCoronagraph")?;
        self.pupil
            .grid()
            .check_same(lyot.grid(), "PerfectCoronagraph Lyot field")?;
        entrance.assign_from(lyot);
        self.project_out(entrance);
        Ok(())
    }
}
