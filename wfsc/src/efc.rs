//! Electric field conjugation (EFC; Bordé & Traub 2006, Give'on et al. 2007): the DM command
//! increment that cancels the estimated dark-hole field to first order,
//!
//! `dc = -gain argmin |J dc + y|^2 + alpha lambda_max |dc|^2 = -gain (J^T J + alpha lambda_max
//! I)^-1 J^T y`,
//!
//! with `J` the model's Jacobian at the current command ([`crate::LinearModel::jacobian`])
//! and `y = [Re E, Im E]` the estimate. Two solvers of the same problem:
//!
//! - [`Efc`]: the explicit Jacobian and control's stored least-squares solution `S`
//!   ([`control::Reconstructor`], any [`Regularisation`]); an increment is one product
//!   `-gain S y`. The method is the caller's ([`Method`]): [`Method::Svd`] is the accurate
//!   one (condition `kappa(J)`) for small problems; [`Method::NormalEquations`] costs
//!   `modes^2 measurements` instead of an SVD of the tall `2 n_pix x modes` matrix, the right
//!   one for a dark hole of thousands of pixels, at the price of `kappa^2`, which a Tikhonov
//!   `alpha >= 1e-10` bounds by `1e10` (well inside f64). The tests use the SVD: their
//!   matrices are small and their regularisation light.
//! - [`JacobianFreeEfc`]: Tikhonov only, by conjugate gradients on the normal equations
//!   through the matrix-free products (`J p`: one forward propagation, `J^T (J p)`: one
//!   backward; `lambda_max` by power iterations on `J^T J`). It stores no matrix.
//!
//! **Crossover.** The explicit EFC costs, per linearisation, `modes` forward propagations
//! and the factorisation, and holds `2 n_pix modes` f64 twice (the Jacobian and `S`); each
//! increment is then one product. The Jacobian-free EFC holds no matrix and costs
//! `2 (power iterations + CG iterations) + 1` propagations per linearisation and increment.
//! Measured by `benches/jacobian.rs` (2 cores, shared with other builds: +-30% between runs):
//!
//! | model (930 Fourier modes, 12 826 / 12 376 dark-hole values) | perfect, 256 px -> 1024^2 | GPI APLC, 253 px -> 1012^2 |
//! |---|---|---|
//! | one forward / backward propagation | 5.1 / 6.3 ms | 7.8 / 8.2 ms |
//! | `J dc` / `J^T v` | 10.1 / 7.9 ms | 13.8 / 13.2 ms |
//! | Jacobian (`modes` propagations, in parallel) | 4.5 s | 10.2 s |
//! | stored solution (normal equations) | 1.0 s | 1.1 s |
//! | memory of the Jacobian (and again of `S`) | 95 MB | 92 MB |
//!
//! (`J dc` as measured before the Fourier synthesis used its cached exponentials with rows in
//! parallel; since, a busier run gives 1.5 forward propagations for it instead of 2.0.)
//! One CG iteration (`J p`, then `J^T`) is 18 ms (perfect) or 27 ms (APLC); 30 power
//! iterations 0.5 s or 0.8 s. Re-linearising at every iteration, the Jacobian-free solver is
//! the cheaper one while the CG needs fewer than about 275 (perfect) or 385 (APLC)
//! iterations per increment. The CG's count grows with the conditioning, `~sqrt(1 / alpha)`,
//! and with the tolerance: on the 256-mode test case, 29 iterations to a relative residual
//! of 1e-3 (either `alpha`), 204 to 1e-6 at `alpha = 1e-4`, 452 at `alpha = 1e-6`. With a
//! frozen Jacobian the explicit solver wins from its second increment, unless its two
//! matrices do not fit in memory (a 40 000-pixel dark hole with 2 000 modes: 1.3 GB each),
//! where the Jacobian-free one is the only choice.

use crate::error::{check_len, Error, Result};
use crate::model::{LinearModel, Linearisation};
use control::{Controller, Method, Plant, Reconstructor, Regularisation};
use optics_core::error::{check_range, check_size};

/// Checks a loop gain: finite in (0, 2] (a first-order EFC step is stable below 2).
fn check_gain(gain: f64) -> Result<f64> {
    Ok(check_range("gain", gain, f64::MIN_POSITIVE, 2.0)?)
}

/// EFC with the explicit Jacobian (module docs).
#[derive(Debug, Clone)]
pub struct Efc {
    model: LinearModel,
    regularisation: Regularisation,
    method: Method,
    gain: f64,
    reconstructor: Reconstructor,
}

impl Efc {
    /// EFC of `model` linearised at `command`, with `regularisation` (relative to the largest
    /// eigenvalue of `J^T J`), the factorisation `method` and `gain` in (0, 2].
    pub fn new(
        model: LinearModel,
        regularisation: Regularisation,
        method: Method,
        gain: f64,
        command: &[f64],
    ) -> Result<Self> {
        check_gain(gain)?;
        regularisation.validate()?;
        let reconstructor = Reconstructor::new(&model.jacobian(command)?, regularisation, method)?;
        Ok(Self {
            model,
            regularisation,
            method,
            gain,
            reconstructor,
        })
    }

    /// The model.
    pub fn model(&self) -> &LinearModel {
        &self.model
    }

    /// The loop gain.
    pub fn gain(&self) -> f64 {
        self.gain
    }

    /// The stored solution of the current linearisation.
    pub fn reconstructor(&self) -> &Reconstructor {
        &self.reconstructor
    }

    /// Re-linearises at `command`: a new Jacobian and solution.
    pub fn relinearise(&mut self, command: &[f64]) -> Result<()> {
        let jacobian = self.model.jacobian(command)?;
        self.reconstructor = Reconstructor::new(&jacobian, self.regularisation, self.method)?;
        Ok(())
    }

    /// `increment = -gain S estimate`.
    pub fn increment_into(&self, estimate: &[f64], increment: &mut [f64]) -> Result<()> {
        self.reconstructor.apply_into(estimate, increment)?;
        for v in increment.iter_mut() {
            *v *= -self.gain;
        }
        Ok(())
    }
}

impl<P: Plant> Controller<P> for Efc
where
    P::Error: From<Error>,
{
    fn increment(
        &mut self,
        plant: &P,
        estimate: &[f64],
        increment: &mut [f64],
    ) -> std::result::Result<(), P::Error> {
        check_len("DM command", self.model.mode_count(), plant.modes())?;
        Ok(self.increment_into(estimate, increment)?)
    }

    fn recalibrate(&mut self, plant: &P) -> std::result::Result<(), P::Error> {
        check_len("DM command", self.model.mode_count(), plant.modes())?;
        Ok(self.relinearise(plant.command())?)
    }
}

/// The conjugate-gradient settings of [`JacobianFreeEfc`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConjugateGradient {
    /// Stop when `|r| <= tolerance |J^T y|` (finite, in (0, 1)).
    pub tolerance: f64,
    /// At most this many iterations (1 to 100 000; each costs two propagations).
    pub max_iterations: usize,
    /// Power iterations for `lambda_max` of `J^T J` (1 to 10 000; two propagations each).
    pub power_iterations: usize,
}

impl Default for ConjugateGradient {
    /// `1e-10`, 500 iterations, 30 power iterations.
    fn default() -> Self {
        Self {
            tolerance: 1e-10,
            max_iterations: 500,
            power_iterations: 30,
        }
    }
}

impl ConjugateGradient {
    /// Checks the three settings (ranges in the field docs).
    pub fn validate(&self) -> Result<()> {
        optics_core::error::check(
            "conjugate_gradient.tolerance",
            self.tolerance,
            self.tolerance.is_finite() && self.tolerance > 0.0 && self.tolerance < 1.0,
            "finite, in (0, 1)",
        )?;
        check_size(
            "conjugate_gradient.max_iterations",
            self.max_iterations,
            1,
            100_000,
        )?;
        check_size(
            "conjugate_gradient.power_iterations",
            self.power_iterations,
            1,
            10_000,
        )?;
        Ok(())
    }
}

/// The vectors of the conjugate-gradient solve.
#[derive(Debug, Clone)]
struct CgBuffers {
    rhs: Vec<f64>,
    solution: Vec<f64>,
    residual: Vec<f64>,
    direction: Vec<f64>,
    normal_product: Vec<f64>,
    field_product: Vec<f64>,
}

/// `sum left_i right_i`, sequentially (the same bytes on every run).
fn dot(left: &[f64], right: &[f64]) -> f64 {
    left.iter().zip(right).map(|(x, y)| x * y).sum()
}

/// Tikhonov EFC without the Jacobian, by conjugate gradients (module docs).
#[derive(Debug)]
pub struct JacobianFreeEfc {
    linearisation: Linearisation,
    alpha: f64,
    gain: f64,
    settings: ConjugateGradient,
    lambda_max: f64,
    buffers: CgBuffers,
    last_iterations: usize,
    last_relative_residual: f64,
}

impl JacobianFreeEfc {
    /// Jacobian-free EFC of `model` at `command`: Tikhonov `alpha` (finite, >= 0, relative to
    /// `lambda_max` of `J^T J`, estimated by power iterations), `gain` in (0, 2], `settings`.
    pub fn new(
        model: LinearModel,
        alpha: f64,
        gain: f64,
        settings: ConjugateGradient,
        command: &[f64],
    ) -> Result<Self> {
        check_gain(gain)?;
        check_range("regularisation.alpha", alpha, 0.0, f64::MAX)?;
        settings.validate()?;
        let (modes, measurements) = (model.mode_count(), model.measurements());
        let mut solver = Self {
            linearisation: model.linearise(command)?,
            alpha,
            gain,
            settings,
            lambda_max: 0.0,
            buffers: CgBuffers {
                rhs: vec![0.0; modes],
                solution: vec![0.0; modes],
                residual: vec![0.0; modes],
                direction: vec![0.0; modes],
                normal_product: vec![0.0; modes],
                field_product: vec![0.0; measurements],
            },
            last_iterations: 0,
            last_relative_residual: 0.0,
        };
        solver.lambda_max = solver.power_iterations()?;
        Ok(solver)
    }

    /// The estimate of the largest eigenvalue of `J^T J` at the linearisation point.
    pub fn lambda_max(&self) -> f64 {
        self.lambda_max
    }

    /// Conjugate-gradient iterations of the last increment.
    pub fn last_iterations(&self) -> usize {
        self.last_iterations
    }

    /// `|r| / |J^T y|` at the end of the last increment.
    pub fn last_relative_residual(&self) -> f64 {
        self.last_relative_residual
    }

    /// The linearisation.
    pub fn linearisation(&self) -> &Linearisation {
        &self.linearisation
    }

    /// `normal_product = J^T J x` for `x` the CG direction (`of_direction`) or the solution
    /// buffer (the power iterate), through `field_product`.
    fn normal_product(&mut self, of_direction: bool) -> Result<()> {
        let buffers = &mut self.buffers;
        let vector = if of_direction {
            &buffers.direction
        } else {
            &buffers.solution
        };
        self.linearisation
            .product_into(vector, &mut buffers.field_product)?;
        self.linearisation
            .adjoint_product_into(&buffers.field_product, &mut buffers.normal_product)
    }

    /// Rayleigh quotients of `J^T J` on power iterates from a fixed start (an irrational
    /// rotation per mode, so it is not orthogonal to a structured top mode): a lower bound of
    /// `lambda_max` that converges as `(lambda_2 / lambda_1)^(2k)`.
    fn power_iterations(&mut self) -> Result<f64> {
        for (m, v) in self.buffers.solution.iter_mut().enumerate() {
            *v = 1.0 + 0.5 * (m as f64 * 0.618_033_988_749_895).fract();
        }
        let mut lambda = 0.0;
        for _ in 0..self.settings.power_iterations {
            let norm = dot(&self.buffers.solution, &self.buffers.solution).sqrt();
            if norm == 0.0 || !norm.is_finite() {
                break;
            }
            for v in self.buffers.solution.iter_mut() {
                *v /= norm;
            }
            self.normal_product(false)?;
            lambda = dot(&self.buffers.solution, &self.buffers.normal_product);
            self.buffers
                .solution
                .copy_from_slice(&self.buffers.normal_product);
        }
        if lambda.is_nan() || lambda <= 0.0 {
            return Err(control::Error::LinearAlgebra {
                context: "Jacobian-free EFC",
                reason: "J^T J is zero: no mode reaches the dark hole".into(),
            }
            .into());
        }
        Ok(lambda)
    }

    /// Re-linearises at `command` (a new entrance field and `lambda_max`).
    pub fn relinearise(&mut self, command: &[f64]) -> Result<()> {
        self.linearisation = self.linearisation.model().linearise(command)?;
        self.lambda_max = self.power_iterations()?;
        Ok(())
    }

    /// `increment = -gain (J^T J + alpha lambda_max I)^-1 J^T estimate` by conjugate
    /// gradients from zero.
    pub fn increment_into(&mut self, estimate: &[f64], increment: &mut [f64]) -> Result<()> {
        check_len(
            "DM command increment",
            self.buffers.solution.len(),
            increment.len(),
        )?;
        let damping = self.alpha * self.lambda_max;
        let buffers = &mut self.buffers;
        self.linearisation
            .adjoint_product_into(estimate, &mut buffers.rhs)?;
        buffers.solution.fill(0.0);
        buffers.residual.copy_from_slice(&buffers.rhs);
        buffers.direction.copy_from_slice(&buffers.rhs);
        let rhs_norm = dot(&buffers.rhs, &buffers.rhs).sqrt();
        let mut residual_squared = dot(&buffers.residual, &buffers.residual);
        let mut iterations = 0;
        while residual_squared.sqrt() > self.settings.tolerance * rhs_norm
            && iterations < self.settings.max_iterations
        {
            self.normal_product(true)?;
            let buffers = &mut self.buffers;
            // A p = (J^T J + alpha lambda_max I) p.
            for (product, p) in buffers.normal_product.iter_mut().zip(&buffers.direction) {
                *product += damping * p;
            }
            let curvature = dot(&buffers.direction, &buffers.normal_product);
            if curvature <= 0.0 || !curvature.is_finite() {
                break;
            }
            let step = residual_squared / curvature;
            for ((x, r), (p, product)) in buffers
                .solution
                .iter_mut()
                .zip(buffers.residual.iter_mut())
                .zip(buffers.direction.iter().zip(&buffers.normal_product))
            {
                *x += step * p;
                *r -= step * product;
            }
            let next = dot(&buffers.residual, &buffers.residual);
            let beta = next / residual_squared;
            for (p, r) in buffers.direction.iter_mut().zip(&buffers.residual) {
                *p = r + beta * *p;
            }
            residual_squared = next;
            iterations += 1;
        }
        self.last_iterations = iterations;
        self.last_relative_residual = if rhs_norm > 0.0 {
            residual_squared.sqrt() / rhs_norm
        } else {
            0.0
        };
        for (out, x) in increment.iter_mut().zip(&self.buffers.solution) {
            *out = -self.gain * x;
        }
        Ok(())
    }
}

impl<P: Plant> Controller<P> for JacobianFreeEfc
where
    P::Error: From<Error>,
{
    fn increment(
        &mut self,
        plant: &P,
        estimate: &[f64],
        increment: &mut [f64],
    ) -> std::result::Result<(), P::Error> {
        check_len(
            "DM command",
            self.linearisation.model().mode_count(),
            plant.modes(),
        )?;
        Ok(self.increment_into(estimate, increment)?)
    }

    fn recalibrate(&mut self, plant: &P) -> std::result::Result<(), P::Error> {
        check_len(
            "DM command",
            self.linearisation.model().mode_count(),
            plant.modes(),
        )?;
        Ok(self.relinearise(plant.command())?)
    }
}
