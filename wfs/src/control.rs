//! The closed loop of the lab (paper section 2.3): "we apply sine waves to the DM in a closed
//! loop procedure, using the expected SHWFS slopes for the desired sine wave ... After
//! calibrating a flat wavefront with the reference slopes from closing the loop on zeros".
//!
//! - **Interaction matrix** by poking: column `k` is the numeric slopes (eq. 4, edge integrals on
//!   the [`EdgeLattice`]) of the wavefront phase `4 pi s_k / lambda` of actuator `k` poked by
//!   `poke` metres of surface, divided by `poke` (slopes per metre of command).
//! - **Reconstructor**: the `control` crate's regularised least squares through faer's thin SVD
//!   `M = U S V^T` ([`Method::Svd`]): `R = V F(S) U^T` with the filter of a truncated SVD
//!   (`1/s` for `s >= cutoff s_max`, else 0) or of Tikhonov (`s / (s^2 + (lambda s_max)^2)`);
//!   the lab config's cutoff and lambda are relative to `s_max`
//!   ([`Regularisation::truncated_singular`], [`Regularisation::tikhonov_singular`]).
//! - **Integrator** ([`control::Integrator`]): `c <- c - g R e` with
//!   `e = (s_measured - s_reference) - s_target`, the target being the closed-form slopes of
//!   the requested sine waves.
//!
//! Two residuals are reported per iteration: `residual_slope_rms`, the rms of `M R e` (the part
//! of the slope error the DM can correct, which the integrator drives to zero geometrically,
//! `(1 - g)^k` without noise), and `total_residual_slope_rms`, the rms of `e` itself, which
//! tends to the DM's fitting error (a 97-actuator DM cannot make a pure sine). The achieved
//! sine amplitude and phase on the DM ([`ClosedLoop::achieved_sines`]) show the same fitting
//! error in the units of eq. 5.

use crate::error::{Error, Result};
use crate::shack_hartmann::{rms, EdgeLattice, ShackHartmann, Slopes};
use control::{
    CorrectionLoop, Estimator, Integrator, InteractionMatrix, Method, Plant, Reconstructor,
    Regularisation,
};
use dm::{fit_sines, ActuatorDm, SineFit, SineWaveSet};
use ndarray::Array2;
use optics_core::error::check_range;
use optics_core::Grid;
use optics_core::ParamError;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use std::f64::consts::PI;

/// The DM as the sensor sees it: influence functions on the edge lattice, precomputed.
#[derive(Debug, Clone)]
pub struct DmOnSensor {
    sensor: ShackHartmann,
    lattice: EdgeLattice,
    /// Influence of each grid column (and row: the geometry is square) at each lattice line.
    influence: Array2<f64>,
    /// `4 pi / lambda`.
    phase_per_metre: f64,
}

impl DmOnSensor {
    /// Precomputes the influence functions of `dm` on the sensor's edge lattice at `wavelength`
    /// (metres). The DM and sensor share the pupil: lattice corner coordinates `t` are the DM's
    /// centred coordinates `t - 1/2`.
    pub fn new(
        sensor: &ShackHartmann,
        lattice: &EdgeLattice,
        dm: &ActuatorDm,
        wavelength: f64,
    ) -> Result<Self> {
        check_range("wavelength", wavelength, 1e-9, 1e-3)?;
        let coords: Vec<f64> = sensor
            .lattice_coords(lattice)
            .iter()
            .map(|t| t - 0.5)
            .collect();
        Ok(Self {
            sensor: sensor.clone(),
            lattice: *lattice,
            influence: dm.influence_1d(&coords),
            phase_per_metre: 4.0 * PI / wavelength,
        })
    }

    /// The wavefront phase (radians) of `commands` on the edge lattice.
    pub fn phase(&self, dm: &ActuatorDm, commands: &[f64]) -> Array2<f64> {
        let mut p = dm.surface_from(&self.influence, &self.influence, commands);
        p.mapv_inplace(|s| s * self.phase_per_metre);
        p
    }

    /// Noiseless slopes of `commands`, written into `out`.
    pub fn slopes_into(&self, dm: &ActuatorDm, commands: &[f64], out: &mut Slopes) {
        let p = self.phase(dm, commands);
        self.sensor.numeric_slopes_into(&self.lattice, &p, out);
    }

    /// The interaction matrix by poking every actuator by `poke` metres of surface: one
    /// response (`[x..., y...]` slopes per metre of command) per actuator.
    pub fn interaction_matrix(&self, dm: &ActuatorDm, poke: f64) -> Result<InteractionMatrix> {
        check_range("poke", poke, 1e-12, dm.config().max_stroke)?;
        let na = dm.n_actuators();
        let nu = self.sensor.n_used();
        let mut im = InteractionMatrix::zeros(2 * nu, na)?;
        let mut c = vec![0.0; na];
        let mut s = Slopes::zeros(nu);
        for k in 0..na {
            c.fill(0.0);
            c[k] = poke;
            self.slopes_into(dm, &c, &mut s);
            let (x, y) = im.response_mut(k).split_at_mut(nu);
            for i in 0..nu {
                x[i] = s.x[i] / poke;
                y[i] = s.y[i] / poke;
            }
        }
        Ok(im)
    }
}

/// Parameters of the closed loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoopConfig {
    /// Wavelength of the sensor and the DM phase, metres (the lab: 655 nm).
    pub wavelength: f64,
    /// Poke for the interaction matrix, metres of surface.
    pub poke: f64,
    /// Reconstructor regularisation (the SVD path of [`Reconstructor`]).
    pub regularisation: Regularisation,
    /// Integrator gain, in (0, 2) (stable for a well-conditioned loop).
    pub gain: f64,
    /// Gaussian noise per measured slope, radians per D rms (>= 0); 0 for a noiseless sensor.
    pub slope_noise: f64,
    /// Frames averaged for the reference slopes of the flat DM (>= 1).
    pub reference_frames: usize,
    /// Seed of the sensor noise (ChaCha8).
    pub seed: u64,
}

impl Default for LoopConfig {
    /// 655 nm, 10 nm poke, truncated SVD 1e-3, gain 0.5, noiseless, 10 reference frames, seed 1.
    fn default() -> Self {
        Self {
            wavelength: 655e-9,
            poke: 10e-9,
            regularisation: Regularisation::default(),
            gain: 0.5,
            slope_noise: 0.0,
            reference_frames: 10,
            seed: 1,
        }
    }
}

impl LoopConfig {
    /// Validates every parameter (named in the error).
    pub fn validate(&self) -> Result<()> {
        check_range("wavelength", self.wavelength, 1e-9, 1e-3)?;
        check_range("poke", self.poke, 1e-12, 1e-3)?;
        check_range("gain", self.gain, 1e-6, 1.999)?;
        check_range("slope_noise", self.slope_noise, 0.0, 1e6)?;
        if self.reference_frames == 0 || self.reference_frames > 100_000 {
            return Err(ParamError::new(
                "reference_frames",
                self.reference_frames,
                "an integer in [1, 100000]",
            )
            .into());
        }
        Ok(())
    }
}

/// What one run of the loop did.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct LoopReport {
    /// Integrator steps taken.
    pub iterations: usize,
    /// Rms of the correctable slope error `M R e`, rad/D: before each step, then after the last.
    pub residual_slope_rms: Vec<f64>,
    /// Rms of the whole slope error `e` (includes the DM fitting error), same sampling.
    pub total_residual_slope_rms: Vec<f64>,
    /// Actuator clips summed over the steps.
    pub clipped: usize,
}

/// The lab's SHWFS + DM closed loop: control's one correction loop ([`CorrectionLoop`]) with the
/// DM seen by the sensor as its plant ([`LabPlant`]), the reference- and target-subtracted
/// slopes through the reconstructor as its estimator ([`SlopeEstimate`]) and the leak-free
/// [`Integrator`] as its controller.
#[derive(Debug, Clone)]
pub struct ClosedLoop {
    config: LoopConfig,
    sensor: ShackHartmann,
    im: InteractionMatrix,
    plant: LabPlant,
    correction: CorrectionLoop<SlopeEstimate, Integrator>,
    /// The correctable part of the last step's error, `M R e` (made once).
    buf_seen: Vec<f64>,
}

/// The DM as the loop's plant: its commands (metres of surface, clipped to the stroke), and the
/// sensor that sees it (numeric slopes on the edge lattice, plus the sensor noise).
#[derive(Debug, Clone)]
pub struct LabPlant {
    dm: ActuatorDm,
    model: DmOnSensor,
    rng: ChaCha8Rng,
    noise: Option<Normal<f64>>,
    buf_slopes: Slopes,
    buf_command: Vec<f64>,
    clipped: usize,
}

impl LabPlant {
    /// One sensor frame of the current DM into `out` (`[x..., y...]`): numeric slopes plus the
    /// sensor noise (no reference subtracted).
    fn measure_raw_into(&mut self, out: &mut [f64]) {
        self.model
            .slopes_into(&self.dm, self.dm.commands(), &mut self.buf_slopes);
        let nu = self.buf_slopes.x.len();
        out[..nu].copy_from_slice(&self.buf_slopes.x);
        out[nu..].copy_from_slice(&self.buf_slopes.y);
        if let Some(n) = self.noise {
            for s in out.iter_mut() {
                *s += n.sample(&mut self.rng);
            }
        }
    }
}

/// The DM's command is the actuators' (after the stroke's clip); an increment is added to it
/// and the sum set on the DM, the clipped actuators counted.
impl Plant for LabPlant {
    type Error = Error;

    fn modes(&self) -> usize {
        self.dm.n_actuators()
    }

    fn command(&self) -> &[f64] {
        self.dm.commands()
    }

    fn add_command(&mut self, increment: &[f64]) -> Result<()> {
        let now = self.dm.commands();
        for ((c, now), d) in self.buf_command.iter_mut().zip(now).zip(increment) {
            *c = now + d;
        }
        self.clipped += self.dm.set_commands(&self.buf_command)?.clipped;
        Ok(())
    }
}

/// The lab's estimator: a frame's slopes minus the flat DM's reference and the target, through
/// the reconstructor (actuator commands, metres per slope), `e = R ((s - s_ref) - s_target)`.
#[derive(Debug, Clone)]
pub struct SlopeEstimate {
    recon: Reconstructor,
    reference: Vec<f64>,
    target: Vec<f64>,
    /// The last step's slope error `(s - s_ref) - s_target`.
    error: Vec<f64>,
}

impl Estimator<LabPlant> for SlopeEstimate {
    fn len(&self) -> usize {
        self.recon.modes()
    }

    fn estimate(&mut self, plant: &mut LabPlant, _: usize, estimate: &mut [f64]) -> Result<()> {
        plant.measure_raw_into(&mut self.error);
        let (reference, target) = (&self.reference, &self.target);
        for ((a, r), t) in self.error.iter_mut().zip(reference).zip(target) {
            *a -= r;
            *a -= t;
        }
        Ok(self.recon.apply_into(&self.error, estimate)?)
    }
}

impl ClosedLoop {
    /// Builds the loop: interaction matrix by poking, reconstructor, and reference slopes from
    /// the flat DM (averaged over `reference_frames` noisy frames). The DM is left flat.
    pub fn new(
        sensor: &ShackHartmann,
        lattice: &EdgeLattice,
        dm: ActuatorDm,
        config: LoopConfig,
    ) -> Result<Self> {
        config.validate()?;
        let model = DmOnSensor::new(sensor, lattice, &dm, config.wavelength)?;
        let im = model.interaction_matrix(&dm, config.poke)?;
        let recon = Reconstructor::new(&im, config.regularisation, Method::Svd)?;
        let integrator = Integrator::new(config.gain, 0.0)?;
        let noise = if config.slope_noise > 0.0 {
            Some(Normal::new(0.0, config.slope_noise).map_err(|e| {
                ParamError::new(
                    "slope_noise",
                    config.slope_noise,
                    format!("a valid standard deviation ({e})"),
                )
            })?)
        } else {
            None
        };
        let (nm, na) = (2 * sensor.n_used(), dm.n_actuators());
        let mut plant = LabPlant {
            rng: ChaCha8Rng::seed_from_u64(config.seed),
            noise,
            buf_slopes: Slopes::zeros(sensor.n_used()),
            buf_command: vec![0.0; na],
            clipped: 0,
            model,
            dm,
        };
        plant.dm.flatten();
        let mut acc = vec![0.0; nm];
        let mut frame = vec![0.0; nm];
        for _ in 0..config.reference_frames {
            plant.measure_raw_into(&mut frame);
            acc.iter_mut().zip(&frame).for_each(|(a, b)| *a += b);
        }
        let f = config.reference_frames as f64;
        let estimate = SlopeEstimate {
            recon,
            reference: acc.into_iter().map(|a| a / f).collect(),
            target: vec![0.0; nm],
            error: vec![0.0; nm],
        };
        Ok(Self {
            config,
            sensor: sensor.clone(),
            im,
            plant,
            correction: CorrectionLoop::new(estimate, integrator, na, na),
            buf_seen: vec![0.0; nm],
        })
    }

    /// The loop's parameters.
    pub fn config(&self) -> &LoopConfig {
        &self.config
    }

    /// The sensor.
    pub fn sensor(&self) -> &ShackHartmann {
        &self.sensor
    }

    /// The DM in its current state.
    pub fn dm(&self) -> &ActuatorDm {
        &self.plant.dm
    }

    /// Mutable access to the DM (e.g. to flatten it between experiments).
    pub fn dm_mut(&mut self) -> &mut ActuatorDm {
        &mut self.plant.dm
    }

    /// The interaction matrix.
    pub fn interaction_matrix(&self) -> &InteractionMatrix {
        &self.im
    }

    /// The reconstructor (commands in metres per slope).
    pub fn reconstructor(&self) -> &Reconstructor {
        &self.correction.estimator().recon
    }

    /// The reference slopes of the flat DM.
    pub fn reference(&self) -> &[f64] {
        &self.correction.estimator().reference
    }

    /// Target slopes for a sine-wave set: the eq. 4 closed form. Errors if a wave is at or
    /// beyond the DM's Nyquist frequency.
    pub fn target_for(&self, set: &SineWaveSet) -> Result<Vec<f64>> {
        self.plant.dm.check_sines(set)?;
        Ok(self.sensor.closed_form_slopes(set).to_vector())
    }

    /// One sensor frame of the current DM: numeric slopes plus the sensor noise (no reference
    /// subtracted).
    pub fn measure_raw(&mut self) -> Vec<f64> {
        let mut v = vec![0.0; self.reference().len()];
        self.plant.measure_raw_into(&mut v);
        v
    }

    /// Measured slopes minus the reference.
    pub fn measure(&mut self) -> Vec<f64> {
        let mut v = self.measure_raw();
        v.iter_mut()
            .zip(self.reference())
            .for_each(|(a, r)| *a -= r);
        v
    }

    /// One integrator step towards `target` (a vector `[x..., y...]`); returns the rms of the
    /// correctable and of the whole error before the step, and the number of clipped
    /// actuators. No allocation: the buffers are the loop's.
    pub fn step(&mut self, target: &[f64]) -> Result<(f64, f64, usize)> {
        let expected = self.reference().len();
        if target.len() != expected {
            return Err(Error::Shape {
                what: "target slopes",
                expected: format!("{expected}"),
                found: format!("{}", target.len()),
            });
        }
        let estimator = self.correction.estimator_mut();
        estimator.target.copy_from_slice(target);
        self.plant.clipped = 0;
        self.correction.step(&mut self.plant, 1)?;
        let change = self.correction.last_estimate();
        self.im.apply_into(change, &mut self.buf_seen)?;
        let error = &self.correction.estimator().error;
        Ok((rms(&self.buf_seen), rms(error), self.plant.clipped))
    }

    /// Runs `iterations` steps towards `target` from the DM's current state.
    pub fn run(&mut self, target: &[f64], iterations: usize) -> Result<LoopReport> {
        let mut rep = LoopReport::default();
        for _ in 0..iterations {
            let (seen, total, clipped) = self.step(target)?;
            rep.residual_slope_rms.push(seen);
            rep.total_residual_slope_rms.push(total);
            rep.clipped += clipped;
            rep.iterations += 1;
        }
        let (seen, total) = self.residual(target)?;
        rep.residual_slope_rms.push(seen);
        rep.total_residual_slope_rms.push(total);
        Ok(rep)
    }

    /// The noiseless residual of the current DM against `target`: (correctable, whole) rms.
    pub fn residual(&self, target: &[f64]) -> Result<(f64, f64)> {
        let (dm, model) = (&self.plant.dm, &self.plant.model);
        let mut s = Slopes::zeros(self.sensor.n_used());
        model.slopes_into(dm, dm.commands(), &mut s);
        let mut flat = Slopes::zeros(self.sensor.n_used());
        model.slopes_into(dm, &vec![0.0; dm.n_actuators()], &mut flat);
        let e: Vec<f64> = s
            .to_vector()
            .iter()
            .zip(flat.to_vector())
            .zip(target)
            .map(|((a, f), t)| a - f - t)
            .collect();
        let dc = self.reconstructor().apply(&e)?;
        let seen = self.im.apply(&dc)?;
        Ok((rms(&seen), rms(&e)))
    }

    /// The DM's wavefront phase (radians) on a pupil `grid` (centred coordinates).
    pub fn dm_phase(&self, grid: &Grid) -> Array2<f64> {
        self.plant.dm.phase_map(grid, self.config.wavelength)
    }

    /// The achieved amplitude and phase of each wave of `set` on the DM: least-squares
    /// projection of the DM phase on `grid`, weighted by `weight` (the pupil).
    pub fn achieved_sines(
        &self,
        set: &SineWaveSet,
        grid: &Grid,
        weight: &Array2<f64>,
    ) -> Result<Vec<SineFit>> {
        Ok(fit_sines(grid, weight, &self.dm_phase(grid), set)?)
    }
}
