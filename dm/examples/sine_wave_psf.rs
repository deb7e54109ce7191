//! The PSF of a grey circular pupil with one DM sine wave (paper eq. 5): the wave puts copies
//! of the star's field at `+-cpa` lambda/D with amplitudes `J_k(a)` (Jacobi-Anger). Each
//! speckle's contrast is `J_1(a)^2` give or take its interference with the star's own Airy
//! wings (of opposite sign on the two sides), and equals, to rounding, the sum of the clean
//! field's shifted copies weighted by Bessel functions.
//!
//! Run: `cargo run --release --example sine_wave_psf -p dm`

use dm::{Origin, SineWave, SineWaveSet};
use optics_core::bessel::bessel_j;
use optics_core::{Complex64, FftPropagator, Grid, Operator, Wavefront};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let (a, cpa, q) = (0.2, 10.0, 4.0); // semi-amplitude (rad), cycles per D, pixels per lambda/D
    let grid = Grid::pupil_across(256)?;
    let amplitude = pupil::circular_pupil(&grid, 4)?;
    let fft = FftPropagator::with_beam_ratio(&grid, q)?;
    let field = |set: &SineWaveSet| -> Result<_, Box<dyn std::error::Error>> {
        let wf = Wavefront::from_field(set.pupil_field(&grid, &amplitude)?, grid, 1.65e-6)?;
        Ok(fft.forward(&wf)?.into_field())
    };
    let clean = field(&SineWaveSet::new(vec![], Origin::Centre))?;
    // Angle 0, phase 0, origin at the pupil centre: Phi = a sin(2 pi cpa x).
    let wave = SineWave::new(a, 0.0, cpa, 0.0)?;
    let waved = field(&SineWaveSet::new(vec![wave], Origin::Centre))?;
    let n = clean.nrows();
    let (axis, shift) = (n / 2, (cpa * q) as usize);
    let peak = clean[[axis, axis]].norm_sqr();
    println!("pupil 256 px, image {n}^2, a = {a} rad at {cpa} cycles per D");
    for (name, col) in [("+1 copy", axis + shift), ("-1 copy", axis - shift)] {
        let ours = waved[[axis, col]].norm_sqr() / peak;
        // Jacobi-Anger: E(u) = sum_k J_k(a) A(u - k cpa), A the clean field.
        let predicted: Complex64 = (-6i32..=6)
            .map(|k| (col as i64 - k as i64 * shift as i64, k))
            .filter(|&(c, _)| (0..n as i64).contains(&c))
            .map(|(c, k)| clean[[axis, c as usize]] * bessel_j(k, a))
            .sum();
        println!(
            "{name} at {:+.0} lambda/D: contrast {ours:.6e}, J1(a)^2 = {:.6e}, \
             Jacobi-Anger sum {:.6e}",
            (col as f64 - axis as f64) / q,
            bessel_j(1, a).powi(2),
            predicted.norm_sqr() / peak
        );
    }
    let centre = waved[[axis, axis]].norm_sqr() / peak;
    println!(
        "on-axis peak: {centre:.6} of the clean peak (J0(a)^2 = {:.6})",
        bessel_j(0, a).powi(2)
    );
    Ok(())
}
