//! Designs the GPI APLC at the paper's size (253-px pupil, 1012 x 1012 image, 5.6 lambda/D
//! mask) and prints the eigenvalues, throughputs, contrasts and the propagation time.
//!
//! `cargo run --release -p coronagraph --example gpi_aplc [samples_per_lambda_d] [pupil]
//! [candidates]` with pupil one of `gpi` (default), `clear`, `annulus`.

use coronagraph::{annulus_mean, design_apodizer, Aplc, DesignCriterion, FocalPlaneMask, LyotStop};
use optics_core::{AmplitudeMask, Grid};
use std::time::Instant;

fn main() {
    let arg = |i: usize| std::env::args().nth(i);
    let q: f64 = arg(1).and_then(|a| a.parse().ok()).unwrap_or(6.0);
    let kind = arg(2).unwrap_or_else(|| "gpi".into());
    let candidates: usize = arg(3).and_then(|a| a.parse().ok()).unwrap_or(8);
    let grid = Grid::pupil_across(253).unwrap();
    let map = match kind.as_str() {
        "clear" => pupil::circular_pupil(&grid, 4).unwrap(),
        "annulus" => pupil::ObstructedAperture::new(1.0, 0.1684, vec![])
            .unwrap()
            .mask(&grid, 4)
            .unwrap(),
        _ => pupil::gpi::pupil(&grid, 4).unwrap(),
    };
    let pupil = AmplitudeMask::new(grid, map).unwrap();
    let fpm = FocalPlaneMask::occulting_disk(5.6, q).unwrap();
    let t = Instant::now();
    let criterion = DesignCriterion::MaxPeakThroughput { candidates };
    let d = design_apodizer(&pupil, &fpm, criterion, 6).unwrap();
    println!(
        "design ({q} samples per lambda/D, {} unknowns): {:?}\n  top eigenvalues {:?}\n  \
         chosen {} throughput {} peak throughput {} residual {:e}",
        d.mask_samples,
        t.elapsed(),
        d.top_eigenvalues,
        d.eigenvalue,
        d.throughput,
        d.peak_throughput,
        d.residual
    );
    println!(
        "  candidates (eigenvalue, peak throughput): {:?}",
        d.candidates
    );
    let stop = LyotStop::gpi_080m12_04(&grid, 4).unwrap();
    let aplc = Aplc::new(pupil, d.apodizer, fpm, stop, 1012).unwrap();
    let wf = aplc.entrance(1.65e-6).unwrap();
    let peak = aplc.reference_peak(1.65e-6).unwrap();
    let mut s = aplc.make_scratch(1.65e-6).unwrap();
    let mut img = ndarray::Array2::zeros((1012, 1012));
    aplc.image_with_scratch(&wf, &mut img, &mut s).unwrap();
    let t = Instant::now();
    for _ in 0..10 {
        aplc.image_with_scratch(&wf, &mut img, &mut s).unwrap();
    }
    println!("one APLC image: {:?}", t.elapsed() / 10);
    let g = aplc.image_grid();
    for (a, b) in [(3.0, 5.0), (5.0, 15.0), (19.0, 51.0), (51.0, 100.0)] {
        println!(
            "mean contrast {a}-{b}: {:e}",
            annulus_mean(&img, g, peak, a, b)
        );
    }
}
