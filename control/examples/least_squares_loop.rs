//! Regularised least squares and an integrator on a linear plant (the loop shared by the lab's
//! Shack-Hartmann and the SCC): a 1-D "DM" of 12 Gaussian actuators seen by 40 samples. The
//! truncated-SVD reconstructor recovers a command exactly in the controllable space; with gain
//! g the residual of a closed loop falls as (1 - g)^k.
//!
//! Run: `cargo run --release --example least_squares_loop -p control`

use control::{
    Integrator, InteractionMatrix, LinearEstimator, Method, Reconstructor, Regularisation,
};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let (modes, measurements) = (12, 40);
    // Response of actuator m at sample i: a Gaussian of width one actuator pitch.
    let responses: Vec<f64> = (0..modes)
        .flat_map(|m| {
            (0..measurements).map(move |i| {
                let d = (i as f64 + 0.5) / measurements as f64 * modes as f64 - (m as f64 + 0.5);
                (-d * d).exp()
            })
        })
        .collect();
    let im = InteractionMatrix::from_responses(measurements, modes, responses)?;
    let rec = Reconstructor::new(&im, Regularisation::Truncated { rcond: 1e-10 }, Method::Svd)?;
    // An aberration the DM can make: a = sin(m / 2).
    let a: Vec<f64> = (0..modes).map(|m| (m as f64 / 2.0).sin()).collect();
    let mut y = vec![0.0; measurements];
    im.apply_into(&a, &mut y)?;
    let mut estimate = vec![0.0; modes];
    rec.estimate_into(&y, &mut estimate)?;
    let err = a
        .iter()
        .zip(&estimate)
        .map(|(x, e)| (x - e).abs())
        .fold(0.0, f64::max);
    println!("one reconstruction: max |estimate - command| = {err:.2e}");

    // Closed loop y = R (c + a), c += -g S y.
    let gain = 0.4;
    let integrator = Integrator::new(gain, 0.0)?;
    let mut command = vec![0.0; modes];
    let rms = |v: &[f64]| (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt();
    println!("step  residual rms   / first   (1 - g)^k");
    let first = rms(&a);
    for k in 0..=10 {
        let sum: Vec<f64> = command.iter().zip(&a).map(|(c, a)| c + a).collect();
        if k % 2 == 0 {
            let r = rms(&sum);
            println!(
                "{k:4}  {r:12.3e}  {:8.2e}  {:9.2e}",
                r / first,
                (1.0 - gain).powi(k)
            );
        }
        im.apply_into(&sum, &mut y)?;
        rec.estimate_into(&y, &mut estimate)?;
        integrator.update(&estimate, &mut command)?;
    }
    Ok(())
}
