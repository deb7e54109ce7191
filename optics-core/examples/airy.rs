//! The Airy pattern of a clear circular pupil (the paper's section 2.1 PSF), by the unitary
//! zero-padded FFT and by the MFT, against the analytic `(2 J1(pi r) / (pi r))^2`.
//!
//! Run: `cargo run --release --example airy -p optics-core`

use ndarray::Array2;
use optics_core::bessel::airy_intensity;
use optics_core::{Complex64, FftPropagator, Grid, MftPropagator, Operator, Wavefront};

fn main() -> Result<(), optics_core::Error> {
    // A hard-edged disk of diameter D on 256 pixels across D, 1.65 um.
    let pupil = Grid::pupil_across(256)?;
    let disk = Array2::from_shape_fn((256, 256), |(r, c)| {
        let inside = pupil.coord(r).hypot(pupil.coord(c)) <= 0.5;
        Complex64::new(if inside { 1.0 } else { 0.0 }, 0.0)
    });
    let wf = Wavefront::from_field(disk, pupil, 1.65e-6)?;

    // FFT at 4 pixels per lambda/D: the optical axis is pixel n/2 of the 1024^2 image.
    let fft = FftPropagator::with_beam_ratio(&pupil, 4.0)?;
    let psf = fft.intensity(&wf)?;
    let axis = psf.nrows() / 2;
    let peak = psf[[axis, axis]];
    println!(
        "Parseval: focal power / pupil power = {:.12}",
        psf.sum() / wf.power()
    );
    println!("r (lambda/D)   FFT / peak     Airy");
    for r_px in [2usize, 4, 5, 6, 8] {
        let r = r_px as f64 / 4.0;
        let ours = psf[[axis, axis + r_px]] / peak;
        println!("{r:10.2}   {ours:10.3e}   {:10.3e}", airy_intensity(r));
    }

    // MFT: 10 samples per lambda/D over +-2 lambda/D, centred on the axis. Both are unitary
    // (`dx du` per axis), so the peak scales with the focal pixel area: (0.1 / 0.25)^2.
    let mft = MftPropagator::new(&pupil, &Grid::focal_centred(41, 0.1)?)?;
    let fine = mft.forward(&wf)?.intensity();
    let mft_peak = fine[[20, 20]];
    println!(
        "MFT peak / FFT peak = {:.6} (expected 0.16)",
        mft_peak / peak
    );
    println!(
        "MFT at 1.2 lambda/D: {:.3e} (Airy {:.3e})",
        fine[[20, 32]] / mft_peak,
        airy_intensity(1.2)
    );
    Ok(())
}
