//! Actuator deformable mirrors with influence functions (paper section 2.3: the lab's 11x11
//! ALPAO DM with 97 actuators in a circular pupil; a 32x32 DM uses the same type).
//!
//! ## Geometry
//! An `N x N` square grid of actuators of pitch `p = D / pupil_diameter_pitches` (units of the
//! pupil diameter D), centred on the pupil: actuator `(row, col)` sits at
//! `x = (col - (N - 1) / 2) p`, `y = (row - (N - 1) / 2) p` from the pupil centre, rows along +y
//! as everywhere in snwfc-rs. An actuator exists (is *active*) when its centre lies inside the
//! pupil disc, `x^2 + y^2 <= (D / 2)^2` (within 1e-9).
//!
//! With the default `pupil_diameter_pitches = N = 11` (actuator centres at `(i + 1/2) D / 11`
//! from the pupil's lower-left corner, so the DM's Nyquist frequency is `N / 2 = 5.5` cycles
//! per aperture), exactly **97** of the 121 grid points fall inside the disc of radius
//! `5.5 p`: rows `|i| = 0, 1, 2, 3, 4, 5` (in pitches from the centre) hold `11, 11, 11, 9, 7, 5`
//! actuators, `11 + 2 (11 + 11 + 9 + 7 + 5) = 97`, the ALPAO DM97 count.
//!
//! ## Influence function and surface
//! Gaussian with inter-actuator coupling `c` (the surface at a neighbour, one pitch away, for a
//! unit poke): `h(r) = exp(ln(c) r^2 / p^2)`; ALPAO quotes about 0.3. The surface is
//! `s(x, y) = sum_k c_k h(|r - r_k|)` (metres); being separable, it is evaluated on any tensor
//! grid of points as `G_y C G_x^T` with the `N x N` command matrix `C`, `O(N P^2)`.
//!
//! ## Surface to phase
//! Reflective: the wavefront phase is `4 pi s / lambda` ([`crate::surface_to_phase`]).
//!
//! ## Stroke
//! Each command is limited to `|c_k| <= max_stroke` (metres of surface); beyond it the DM either
//! refuses the command with an error naming the actuator ([`StrokePolicy::Error`]) or clips it
//! and reports how many actuators were clipped ([`StrokePolicy::Clip`]).

use crate::error::Result;
use crate::sine::{SineWave, SineWaveSet};
use ndarray::{Array1, Array2};
use optics_core::error::{check, ParamError};
use optics_core::Grid;

/// Largest actuator grid side accepted.
pub const MAX_ACTUATORS_ACROSS: usize = 128;

/// What the DM does with a command beyond its stroke.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StrokePolicy {
    /// Refuse the whole command with [`crate::Error::Param`] naming the first offending actuator.
    Error,
    /// Clip each command to `+-max_stroke` and report the count in [`StrokeReport`].
    Clip,
}

/// Parameters of an [`ActuatorDm`]; the default is the lab's ALPAO DM97.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActuatorDmConfig {
    /// Actuators along each side of the square grid (11 for the DM97).
    pub actuators_across: usize,
    /// Pupil diameter in actuator pitches (11 for the DM97: Nyquist 5.5 cpa).
    pub pupil_diameter_pitches: f64,
    /// Gaussian influence at one pitch from a unit poke, in (0, 1) (about 0.3 for ALPAO).
    pub coupling: f64,
    /// Largest command magnitude, metres of surface (> 0).
    pub max_stroke: f64,
    /// What to do beyond `max_stroke`.
    pub stroke_policy: StrokePolicy,
}

impl Default for ActuatorDmConfig {
    /// The ALPAO DM97 of the paper's lab: 11 x 11 grid, pupil of 11 pitches (97 actuators),
    /// coupling 0.3, stroke +-10 um of surface, clipping.
    fn default() -> Self {
        Self {
            actuators_across: 11,
            pupil_diameter_pitches: 11.0,
            coupling: 0.3,
            max_stroke: 10e-6,
            stroke_policy: StrokePolicy::Clip,
        }
    }
}

/// What [`ActuatorDm::set_commands`] did about the stroke limit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct StrokeReport {
    /// Number of actuators clipped to `+-max_stroke` (0 with [`StrokePolicy::Error`]).
    pub clipped: usize,
}

/// One fitted sine wave: the projection of a phase map onto a requested wave of eq. 5.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SineFit {
    /// Achieved semi-amplitude `a` (radians of phase when the map is a phase).
    pub amplitude: f64,
    /// Achieved phase `phi` of eq. 5 (radians, wrapped near the requested phase).
    pub phase: f64,
}

/// An `N x N` actuator DM with Gaussian influence functions; only actuators whose centre lies
/// inside the pupil exist.
#[derive(Debug, Clone)]
pub struct ActuatorDm {
    config: ActuatorDmConfig,
    pitch: f64,
    /// `ln(c) / p^2` (negative): the Gaussian's exponent per D^2.
    exponent: f64,
    /// `(row, col)` on the actuator grid of each active actuator, row-major from the bottom.
    grid_index: Vec<(usize, usize)>,
    /// Active-actuator index of each grid point (`None` outside the pupil).
    active: Vec<Option<usize>>,
    commands: Vec<f64>,
}

impl ActuatorDm {
    /// A DM from its parameters, validated (every parameter names its allowed range; a
    /// geometry that leaves no actuator inside the pupil is an error).
    pub fn new(config: ActuatorDmConfig) -> Result<Self> {
        let n = config.actuators_across;
        if !(1..=MAX_ACTUATORS_ACROSS).contains(&n) {
            return Err(ParamError::new(
                "actuators_across",
                n,
                format!("an integer in [1, {MAX_ACTUATORS_ACROSS}]"),
            )
            .into());
        }
        let d = config.pupil_diameter_pitches;
        if !(d.is_finite() && d > 0.0 && d <= 4.0 * MAX_ACTUATORS_ACROSS as f64) {
            return Err(ParamError::new(
                "pupil_diameter_pitches",
                d,
                format!("finite, in (0, {}]", 4 * MAX_ACTUATORS_ACROSS),
            )
            .into());
        }
        let c = config.coupling;
        check(
            "coupling",
            c,
            c.is_finite() && c > 0.0 && c < 1.0,
            "finite, in (0, 1)",
        )?;
        check(
            "max_stroke",
            config.max_stroke,
            config.max_stroke.is_finite() && config.max_stroke > 0.0,
            "finite and > 0 (metres of surface)",
        )?;
        let pitch = 1.0 / d;
        let mut grid_index = Vec::new();
        let mut active = vec![None; n * n];
        let r2 = 0.25 * (1.0 + 1e-9);
        for row in 0..n {
            for col in 0..n {
                let (x, y) = (Self::axis(n, pitch, col), Self::axis(n, pitch, row));
                if x * x + y * y <= r2 {
                    active[row * n + col] = Some(grid_index.len());
                    grid_index.push((row, col));
                }
            }
        }
        if grid_index.is_empty() {
            return Err(ParamError::new(
                "pupil_diameter_pitches",
                d,
                format!(
                    "a pupil that contains at least one actuator centre of the {n}x{n} grid \
                     (none lies within D/2 of the pupil centre)"
                ),
            )
            .into());
        }
        Ok(Self {
            config,
            pitch,
            exponent: c.ln() / (pitch * pitch),
            commands: vec![0.0; grid_index.len()],
            grid_index,
            active,
        })
    }

    /// The lab's ALPAO DM97 ([`ActuatorDmConfig::default`]).
    pub fn alpao_dm97() -> Self {
        Self::new(ActuatorDmConfig::default()).expect("the default DM97 geometry is valid")
    }

    fn axis(n: usize, pitch: f64, i: usize) -> f64 {
        (i as f64 - (n as f64 - 1.0) / 2.0) * pitch
    }

    /// The parameters.
    pub fn config(&self) -> &ActuatorDmConfig {
        &self.config
    }

    /// Number of actuators (inside the pupil): 97 for the DM97.
    pub fn n_actuators(&self) -> usize {
        self.grid_index.len()
    }

    /// Actuators along a side of the grid.
    pub fn actuators_across(&self) -> usize {
        self.config.actuators_across
    }

    /// Actuator pitch in units of D.
    pub fn pitch(&self) -> f64 {
        self.pitch
    }

    /// The DM's Nyquist frequency, `pupil_diameter_pitches / 2` cycles per aperture.
    pub fn nyquist_cpa(&self) -> f64 {
        0.5 * self.config.pupil_diameter_pitches
    }

    /// Errors with [`crate::Error::AboveNyquist`] if the wave is at or beyond the DM's Nyquist
    /// limit.
    pub fn check_sine(&self, wave: &SineWave) -> Result<()> {
        let n = self.config.actuators_across;
        wave.check_nyquist(self.nyquist_cpa(), &format!("the {n}x{n}-actuator DM"))
    }

    /// Checks every wave of a set ([`ActuatorDm::check_sine`]).
    pub fn check_sines(&self, set: &SineWaveSet) -> Result<()> {
        set.waves().iter().try_for_each(|w| self.check_sine(w))
    }

    /// Position `(x, y)` of active actuator `k` from the pupil centre, units of D.
    pub fn position(&self, k: usize) -> (f64, f64) {
        let (row, col) = self.grid_index[k];
        let n = self.config.actuators_across;
        (
            Self::axis(n, self.pitch, col),
            Self::axis(n, self.pitch, row),
        )
    }

    /// `(row, col)` on the actuator grid of active actuator `k`.
    pub fn grid_index(&self, k: usize) -> (usize, usize) {
        self.grid_index[k]
    }

    /// The current commands, metres of surface, one per active actuator.
    pub fn commands(&self) -> &[f64] {
        &self.commands
    }

    /// Sets all commands (metres of surface), applying the stroke policy.
    pub fn set_commands(&mut self, commands: &[f64]) -> Result<StrokeReport> {
        if commands.len() != self.n_actuators() {
            return Err(ParamError::new(
                "number of actuator commands",
                commands.len(),
                format!("exactly {}", self.n_actuators()),
            )
            .into());
        }
        let max = self.config.max_stroke;
        if let Some((k, &v)) = commands.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(
                ParamError::new("actuator command", v, format!("finite (actuator {k})")).into(),
            );
        }
        let mut report = StrokeReport::default();
        match self.config.stroke_policy {
            StrokePolicy::Error => {
                if let Some((k, &v)) = commands.iter().enumerate().find(|(_, v)| v.abs() > max) {
                    return Err(ParamError::new(
                        "actuator command",
                        v,
                        format!("|command| <= max_stroke = {max} m (actuator {k})"),
                    )
                    .into());
                }
                self.commands.copy_from_slice(commands);
            }
            StrokePolicy::Clip => {
                for (c, &v) in self.commands.iter_mut().zip(commands) {
                    if v.abs() > max {
                        report.clipped += 1;
                    }
                    *c = v.clamp(-max, max);
                }
            }
        }
        Ok(report)
    }

    /// Flattens the DM (all commands 0).
    pub fn flatten(&mut self) {
        self.commands.fill(0.0);
    }

    /// The influence of a unit poke at distance `(dx, dy)` (units of D).
    #[inline]
    pub fn influence(&self, dx: f64, dy: f64) -> f64 {
        (self.exponent * (dx * dx + dy * dy)).exp()
    }

    /// The 1-D influence matrix `g[i][j] = exp(ln(c) (t_i - a_j)^2 / p^2)` for points `t_i` (units
    /// of D from the pupil centre) against grid column/row positions `a_j`.
    pub fn influence_1d(&self, coords: &[f64]) -> Array2<f64> {
        let n = self.config.actuators_across;
        Array2::from_shape_fn((coords.len(), n), |(i, j)| {
            let d = coords[i] - Self::axis(n, self.pitch, j);
            (self.exponent * d * d).exp()
        })
    }

    /// The `N x N` command matrix `[row, col]` of `commands` (zeros outside the pupil).
    pub fn command_matrix(&self, commands: &[f64]) -> Array2<f64> {
        let n = self.config.actuators_across;
        let mut m = Array2::zeros((n, n));
        for (k, &(r, c)) in self.grid_index.iter().enumerate() {
            m[[r, c]] = commands[k];
        }
        m
    }

    /// The surface (metres) of `commands` on the tensor grid `ys x xs` (units of D from the pupil
    /// centre), `[row (y), col (x)]`, from precomputed [`ActuatorDm::influence_1d`] matrices.
    pub fn surface_from(
        &self,
        gy: &Array2<f64>,
        gx: &Array2<f64>,
        commands: &[f64],
    ) -> Array2<f64> {
        let c = self.command_matrix(commands);
        gy.dot(&c).dot(&gx.t())
    }

    /// The current surface (metres) on the tensor grid `ys x xs` (units of D from the centre).
    pub fn surface_on(&self, xs: &[f64], ys: &[f64]) -> Array2<f64> {
        self.surface_from(
            &self.influence_1d(ys),
            &self.influence_1d(xs),
            &self.commands,
        )
    }

    /// The current wavefront phase (radians) on a pupil `grid` at `wavelength` (metres):
    /// `4 pi s / lambda` (reflective).
    pub fn phase_map(&self, grid: &Grid, wavelength: f64) -> Array2<f64> {
        let c = grid.coords();
        self.surface_on(&c, &c)
            .mapv(|s| optics_core::units::surface_to_phase(s, wavelength))
    }

    /// Whether grid point `(row, col)` carries an actuator.
    pub fn is_active(&self, row: usize, col: usize) -> bool {
        let n = self.config.actuators_across;
        row < n && col < n && self.active[row * n + col].is_some()
    }
}

/// Least-squares projection of a `phase` map (on `grid`, weighted by `weight`, e.g. the grey
/// pupil) onto the sine waves of `set`: fits `sum_w (A_w sin t_w + B_w cos t_w) + piston`
/// jointly, where `t_w` is the requested argument of wave `w` (its phase included), and
/// returns each wave's achieved amplitude `sqrt(A^2 + B^2)` and phase `phi_w + atan2(-B, A)`
/// (so a perfect map returns the request). Grid coordinates are converted to the set's origin.
pub fn fit_sines(
    grid: &Grid,
    weight: &Array2<f64>,
    phase: &Array2<f64>,
    set: &SineWaveSet,
) -> Result<Vec<SineFit>> {
    let n = grid.n();
    if weight.dim() != (n, n) || phase.dim() != (n, n) {
        return Err(
            ParamError::new("map size", phase.nrows(), format!("{n} x {n} (the grid)")).into(),
        );
    }
    let nw = set.waves().len();
    let m = 2 * nw + 1;
    let off = set.origin().offset();
    let mut normal = Array2::<f64>::zeros((m, m));
    let mut rhs = Array1::<f64>::zeros(m);
    let mut basis = vec![0.0; m];
    for r in 0..n {
        let y = grid.coord(r) + off;
        for c in 0..n {
            let w = weight[[r, c]];
            if w == 0.0 {
                continue;
            }
            let x = grid.coord(c) + off;
            for (i, wave) in set.waves().iter().enumerate() {
                let t = wave.argument(x, y);
                basis[2 * i] = t.sin();
                basis[2 * i + 1] = t.cos();
            }
            basis[m - 1] = 1.0;
            let p = phase[[r, c]];
            for i in 0..m {
                rhs[i] += w * basis[i] * p;
                for j in 0..m {
                    normal[[i, j]] += w * basis[i] * basis[j];
                }
            }
        }
    }
    let coef = solve_small(normal, rhs)?;
    Ok(set
        .waves()
        .iter()
        .enumerate()
        .map(|(i, wave)| {
            let (a, b) = (coef[2 * i], coef[2 * i + 1]);
            let delta = (-b).atan2(a);
            SineFit {
                amplitude: a.hypot(b),
                phase: wave.phase() + delta,
            }
        })
        .collect())
}

/// Gaussian elimination with partial pivoting for the small normal systems of [`fit_sines`].
fn solve_small(mut a: Array2<f64>, mut b: Array1<f64>) -> Result<Vec<f64>> {
    let m = b.len();
    let scale = a.iter().fold(0.0f64, |s, v| s.max(v.abs())).max(1e-300);
    for k in 0..m {
        let p = (k..m)
            .max_by(|&i, &j| a[[i, k]].abs().total_cmp(&a[[j, k]].abs()))
            .unwrap_or(k);
        if a[[p, k]].abs() <= 1e-12 * scale {
            return Err(ParamError::new(
                "sine-wave fit",
                a[[p, k]],
                "distinct, resolvable sine waves over the weighted pupil",
            )
            .into());
        }
        if p != k {
            for j in 0..m {
                a.swap([k, j], [p, j]);
            }
            b.swap(k, p);
        }
        for i in k + 1..m {
            let f = a[[i, k]] / a[[k, k]];
            for j in k..m {
                a[[i, j]] -= f * a[[k, j]];
            }
            b[i] -= f * b[k];
        }
    }
    let mut x = vec![0.0; m];
    for k in (0..m).rev() {
        let s: f64 = (k + 1..m).map(|j| a[[k, j]] * x[j]).sum();
        x[k] = (b[k] - s) / a[[k, k]];
    }
    Ok(x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sine::Origin;
    use crate::Error;

    #[test]
    fn dm97_has_97_actuators_and_nyquist_5_5() {
        let dm = ActuatorDm::alpao_dm97();
        assert_eq!(dm.n_actuators(), 97);
        assert_eq!(dm.nyquist_cpa(), 5.5);
        // The corners of the 11 x 11 grid carry no actuator, the centre row is full.
        assert!(!dm.is_active(0, 0));
        assert!((0..11).all(|c| dm.is_active(5, c)));
        // Symmetric under the eight symmetries of the square.
        for k in 0..dm.n_actuators() {
            let (r, c) = dm.grid_index(k);
            assert!(dm.is_active(10 - r, c) && dm.is_active(c, r));
        }
    }

    #[test]
    fn a_32_across_dm_uses_the_same_type() {
        let dm = ActuatorDm::new(ActuatorDmConfig {
            actuators_across: 32,
            pupil_diameter_pitches: 32.0,
            ..Default::default()
        })
        .unwrap();
        // Lattice points of a 32x32 grid inside the inscribed disc: about pi/4 of 1024.
        let n = dm.n_actuators() as f64;
        assert!(
            (n / 1024.0 - std::f64::consts::FRAC_PI_4).abs() < 0.03,
            "{n}"
        );
        assert_eq!(dm.nyquist_cpa(), 16.0);
    }

    #[test]
    fn bad_geometry_and_parameters_are_errors() {
        let bad = |cfg: ActuatorDmConfig| ActuatorDm::new(cfg).unwrap_err().to_string();
        let d = ActuatorDmConfig::default();
        assert!(bad(ActuatorDmConfig {
            actuators_across: 0,
            ..d
        })
        .contains("actuators_across"));
        let e = bad(ActuatorDmConfig {
            actuators_across: 2,
            pupil_diameter_pitches: 0.5,
            ..d
        });
        assert!(e.contains("at least one actuator"), "{e}");
        assert!(bad(ActuatorDmConfig { coupling: 1.0, ..d }).contains("coupling"));
        assert!(bad(ActuatorDmConfig {
            max_stroke: -1.0,
            ..d
        })
        .contains("max_stroke"));
        let dm = ActuatorDm::alpao_dm97();
        let w = SineWave::new(0.1, 0.0, 5.5, 0.0).unwrap();
        assert!(matches!(dm.check_sine(&w), Err(Error::AboveNyquist { .. })));
        assert!(dm
            .check_sine(&SineWave::new(0.1, 0.0, 5.4, 0.0).unwrap())
            .is_ok());
    }

    #[test]
    fn coupling_is_the_influence_one_pitch_away() {
        let dm = ActuatorDm::alpao_dm97();
        assert!((dm.influence(dm.pitch(), 0.0) - 0.3).abs() < 1e-12);
        assert!((dm.influence(0.0, 0.0) - 1.0).abs() < 1e-15);
    }

    #[test]
    fn stroke_policies() {
        let mut dm = ActuatorDm::alpao_dm97();
        let mut c = vec![0.0; 97];
        c[3] = 2e-5;
        c[7] = -3e-5;
        let r = dm.set_commands(&c).unwrap();
        assert_eq!(r.clipped, 2);
        assert_eq!(dm.commands()[3], 1e-5);
        assert_eq!(dm.commands()[7], -1e-5);
        let mut strict = ActuatorDm::new(ActuatorDmConfig {
            stroke_policy: StrokePolicy::Error,
            ..Default::default()
        })
        .unwrap();
        let e = strict.set_commands(&c).unwrap_err().to_string();
        assert!(e.contains("actuator 3"), "{e}");
        assert!(strict.commands().iter().all(|&v| v == 0.0));
        assert!(dm.set_commands(&[0.0; 3]).is_err());
    }

    #[test]
    fn separable_surface_matches_the_sum_of_influences() {
        let mut dm = ActuatorDm::alpao_dm97();
        let c: Vec<f64> = (0..97)
            .map(|k| ((k * 37 % 11) as f64 - 5.0) * 1e-8)
            .collect();
        dm.set_commands(&c).unwrap();
        let xs = [-0.41, -0.1, 0.0, 0.23, 0.49];
        let ys = [-0.3, 0.05, 0.33];
        let s = dm.surface_on(&xs, &ys);
        for (i, &y) in ys.iter().enumerate() {
            for (j, &x) in xs.iter().enumerate() {
                let direct: f64 = (0..97)
                    .map(|k| {
                        let (ax, ay) = dm.position(k);
                        c[k] * dm.influence(x - ax, y - ay)
                    })
                    .sum();
                assert!((s[[i, j]] - direct).abs() < 1e-20 + 1e-12 * direct.abs());
            }
        }
    }

    #[test]
    fn fit_recovers_a_pure_sine_map() {
        let g = Grid::pupil_across(64).unwrap();
        let w = SineWave::new(0.3, 28.7, 2.95, 0.7).unwrap();
        let set = SineWaveSet::new(vec![w], Origin::Corner);
        let weight = Array2::from_shape_fn((64, 64), |(r, c)| {
            let (x, y) = (g.coord(c), g.coord(r));
            f64::from(x * x + y * y < 0.25)
        });
        let phase = set.phase_map(&g).unwrap() + 0.2;
        let fit = fit_sines(&g, &weight, &phase, &set).unwrap();
        assert!((fit[0].amplitude - 0.3).abs() < 1e-12);
        assert!((fit[0].phase - 0.7).abs() < 1e-12);
    }
}
