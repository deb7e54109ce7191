//! The DM's mode space as phase maps: [`PhaseModes`], the phase `phi_m` (radians per unit
//! coefficient) of every mode `m` on the entrance grid, so that a command `c` makes the DM
//! phase `phi(c) = sum_m c_m phi_m`.
//!
//! The model needs three things of a mode set: one mode's map ([`PhaseModes::mode_into`], one
//! per Jacobian column), the combination `phi(c)` ([`PhaseModes::combine_into`], the entrance
//! field of a command) and the transpose `<phi_m, map> = sum_x phi_m(x) map(x)` for every `m`
//! ([`PhaseModes::transpose_into`], the last step of the adjoint product `J^T v`).
//!
//! **Memory.** A big set is never stored as full maps: 944 modes on a 1012^2 grid would be
//! 7.7 GB. The Fourier set keeps one row of exponentials per distinct `fx` and per distinct
//! `fy` (16 n bytes each) and makes a map on demand into the caller's buffer (one per thread); the
//! actuator set makes it from its actuator commands. Only [`ModeMaps`] holds maps, for small
//! sets and tests.
//!
//! Implementations: [`ModeMaps`] (explicit maps), [`FourierPhaseModes`] (a
//! [`dm::FourierModeSet`] on a grid, the set's own `sin / cos(2 pi f . x)` convention at a
//! mode amplitude) and [`ActuatorPhaseModes`] (a [`dm::ActuatorModes`] on a grid: the modes as
//! the actuator DM makes them).

use crate::error::{check_len, Error, Result};
use dm::{ActuatorModes, FourierModeSet, Quadrature};
use ndarray::Array2;
use num_complex::Complex64;
use optics_core::error::check_finite;
use optics_core::Grid;
use rayon::prelude::*;

/// A set of DM modes as phase maps on one grid (module docs).
pub trait PhaseModes: Send + Sync {
    /// Number of modes (the length of a command).
    fn len(&self) -> usize;

    /// `true` for a set of no modes.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The grid the maps live on (the model's entrance grid).
    fn grid(&self) -> &Grid;

    /// The phase map of mode `m` (radians per unit coefficient) into `out` (`n x n` of the
    /// grid). Errors for a mode beyond the set or a map of another shape.
    fn mode_into(&self, m: usize, out: &mut Array2<f64>) -> Result<()>;

    /// `coefficients[m] = <phi_m, map> = sum_x phi_m(x) map(x)` for every mode (the transpose
    /// of the combination). The default makes each mode's map with
    /// [`PhaseModes::mode_into`], modes in parallel with one map buffer per task; each
    /// coefficient is one sequential sum, so the bytes do not depend on the thread count.
    fn transpose_into(&self, map: &Array2<f64>, coefficients: &mut [f64]) -> Result<()> {
        let n = self.grid().n();
        check_len("map", n * n, map.len())?;
        check_len("mode coefficients", self.len(), coefficients.len())?;
        coefficients
            .par_iter_mut()
            .enumerate()
            .with_min_len(4)
            .try_for_each_init(
                || Array2::<f64>::zeros((n, n)),
                |buffer, (m, coefficient)| {
                    self.mode_into(m, buffer)?;
                    *coefficient = buffer.iter().zip(map.iter()).map(|(p, v)| p * v).sum();
                    Ok(())
                },
            )
    }

    /// The DM phase `phi(c) = sum_m c_m phi_m` into `out` (`n x n`). The default adds the
    /// modes' maps one at a time (one extra map buffer); sets with a faster synthesis
    /// override it.
    fn combine_into(&self, coefficients: &[f64], out: &mut Array2<f64>) -> Result<()> {
        let n = self.grid().n();
        check_len("mode coefficients", self.len(), coefficients.len())?;
        check_len("phase map", n * n, out.len())?;
        out.fill(0.0);
        let mut buffer = Array2::<f64>::zeros((n, n));
        for (m, &c) in coefficients.iter().enumerate() {
            if c != 0.0 {
                self.mode_into(m, &mut buffer)?;
                out.scaled_add(c, &buffer);
            }
        }
        Ok(())
    }
}

/// Checks a mode index and the shape of a map buffer for [`PhaseModes::mode_into`].
fn check_mode(m: usize, modes: usize, grid: &Grid, out: &Array2<f64>) -> Result<()> {
    if m >= modes {
        return Err(Error::ModeOutOfRange { mode: m, modes });
    }
    check_len("phase map", grid.n() * grid.n(), out.len())?;
    if out.nrows() != grid.n() {
        return Err(Error::Shape {
            what: "phase map rows",
            expected: grid.n(),
            found: out.nrows(),
        });
    }
    Ok(())
}

/// Explicit phase maps, one per mode, on one grid (small sets and tests).
#[derive(Debug, Clone)]
pub struct ModeMaps {
    grid: Grid,
    maps: Vec<Array2<f64>>,
}

impl ModeMaps {
    /// The maps (each `n x n` of `grid`, finite; at least one).
    pub fn new(grid: Grid, maps: Vec<Array2<f64>>) -> Result<Self> {
        if maps.is_empty() {
            return Err(Error::Shape {
                what: "mode maps (at least one mode)",
                expected: 1,
                found: 0,
            });
        }
        for map in &maps {
            if map.dim() != (grid.n(), grid.n()) {
                return Err(Error::Shape {
                    what: "mode map (n x n of the grid)",
                    expected: grid.n() * grid.n(),
                    found: map.len(),
                });
            }
            if let Some(v) = map.iter().find(|v| !v.is_finite()) {
                check_finite("mode map", *v)?;
            }
        }
        Ok(Self { grid, maps })
    }

    /// The maps.
    pub fn maps(&self) -> &[Array2<f64>] {
        &self.maps
    }
}

impl PhaseModes for ModeMaps {
    fn len(&self) -> usize {
        self.maps.len()
    }

    fn grid(&self) -> &Grid {
        &self.grid
    }

    fn mode_into(&self, m: usize, out: &mut Array2<f64>) -> Result<()> {
        check_mode(m, self.maps.len(), &self.grid, out)?;
        out.assign(&self.maps[m]);
        Ok(())
    }
}

/// A [`FourierModeSet`] on a grid at a mode amplitude: `phi_m = amplitude sin / cos(2 pi f_m .
/// x)` with `x` from the pupil centre, the set's own convention ([`dm::FourierMode::phase_map`],
/// which this equals bit for bit at amplitude 1). It keeps `exp(2 pi i fx x)` per mode and
/// `exp(2 pi i fy y)` per distinct `fy` (module docs: no maps stored).
#[derive(Debug, Clone)]
pub struct FourierPhaseModes {
    set: FourierModeSet,
    grid: Grid,
    amplitude: f64,
    /// Per mode: its `fx` group, its `fy` group and whether it is a sine.
    modes: Vec<(usize, usize, bool)>,
    /// Per distinct `fx`, `exp(2 pi i fx x)` on the grid's columns (`groups x n`).
    along_x: Vec<Complex64>,
    /// Per distinct `fy`, `exp(2 pi i fy y)` on the grid's rows (`groups x n`).
    along_y: Vec<Complex64>,
}

/// The index of `value` in `seen`, appending it (and its exponentials) when new.
fn group_of(
    seen: &mut Vec<f64>,
    value: f64,
    exponentials: &mut Vec<Complex64>,
    make: impl FnOnce() -> Vec<Complex64>,
) -> usize {
    match seen.iter().position(|v| *v == value) {
        Some(g) => g,
        None => {
            seen.push(value);
            exponentials.extend(make());
            seen.len() - 1
        }
    }
}

impl FourierPhaseModes {
    /// The modes of `set` on `grid`, `amplitude_rad` radians of phase per unit coefficient
    /// (finite, non-zero; the set must not be empty).
    pub fn new(set: FourierModeSet, grid: Grid, amplitude_rad: f64) -> Result<Self> {
        optics_core::error::check(
            "mode amplitude",
            amplitude_rad,
            amplitude_rad.is_finite() && amplitude_rad != 0.0,
            "finite and non-zero radians",
        )?;
        if set.is_empty() {
            return Err(Error::Shape {
                what: "Fourier mode set (at least one mode)",
                expected: 1,
                found: 0,
            });
        }
        let (mut fxs, mut fys) = (Vec::new(), Vec::new());
        let (mut along_x, mut along_y) = (Vec::new(), Vec::new());
        let mut modes = Vec::with_capacity(set.len());
        for mode in set.modes() {
            let gx = group_of(&mut fxs, mode.fx, &mut along_x, || {
                mode.exponentials(&grid, true)
            });
            let gy = group_of(&mut fys, mode.fy, &mut along_y, || {
                mode.exponentials(&grid, false)
            });
            modes.push((gx, gy, mode.quadrature == Quadrature::Sin));
        }
        Ok(Self {
            set,
            grid,
            amplitude: amplitude_rad,
            modes,
            along_x,
            along_y,
        })
    }

    /// The mode set.
    pub fn set(&self) -> &FourierModeSet {
        &self.set
    }

    /// Radians of phase per unit coefficient.
    pub fn amplitude(&self) -> f64 {
        self.amplitude
    }
}

impl PhaseModes for FourierPhaseModes {
    fn len(&self) -> usize {
        self.modes.len()
    }

    fn grid(&self) -> &Grid {
        &self.grid
    }

    fn mode_into(&self, m: usize, out: &mut Array2<f64>) -> Result<()> {
        check_mode(m, self.modes.len(), &self.grid, out)?;
        let n = self.grid.n();
        let (gx, gy, sine) = self.modes[m];
        let along_x = &self.along_x[gx * n..(gx + 1) * n];
        let along_y = &self.along_y[gy * n..(gy + 1) * n];
        for (row, ey) in out.rows_mut().into_iter().zip(along_y) {
            for (v, ex) in row.into_iter().zip(along_x) {
                let z = ey * ex;
                *v = self.amplitude * if sine { z.im } else { z.re };
            }
        }
        Ok(())
    }

    /// Separable: `<phi_m, h> = a Im / Re(sum_y e^{2 pi i fy y} sum_x e^{2 pi i fx x} h(x,
    /// y))`, so the inner sums over x are made once per distinct `fx` (in parallel, one
    /// sequential sum each: the same bytes for any thread count) and each mode costs one sum
    /// over y: `n_fx n^2 + modes n` products instead of `modes n^2`.
    fn transpose_into(&self, map: &Array2<f64>, coefficients: &mut [f64]) -> Result<()> {
        let n = self.grid.n();
        check_len("map", n * n, map.len())?;
        check_len("mode coefficients", self.len(), coefficients.len())?;
        let groups = self.along_x.len() / n;
        let mut row_sums = vec![Complex64::new(0.0, 0.0); groups * n];
        row_sums
            .par_chunks_mut(n)
            .enumerate()
            .for_each(|(g, sums)| {
                let along_x = &self.along_x[g * n..(g + 1) * n];
                for (sum, row) in sums.iter_mut().zip(map.rows()) {
                    *sum = row.iter().zip(along_x).map(|(h, e)| e * *h).sum();
                }
            });
        for (coefficient, &(gx, gy, sine)) in coefficients.iter_mut().zip(&self.modes) {
            let along_y = &self.along_y[gy * n..(gy + 1) * n];
            let sums = &row_sums[gx * n..(gx + 1) * n];
            let z: Complex64 = along_y.iter().zip(sums).map(|(e, s)| e * s).sum();
            *coefficient = self.amplitude * if sine { z.im } else { z.re };
        }
        Ok(())
    }

    /// Separable synthesis (the set's own [`FourierModeSet::phase`] sum, with the cached
    /// exponentials): `phi = Re sum_fy e^{2 pi i fy y} X_fy(x)`, `X_fy = sum_{modes at fy} w_m
    /// e^{2 pi i fx x}`, `w = a c` for a cosine and `-i a c` for a sine; rows in parallel, each
    /// summed over the `fy` groups in one order (the same bytes for any thread count).
    fn combine_into(&self, coefficients: &[f64], out: &mut Array2<f64>) -> Result<()> {
        let n = self.grid.n();
        check_len("mode coefficients", self.len(), coefficients.len())?;
        check_len("phase map", n * n, out.len())?;
        if let Some(v) = coefficients.iter().find(|v| !v.is_finite()) {
            check_finite("mode coefficients", *v)?;
        }
        let groups = self.along_y.len() / n;
        let mut along_x_sums = vec![Complex64::new(0.0, 0.0); groups * n];
        for (&c, &(gx, gy, sine)) in coefficients.iter().zip(&self.modes) {
            if c == 0.0 {
                continue;
            }
            let weight = if sine {
                Complex64::new(0.0, -c * self.amplitude)
            } else {
                Complex64::new(c * self.amplitude, 0.0)
            };
            let along_x = &self.along_x[gx * n..(gx + 1) * n];
            for (sum, e) in along_x_sums[gy * n..(gy + 1) * n].iter_mut().zip(along_x) {
                *sum += weight * e;
            }
        }
        let along_y = &self.along_y;
        out.axis_iter_mut(ndarray::Axis(0))
            .into_par_iter()
            .enumerate()
            .for_each(|(r, mut row)| {
                row.fill(0.0);
                for (g, sums) in along_x_sums.chunks_exact(n).enumerate() {
                    let ey = along_y[g * n + r];
                    for (v, x) in row.iter_mut().zip(sums) {
                        *v += ey.re * x.re - ey.im * x.im;
                    }
                }
            });
        Ok(())
    }
}

/// A [`dm::ActuatorModes`] on its grid: `phi_m` is the phase per unit coefficient that
/// [`ActuatorModes::phase_into`] makes (its reference amplitude included), computed per mode
/// from the mode's actuator commands ([`ActuatorModes::mode_phase_into`], scaled by the
/// amplitude). The amplitude is read back from the set at construction, so the model's
/// command means what the set's `phase_into` means.
#[derive(Debug, Clone)]
pub struct ActuatorPhaseModes {
    modes: ActuatorModes,
    grid: Grid,
    amplitude: f64,
    /// `P x N`: the normalised influence `g(y_i - y_r)` of actuator row (or column) `r` at
    /// grid row (or column) `i`, read back from the set's surfaces (the transpose's factor).
    influence: Array2<f64>,
}

/// The set's one-dimensional influence `g` (`P x N`), read back from its surfaces: the
/// surface of the single-actuator command `e_{r, c}` is `g[:, r] g[:, c]^T`, so with a
/// central column `c0` and the grid sample `j0` where `g[j0, c0]` peaks, `g[:, r] =
/// surface(e_{r, c0})[:, j0] / g[j0, c0]` and `g[j0, c0] = sqrt(surface(e_{c0, c0})[j0,
/// j0])` (the Gaussian influence is positive). `N + 1` surfaces, once.
fn influence_of(modes: &ActuatorModes, p: usize) -> Array2<f64> {
    let n = modes.n_act();
    let centre = n / 2;
    let poke = |r: usize| {
        let mut command = Array2::zeros((n, n));
        command[[r, centre]] = 1.0;
        modes.surface(&command)
    };
    let own = poke(centre);
    let (peak_at, peak) =
        (0..p).map(|j| (j, own[[j, j]])).fold(
            (0, 0.0),
            |best, (j, v)| if v > best.1 { (j, v) } else { best },
        );
    let scale = peak.max(0.0).sqrt();
    let mut influence = Array2::zeros((p, n));
    if scale > 0.0 {
        for r in 0..n {
            let surface = poke(r);
            for i in 0..p {
                influence[[i, r]] = surface[[i, peak_at]] / scale;
            }
        }
    }
    influence
}

impl ActuatorPhaseModes {
    /// The modes of `modes` on `grid` (the grid the set was built for; at least one mode and
    /// a non-zero first mode on the grid).
    pub fn new(modes: ActuatorModes, grid: Grid) -> Result<Self> {
        if modes.is_empty() {
            return Err(Error::Shape {
                what: "actuator mode set (at least one mode)",
                expected: 1,
                found: 0,
            });
        }
        let n = grid.n();
        // phase_into checks the grid's size; the unit command of mode 0 against the
        // unit-amplitude map gives the set's amplitude (a least-squares ratio, exact up to
        // rounding since the two differ by that factor only).
        let mut commanded = Array2::zeros((n, n));
        let mut unit_command = vec![0.0; modes.len()];
        unit_command[0] = 1.0;
        modes.phase_into(&unit_command, &mut commanded)?;
        let mut unit = Array2::zeros((n, n));
        modes.mode_phase_into(0, &mut unit);
        let norm: f64 = unit.iter().map(|v| v * v).sum();
        let amplitude = if norm > 0.0 {
            commanded.iter().zip(&unit).map(|(a, b)| a * b).sum::<f64>() / norm
        } else {
            0.0
        };
        optics_core::error::check(
            "actuator mode amplitude",
            amplitude,
            amplitude.is_finite() && amplitude != 0.0,
            "finite and non-zero radians (mode 0 must reach the grid)",
        )?;
        let influence = influence_of(&modes, n);
        Ok(Self {
            modes,
            grid,
            amplitude,
            influence,
        })
    }

    /// The actuator mode set.
    pub fn modes(&self) -> &ActuatorModes {
        &self.modes
    }

    /// Radians of phase per unit coefficient (the set's reference amplitude).
    pub fn amplitude(&self) -> f64 {
        self.amplitude
    }
}

impl PhaseModes for ActuatorPhaseModes {
    fn len(&self) -> usize {
        self.modes.len()
    }

    fn grid(&self) -> &Grid {
        &self.grid
    }

    fn mode_into(&self, m: usize, out: &mut Array2<f64>) -> Result<()> {
        check_mode(m, self.modes.len(), &self.grid, out)?;
        self.modes.mode_phase_into(m, out);
        out.mapv_inplace(|v| v * self.amplitude);
        Ok(())
    }

    /// Through the actuators: `phi_m = g C_m g^T` with `C_m` the mode's actuator commands
    /// ([`ActuatorModes::commands`], amplitude included) and `g` the influence, so `<phi_m,
    /// h> = <C_m, g^T h g>`: one `N x N` reduction of the map (`2 N P^2` products), then `N^2`
    /// per mode, instead of a `P x P` surface per mode. Modes in parallel, one sequential sum
    /// each (the same bytes for any thread count).
    fn transpose_into(&self, map: &Array2<f64>, coefficients: &mut [f64]) -> Result<()> {
        let n = self.grid.n();
        check_len("map", n * n, map.len())?;
        check_len("mode coefficients", self.len(), coefficients.len())?;
        let reduced = self.influence.t().dot(map).dot(&self.influence);
        let modes = self.modes.len();
        coefficients
            .par_iter_mut()
            .enumerate()
            .with_min_len(16)
            .try_for_each_init(
                || vec![0.0; modes],
                |unit, (m, coefficient)| {
                    unit[m] = 1.0;
                    let commands = self.modes.commands(unit);
                    unit[m] = 0.0;
                    *coefficient = commands?
                        .iter()
                        .zip(reduced.iter())
                        .map(|(c, k)| c * k)
                        .sum();
                    Ok::<(), Error>(())
                },
            )
    }

    /// The set's own synthesis ([`ActuatorModes::phase_into`]: one surface of the summed
    /// actuator commands).
    fn combine_into(&self, coefficients: &[f64], out: &mut Array2<f64>) -> Result<()> {
        check_len("mode coefficients", self.len(), coefficients.len())?;
        self.modes.phase_into(coefficients, out)?;
        Ok(())
    }
}
