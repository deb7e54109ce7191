//! Physics checks of the vortex coronagraph (multi-scale Fourier method): the Lyot field of a
//! Gaussian beam against its closed form, the on-axis rejection of a clear circular pupil, the
//! off-axis throughput against HCIPy's and its small-offset power law, the adjoint, and two
//! invariants (90-degree rotation covariance, no energy created).

mod common;
use common::small_vortex;
use coronagraph::{LyotStop, Vortex, VortexMask, VortexSampling};
use ndarray::Array2;
use num_complex::Complex64;
use optics_core::testkit::{fixed_seed_config, random_wavefront};
use optics_core::{AmplitudeMask, Grid, Operator, Wavefront};
use proptest::prelude::*;
use std::f64::consts::PI;

const SS: usize = 8;

/// A clear circular pupil of diameter 1 D on `p` pixels (grey, supersampling 8) and a binary
/// stop of the pixels wholly inside a circle of `stop_d` D (HCIPy's test; `None`: the pupil).
fn circular(p: usize, charge: u32, stop_d: Option<f64>) -> Vortex {
    let grid = Grid::pupil_across(p).unwrap();
    let map = pupil::circular_pupil(&grid, SS).unwrap();
    let stop = match stop_d {
        Some(d) => pupil::grey_mask(&grid, &pupil::Circular::new(d).unwrap(), SS)
            .unwrap()
            .mapv(|t| if t > 1.0 - 1e-5 { 1.0 } else { 0.0 }),
        None => map.clone(),
    };
    let pupil = AmplitudeMask::new(grid, map).unwrap();
    let stop = LyotStop::new(grid, stop).unwrap();
    Vortex::new(pupil, charge, VortexSampling::default(), stop, 4 * p).unwrap()
}

/// The peak of the star's image through the full pupil without the vortex (the
/// non-coronagraphic peak).
fn open_peak(v: &Vortex) -> f64 {
    let e = v.entrance(1.0).unwrap();
    let img = v.image_propagator().intensity(&e).unwrap();
    img.iter().cloned().fold(0.0, f64::max)
}

/// Max of `img` over `|u|, |v| <= half` lambda/D.
fn max_within(img: &Array2<f64>, g: &Grid, half: f64) -> f64 {
    img.indexed_iter()
        .filter(|((r, c), _)| g.coord(*r).abs() <= half && g.coord(*c).abs() <= half)
        .map(|(_, &x)| x)
        .fold(0.0, f64::max)
}

/// The ideal vortex of charge 2 on a Gaussian beam `exp(-r^2 / 2 s^2)`: with its transform
/// `G(rho) = 2 pi s^2 exp(-2 pi^2 s^2 rho^2)`, `L = 2 pi i^2 e^{2 i phi} int G J_2(2 pi rho r)
/// rho d rho`, and (from `J_2 = 2 J_1 / z - J_0` and the two Gaussian-Bessel integrals)
/// `int x e^{-a x^2} J_2(b x) dx = 2 (1 - e^{-b^2/4a}) / b^2 - e^{-b^2/4a} / (2 a)`.
/// The beam is smooth and band-limited on the grid, so the sampled problem is the continuous
/// one: this checks the multi-scale method itself, away from any pupil-edge pixelation.
#[test]
fn a_gaussian_beam_gets_the_closed_form_charge_2_field() {
    let (p, s) = (64, 0.07);
    let grid = Grid::pupil_across(p).unwrap();
    let beam = Array2::from_shape_fn((p, p), |(r, c)| {
        let (x, y) = (grid.coord(c), grid.coord(r));
        Complex64::new((-(x * x + y * y) / (2.0 * s * s)).exp(), 0.0)
    });
    let wf = Wavefront::from_field(beam, grid, 1.0).unwrap();
    let mask = VortexMask::new(grid, 2, VortexSampling::default()).unwrap();
    let out = mask.forward(&wf).unwrap();
    let a = 2.0 * PI * PI * s * s;
    let mut worst = 0.0f64;
    for ((r, c), v) in out.field().indexed_iter() {
        let (x, y) = (grid.coord(c), grid.coord(r));
        let rr = x.hypot(y);
        let b = 2.0 * PI * rr;
        let e = (-b * b / (4.0 * a)).exp();
        let hankel = 2.0 * (1.0 - e) / (b * b) - e / (2.0 * a);
        let exact =
            Complex64::from_polar(1.0, 2.0 * y.atan2(x)) * (-2.0 * PI * 2.0 * PI * s * s) * hankel;
        worst = worst.max((v - exact).norm());
    }
    // The field's peak is about 0.3 (of the beam's 1); the error is in field amplitude.
    eprintln!("Gaussian beam, charge 2: max |L - L_exact| = {worst:e}");
    assert!(worst < 1e-6, "max |L - L_exact| = {worst:e}");
}

/// HCIPy's own acceptance test of its vortex (tests/test_coronagraphy.py): 256-px clear
/// circular pupil (supersampling 8), the binary stop of the pixels wholly inside 0.99 D, image
/// within 32 lambda/D: the residual is below 1e-8 of the non-coronagraphic peak for every even
/// charge. Default sampling: five levels, 1/1024 lambda/D at the finest.
#[test]
fn a_clear_circular_pupil_is_rejected_below_1e_8() {
    for charge in [2, 4, 6] {
        let v = circular(256, charge, Some(0.99));
        let img = v.image(&v.entrance(1.0).unwrap()).unwrap();
        let r = max_within(&img, v.image_grid(), 32.0) / open_peak(&v);
        eprintln!("charge {charge}: residual within 32 lambda/D {r:e}");
        assert!(r < 1e-8, "charge {charge}: residual {r:e}");
    }
}

/// With a stop equal to the grey pupil the edge pixels pass what the vortex sends just outside
/// the geometric edge: the pixelated edge is not a circle, and its leak (one pixel wide along
/// the perimeter) falls as the pixel squared, so halving the pixel divides the residual by
/// about 4 (measured 3.7-4.1 from 64 to 128 px; 2.6e-5, 1.7e-5, 1.2e-5 at 64 px for charges 2,
/// 4, 6). 1e-8 with this stop would need about 3000 px.
#[test]
fn a_stop_equal_to_the_pupil_leaks_as_the_pixel_squared() {
    for charge in [2, 4, 6] {
        let res = |p: usize| {
            let v = circular(p, charge, None);
            let img = v.image(&v.entrance(1.0).unwrap()).unwrap();
            img.iter().cloned().fold(0.0, f64::max) / open_peak(&v)
        };
        let (r64, r128) = (res(64), res(128));
        let ratio = r64 / r128;
        eprintln!("charge {charge}: stop = pupil, {r64:e} at 64 px, {r128:e} at 128 px");
        assert!(
            (3.4..4.6).contains(&ratio),
            "charge {charge}: {r64:e} / {r128:e} = {ratio}"
        );
        assert!(r64 < 3e-5, "charge {charge}: {r64:e}");
    }
}

/// The energy through the stop of a source `alpha` lambda/D off axis over that of the same
/// source without the vortex.
fn throughput(v: &Vortex, alpha: f64) -> f64 {
    let grid = *v.pupil_grid();
    let mut e = v.entrance(1.0).unwrap();
    for ((_, c), f) in e.field_mut().indexed_iter_mut() {
        *f *= Complex64::from_polar(1.0, 2.0 * PI * alpha * grid.coord(c));
    }
    let l = v.lyot_field(&e).unwrap();
    let stop = v.lyot_stop().transmission();
    let through: f64 = l
        .field()
        .iter()
        .zip(stop)
        .map(|(f, t)| (f * t).norm_sqr())
        .sum();
    let open: f64 = e
        .field()
        .iter()
        .zip(stop)
        .map(|(f, t)| (f * t).norm_sqr())
        .sum();
    through / open
}

/// The off-axis throughput curves of charges 2 and 4 against HCIPy 0.7.1's
/// `VortexCoronagraph(grid, charge)` on the same pupil and stop (128 px, supersampling 8, the
/// binary 0.99 D stop; `bench/compare/vortex_throughput.py` recomputes them): an independent
/// implementation (Hann windows, coarse levels corrected by the finer ones).
#[test]
fn the_throughput_curves_match_hcipy() {
    let alphas = [0.25, 0.5, 1.0, 2.0, 4.0, 8.0];
    let hcipy: [(u32, [f64; 6]); 2] = [
        (
            2,
            [0.070732, 0.244977, 0.589667, 0.795400, 0.900708, 0.955875],
        ),
        (
            4,
            [0.0018474, 0.024252, 0.218310, 0.596270, 0.800614, 0.907521],
        ),
    ];
    for (charge, reference) in hcipy {
        let v = circular(128, charge, Some(0.99));
        for (&a, &h) in alphas.iter().zip(&reference) {
            let t = throughput(&v, a);
            eprintln!(
                "charge {charge}, {a} lambda/D: {t:.6} vs HCIPy {h} ({:+.1e})",
                t / h - 1.0
            );
            assert!(
                (t - h).abs() < 2e-3 * h.max(0.01),
                "charge {charge}, {a} lambda/D: {t} vs HCIPy {h}"
            );
        }
    }
}

/// Near the axis the vortex of charge `l` passes a tilt as `alpha^l` (it removes the pupil's
/// modes of radial order below `l / 2`, so the leading passed term of `exp(2 pi i alpha x)` is
/// of order `alpha^(l/2)` in field): doubling a small offset multiplies the throughput by
/// about `2^l`, once the on-axis leak of the pixelated edge `T(0)` (7.5e-5 and 1.1e-4 of the
/// energy at 128 px) is taken off. Measured: 3.98 (charge 2, 0.05 -> 0.1 lambda/D) and 15.8
/// (charge 4, 0.1 -> 0.2 lambda/D); the next order lowers both.
#[test]
fn the_throughput_starts_as_alpha_to_the_charge() {
    for (charge, a, lo, hi) in [(2u32, 0.05, 3.6, 4.2), (4, 0.1, 13.0, 17.0)] {
        let v = circular(128, charge, Some(0.99));
        let t0 = throughput(&v, 0.0);
        let ratio = (throughput(&v, 2.0 * a) - t0) / (throughput(&v, a) - t0);
        eprintln!("charge {charge}: T({})/T({a}) = {ratio}", 2.0 * a);
        assert!(
            (lo..hi).contains(&ratio),
            "charge {charge}: T(2a)/T(a) = {ratio}"
        );
    }
}

/// Odd charges, zero and large charges are rejected with one line naming the parameter.
#[test]
fn only_charges_2_4_6_are_accepted() {
    let grid = Grid::pupil_across(32).unwrap();
    for bad in [0, 1, 3, 8] {
        let e = VortexMask::new(grid, bad, VortexSampling::default())
            .err()
            .unwrap();
        let msg = e.to_string();
        assert!(
            msg.contains("vortex charge") && msg.contains("2, 4 or 6"),
            "{msg}"
        );
    }
    let tight = VortexSampling {
        window_radius: 12.0,
        ..Default::default()
    };
    let msg = VortexMask::new(grid, 2, tight).err().unwrap().to_string();
    assert!(msg.contains("window_radius"), "{msg}");
}

#[test]
fn the_vortex_and_its_mask_have_adjoints() {
    for charge in [2, 4, 6] {
        let v = small_vortex(charge);
        optics_core::testkit::assert_adjoint(v.mask(), 1.65e-6, 3, 1e-12);
        optics_core::testkit::assert_adjoint(&v, 1.65e-6, 5, 1e-12);
    }
}

/// Rotates a square field by +90 degrees (x -> y, y -> -x in the grid's centred coordinates).
fn rotate(f: &Array2<Complex64>) -> Array2<Complex64> {
    let n = f.nrows();
    Array2::from_shape_fn((n, n), |(r, c)| f[[c, n - 1 - r]])
}

proptest! {
    #![proptest_config(fixed_seed_config(8, 0x5eed_0f1e, "proptest-regressions/vortex.txt"))]

    /// The mask `exp(i l theta)` turns into `exp(i l pi / 2)` times itself under a quarter
    /// turn, and every level is sampled on grids with that symmetry: `L[R E] = i^l R L[E]`
    /// (to rounding), and no energy is created (`|L|^2 <= |E|^2`: each level is a Fourier
    /// filter with `|M| <= 1` and their weights sum to 1; 1e-9 allows the rounding).
    #[test]
    fn quarter_turn_covariance_and_no_energy_created(seed in any::<u64>(), k in 0usize..3) {
        let charge = [2u32, 4, 6][k];
        let grid = Grid::pupil_across(24).unwrap();
        let sampling = VortexSampling { window_radius: 4.0, levels: 4, ..Default::default() };
        let mask = VortexMask::new(grid, charge, sampling).unwrap();
        let e = random_wavefront(grid, 1.0, seed);
        let l = mask.forward(&e).unwrap();
        let er = Wavefront::from_field(rotate(e.field()), grid, 1.0).unwrap();
        let lr = mask.forward(&er).unwrap();
        let phase = Complex64::from_polar(1.0, charge as f64 * PI / 2.0);
        let expected = rotate(l.field()).mapv(|v| v * phase);
        let scale = l.field().iter().fold(0.0f64, |m, v| m.max(v.norm()));
        let worst = lr.field().iter().zip(&expected).fold(0.0f64, |m, (a, b)| m.max((a - b).norm()));
        prop_assert!(worst <= 1e-12 * scale, "rotation: {worst:e} of {scale:e}");
        prop_assert!(l.power() <= e.power() * (1.0 + 1e-9), "{} > {}", l.power(), e.power());
    }
}

/// A vortex's (and an FQPM's) scratch size from the geometry alone, before anything is built,
/// is the size the built coronagraph reports from its own arrays: on a grid the pupil fills,
/// on one padded around it (the SCC's, with room for the reference hole), odd and even sides,
/// the default sampling and a lighter one.
#[test]
fn the_scratch_size_from_the_geometry_is_the_built_coronagraphs() {
    let light = VortexSampling {
        window_radius: 4.0,
        levels: 4,
        ..Default::default()
    };
    for (across, side, image, sampling) in [
        (32, 32, 128, VortexSampling::default()),
        (34, 70, 96, VortexSampling::default()),
        (21, 33, 100, light),
    ] {
        let grid = Grid::pupil(side, 1.0 / across as f64).unwrap();
        let map = pupil::circular_pupil(&grid, 2).unwrap();
        let stop = LyotStop::new(grid, map.clone()).unwrap();
        let pupil = AmplitudeMask::new(grid, map).unwrap();
        let expected = Vortex::scratch_bytes_for(&grid, &sampling, image).unwrap();
        let mask = VortexMask::new(grid, 2, sampling).unwrap();
        assert_eq!(
            mask.scratch_bytes(),
            VortexMask::scratch_bytes_for(&grid, &sampling).unwrap(),
            "{across} px across on {side}"
        );
        let vortex = Vortex::new(pupil.clone(), 2, sampling, stop.clone(), image).unwrap();
        assert_eq!(
            Operator::scratch_bytes(&vortex),
            expected,
            "vortex, {side} px"
        );
        let fqpm = coronagraph::Fqpm::new(pupil, sampling, stop, image).unwrap();
        assert_eq!(Operator::scratch_bytes(&fqpm), expected, "FQPM, {side} px");
    }
}
