//! Fourier sine/cosine DM mode sets for the SCC interaction matrix (paper section 3).
//!
//! The paper builds its reference images from "sines and cosines (each with zero phase) at
//! every lambda/D interval within a symmetric half-Nyquist region (offset by 0.5 lambda/D to
//! preserve symmetry)". A [`FourierModeSet`] is that set: spatial frequencies
//!
//! `f = p d + q d_perp`, `p in {o, o + 1, ..., N_act/2 - (1 - o)}`,
//! `q in {-N_act/2 + o, ..., N_act/2 - o}`
//!
//! with `d = (cos theta, sin theta)` the direction of the half plane, `d_perp` its normal and
//! `o` the offset (0.5 in the paper), so a 32x32 DM gives 16 x 32 = 512 frequencies and
//! 1024 modes. Each frequency carries a sine and a cosine of unit phase amplitude,
//!
//! `phi_sin(x, y) = sin(2 pi (fx x + fy y))`, `phi_cos(x, y) = cos(2 pi (fx x + fy y))`,
//!
//! with `x, y` in units of D from the **pupil centre**. With optics-core's Fourier sign, a
//! small phase `a phi` puts its `+1` copy at `+f` lambda/D and its `-1` copy at `-f`, so the
//! sine and cosine of one frequency give both quadratures of the field at `+f`: the set
//! controls amplitude and phase in the half dark hole `f . d > 0` (and its mirror image).
//!
//! **The DM's own Nyquist square.** A DM of `N_act` actuators across makes frequencies with
//! `|fx| < N_act/2` and `|fy| < N_act/2` along *its* axes (the grid's x and y), whatever the
//! half plane's direction: for a direction that is not a multiple of 90 deg the rotated set's
//! corners fall outside that square (up to `N_act/2 sqrt(2)` cycles per D along an axis,
//! 21.9 for 31 of a 32-actuator DM at 45 deg), and [`FourierModeSet::half_nyquist`] leaves
//! them out. For the axis-aligned directions every mode is inside and the set is unchanged.
//!
//! These are Fourier modes of a perfect DM (no influence functions or fitting error, as the
//! paper's simulation); the DM command is `sum_m c_m a phi_m` with `a` the mode amplitude.

use crate::error::Result;
use ndarray::Array2;
use optics_core::error::{check, ParamError};
use optics_core::Grid;
use std::f64::consts::PI;

/// Sine or cosine.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Quadrature {
    /// `sin(2 pi f . x)`.
    Sin,
    /// `cos(2 pi f . x)`.
    Cos,
}

/// One Fourier mode: a spatial frequency (cycles per D) and a quadrature.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FourierMode {
    /// Frequency along x, cycles per D (its `+1` copy lands at `fx` lambda/D).
    pub fx: f64,
    /// Frequency along y, cycles per D.
    pub fy: f64,
    /// Sine or cosine.
    pub quadrature: Quadrature,
}

impl FourierMode {
    /// The unit-amplitude phase of the mode at pupil coordinates `(x, y)` (D, from the centre).
    #[inline]
    pub fn value(&self, x: f64, y: f64) -> f64 {
        let arg = 2.0 * PI * (self.fx * x + self.fy * y);
        match self.quadrature {
            Quadrature::Sin => arg.sin(),
            Quadrature::Cos => arg.cos(),
        }
    }

    /// `|f|`, cycles per D (= the distance of its copies from the axis, lambda/D).
    pub fn radius(&self) -> f64 {
        self.fx.hypot(self.fy)
    }

    /// The unit-amplitude phase map on `grid` (radians per radian of mode amplitude).
    pub fn phase_map(&self, grid: &Grid) -> Array2<f64> {
        let n = grid.n();
        let (ex, ey) = (
            self.exponentials(grid, true),
            self.exponentials(grid, false),
        );
        Array2::from_shape_fn((n, n), |(r, c)| {
            let z = ey[r] * ex[c];
            match self.quadrature {
                Quadrature::Sin => z.im,
                Quadrature::Cos => z.re,
            }
        })
    }

    /// `exp(2 pi i fx x_c)` per column (`along_x`) or `exp(2 pi i fy y_r)` per row: the mode is
    /// `Im` (sine) or `Re` (cosine) of their outer product, which makes it cheap to generate.
    pub fn exponentials(&self, grid: &Grid, along_x: bool) -> Vec<num_complex::Complex64> {
        let f = if along_x { self.fx } else { self.fy };
        (0..grid.n())
            .map(|i| num_complex::Complex64::from_polar(1.0, 2.0 * PI * f * grid.coord(i)))
            .collect()
    }
}

/// A half-Nyquist set of Fourier modes (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct FourierModeSet {
    n_act: usize,
    direction: f64,
    offset: f64,
    modes: Vec<FourierMode>,
}

impl FourierModeSet {
    /// The half-Nyquist set of a DM with `n_act` actuators across (2 to 256), for the half
    /// plane in the direction `direction_deg` (degrees, counter-clockwise from +x), on a grid of
    /// frequencies offset by `offset` cycles per D (in `[0, 1)`; 0.5 in the paper). Modes are
    /// ordered by frequency (`p` outer, `q` inner), the sine before the cosine of each; the
    /// frequencies outside the DM's own Nyquist square (`|fx|, |fy| < n_act / 2`, module docs)
    /// are left out.
    pub fn half_nyquist(n_act: usize, direction_deg: f64, offset: f64) -> Result<Self> {
        if !(2..=256).contains(&n_act) {
            return Err(ParamError::new("n_act", n_act, "2 to 256 actuators across").into());
        }
        if !direction_deg.is_finite() {
            return Err(ParamError::new("direction", direction_deg, "finite (degrees)").into());
        }
        check(
            "mode offset",
            offset,
            offset.is_finite() && (0.0..1.0).contains(&offset),
            "[0, 1) cycles per D",
        )?;
        let half = n_act as f64 / 2.0;
        let theta = direction_deg.to_radians();
        let (c, s) = (theta.cos(), theta.sin());
        // Along the half-plane direction: strictly positive frequencies below N/2.
        let along: Vec<f64> = (0..)
            .map(|k| k as f64 + offset)
            .skip_while(|p| *p <= 0.0)
            .take_while(|p| *p < half)
            .collect();
        // Across: the symmetric range (-N/2, N/2).
        let across: Vec<f64> = (0..n_act + 1)
            .map(|k| -half + offset + k as f64)
            .filter(|q| *q > -half && *q < half)
            .collect();
        let mut modes = Vec::with_capacity(2 * along.len() * across.len());
        // The DM's Nyquist square in its own axes; the tolerance absorbs the rounding of the
        // rotation at multiples of 90 deg (cos 90 deg = 6e-17), where every mode is inside.
        let inside = |f: f64| f.abs() < half - 1e-9;
        for p in &along {
            for q in &across {
                let fx = p * c - q * s;
                let fy = p * s + q * c;
                if !(inside(fx) && inside(fy)) {
                    continue;
                }
                for quadrature in [Quadrature::Sin, Quadrature::Cos] {
                    modes.push(FourierMode { fx, fy, quadrature });
                }
            }
        }
        Ok(Self {
            n_act,
            direction: direction_deg,
            offset,
            modes,
        })
    }

    /// The same set with only the modes whose frequency satisfies `keep`.
    pub fn filtered(mut self, keep: impl Fn(&FourierMode) -> bool) -> Self {
        self.modes.retain(|m| keep(m));
        self
    }

    /// Actuators across the DM.
    pub fn n_act(&self) -> usize {
        self.n_act
    }

    /// Direction of the half plane, degrees.
    pub fn direction_deg(&self) -> f64 {
        self.direction
    }

    /// Offset of the frequency grid, cycles per D.
    pub fn offset(&self) -> f64 {
        self.offset
    }

    /// The modes.
    pub fn modes(&self) -> &[FourierMode] {
        &self.modes
    }

    /// Number of modes.
    pub fn len(&self) -> usize {
        self.modes.len()
    }

    /// Whether the set is empty.
    pub fn is_empty(&self) -> bool {
        self.modes.is_empty()
    }

    /// The phase `amplitude * sum_m coefficients[m] phi_m` on `grid` (radians when `amplitude`
    /// is the mode amplitude in radians). Errors if the lengths differ or a value is not finite.
    pub fn phase(&self, grid: &Grid, coefficients: &[f64], amplitude: f64) -> Result<Array2<f64>> {
        if coefficients.len() != self.modes.len() {
            return Err(ParamError::new(
                "coefficients",
                coefficients.len(),
                format!("exactly {} values, one per mode", self.modes.len()),
            )
            .into());
        }
        if !amplitude.is_finite() || coefficients.iter().any(|c| !c.is_finite()) {
            return Err(ParamError::new("coefficients", f64::NAN, "finite values").into());
        }
        // phase = Re( sum_f w_f exp(2 pi i fy y) exp(2 pi i fx x) ), w_f = c_cos - i c_sin;
        // grouped by fy, the sum is a product of a (P x n_fy) and an (n_fy x P) matrix:
        // separable for the axis-aligned sets (32 x P^2 products instead of 1024 x P^2).
        let n = grid.n();
        let mut groups: Vec<(f64, Vec<num_complex::Complex64>)> = Vec::new();
        for (m, c) in self.modes.iter().zip(coefficients) {
            if *c == 0.0 {
                continue;
            }
            let w = match m.quadrature {
                Quadrature::Sin => num_complex::Complex64::new(0.0, -c * amplitude),
                Quadrature::Cos => num_complex::Complex64::new(c * amplitude, 0.0),
            };
            let ex = m.exponentials(grid, true);
            let idx = match groups.iter().position(|(fy, _)| *fy == m.fy) {
                Some(i) => i,
                None => {
                    groups.push((m.fy, vec![num_complex::Complex64::default(); n]));
                    groups.len() - 1
                }
            };
            for (g, e) in groups[idx].1.iter_mut().zip(&ex) {
                *g += w * e;
            }
        }
        let ey: Vec<Vec<num_complex::Complex64>> = groups
            .iter()
            .map(|(fy, _)| {
                (0..n)
                    .map(|r| num_complex::Complex64::from_polar(1.0, 2.0 * PI * fy * grid.coord(r)))
                    .collect()
            })
            .collect();
        let mut out = Array2::zeros((n, n));
        for (r, mut row) in out.rows_mut().into_iter().enumerate() {
            for ((_, x), e) in groups.iter().zip(&ey) {
                let ey_r = e[r];
                for (v, xc) in row.iter_mut().zip(x) {
                    *v += (ey_r * xc).re;
                }
            }
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_set_has_1024_modes_in_the_half_plane() {
        let set = FourierModeSet::half_nyquist(32, 0.0, 0.5).unwrap();
        assert_eq!(set.len(), 1024);
        assert!(set
            .modes()
            .iter()
            .all(|m| m.fx > 0.0 && m.fx < 16.0 && m.fy.abs() < 16.0));
        // Offset 0.5: no frequency on the axes, symmetric in fy.
        let sum_fy: f64 = set.modes().iter().map(|m| m.fy).sum();
        assert!(sum_fy.abs() < 1e-9);
        assert!(set
            .modes()
            .iter()
            .all(|m| (m.fx.fract() - 0.5).abs() < 1e-12));
    }

    #[test]
    fn rotated_set_points_along_its_direction() {
        let set = FourierModeSet::half_nyquist(8, 90.0, 0.5).unwrap();
        assert_eq!(set.len(), 2 * 4 * 8);
        assert!(set.modes().iter().all(|m| m.fy > 0.0));
    }

    #[test]
    fn rotated_sets_stay_inside_the_dms_nyquist_square() {
        // At 30 deg the rotated half-Nyquist square reaches 15.5 (cos 30 + sin 30) = 21.2
        // cycles per D along x; the DM makes at most N/2 = 16 along either of its axes.
        for angle in [30.0, 45.0, 131.0] {
            let set = FourierModeSet::half_nyquist(32, angle, 0.5).unwrap();
            assert!(
                set.len() < 1024 && !set.is_empty(),
                "{angle}: {}",
                set.len()
            );
            assert!(
                set.modes()
                    .iter()
                    .all(|m| m.fx.abs() < 16.0 && m.fy.abs() < 16.0),
                "{angle}"
            );
            // Every kept frequency is in the half plane of the direction.
            let (c, s) = (angle.to_radians().cos(), angle.to_radians().sin());
            assert!(set.modes().iter().all(|m| m.fx * c + m.fy * s > 0.0));
            // And nothing the DM can make on the rotated lattice is missing: a brute-force
            // count of the lattice points inside the square (each a sine and a cosine).
            let mut count = 0;
            for i in 0..16 {
                for j in 0..32 {
                    let (p, q) = (i as f64 + 0.5, j as f64 - 15.5);
                    let (fx, fy) = (p * c - q * s, p * s + q * c);
                    count += 2 * usize::from(fx.abs() < 16.0 && fy.abs() < 16.0);
                }
            }
            assert_eq!(set.len(), count, "{angle}");
        }
        // Axis-aligned directions keep the whole set.
        for angle in [0.0, 90.0, 180.0, 270.0] {
            assert_eq!(
                FourierModeSet::half_nyquist(32, angle, 0.5).unwrap().len(),
                1024
            );
        }
    }

    #[test]
    fn phase_sum_matches_mode_maps() {
        let grid = Grid::pupil_across(24).unwrap();
        // A rotated set and the separable (axis-aligned) one: the direct sum of the mode maps.
        type Coefficient = fn(usize) -> f64;
        let cases: [(f64, Coefficient, f64); 2] = [
            (30.0, |i| (i as f64 * 0.37).sin(), 0.2),
            (0.0, |i| (i as f64 * 0.91).cos(), 0.3),
        ];
        for (angle, coefficient, scale) in cases {
            let set = FourierModeSet::half_nyquist(4, angle, 0.5).unwrap();
            let coeffs: Vec<f64> = (0..set.len()).map(coefficient).collect();
            let sum = set.phase(&grid, &coeffs, scale).unwrap();
            let mut direct = Array2::<f64>::zeros((24, 24));
            for (m, c) in set.modes().iter().zip(&coeffs) {
                direct = direct + m.phase_map(&grid) * (scale * c);
            }
            let err = (&sum - &direct).iter().fold(0.0f64, |a, v| a.max(v.abs()));
            assert!(err < 1e-12, "angle {angle}: {err}");
        }
        let set = FourierModeSet::half_nyquist(4, 30.0, 0.5).unwrap();
        let m = set.modes()[3];
        let map = m.phase_map(&grid);
        assert!((map[[5, 7]] - m.value(grid.coord(7), grid.coord(5))).abs() < 1e-12);
    }

    #[test]
    fn bad_parameters_are_rejected() {
        assert!(FourierModeSet::half_nyquist(1, 0.0, 0.5).is_err());
        assert!(FourierModeSet::half_nyquist(32, f64::NAN, 0.5).is_err());
        assert!(FourierModeSet::half_nyquist(32, 0.0, 1.0).is_err());
        let set = FourierModeSet::half_nyquist(4, 0.0, 0.5).unwrap();
        let grid = Grid::pupil_across(8).unwrap();
        assert!(set.phase(&grid, &[1.0], 1.0).is_err());
    }
}
