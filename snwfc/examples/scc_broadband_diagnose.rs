//! Diagnoses a broadband SCC correction (README, section 3 in broadband light: why the 20%
//! band's broadband calibration diverges): `cargo run --release -p snwfc --example
//! scc_broadband_diagnose -- SIZE WIDTH SAMPLES` (`SIZE` = `small` or `paper`).
//!
//! Environment: `SEP` (hole separation, D; 1.75), `ANGLE` (degrees; 45), `ALPHAS` (Tikhonov
//! parameters, comma-separated; `1e-3`), `GAINS` (`1`), `MODEL` (`static`, the default, or
//! `full`: the calibration model), `LINEAR` (the number of modes whose linearity is checked;
//! 0).
//!
//! It builds the broadband interaction matrix once and prints: the geometry (the separation
//! against the band's minimum, the lobe's reach against the MTF plane's half-width of
//! `image_size / (2 pupil_pixels)` D at the bluest wavelength); the spectrum of `R^T R`; the
//! raw contrast and the extracted broadband `I-` against the ideal one (`sum_k w_k A_k
//! conj R_k`, a perfect extraction); then, for every regularisation and gain, the contrast
//! after one correction from the extracted and from the ideal `I-` (per wavelength too), the
//! DM's rms and the ideal `I-` left; and the linearity of the broadband `I-` in a few modes
//! (`(I-(+a) - I-(-a)) / 2` against the interaction matrix's column, and the even part
//! `I-(+a) + I-(-a) - 2 I-(0)` against the odd one), around the true field and around the
//! calibration's.
use ndarray::Array2;
use scc::{contrast, BroadbandResponse, Calibration, Extractor};
use snwfc::null::BandpassConfig;
use snwfc::super_nyquist::broadband::{broadband_extractor, broadband_setup, entrances};
use snwfc::super_nyquist::{Aberrated, CalibrationModel, CorrectionStep, SccConfig};
use wfs::{Method, Reconstructor, Regularisation};

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

fn diff(a: &[f64], b: &[f64]) -> Vec<f64> {
    a.iter().zip(b).map(|(x, y)| x - y).collect()
}

fn env_list(name: &str, default: &str) -> Vec<f64> {
    std::env::var(name)
        .unwrap_or_else(|_| default.into())
        .split(',')
        .map(|v| v.trim().parse().expect("a number"))
        .collect()
}

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let mut c = if a[1] == "small" {
        SccConfig::small()
    } else {
        SccConfig::default()
    };
    c.cache.enabled = false;
    c.reference_hole.separation_d = env_list("SEP", "1.75")[0];
    c.reference_hole.angle_deg = env_list("ANGLE", "45")[0];
    if std::env::var("MODEL").as_deref() == Ok("full") {
        c.control.calibration = CalibrationModel::Full;
    }
    let (w, n): (f64, usize) = (a[2].parse().unwrap(), a[3].parse().unwrap());
    c.bandpass = Some(BandpassConfig::uniform(w, n));
    let alphas = env_list("ALPHAS", "1e-3");
    let gains = env_list("GAINS", "1");
    let linear = env_list("LINEAR", "0")[0] as usize;
    let band = c
        .bandpass
        .as_ref()
        .unwrap()
        .bandpass(c.wavelength_m.get())
        .unwrap();
    let b = broadband_setup(&c, &band).unwrap();
    let s = &b.setup;
    let m = &s.model;
    let s_max = b.scc.scales().iter().fold(0.0f64, |x, &v| x.max(v));
    let sb = *m.sideband();
    let h = m.hole();
    let (hx, hy) = h.centre();
    let half = c.image_size as f64 / (2.0 * c.pupil_pixels as f64);
    let reach = (hx.abs().max(hy.abs()) + sb.lobe_radius_d) * s_max;
    println!(
        "stop_radius_d {:.4} hole_radius_d {:.4} sep {:.3} min_sep {:.4}; lobe radius {:.4} D, \
         central radius {:.4} D; bluest lobe reaches {reach:.4} D of the MTF plane's {half} D",
        m.stop_radius_d(),
        m.hole_radius_d(),
        h.separation_d(),
        b.scc.minimum_separation_d(),
        sb.lobe_radius_d,
        sb.central_radius_d
    );
    let zero = Array2::<f64>::zeros(s.pupil.dim());
    let plate = c.phase_plate.enabled;
    let mut sc = b.scc.make_scratch();
    let pk = entrances(&b, Aberrated::Truth, plate, &zero).unwrap();
    let peak = b
        .scc
        .image(&pk, false, false, &mut sc)
        .unwrap()
        .iter()
        .fold(0.0f64, |x, v| x.max(*v));
    let est = c.estimator();
    let ex: Extractor = broadband_extractor(&b).unwrap();
    let grid = *m.grid();
    let amplitude =
        2.0 * std::f64::consts::PI * c.control.reference_amplitude_nm * 1e-9 / c.wavelength_m.get();
    let modes = &s.modes;
    // The interaction matrix, once (as `calibrate_broadband` makes it).
    let t = std::time::Instant::now();
    let e0s = entrances(&b, Aberrated::Known, plate, &zero).unwrap();
    let resp = BroadbandResponse::new(&b.scc, e0s, ex.pixels()).unwrap();
    let im = resp
        .interaction_matrix(
            modes.len(),
            amplitude,
            &|k, phi| phi.assign(&modes.modes()[k].phase_map(&grid)),
            &|| {},
        )
        .unwrap();
    println!(
        "interaction matrix {:.1} s, {} modes, {} pixels",
        t.elapsed().as_secs_f64(),
        modes.len(),
        ex.pixels().len()
    );
    let recs: Vec<Reconstructor> = alphas
        .iter()
        .map(|&alpha| {
            Reconstructor::new(
                &im,
                Regularisation::Tikhonov { alpha },
                Method::NormalEquations,
            )
            .unwrap()
        })
        .collect();
    let mut ev = recs[0].eigenvalues().to_vec();
    ev.sort_by(|x, y| y.partial_cmp(x).unwrap());
    let top = ev[0];
    let below = |r: f64| ev.iter().filter(|&&v| v < r * top).count();
    println!(
        "R^T R: lambda_max {top:.3e}, lambda_min/max {:.3e}; below 1e-3 / 1e-2 / 1e-1 of max: {} / {} / {}; \
         deciles {}",
        ev[ev.len() - 1] / top,
        below(1e-3),
        below(1e-2),
        below(1e-1),
        (1..10)
            .map(|d| format!("{:.1e}", ev[d * ev.len() / 10] / top))
            .collect::<Vec<_>>()
            .join(" ")
    );
    let ideal_of = |dm: &Array2<f64>| {
        resp.ideal_measurement(&entrances(&b, Aberrated::Truth, plate, dm).unwrap())
            .unwrap()
    };
    let mut report = |label: &str, dm: &Array2<f64>, ctrl: &Calibration| {
        let e = entrances(&b, Aberrated::Truth, plate, dm).unwrap();
        let img = b.scc.image(&e, false, true, &mut sc).unwrap();
        let con = contrast(&img, &s.score, peak, est);
        let per: Vec<String> = b
            .scc
            .images(&sc)
            .iter()
            .map(|i| format!("{:.2e}", contrast(i, &s.score, peak, est)))
            .collect();
        let frame = b.scc.image(&e, true, true, &mut sc).unwrap();
        let mut step = CorrectionStep::new(&ex, ctrl, &grid);
        step.measure(&ex, &frame).unwrap();
        let y = step.measurement().to_vec();
        let ideal = resp.ideal_measurement(&e).unwrap();
        let rms = (dm.iter().map(|v| v * v).sum::<f64>() / dm.len() as f64).sqrt()
            * c.wavelength_m.get()
            / (2.0 * std::f64::consts::PI)
            * 1e9;
        println!(
            "{label}: contrast {con:.3e} |ideal I-| {:.4e} |y-ideal|/|ideal| {:.3e} dm_rms {rms:.2} nm",
            norm(&ideal),
            norm(&diff(&y, &ideal)) / norm(&ideal)
        );
        println!("   per wavelength (blue first) {}", per.join(" "));
        (y, ideal)
    };
    let ctrl_of = |r: &Reconstructor| Calibration {
        modes: modes.clone(),
        amplitude_rad: amplitude,
        solution: r.clone(),
    };
    let (y0, ideal0) = report("raw", &zero, &ctrl_of(&recs[0]));
    let mut largest = Vec::new();
    for (alpha, r) in alphas.iter().zip(&recs) {
        let ctrl = ctrl_of(r);
        for &g in &gains {
            for (name, y) in [("frame", &y0), ("ideal", &ideal0)] {
                let coef = ctrl.coefficients(y, g).unwrap();
                if largest.is_empty() {
                    let mut idx: Vec<usize> = (0..coef.len()).collect();
                    idx.sort_by(|&i, &j| coef[j].abs().partial_cmp(&coef[i].abs()).unwrap());
                    largest = idx;
                }
                let dm = ctrl.phase(&grid, &coef).unwrap();
                // The linear model's prediction of the I- left: y + R c (the command's sign
                // convention is the reconstructor's: whichever of y +- R c is smaller).
                let rc: Vec<f64> = (0..im.measurements())
                    .map(|j| (0..coef.len()).map(|k| im.get(j, k) * coef[k]).sum())
                    .collect();
                let plus: Vec<f64> = y.iter().zip(&rc).map(|(u, v)| u + v).collect();
                let pred = norm(&plus).min(norm(&diff(y, &rc)));
                let crms = (coef.iter().map(|v| v * v).sum::<f64>() / coef.len() as f64).sqrt();
                let label = format!(
                    "alpha {alpha} gain {g} from {name} (model predicts |I-| {pred:.4e}; coefficient rms {crms:.3e})"
                );
                report(&label, &dm, &ctrl);
            }
        }
    }
    // Linearity in the modes with the largest coefficients of the first solution.
    let e_static = |dm: &Array2<f64>| {
        resp.ideal_measurement(&entrances(&b, Aberrated::Known, plate, dm).unwrap())
            .unwrap()
    };
    let i0_static = e_static(&zero);
    for &k in largest.iter().take(linear) {
        let phi = modes.modes()[k].phase_map(&grid).mapv(|v| v * amplitude);
        let col: Vec<f64> = (0..im.measurements()).map(|j| im.get(j, k)).collect();
        for (name, f, i0) in [
            (
                "true field",
                &ideal_of as &dyn Fn(&Array2<f64>) -> Vec<f64>,
                &ideal0,
            ),
            ("calibration field", &e_static, &i0_static),
        ] {
            let (p, q) = (f(&phi), f(&phi.mapv(|v| -v)));
            let odd: Vec<f64> = p.iter().zip(&q).map(|(x, y)| 0.5 * (x - y)).collect();
            let even: Vec<f64> = p
                .iter()
                .zip(&q)
                .zip(i0)
                .map(|((x, y), z)| x + y - 2.0 * z)
                .collect();
            println!(
                "mode {k} around the {name}: |odd - column|/|column| {:.3e}, |even|/|2 odd| {:.3e}, |column| {:.3e}",
                norm(&diff(&odd, &col)) / norm(&col),
                norm(&even) / (2.0 * norm(&odd)),
                norm(&col)
            );
        }
    }
}
