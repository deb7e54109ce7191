//! The SCC's estimation error at the dark-hole pixels (README section 3, error budget term 3):
//! for Mazoyer's reference hole (D_R = 1.22 sqrt(2) / N_act D) and the hole sized for this
//! dark hole (D_R = 0.0216 D, first null beyond the hole's far corner), the initial frame's
//! `I-` against `A_S conj(A_R)` (paper eq. 1-3: what `I-` is when the side lobe holds the
//! cross term alone), with `A_S` the true science field ([`scc::TrueField`]) and `A_R` the
//! reference field, at the default configuration (seed 1, paper size). Prints, per hole, the
//! reference and the science intensities at the pixels (contrast units), the relative error of
//! `I-`, `sum |I- - A_S conj(A_R)|^2 / sum |A_S conj(A_R)|^2` (what the controller is told
//! that is not there), and the spread of `|A_R|^2` over the pixels: the least squares on `I-`
//! weights each pixel's field error by `|A_R|^2`.
//!
//! `cargo run --release -p snwfc --example scc_estimate_error` (seconds: images only, no
//! calibration).

use ndarray::Array2;
use snwfc::super_nyquist::{setup, Aberrated, SccConfig};

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    println!(
        "| D_R (D) | median |A_R|^2 | |A_R|^2 min / 10% / 90% / max over the median | \
         mean |A_S|^2 | I- relative error |"
    );
    println!("|---|---|---|---|---|");
    for d in [None, Some(0.0216)] {
        let mut c = SccConfig::default();
        c.cache.enabled = false;
        c.reference_hole.diameter_d = d;
        let s = setup(&c)?;
        let zero = Array2::zeros(s.pupil.dim());
        let e = s.optics.entrance(Aberrated::Truth, true, &zero)?;
        let ex = s.model.extractor(&s.control)?;
        let frame = s.model.image(&e, true)?;
        let n = ex.pixels().len();
        let mut y = vec![0.0; 2 * n];
        ex.measure(&frame, &mut ex.make_measure_scratch(), &mut y)?;
        let truth = scc::TrueField::new(&s.model, ex.pixels())?;
        let mut yt = vec![0.0; 2 * n];
        truth.measure(&s.model, &e, &mut truth.make_scratch(&s.model), &mut yt)?;
        let a_r = s.model.reference_field(&e, ex.pixels())?;
        let (mut signal, mut error, mut science) = (0.0, 0.0, 0.0);
        let mut r2 = Vec::with_capacity(n);
        for i in 0..n {
            let im = num_complex::Complex64::new(y[i], y[n + i]);
            let a_s = num_complex::Complex64::new(yt[i], yt[n + i]);
            let cross = a_s * a_r[i].conj();
            signal += cross.norm_sqr();
            error += (im - cross).norm_sqr();
            science += a_s.norm_sqr();
            r2.push(a_r[i].norm_sqr() / s.peak);
        }
        let med = median(r2.clone());
        r2.sort_by(f64::total_cmp);
        let q = |f: f64| r2[((n - 1) as f64 * f) as usize] / med;
        let hole = s.model.hole().diameter_d();
        println!(
            "| {hole:.4} | {med:.2e} | {:.3} / {:.2} / {:.2} / {:.2} | {:.2e} | {:.4} |",
            q(0.0),
            q(0.1),
            q(0.9),
            q(1.0),
            science / n as f64 / s.peak,
            error / signal
        );
    }
    Ok(())
}
