//! Fourier modes as an actuator DM makes them (the SCC error budget's DM term, paper section
//! 3): the paper's simulation applies its sines and cosines as a perfect Fourier synthesiser
//! ([`crate::ModeSynthesis`]); a real `N x N` DM can only sample them.
//!
//! **Fitting: sampling at the actuator positions.** The command of actuator `(row, col)` is the
//! commanded phase at its centre, `C[r, c] = a sum_m c_m phi_m(x_c, y_r)` (no least squares:
//! the sampled command is what a DM's Fourier-mode interface sends, and it keeps each mode's
//! replicas exactly where the lattice puts them). The surface is the sum of the influence
//! functions of [`ActuatorDm`] (Gaussian, coupling `c` one pitch away), on all `N x N`
//! actuators of the square grid of pitch `p = D / N` (a DM larger than the circular pupil),
//! divided by the lattice's DC gain `(1/p) int h = sqrt(pi / -ln c)` per axis, so that a slow
//! mode keeps its amplitude:
//!
//! `s(x, y) = sum_{r, c} C[r, c] g(x - x_c) g(y - y_r)`, `g(t) = exp(ln(c) t^2 / p^2) /
//! sqrt(pi / -ln c)`.
//!
//! **Replicas.** By Poisson's sum, a sampled `sin(2 pi k x)` on the infinite lattice has copies
//! at `k + n N` cycles per D (`n` any integer), each weighted by the normalised transform of
//! `g`, `G(f) = exp(-pi^2 f^2 p^2 / -ln c)` ([`ActuatorModes::transfer`]), and by `(-1)^n`
//! (the actuators sit at half-integer pitches from the centre for even `N`): the main copy is
//! the mode times `G(k)`, the first replicas are the mode moved to `k + N` times `-G(N + k)` and
//! moved to `k - N` times `-G(N - k)` (for a sine, `+G(N - k)` times the sine at `N - k`;
//! `dm/tests/actuator_modes.rs` checks both to 1e-12). With the plate at
//! `1.1 N`, the replicas at `N + k` land in the super-Nyquist dark hole.

use crate::actuator::{ActuatorDm, ActuatorDmConfig};
use crate::error::Result;
use crate::modes::{FourierMode, FourierModeSet, Quadrature};
use crate::synthesis::{check_coefficients, ModeSynthesis};
use ndarray::Array2;
use num_complex::Complex64;
use optics_core::error::ParamError;
use optics_core::Grid;
use std::f64::consts::PI;

/// The influence coupling of [`ActuatorModes`] when none is given: the Gaussian's value one
/// pitch away, [`ActuatorDmConfig`]'s default (ALPAO's quoted 0.3).
pub const DEFAULT_COUPLING: f64 = 0.3;

/// Fourier modes sampled by an `N x N` actuator DM (module docs).
#[derive(Debug, Clone)]
pub struct ActuatorModes {
    modes: Vec<FourierMode>,
    amplitude: f64,
    /// Actuator centres along either axis, D from the pupil centre.
    coords: Vec<f64>,
    /// `P x N`: the normalised influence `g(y_i - y_r)` of actuator row `r` at grid row `i`.
    gy: Array2<f64>,
    /// `N x P`: the same along x, transposed.
    gx_t: Array2<f64>,
    /// `-ln c / p^2`, per D^2.
    width: f64,
}

impl ActuatorModes {
    /// The modes of `modes` as its `n_act x n_act` DM (pitch `D / n_act`, influence coupling
    /// `coupling` in (0, 1)) makes them on the entrance `grid`, at the reference amplitude
    /// `amplitude_rad`.
    pub fn new(
        modes: &FourierModeSet,
        grid: &Grid,
        amplitude_rad: f64,
        coupling: f64,
    ) -> Result<Self> {
        let n = modes.n_act();
        let dm = ActuatorDm::new(ActuatorDmConfig {
            actuators_across: n,
            pupil_diameter_pitches: n as f64,
            coupling,
            ..Default::default()
        })?;
        if !amplitude_rad.is_finite() {
            return Err(ParamError::new("mode amplitude", amplitude_rad, "finite radians").into());
        }
        let dc = (PI / -coupling.ln()).sqrt();
        let g = dm.influence_1d(&grid.coords()).mapv(|v| v / dc);
        let p = dm.pitch();
        Ok(Self {
            modes: modes.modes().to_vec(),
            amplitude: amplitude_rad,
            coords: (0..n)
                .map(|i| (i as f64 - (n as f64 - 1.0) / 2.0) * p)
                .collect(),
            gx_t: g.t().to_owned(),
            gy: g,
            width: -coupling.ln() / (p * p),
        })
    }

    /// Number of modes.
    pub fn len(&self) -> usize {
        self.modes.len()
    }

    /// Whether there is no mode.
    pub fn is_empty(&self) -> bool {
        self.modes.is_empty()
    }

    /// Actuators across.
    pub fn n_act(&self) -> usize {
        self.coords.len()
    }

    /// The normalised transform of the influence function at `f` cycles per D along one axis,
    /// `G(f) = exp(-pi^2 f^2 / width)` (module docs): the amplitude of a sampled mode's copy
    /// at `f`.
    pub fn transfer(&self, f: f64) -> f64 {
        (-PI * PI * f * f / self.width).exp()
    }

    /// The `N x N` actuator commands (radians of phase, `[row (y), col (x)]`) of `coefficients`
    /// (one per mode, in units of the reference amplitude): the commanded phase sampled at the
    /// actuator centres.
    pub fn commands(&self, coefficients: &[f64]) -> Result<Array2<f64>> {
        check_coefficients(coefficients, self.modes.len())?;
        let n = self.n_act();
        let mut command = Array2::zeros((n, n));
        for (m, &c) in self.modes.iter().zip(coefficients) {
            if c != 0.0 {
                self.add_mode(m, c * self.amplitude, &mut command);
            }
        }
        Ok(command)
    }

    fn add_mode(&self, m: &FourierMode, weight: f64, command: &mut Array2<f64>) {
        let axis = |f: f64| -> Vec<Complex64> {
            self.coords
                .iter()
                .map(|t| Complex64::from_polar(1.0, 2.0 * PI * f * t))
                .collect()
        };
        let (ex, ey) = (axis(m.fx), axis(m.fy));
        for ((r, c), v) in command.indexed_iter_mut() {
            let z = ey[r] * ex[c];
            *v += weight
                * match m.quadrature {
                    Quadrature::Sin => z.im,
                    Quadrature::Cos => z.re,
                };
        }
    }

    /// The surface phase (radians) of `N x N` actuator commands on the grid, `G_y C G_x^T`.
    pub fn surface(&self, command: &Array2<f64>) -> Array2<f64> {
        self.gy.dot(command).dot(&self.gx_t)
    }

    /// The DM phase of `coefficients` into `out` (the grid's `P x P`).
    pub fn phase_into(&self, coefficients: &[f64], out: &mut Array2<f64>) -> Result<()> {
        let p = self.gy.nrows();
        if out.dim() != (p, p) {
            return Err(ParamError::new("phase", out.len(), format!("{p}x{p} values")).into());
        }
        let surface = self.surface(&self.commands(coefficients)?);
        out.assign(&surface);
        Ok(())
    }

    /// The unit-amplitude phase of mode `m` as the DM makes it, into `out` (`P x P`): what
    /// the calibration pokes.
    pub fn mode_phase_into(&self, m: usize, out: &mut Array2<f64>) {
        let n = self.n_act();
        let mut command = Array2::zeros((n, n));
        self.add_mode(&self.modes[m], 1.0, &mut command);
        out.assign(&self.surface(&command));
    }
}

/// The DM that turns mode coefficients into a phase: the paper's perfect Fourier synthesiser
/// or an actuator DM that samples the modes.
#[derive(Debug, Clone)]
pub enum CommandSynthesis {
    /// Every mode exactly ([`ModeSynthesis`]).
    Fourier(ModeSynthesis),
    /// The modes sampled by an actuator DM ([`ActuatorModes`]).
    Actuator(ActuatorModes),
}

impl CommandSynthesis {
    /// Buffers for [`CommandSynthesis::phase_into`].
    pub fn make_scratch(&self) -> (Vec<f64>, Vec<f64>) {
        match self {
            Self::Fourier(s) => s.make_scratch(),
            Self::Actuator(_) => (Vec::new(), Vec::new()),
        }
    }

    /// The DM phase of `coefficients` (one per mode) into `out`.
    pub fn phase_into(
        &self,
        coefficients: &[f64],
        scratch: &mut (Vec<f64>, Vec<f64>),
        out: &mut Array2<f64>,
    ) -> Result<()> {
        match self {
            Self::Fourier(s) => s.phase_into(coefficients, scratch, out),
            Self::Actuator(a) => a.phase_into(coefficients, out),
        }
    }
}
