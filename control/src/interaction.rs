//! The interaction matrix `R`: the measurement (slopes, `[Re I-, Im I-]`) of each mode (an
//! actuator poke, a Fourier mode) at unit command, `y = R c` to first order.
//!
//! **Storage: one contiguous response per mode** (mode-major: element `(measurement i,
//! mode m)` at `m * measurements + i`; column-major `measurements x modes`, faer's native
//! layout). Every producer makes one mode at a time (a poke, a mode's linear response, in
//! parallel over modes), so each writes one contiguous slice; the Gram matrix `R^T R` of the
//! least squares is a faer product on the borrowed data without a copy; and `R c` is an axpy
//! per mode that streams the matrix once.

use crate::error::{check_len, Error, Result};

/// The interaction matrix (module docs): `measurements x modes`, one contiguous response per
/// mode.
#[derive(Debug, Clone, PartialEq)]
pub struct InteractionMatrix {
    measurements: usize,
    modes: usize,
    data: Vec<f64>,
}

impl InteractionMatrix {
    /// Wraps mode-major data: `modes` responses of `measurements` values each, back to back.
    pub fn from_responses(measurements: usize, modes: usize, data: Vec<f64>) -> Result<Self> {
        if measurements == 0 || modes == 0 {
            return Err(Error::Shape {
                what: "interaction matrix (measurements and modes must be non-zero)",
                expected: measurements.max(1) * modes.max(1),
                found: data.len(),
            });
        }
        let expected = measurements.checked_mul(modes).ok_or(Error::Shape {
            what: "interaction matrix",
            expected: usize::MAX,
            found: data.len(),
        })?;
        check_len("interaction matrix", expected, data.len())?;
        Ok(Self {
            measurements,
            modes,
            data,
        })
    }

    /// A zero matrix, to be filled one response at a time ([`InteractionMatrix::response_mut`]
    /// or [`InteractionMatrix::responses_mut`]).
    pub fn zeros(measurements: usize, modes: usize) -> Result<Self> {
        let len = measurements.checked_mul(modes).ok_or(Error::Shape {
            what: "interaction matrix",
            expected: usize::MAX,
            found: 0,
        })?;
        Self::from_responses(measurements, modes, vec![0.0; len])
    }

    /// Number of measurements per mode (rows).
    pub fn measurements(&self) -> usize {
        self.measurements
    }

    /// Number of modes (columns).
    pub fn modes(&self) -> usize {
        self.modes
    }

    /// Element `(measurement, mode)`.
    pub fn get(&self, measurement: usize, mode: usize) -> f64 {
        self.data[mode * self.measurements + measurement]
    }

    /// The response of mode `m` (its column).
    pub fn response(&self, m: usize) -> &[f64] {
        &self.data[m * self.measurements..(m + 1) * self.measurements]
    }

    /// The response of mode `m`, to fill.
    pub fn response_mut(&mut self, m: usize) -> &mut [f64] {
        &mut self.data[m * self.measurements..(m + 1) * self.measurements]
    }

    /// All responses, to fill (e.g. with `par_chunks_mut(measurements)`, one task per mode).
    pub fn responses_mut(&mut self) -> &mut [f64] {
        &mut self.data
    }

    /// The mode-major data.
    pub fn data(&self) -> &[f64] {
        &self.data
    }

    /// `out = R c` (one axpy per mode, in mode order), without allocating.
    pub fn apply_into(&self, c: &[f64], out: &mut [f64]) -> Result<()> {
        check_len("mode coefficients", self.modes, c.len())?;
        check_len("measurement", self.measurements, out.len())?;
        out.fill(0.0);
        for (cm, col) in c.iter().zip(self.data.chunks_exact(self.measurements)) {
            for (o, r) in out.iter_mut().zip(col) {
                *o += r * cm;
            }
        }
        Ok(())
    }

    /// `R c`, allocated.
    pub fn apply(&self, c: &[f64]) -> Result<Vec<f64>> {
        let mut out = vec![0.0; self.measurements];
        self.apply_into(c, &mut out)?;
        Ok(out)
    }

    /// `diag(w) R`: every response scaled by the per-measurement weights `w`.
    pub fn weighted_rows(&self, w: &[f64]) -> Result<Self> {
        check_len("weights", self.measurements, w.len())?;
        let mut scaled = self.clone();
        for col in scaled.data.chunks_exact_mut(self.measurements) {
            for (v, wi) in col.iter_mut().zip(w) {
                *v *= wi;
            }
        }
        Ok(scaled)
    }
}
