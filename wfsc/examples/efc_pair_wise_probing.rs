//! EFC with pair-wise probing on a half dark hole behind the perfect coronagraph: a 64-px
//! circular pupil imaged onto 128^2 (2 px per lambda/D), a 16-actuator Fourier DM (256
//! modes), a phase aberration inside the DM's span (0.02 rad per mode), the dark hole 2 to 7
//! lambda/D in x and |y| <= 7 lambda/D. Each iteration takes 2 x 2 probed frames (two sinc
//! probes in the mode space, phases 0 and pi/2, at a tenth of the current unprobed
//! intensity's amplitude), estimates the field from the model's probe fields and applies EFC
//! (Tikhonov 1e-6, gain 1, the Jacobian re-linearised every iteration), noise-free, the model
//! exact. A reader can check that the mean normalised intensity falls from 5.2e-5 to 6.4e-6,
//! 2.8e-7, 9.4e-10 and 2.6e-12 over the four iterations, and that the perfect estimator (the
//! true field) gives the same curve to within 1%.
//!
//! Run: `cargo run --release --example efc_pair_wise_probing -p wfsc`

use control::{CorrectionLoop, Method, Recalibration, Regularisation};
use ndarray::Array2;
use num_complex::Complex64;
use optics_core::{AmplitudeMask, Grid, Operator, Wavefront};
use std::sync::Arc;
use wfsc::{
    Efc, FourierPhaseModes, LinearModel, ModelPlant, PairwiseProbing, PerfectEstimator, PhaseModes,
    ProbeSet,
};

const PUPIL: usize = 64;
const FOCAL: usize = 128;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let grid = Grid::pupil_across(PUPIL)?;
    let pupil = Array2::from_shape_fn((PUPIL, PUPIL), |(r, c)| {
        f64::from(u8::from(grid.coord(c).hypot(grid.coord(r)) <= 0.5))
    });
    let coronagraph =
        coronagraph::PerfectCoronagraph::new(AmplitudeMask::new(grid, pupil.clone())?, FOCAL)?;
    let scale = 1.0 / coronagraph.reference_peak(1e-6)?.sqrt();
    let operator: Arc<dyn Operator> = Arc::new(coronagraph);
    let set = dm::FourierModeSet::half_nyquist(16, 0.0, 0.5)?;
    let modes: Arc<dyn PhaseModes> = Arc::new(FourierPhaseModes::new(set.clone(), grid, 1.0)?);
    let count = modes.len();
    let aberration: Vec<f64> = (0..count).map(|m| 0.02 * (0.7 * m as f64).sin()).collect();
    let mut phase = Array2::zeros((PUPIL, PUPIL));
    modes.combine_into(&aberration, &mut phase)?;
    let field = ndarray::Zip::from(&pupil)
        .and(&phase)
        .map_collect(|a, p| *a * Complex64::from_polar(1.0, *p));
    let entrance = Wavefront::from_field(field, grid, 1e-6)?;
    let focal = *operator.output_grid();
    let pixels: Vec<usize> = (0..FOCAL * FOCAL)
        .filter(|p| {
            let (x, y) = (focal.coord(p % FOCAL), focal.coord(p / FOCAL));
            (2.0..=7.0).contains(&x) && y.abs() <= 7.0
        })
        .collect();
    let model = LinearModel::new(
        operator.clone(),
        entrance.clone(),
        modes.clone(),
        pixels.clone(),
        scale,
    )?;
    let flat = vec![0.0; count];
    let efc = |model: &LinearModel| {
        let tikhonov = Regularisation::Tikhonov { alpha: 1e-6 };
        Efc::new(model.clone(), tikhonov, Method::Svd, 1.0, &flat)
    };
    // Two sinc probes: every mode, cosines at cos(theta) and sines at -sin(theta).
    let sinc = |theta: f64, amplitude: f64| -> Vec<f64> {
        set.modes()
            .iter()
            .map(|m| match m.quadrature {
                dm::Quadrature::Cos => amplitude * theta.cos(),
                dm::Quadrature::Sin => -amplitude * theta.sin(),
            })
            .collect()
    };
    println!("iteration  probing+EFC   perfect+EFC");
    let mut probing_plant =
        ModelPlant::new(operator.clone(), entrance.clone(), modes.clone(), scale)?;
    let mut perfect_plant = ModelPlant::new(operator, entrance, modes, scale)?;
    let mut probed = CorrectionLoop::new(
        PairwiseProbing::new(
            model.clone(),
            ProbeSet::from_commands(vec![
                sinc(0.0, 1e-3),
                sinc(std::f64::consts::FRAC_PI_2, 1e-3),
            ])?,
            100.0,
        )?,
        efc(&model)?,
        count,
        2 * pixels.len(),
    )
    .with_recalibration(Recalibration::Every { period: 1 });
    let mut perfect = CorrectionLoop::new(
        PerfectEstimator::new(pixels.clone())?,
        efc(&model)?,
        count,
        2 * pixels.len(),
    )
    .with_recalibration(Recalibration::Every { period: 1 });
    println!(
        "{:9}  {:11.3e}   {:11.3e}",
        0,
        probing_plant.mean_intensity(&pixels)?,
        perfect_plant.mean_intensity(&pixels)?
    );
    for iteration in 1..=4 {
        // Probes at a tenth of the unprobed field's amplitude: sqrt(0.01 I) per mode's share.
        let intensity = probing_plant.mean_intensity(&pixels)?;
        let amplitude = 2.0 * (0.01 * intensity).sqrt();
        probed
            .estimator_mut()
            .set_probes(ProbeSet::from_commands(vec![
                sinc(0.0, amplitude),
                sinc(std::f64::consts::FRAC_PI_2, amplitude),
            ])?)?;
        probed.step(&mut probing_plant, iteration)?;
        perfect.step(&mut perfect_plant, iteration)?;
        println!(
            "{iteration:9}  {:11.3e}   {:11.3e}",
            probing_plant.mean_intensity(&pixels)?,
            perfect_plant.mean_intensity(&pixels)?
        );
    }
    Ok(())
}
