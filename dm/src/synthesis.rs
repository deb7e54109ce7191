//! The DM phase of Fourier-mode coefficients with the modes' exponentials computed once (the
//! SCC's DM command, paper section 3): the fast path of [`FourierModeSet::phase`], which
//! recomputes them on every call. Used by the SCC's correction step and by [`crate::ModalPhase`]
//! (whose coefficients change every iteration without allocating).

use crate::error::Result;
use crate::modes::{FourierModeSet, Quadrature};
use ndarray::Array2;
use num_complex::Complex64;
use optics_core::{Grid, ParamError};
use rayon::prelude::*;

/// The DM phase of mode coefficients, with the modes' exponentials computed once (the
/// module docs). The same separable sum, `phase = Re sum_fy e^{2 pi i fy y}
/// (sum_{modes at fy} w_m e^{2 pi i fx x})` with `w = a (c_cos - i c_sin)`, rows in
/// parallel. A property test checks it against [`FourierModeSet::phase`].
#[derive(Debug, Clone)]
pub struct ModeSynthesis {
    n: usize,
    amplitude: f64,
    /// Per mode: its `fy` group and whether it is a sine.
    modes: Vec<(usize, bool)>,
    /// Per mode, `e^{2 pi i fx x}` on the grid's columns (`modes x n`).
    ex: Vec<Complex64>,
    /// Per group, `e^{2 pi i fy y}` on the grid's rows (`groups x n`), split re / im.
    ey_re: Vec<f64>,
    ey_im: Vec<f64>,
    groups: usize,
}

impl ModeSynthesis {
    /// The synthesis of `modes` on `grid` at the reference amplitude `amplitude_rad`.
    pub fn new(modes: &FourierModeSet, grid: &Grid, amplitude_rad: f64) -> Self {
        let n = grid.n();
        let mut fys: Vec<f64> = Vec::new();
        let mut ey_re = Vec::new();
        let mut ey_im = Vec::new();
        let mut ex = Vec::with_capacity(modes.len() * n);
        let mut list = Vec::with_capacity(modes.len());
        for m in modes.modes() {
            let g = match fys.iter().position(|fy| *fy == m.fy) {
                Some(g) => g,
                None => {
                    fys.push(m.fy);
                    let e = m.exponentials(grid, false);
                    ey_re.extend(e.iter().map(|z| z.re));
                    ey_im.extend(e.iter().map(|z| z.im));
                    fys.len() - 1
                }
            };
            ex.extend(m.exponentials(grid, true));
            list.push((g, m.quadrature == Quadrature::Sin));
        }
        Self {
            n,
            amplitude: amplitude_rad,
            modes: list,
            ex,
            ey_re,
            ey_im,
            groups: fys.len(),
        }
    }

    /// Buffers for [`ModeSynthesis::phase_into`].
    pub fn make_scratch(&self) -> (Vec<f64>, Vec<f64>) {
        (
            vec![0.0; self.groups * self.n],
            vec![0.0; self.groups * self.n],
        )
    }

    /// The phase of `coefficients` (one per mode, finite) into `out` (`n x n`).
    pub fn phase_into(
        &self,
        coefficients: &[f64],
        scratch: &mut (Vec<f64>, Vec<f64>),
        out: &mut Array2<f64>,
    ) -> Result<()> {
        let n = self.n;
        check_coefficients(coefficients, self.modes.len())?;
        if out.dim() != (n, n) {
            return Err(ParamError::new("phase", out.len(), format!("{n}x{n} values")).into());
        }
        let (gr, gi) = scratch;
        gr.fill(0.0);
        gi.fill(0.0);
        for (((g, sin), c), ex) in self.modes.iter().zip(coefficients).zip(self.ex.chunks(n)) {
            if *c == 0.0 {
                continue;
            }
            let w = if *sin {
                Complex64::new(0.0, -c * self.amplitude)
            } else {
                Complex64::new(c * self.amplitude, 0.0)
            };
            let (r, i) = (&mut gr[g * n..(g + 1) * n], &mut gi[g * n..(g + 1) * n]);
            for ((r, i), e) in r.iter_mut().zip(i.iter_mut()).zip(ex) {
                let z = w * e;
                *r += z.re;
                *i += z.im;
            }
        }
        let (gr, gi) = (&*gr, &*gi);
        out.axis_iter_mut(ndarray::Axis(0))
            .into_par_iter()
            .enumerate()
            .for_each(|(r, mut row)| {
                row.fill(0.0);
                for g in 0..self.groups {
                    let (yr, yi) = (self.ey_re[g * n + r], self.ey_im[g * n + r]);
                    let (xr, xi) = (&gr[g * n..(g + 1) * n], &gi[g * n..(g + 1) * n]);
                    for ((v, a), b) in row.iter_mut().zip(xr).zip(xi) {
                        *v += yr * a - yi * b;
                    }
                }
            });
        Ok(())
    }
}

/// Errors unless `coefficients` holds `modes` finite values (one per mode).
pub(crate) fn check_coefficients(coefficients: &[f64], modes: usize) -> Result<()> {
    if coefficients.len() != modes || coefficients.iter().any(|c| !c.is_finite()) {
        return Err(ParamError::new(
            "coefficients",
            coefficients.len(),
            format!("{modes} finite values, one per mode"),
        )
        .into());
    }
    Ok(())
}
