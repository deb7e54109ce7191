//! The perfect coronagraph (Cavarroc et al. 2006): it removes exactly the projection of the
//! entrance field onto the unaberrated pupil mode, `E - <P, E> / <P, P> P`, and so cancels a
//! perfect star completely while passing every aberration orthogonal to it. A reference for
//! what any real coronagraph can reach.

use crate::error::Result;
use ndarray::Array2;
use num_complex::Complex64;
use optics_core::{AmplitudeMask, FftPropagator, Grid, Wavefront};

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
        let t = self.pupil.transmission();
        let proj: Complex64 = entrance
            .field()
            .iter()
            .zip(t.iter())
            .map(|(e, p)| e * *p)
            .sum::<Complex64>()
            / self.norm.max(1e-300);
        let mut out = entrance.clone();
        ndarray::Zip::from(out.field_mut())
            .and(t)
            .for_each(|e, &p| *e -= proj * p);
        Ok(out)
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
