//! Estimators and controllers: the two halves of a wavefront-control loop (HCIPy's
//! `wavefront_control`).
//!
//! - A [`LinearEstimator`] maps a measurement (Shack-Hartmann slopes, the SCC's
//!   `[Re I-, Im I-]`) to a mode-space estimate of the residual (actuator commands,
//!   Fourier-mode coefficients): a [`crate::Reconstructor`], `e = S y`.
//! - A [`Controller`] of the correction loop turns an estimate into the next DM command
//!   increment ([`crate::correction`]). The [`Integrator`] is the
//!   classical leaky integrator `c_{k+1} = (1 - leak) c_k - gain e_k`: with a perfect
//!   estimate of a static aberration and no leak the correctable residual falls as
//!   `(1 - gain)^k`.

use crate::correction::{Controller, Plant};
use crate::error::{check_len, Result};
use optics_core::error::check_range;

/// Maps a measurement to a mode-space estimate linearly (module docs).
pub trait LinearEstimator {
    /// Length of a measurement.
    fn measurements(&self) -> usize;

    /// Length of an estimate (modes or actuators).
    fn modes(&self) -> usize;

    /// Writes the estimate of `measurement` into `estimate` (`modes()` long), without
    /// allocating.
    fn estimate_into(&self, measurement: &[f64], estimate: &mut [f64]) -> Result<()>;
}

/// The leaky integrator `c <- (1 - leak) c - gain e`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Integrator {
    gain: f64,
    leak: f64,
}

impl Integrator {
    /// An integrator with `gain` in (0, 2] (stable for a well-conditioned loop below 2) and
    /// `leak` in [0, 1] (0: a pure integrator).
    pub fn new(gain: f64, leak: f64) -> Result<Self> {
        check_range("gain", gain, f64::MIN_POSITIVE, 2.0)?;
        check_range("leak", leak, 0.0, 1.0)?;
        Ok(Self { gain, leak })
    }

    /// The loop gain.
    pub fn gain(&self) -> f64 {
        self.gain
    }

    /// The leak.
    pub fn leak(&self) -> f64 {
        self.leak
    }

    /// The command change of a leak-free step, in place: `e <- -gain e`. For a loop that
    /// accumulates the command in another space (the SCC adds the phase synthesised from the
    /// increment to its DM map).
    pub fn increment_in_place(&self, estimate: &mut [f64]) {
        for e in estimate {
            *e *= -self.gain;
        }
    }
}

impl Integrator {
    /// Updates `command` in place from the mode-space `estimate` (same length), without
    /// allocating: `c <- (1 - leak) c - gain e`.
    pub fn update(&self, estimate: &[f64], command: &mut [f64]) -> Result<()> {
        check_len("command", estimate.len(), command.len())?;
        let keep = 1.0 - self.leak;
        for (c, e) in command.iter_mut().zip(estimate) {
            *c = keep * *c - self.gain * e;
        }
        Ok(())
    }
}

/// The integrator as a loop controller on a mode-space estimate: the increment
/// `-leak c - gain e` takes the plant's command `c` to `(1 - leak) c - gain e`.
impl<P: Plant> Controller<P> for Integrator {
    fn increment(
        &mut self,
        plant: &P,
        estimate: &[f64],
        increment: &mut [f64],
    ) -> std::result::Result<(), P::Error> {
        let command = plant.command();
        check_len("mode estimate", command.len(), estimate.len())?;
        check_len("DM command increment", command.len(), increment.len())?;
        for ((d, c), e) in increment.iter_mut().zip(command).zip(estimate) {
            *d = -self.leak * c - self.gain * e;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The integrator on a unit plant (`e = c + a`, a static aberration `a`): the residual
    /// falls as `(1 - g)^k` without leak; with a leak it settles at the fixed point
    /// `c* = -g a / (leak + g)`, i.e. a residual `leak a / (leak + g)`.
    #[test]
    fn integrator_residual_on_a_unit_plant() {
        let a = [0.7, -1.3];
        let ctrl = Integrator::new(0.4, 0.0).unwrap();
        let mut c = [0.0; 2];
        let mut e = [0.0; 2];
        for k in 1..=20 {
            for ((e, c), a) in e.iter_mut().zip(&c).zip(&a) {
                *e = c + a;
            }
            ctrl.update(&e, &mut c).unwrap();
            for (c, a) in c.iter().zip(&a) {
                let want = a * 0.6f64.powi(k);
                assert!(((c + a) - want).abs() < 1e-14, "step {k}");
            }
        }
        let leaky = Integrator::new(0.5, 0.1).unwrap();
        let mut c = [0.0; 2];
        for _ in 0..400 {
            for ((e, c), a) in e.iter_mut().zip(&c).zip(&a) {
                *e = c + a;
            }
            leaky.update(&e, &mut c).unwrap();
        }
        for (c, a) in c.iter().zip(&a) {
            assert!((c + a - 0.1 * a / 0.6).abs() < 1e-12);
        }
    }

    #[test]
    fn integrator_checks_its_parameters() {
        assert!(Integrator::new(0.0, 0.0).is_err());
        assert!(Integrator::new(2.5, 0.0).is_err());
        assert!(Integrator::new(1.0, -0.1).is_err());
        assert!(Integrator::new(2.0, 1.0).is_ok());
        let i = Integrator::new(1.0, 0.0).unwrap();
        assert!(i.update(&[1.0], &mut [0.0, 0.0]).is_err());
    }
}
