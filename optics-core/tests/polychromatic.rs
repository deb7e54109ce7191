//! Broadband imaging physics ([`optics_core::Polychromatic`] on a [`optics_core::Bandpass`]):
//! the clear circular pupil's broadband PSF against the weighted sum of analytic Airy patterns,
//! its first dark ring's fill-in against the analytic band integral, a sine wave's copy moving
//! radially as `lambda / lambda_ref` (with its phase scaling as `lambda_ref / lambda`), Parseval
//! per wavelength; and, as properties, a one-sample band equal to the monochromatic FFT bit for
//! bit and the weights' normalisation.

use ndarray::Array2;
use optics_core::bessel::j1;
use optics_core::testkit::{fixed_seed_config, random_field};
use optics_core::{
    Bandpass, Complex64, FftPropagator, Grid, OpdElement, Operator, Polychromatic, Wavefront,
};
use proptest::prelude::*;
use std::f64::consts::PI;

const LAMBDA_REF: f64 = 1.6e-6;

/// `int sqrt(R^2 - x^2) dx`.
fn half_chord_integral(x: f64, r: f64) -> f64 {
    let x = x.clamp(-r, r);
    0.5 * (x * (r * r - x * x).max(0.0).sqrt() + r * r * (x / r).asin())
}

/// The exact area of the disc `x^2 + y^2 <= r^2` inside `[x0, x1] x [y0, y1]`: the integral
/// over x of the clipped chord, split where the chord meets the rectangle's edges (on each piece
/// the upper and lower ends are a constant or `+-sqrt(r^2 - x^2)`).
fn disc_area_in_rect(x0: f64, x1: f64, y0: f64, y1: f64, r: f64) -> f64 {
    let mut cuts = vec![x0, x1];
    for y in [y0, y1] {
        if y.abs() < r {
            let c = (r * r - y * y).sqrt();
            cuts.extend([-c, c]);
        }
    }
    cuts.extend([-r, r]);
    cuts.retain(|&c| c >= x0 && c <= x1);
    cuts.sort_by(f64::total_cmp);
    let mut area = 0.0;
    for w in cuts.windows(2) {
        let (a, b) = (w[0], w[1]);
        let m = 0.5 * (a + b);
        if m.abs() >= r || b <= a {
            continue;
        }
        let s = (r * r - m * m).sqrt();
        let chord = |x: f64| half_chord_integral(x, r);
        let upper = if s < y1 {
            chord(b) - chord(a)
        } else {
            y1 * (b - a)
        };
        let lower = if -s > y0 {
            -(chord(b) - chord(a))
        } else {
            y0 * (b - a)
        };
        area += (upper - lower).max(0.0);
    }
    area
}

/// The clear circular pupil (diameter 1 D) integrated exactly over each of `p x p` pixels: its
/// transform is the Airy amplitude times the pixel's `sinc(u dx) sinc(v dx)`, plus aliases at
/// multiples of `1/dx` that the sinc nearly cancels near the axis (Poisson summation).
fn exact_grey_disc(p: usize) -> (Grid, Array2<Complex64>) {
    let g = Grid::pupil_across(p).unwrap();
    let h = 0.5 * g.pixel_scale();
    let a = Array2::from_shape_fn((p, p), |(r, c)| {
        let (x, y) = (g.coord(c), g.coord(r));
        let area = disc_area_in_rect(x - h, x + h, y - h, y + h, 0.5);
        Complex64::new(area / (4.0 * h * h), 0.0)
    });
    (g, a)
}

fn sinc(x: f64) -> f64 {
    if x == 0.0 {
        1.0
    } else {
        (PI * x).sin() / (PI * x)
    }
}

/// The analytic image of [`exact_grey_disc`] at `lambda` on a focal pixel at `(u, v)`
/// `lambda_ref/D`, in the propagators' convention (`F = dx du sum E ...`, so `(du / dx)^2` times
/// the continuous Fraunhofer intensity, `du = du_ref lambda_ref / lambda`): the Airy amplitude
/// `(pi/4) 2 J1(pi r) / (pi r)` times the pixel transfer `sinc(u dx) sinc(v dx)`.
fn analytic_grey_airy(u: f64, v: f64, lambda: f64, du_ref: f64, dx: f64) -> f64 {
    let s = LAMBDA_REF / lambda;
    let (u, v) = (u * s, v * s);
    let r = u.hypot(v);
    let airy = if r == 0.0 {
        1.0
    } else {
        2.0 * j1(PI * r) / (PI * r)
    };
    let amplitude = PI / 4.0 * airy * sinc(u * dx) * sinc(v * dx);
    let du = du_ref * s;
    (du / dx * amplitude).powi(2)
}

#[test]
fn physics_broadband_psf_of_the_clear_pupil_is_the_weighted_sum_of_airy_patterns() {
    // 20% band, 7 samples with unequal weights; 256 px pupil, 4 px per lambda_ref/D over
    // +-8 lambda_ref/D: a 1024-point FFT at the centre, and each other wavelength moved to its
    // nearest integer padding (at most 1/(2 M) relative) and imaged by that FFT cropped to the
    // 64 px grid, or by the MFT at the requested wavelength where that size's FFT would cost
    // more (`fraunhofer`'s unit tests check both plans against the naive DFT). The analytic
    // model is evaluated at the propagated wavelengths.
    let (g, disc) = exact_grey_disc(256);
    let du = 0.25;
    let f = Grid::focal(64, du).unwrap();
    let band = Bandpass::weighted(LAMBDA_REF, 0.2, &[1.0, 2.0, 3.0, 4.0, 3.0, 2.0, 1.0]).unwrap();
    let poly = Polychromatic::new(&g, &f, band.clone()).unwrap();
    let img = poly
        .intensity(|l| Wavefront::from_field(disc.clone(), g, l))
        .unwrap();
    let fg = poly.focal_grid();
    let sizes: Vec<_> = poly.propagators().iter().map(|p| p.fft_size()).collect();
    let moved = poly.largest_wavelength_move();
    println!("FFT sizes {sizes:?}, largest wavelength move {moved:.3e} (bound 1/(2 M))");
    assert_eq!(sizes[3], Some(1024));
    assert!(sizes.iter().filter(|s| s.is_some()).count() > 1);
    for p in poly.propagators() {
        let bound = p.fft_size().map_or(0.0, |m| 0.5 / m as f64);
        assert!((p.wavelength() / p.requested_wavelength() - 1.0).abs() <= bound + 1e-15);
    }
    let propagated = poly.propagated_bandpass().unwrap();
    assert_eq!(propagated.weights(), band.weights());
    let expected = Array2::from_shape_fn((64, 64), |(r, c)| {
        propagated
            .samples()
            .map(|(l, w)| w * analytic_grey_airy(fg.coord(c), fg.coord(r), l, du, g.pixel_scale()))
            .sum::<f64>()
    });
    let peak = expected[[32, 32]];
    let diff = (&img - &expected).mapv(f64::abs);
    let (at, err) = diff
        .indexed_iter()
        .fold(((0, 0), 0.0), |a, (i, &d)| if d > a.1 { (i, d) } else { a });
    let err = err / peak;
    println!("broadband Airy: max |ours - analytic| / peak = {err:.3e} at {at:?}");
    // The residual is the aliases of the pixel grid (the disc's transform at ~256 lambda/D,
    // ~7e-5 of the axis, times the sinc's ~u dx near the axis): below 1e-6 of the peak.
    assert!(err < 1e-6, "max error {err:e} of the peak");
}

/// `intensity_into` a reused buffer holding an earlier image (and garbage) gives the allocating
/// call's image bit for bit, twice in a row; a buffer of the wrong side is refused.
#[test]
fn intensity_into_a_reused_buffer_overwrites_it() {
    let (g, disc) = exact_grey_disc(64);
    let f = Grid::focal(48, 0.25).unwrap();
    let band = Bandpass::uniform(LAMBDA_REF, 0.1, 5).unwrap();
    let poly = Polychromatic::new(&g, &f, band).unwrap();
    let fresh = poly
        .intensity(|l| Wavefront::from_field(disc.clone(), g, l))
        .unwrap();
    let mut out = Array2::from_elem((48, 48), 7.0);
    for _ in 0..2 {
        poly.intensity_into(|l| Wavefront::from_field(disc.clone(), g, l), &mut out)
            .unwrap();
        assert_eq!(out, fresh);
    }
    let mut wrong = Array2::zeros((47, 48));
    let err = poly
        .intensity_into(|l| Wavefront::from_field(disc.clone(), g, l), &mut wrong)
        .unwrap_err();
    assert!(err.to_string().contains("48x48"), "{err}");
}

/// `int w(lambda) (lambda_ref/lambda)^2 airy(r lambda_ref / lambda) dlambda` over a uniform band
/// of fractional width `width`, by Simpson's rule on 4000 intervals (the continuous band).
fn band_integral(r: f64, width: f64) -> f64 {
    let n = 4000;
    let h = width / n as f64;
    let f = |x: f64| {
        let s = 1.0 / (1.0 + x);
        s * s * optics_core::bessel::airy_intensity(r * s)
    };
    let mut sum = f(-0.5 * width) + f(0.5 * width);
    for k in 1..n {
        let x = -0.5 * width + k as f64 * h;
        sum += if k % 2 == 1 { 4.0 } else { 2.0 } * f(x);
    }
    sum * h / 3.0 / width
}

#[test]
fn physics_the_first_dark_ring_fills_in_as_the_band_integral_says() {
    // A 10% band sampled at 11 midpoints: the contrast at the centre wavelength's first dark
    // ring (1.2197 lambda_ref/D, on the +x axis) against the continuous band integral of the
    // Airy pattern. Evaluated with a focal grid whose pixel lands on the ring.
    let (g, disc) = exact_grey_disc(128);
    let r0 = 1.219_669_891_266_504_5;
    let f = Grid::focal_centred(3, r0).unwrap();
    for (width, samples) in [(0.1, 41), (0.2, 61)] {
        let band = Bandpass::uniform(LAMBDA_REF, width, samples).unwrap();
        let poly = Polychromatic::new(&g, &f, band).unwrap();
        let img = poly
            .intensity(|l| Wavefront::from_field(disc.clone(), g, l))
            .unwrap();
        let ours = img[[1, 2]] / img[[1, 1]];
        let analytic = band_integral(r0, width) / band_integral(0.0, width);
        let rel = (ours - analytic).abs() / analytic;
        println!("{width}: fill-in {ours:.6e}, analytic {analytic:.6e}, rel {rel:.2e}");
        // The fill-in grows as (dlambda / lambda)^2 about the ring's zero, and the midpoint rule
        // on n sub-bands integrates a parabola low by exactly 1/n^2 of it (0.06% at 41); the
        // pixel transfer (sinc(u dx)^2 at 1.2 lambda/D, 128 px) moves the ratio by 3e-4.
        assert!(
            ours < analytic,
            "the midpoint rule is low on a convex integrand"
        );
        let bound = 1.0 / (samples * samples) as f64 + 5e-4;
        assert!(
            rel < bound,
            "fill-in {ours:e} against {analytic:e} ({rel:e} > {bound:e})"
        );
        // Far from monochromatic: the dark ring is not dark any more.
        assert!(ours > 1e-4);
    }
}

/// The transform of [`exact_grey_disc`] at `(u, v)` `lambda/D` (Fraunhofer integral, units
/// of D^2): the Airy amplitude times the pixel transfer.
fn grey_disc_transform(u: f64, v: f64, dx: f64) -> f64 {
    let r = u.hypot(v);
    let airy = if r == 0.0 {
        1.0
    } else {
        2.0 * j1(PI * r) / (PI * r)
    };
    PI / 4.0 * airy * sinc(u * dx) * sinc(v * dx)
}

/// The DFT of [`exact_grey_disc`] on its `1/dx`-periodic lattice (Poisson summation over the
/// nearest 3 x 3 aliases, each with the sign `(-1)^(m1 + m2)` of an even grid centred between
/// pixels): the copies' aliases do not vanish near the axis as the star's do.
fn sampled_disc_transform(u: f64, v: f64, dx: f64) -> f64 {
    let period = 1.0 / dx;
    let mut sum = 0.0;
    for m1 in -1i32..=1 {
        for m2 in -1i32..=1 {
            let sign = if (m1 + m2) % 2 == 0 { 1.0 } else { -1.0 };
            sum += sign * grey_disc_transform(u + m1 as f64 * period, v + m2 as f64 * period, dx);
        }
    }
    sum
}

#[test]
fn physics_a_sine_waves_copy_moves_radially_as_lambda_over_lambda_ref() {
    // A sine wave of 0.3 rad at lambda_ref, 10 cpa (centre origin), as an OPD element: at
    // lambda its amplitude is a' = 0.3 lambda_ref / lambda and, by Jacobi-Anger, the focal
    // field is sum_n J_n(a') G(u' - n k) with u' = u lambda_ref / lambda the detector's angle
    // in lambda/D: the copies sit at n k lambda / lambda_ref in lambda_ref/D. The image matches
    // that model on the axis and at the moved copy, and its brightest off-axis pixel on the +1
    // side is at k lambda / lambda_ref (not at k).
    let p = 128;
    let (g, disc) = exact_grey_disc(p);
    let dx = g.pixel_scale();
    let (a, cpa, angle) = (0.3_f64, 10.0_f64, 0.4_f64);
    let (kx, ky) = (cpa * angle.cos(), cpa * angle.sin());
    let phase = Array2::from_shape_fn((p, p), |(r, c)| {
        a * (2.0 * PI * (kx * g.coord(c) + ky * g.coord(r))).sin()
    });
    let wave = OpdElement::from_phase(g, phase, LAMBDA_REF).unwrap();
    let du = 0.25;
    let f = Grid::focal(128, du).unwrap();
    let band = Bandpass::uniform(LAMBDA_REF, 0.3, 3).unwrap();
    let poly = Polychromatic::new(&g, &f, band).unwrap();
    let cube = poly
        .intensity_cube(|l| wave.forward(&Wavefront::from_field(disc.clone(), g, l)?))
        .unwrap();
    let fg = *poly.focal_grid();
    for (img, l) in cube.per_wavelength.iter().zip(poly.wavelengths()) {
        let s = LAMBDA_REF / l;
        let j = optics_core::bessel::bessel_j_all(8, a * s);
        let model = |r: usize, c: usize| {
            let (u, v) = (fg.coord(c) * s, fg.coord(r) * s);
            let field: f64 = (-8i32..=8)
                .map(|n| {
                    let jn = if n < 0 && n % 2 != 0 {
                        -j[(-n) as usize]
                    } else {
                        j[n.unsigned_abs() as usize]
                    };
                    jn * sampled_disc_transform(u - n as f64 * kx, v - n as f64 * ky, dx)
                })
                .sum();
            (du * s / dx * field).powi(2)
        };
        // The model at the copy's pixel (the moved one) and on the axis: the image's pixels
        // equal it to 5e-6 of the peak (measured 4.7e-6 at worst over the whole image: the
        // aliases at 2/dx that the model leaves out), i.e. 2e-4 of the copy.
        let o = fg.origin() as usize;
        let copy = (
            (fg.origin() + ky / s / du).round() as usize,
            (fg.origin() + kx / s / du).round() as usize,
        );
        let peak = model(o, o);
        for (r, c) in [(o, o), copy] {
            let err = (img[[r, c]] - model(r, c)).abs() / peak;
            assert!(
                err < 5e-6,
                "lambda {l:e}: pixel ({r}, {c}) against Jacobi-Anger {err:e}"
            );
        }
        // The brightest pixel of the +1 side beyond 5 lambda_ref/D.
        let (mut best, mut at) = (0.0, (0.0, 0.0));
        for ((r, c), &v) in img.indexed_iter() {
            let (x, y) = (fg.coord(c), fg.coord(r));
            if x * kx + y * ky > 5.0 * cpa && v > best {
                best = v;
                at = (x, y);
            }
        }
        let radius = at.0.hypot(at.1);
        let want = cpa / s;
        println!("lambda {l:.4e}: copy's brightest pixel at r = {radius:.4} (expected {want:.4})");
        // Within one pixel diagonal of the moved copy.
        assert!(
            (radius - want).abs() <= du * 2f64.sqrt(),
            "{radius} vs {want}"
        );
    }
}

#[test]
fn physics_parseval_holds_at_every_wavelength() {
    // A Gaussian pupil field (sigma 0.08 D: 3e-9 at the grid's edge) has a focal field of
    // sigma 2 lambda/D that the +-24 lambda_ref/D grid holds to exp(-30) at every wavelength,
    // sampled at <= 1/3 lambda/D (no aliasing of a pupil that fits in 1 D): the focal power
    // equals the pupil power to rounding, for the FFT at the centre (192 points) and the
    // windowed FFTs of the other (moved) wavelengths, cropped (red) or periodically continued
    // (blue: the 192 px grid is wider than their period).
    let g = Grid::pupil_across(48).unwrap();
    let gauss = Array2::from_shape_fn((48, 48), |(r, c)| {
        let r2 = g.coord(r).powi(2) + g.coord(c).powi(2);
        Complex64::from_polar((-r2 / (2.0 * 0.08 * 0.08)).exp(), 3.0 * g.coord(c))
    });
    let f = Grid::focal(192, 0.25).unwrap();
    let band = Bandpass::uniform(LAMBDA_REF, 0.5, 5).unwrap();
    let poly = Polychromatic::new(&g, &f, band).unwrap();
    let cube = poly
        .intensity_cube(|l| Wavefront::from_field(gauss.clone(), g, l))
        .unwrap();
    let power: f64 = gauss.iter().map(|z| z.norm_sqr()).sum();
    for (img, p) in cube.per_wavelength.iter().zip(poly.propagators()) {
        let rel = (img.sum() - power).abs() / power;
        assert!(rel < 1e-10, "lambda {}: {rel:e}", p.wavelength());
    }
    let sizes: Vec<_> = poly.propagators().iter().map(|p| p.fft_size()).collect();
    assert_eq!(sizes[2], Some(192));
    assert!(
        sizes[0].unwrap() < 192 && sizes[4].unwrap() > 192,
        "{sizes:?}"
    );
    // The broadband image's power is the weighted sum (weights sum to 1).
    assert!((cube.image.sum() - power).abs() < 1e-10 * power);
}

proptest! {
    #![proptest_config(fixed_seed_config(8, 0x5eed1601, "proptest-regressions/polychromatic.txt"))]

    /// A one-sample band is the monochromatic FFT image, bit for bit, whatever its width.
    #[test]
    fn one_sample_band_is_the_monochromatic_image(p in 4usize..24, pad in 2usize..4, seed in any::<u64>(), width in 0.0f64..1.9) {
        let g = Grid::pupil_across(p).unwrap();
        let fft = FftPropagator::new(&g, p * pad).unwrap();
        let e = random_field(p, seed);
        let mono = fft.intensity(&Wavefront::from_field(e.clone(), g, LAMBDA_REF).unwrap()).unwrap();
        let band = Bandpass::uniform(LAMBDA_REF, width, 1).unwrap();
        let poly = Polychromatic::new(&g, fft.output_grid_ref(), band).unwrap();
        let broad = poly.intensity(|l| Wavefront::from_field(e.clone(), g, l)).unwrap();
        prop_assert!(poly.propagators()[0].uses_fft());
        prop_assert_eq!(broad, mono);
    }

    /// The weights are the given ones over their sum: they sum to 1 and keep their ratios.
    #[test]
    fn weights_are_normalised(weights in proptest::collection::vec(0.0f64..10.0, 1..12), width in 0.0f64..1.9) {
        prop_assume!(weights.iter().sum::<f64>() > 1e-6);
        let b = Bandpass::weighted(LAMBDA_REF, width, &weights).unwrap();
        let sum: f64 = b.weights().iter().sum();
        prop_assert!((sum - 1.0).abs() < 1e-14);
        let total: f64 = weights.iter().sum();
        for (w, given) in b.weights().iter().zip(&weights) {
            prop_assert!((w - given / total).abs() <= 1e-15);
        }
        // Wavelengths increase across the band and stay inside it.
        for pair in b.wavelengths().windows(2) {
            prop_assert!(pair[0] <= pair[1]);
        }
        let half = 0.5 * width * LAMBDA_REF;
        prop_assert!(b.wavelengths().iter().all(|&l| (l - LAMBDA_REF).abs() <= half * (1.0 + 1e-12)));
    }
}
