//! Physics checks of the four-quadrant phase mask coronagraph (multi-scale Fourier method
//! shared with the vortex): the adjoint of the operator and of its Lyot access, the Lyot field
//! against the exact discrete answer (the separable discrete Hilbert kernel) and the second-order
//! convergence of the step error, the on-axis rejection of a clear circular pupil against the
//! analytic expectation (total: Rouan et al. 2000, Abe et al. 2003), the quarter-turn symmetry
//! and no energy created, and HCIPy 0.7.1's `FQPMCoronagraph` as an independent oracle.

mod common;
use common::LyotAccess;
use coronagraph::{Coronagraph, Fqpm, LyotStop, VortexSampling};
use ndarray::Array2;
use num_complex::Complex64;
use optics_core::testkit::{fixed_seed_config, random_wavefront};
use optics_core::{AmplitudeMask, Grid, Wavefront};
use proptest::prelude::*;
use std::f64::consts::PI;
use std::path::{Path, PathBuf};

const SS: usize = 8;

/// A clear circular pupil of diameter 1 D on `p` pixels (grey, supersampling 8) and a binary
/// stop of the pixels wholly inside a circle of `stop_d` D (`None`: the grey pupil itself).
fn circular(p: usize, stop_d: Option<f64>, sampling: VortexSampling) -> Fqpm {
    let grid = Grid::pupil_across(p).unwrap();
    let map = pupil::circular_pupil(&grid, SS).unwrap();
    let stop = match stop_d {
        Some(d) => pupil::grey_mask(&grid, &pupil::Circular::new(d).unwrap(), SS)
            .unwrap()
            .mapv(|t| if t > 1.0 - 1e-5 { 1.0 } else { 0.0 }),
        None => map.clone(),
    };
    let pupil = AmplitudeMask::new(grid, map).unwrap();
    Fqpm::new(pupil, sampling, LyotStop::new(grid, stop).unwrap(), 4 * p).unwrap()
}

/// A small FQPM (24 px, light sampling) with a grey, non-symmetric stop.
fn small_fqpm() -> Fqpm {
    let grid = Grid::pupil_across(24).unwrap();
    let pupil = AmplitudeMask::new(grid, pupil::circular_pupil(&grid, 2).unwrap()).unwrap();
    let stop = Array2::from_shape_fn((24, 24), |(r, c)| ((r + 2 * c) % 5) as f64 / 4.0);
    let sampling = VortexSampling {
        window_radius: 4.0,
        levels: 4,
        ..Default::default()
    };
    Fqpm::new(pupil, sampling, LyotStop::new(grid, stop).unwrap(), 48).unwrap()
}

#[test]
fn the_fqpm_and_its_lyot_access_have_adjoints() {
    let fqpm = small_fqpm();
    optics_core::testkit::assert_adjoint(&fqpm, 1.65e-6, 5, 1e-12);
    optics_core::testkit::assert_adjoint(&LyotAccess(&fqpm), 1.65e-6, 3, 1e-12);
    assert_eq!(fqpm.kind(), "fqpm");
    assert_eq!(Coronagraph::lyot_grid(&fqpm), fqpm.pupil_grid());
    let want = fqpm.reference_peak(1.65e-6).unwrap();
    let got = Coronagraph::reference_peak(&fqpm, 1.65e-6).unwrap();
    assert_eq!(got.to_bits(), want.to_bits());
}

/// The exact Lyot field of the sampled problem the multi-scale method approximates: the focal
/// plane of a field sampled at `dx` is one period `[-1/2dx, 1/2dx]^2` of its spectrum, and over
/// it `int sign(u) exp(2 pi i u k dx) du = 2 i / (pi k dx)` for odd `k`, 0 for even `k`, so the
/// FQPM is the separable convolution `L[j, m] = sum_{k, l odd} -4 / (pi^2 k l) E[j - l, m - k]`
/// (the discrete Hilbert transform along each axis), evaluated here as explicit sums.
fn exact_fqpm(e: &Array2<Complex64>) -> Array2<Complex64> {
    let n = e.nrows() as i64;
    let kernel = |k: i64| {
        if k % 2 == 0 {
            0.0
        } else {
            2.0 / (PI * k as f64)
        }
    };
    // Along x (columns) then along y (rows); each factor 2 i / (pi k): i^2 = -1 overall.
    let rows = Array2::from_shape_fn(e.dim(), |(r, c)| {
        (0..n)
            .map(|c2| e[[r, c2 as usize]] * kernel(c as i64 - c2))
            .sum::<Complex64>()
    });
    Array2::from_shape_fn(e.dim(), |(r, c)| {
        -(0..n)
            .map(|r2| rows[[r2 as usize, c]] * kernel(r as i64 - r2))
            .sum::<Complex64>()
    })
}

/// `max |a - b|` over the samples.
fn max_difference(a: &Array2<Complex64>, b: &Array2<Complex64>) -> f64 {
    a.iter().zip(b).fold(0.0, |m, (x, y)| m.max((x - y).norm()))
}

/// The leak of an on-axis star through the stop: (peak of the coronagraphic image / the
/// reference peak, power through the stop / the entrance's power through it), and the same
/// power for the exact discrete Lyot field.
fn on_axis_leak(f: &Fqpm) -> (f64, f64, f64) {
    let e = f.entrance(1.0).unwrap();
    let img = f.image(&e).unwrap();
    let peak = img.iter().cloned().fold(0.0, f64::max) / f.reference_peak(1.0).unwrap();
    let t = f.lyot_stop().transmission();
    let through =
        |a: &Array2<Complex64>| -> f64 { a.iter().zip(t).map(|(a, t)| (a * t).norm_sqr()).sum() };
    let open = through(e.field());
    let lyot = f.lyot_field(&e).unwrap();
    (
        peak,
        through(lyot.field()) / open,
        through(&exact_fqpm(e.field())) / open,
    )
}

/// The multi-scale Lyot field converges to the exact discrete one ([`exact_fqpm`]) as the
/// square of the coarse sampling step, the quadrature error of the phase steps (module docs of
/// `coronagraph::fqpm`): doubling `coarse_sampling` divides the largest error by 4 (measured
/// 5.43e-3, 1.35e-3, 3.36e-4 at 4, 8, 16 samples per lambda/D on a 64-px clear circular
/// pupil, in field amplitude of a pupil of amplitude 1; 1.3e-3 relative in L2 at the default 4).
#[test]
fn the_lyot_field_converges_to_the_exact_one_as_the_sampling_squared() {
    let error = |coarse_sampling: usize| {
        let sampling = VortexSampling {
            coarse_sampling,
            ..Default::default()
        };
        let f = circular(64, None, sampling);
        let e = f.entrance(1.0).unwrap();
        let l = f.lyot_field(&e).unwrap();
        let exact = exact_fqpm(e.field());
        (
            max_difference(l.field(), &exact),
            relative_l2(l.field(), &exact),
        )
    };
    let ((max4, l2_4), (max8, _)) = (error(4), error(8));
    let ratio = max4 / max8;
    eprintln!(
        "max |L - L_exact|: {max4:e} at 4, {max8:e} at 8 per lambda/D ({ratio}); L2 {l2_4:e}"
    );
    assert!((3.6..4.4).contains(&ratio), "{max4:e} / {max8:e} = {ratio}");
    assert!(max4 < 6e-3 && l2_4 < 1.5e-3, "{max4:e}, {l2_4:e}");
}

/// Behind a clear circular pupil the ideal FQPM rejects an on-axis star completely (Rouan et
/// al. 2000; Abe et al. 2003): the analytic residual is 0. What leaks here is the pixelated
/// pupil's own: the exact discrete Lyot field ([`exact_fqpm`]) passes the same power through
/// the stop to 1%, so the sampling of the phase steps is not the limit, the pixelation of the
/// pupil edge is. With the stop equal to the grey pupil, measured at 64 and 128 px: peak
/// 4.15e-5 and 1.02e-5 of the reference peak (the pixel squared: ratio 4.06), power through
/// the stop 3.02e-3 and 1.47e-3 of the entrance's (the pixel: ratio 2.05, where the vortex's
/// falls as the pixel squared: consistent with the FQPM's Lyot-plane light lying closer to
/// the pupil edge). With the
/// binary stop of the pixels inside 0.99 D at 128 px: peak 1.47e-6, power 2.0e-4.
#[test]
fn a_clear_circular_pupil_leaks_only_through_its_pixelated_edge() {
    let sampling = VortexSampling::default();
    let (peak64, power64, exact64) = on_axis_leak(&circular(64, None, sampling));
    let (peak128, power128, exact128) = on_axis_leak(&circular(128, None, sampling));
    eprintln!("stop = pupil: peak {peak64:e}, {peak128:e}; power {power64:e}, {power128:e}");
    for (power, exact) in [(power64, exact64), (power128, exact128)] {
        assert!(
            (power / exact - 1.0).abs() < 0.01,
            "{power:e} vs exact {exact:e}"
        );
    }
    let peak_ratio = peak64 / peak128;
    let power_ratio = power64 / power128;
    assert!((3.6..4.5).contains(&peak_ratio), "peak ratio {peak_ratio}");
    assert!(
        (1.8..2.3).contains(&power_ratio),
        "power ratio {power_ratio}"
    );
    assert!(
        peak128 < 1.2e-5 && power128 < 1.6e-3,
        "{peak128:e}, {power128:e}"
    );
    let (peak, power, exact) = on_axis_leak(&circular(128, Some(0.99), sampling));
    eprintln!("0.99 D stop, 128 px: peak {peak:e}, power {power:e} (exact {exact:e})");
    assert!(
        (power / exact - 1.0).abs() < 0.02,
        "{power:e} vs exact {exact:e}"
    );
    assert!(peak < 2e-6 && power < 2.5e-4, "{peak:e}, {power:e}");
}

/// The Python that runs `bench/compare/fqpm_oracle.py`: the one `SNWFC_FQPM_ORACLE` names
/// (CI sets it, so a missing venv fails there), else `bench/compare/.venv` where
/// `bench/compare/setup.sh` made it, else none (the oracle is skipped, with a line saying so).
fn oracle_python() -> Option<PathBuf> {
    let venv = repository_root().join("bench/compare/.venv/bin/python");
    match std::env::var_os("SNWFC_FQPM_ORACLE") {
        Some(p) => Some(PathBuf::from(p)),
        None if venv.is_file() => Some(venv),
        None => None,
    }
}

fn repository_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// HCIPy's FQPM Lyot fields (no stop) of `fields` on a `p`-pixel pupil grid, through the files
/// `fqpm_oracle.py` reads and writes (complex128, little endian, row-major).
fn hcipy_lyot_fields(
    python: &Path,
    p: usize,
    fields: &[(&str, &Wavefront)],
) -> Vec<Array2<Complex64>> {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("fqpm_oracle");
    std::fs::create_dir_all(&dir).unwrap();
    for (name, wf) in fields {
        let bytes: Vec<u8> = wf
            .as_slice()
            .iter()
            .flat_map(|c| [c.re.to_le_bytes(), c.im.to_le_bytes()].concat())
            .collect();
        std::fs::write(dir.join(format!("{name}.in")), bytes).unwrap();
    }
    let script = repository_root().join("bench/compare/fqpm_oracle.py");
    let o = std::process::Command::new(python)
        .arg(&script)
        .arg(&dir)
        .arg(p.to_string())
        .args(fields.iter().map(|(n, _)| *n))
        .output()
        .unwrap_or_else(|e| panic!("{}: {e}", python.display()));
    let report = [&o.stdout, &o.stderr].map(|b| String::from_utf8_lossy(b).into_owned());
    assert!(o.status.success(), "HCIPy FQPM oracle: {}", report.concat());
    fields
        .iter()
        .map(|(name, _)| {
            let bytes = std::fs::read(dir.join(format!("{name}.out"))).unwrap();
            assert_eq!(bytes.len(), 16 * p * p, "{name}.out");
            let value = |k: usize| f64::from_le_bytes(bytes[8 * k..8 * k + 8].try_into().unwrap());
            Array2::from_shape_fn((p, p), |(r, c)| {
                let k = 2 * (r * p + c);
                Complex64::new(value(k), value(k + 1))
            })
        })
        .collect()
}

/// `||a - b|| / ||b||` (Frobenius).
fn relative_l2(a: &Array2<Complex64>, b: &Array2<Complex64>) -> f64 {
    let d: f64 = a.iter().zip(b).map(|(x, y)| (x - y).norm_sqr()).sum();
    (d / b.iter().map(|y| y.norm_sqr()).sum::<f64>()).sqrt()
}

/// The entrance field of a source at `(alpha_x, alpha_y)` lambda/D.
fn tilted(f: &Fqpm, alpha_x: f64, alpha_y: f64) -> Wavefront {
    let grid = *f.pupil_grid();
    let mut e = f.entrance(1.0).unwrap();
    for ((r, c), v) in e.field_mut().indexed_iter_mut() {
        let phase = 2.0 * PI * (alpha_x * grid.coord(c) + alpha_y * grid.coord(r));
        *v *= Complex64::from_polar(1.0, phase);
    }
    e
}

/// HCIPy 0.7.1's `FQPMCoronagraph(grid)` (defaults: q = 1024, scaling 4, window 32; an
/// independent multi-scale implementation: Hann windows, coarse levels corrected by the finer
/// ones) on the same 128-px grey circular pupil, for an on-axis star and sources at
/// (1.5, 0) (on a phase step), (1.4, 1.4) and (3, 2) lambda/D, through
/// `bench/compare/fqpm_oracle.py`. The Lyot fields before the stop agree to 2.8e-3 - 4.4e-3
/// (relative L2 over the plane; inside the 0.99 D stop 0.8e-3 - 2.8e-3 of the entrance field
/// through it). The difference is HCIPy's step error: its coarse level samples the focal plane
/// at 2 per lambda/D (ours 4), and against the exact discrete field it is off by 3.3e-3 -
/// 4.7e-3, ours by 0.7e-3 - 1.2e-3 (the ratio ~4 of the steps' squares).
#[test]
fn the_lyot_fields_match_hcipy() {
    let Some(python) = oracle_python() else {
        eprintln!("no bench/compare/.venv and no SNWFC_FQPM_ORACLE: HCIPy FQPM oracle not run");
        return;
    };
    let p = 128;
    let f = circular(p, Some(0.99), VortexSampling::default());
    let cases = [
        ("on_axis", 0.0, 0.0),
        ("x_1_5", 1.5, 0.0),
        ("diagonal_2", 1.4, 1.4),
        ("off_4", 3.0, 2.0),
    ];
    let entrances: Vec<Wavefront> = cases
        .iter()
        .map(|&(_, ax, ay)| tilted(&f, ax, ay))
        .collect();
    let named: Vec<(&str, &Wavefront)> = cases
        .iter()
        .zip(&entrances)
        .map(|(c, e)| (c.0, e))
        .collect();
    let hcipy = hcipy_lyot_fields(&python, p, &named);
    let t = f.lyot_stop().transmission();
    for ((name, e), h) in named.iter().zip(&hcipy) {
        let ours = f.lyot_field(e).unwrap();
        let exact = exact_fqpm(e.field());
        let stopped =
            |a: &Array2<Complex64>| Array2::from_shape_fn(a.dim(), |(r, c)| a[[r, c]] * t[[r, c]]);
        let open: f64 = e
            .field()
            .iter()
            .zip(t)
            .map(|(a, t)| (a * t).norm_sqr())
            .sum();
        let in_stop = |a: &Array2<Complex64>, b: &Array2<Complex64>| {
            (stopped(a)
                .iter()
                .zip(&stopped(b))
                .map(|(x, y)| (x - y).norm_sqr())
                .sum::<f64>()
                / open)
                .sqrt()
        };
        let (versus, versus_in_stop) = (relative_l2(ours.field(), h), in_stop(ours.field(), h));
        eprintln!(
            "{name}: ours vs HCIPy {:.3e} (in stop {:.3e}), ours vs exact {:.3e} (in stop {:.3e}), HCIPy vs exact {:.3e} (in stop {:.3e}); max |ours - HCIPy| {:.3e}",
            relative_l2(ours.field(), h), in_stop(ours.field(), h),
            relative_l2(ours.field(), &exact), in_stop(ours.field(), &exact),
            relative_l2(h, &exact), in_stop(h, &exact), max_difference(ours.field(), h)
        );
        assert!(versus < 6e-3, "{name}: {versus:e} relative to HCIPy");
        assert!(
            versus_in_stop < 4e-3,
            "{name}: {versus_in_stop:e} in the stop"
        );
    }
}

/// Rotates a square field by +90 degrees (x -> y, y -> -x in the grid's centred coordinates).
fn rotate(f: &Array2<Complex64>) -> Array2<Complex64> {
    let n = f.nrows();
    Array2::from_shape_fn((n, n), |(r, c)| f[[c, n - 1 - r]])
}

proptest! {
    #![proptest_config(fixed_seed_config(8, 0x0f9a_4d12, "proptest-regressions/fqpm.txt"))]

    /// `sign(u) sign(v)` changes sign under a quarter turn and every level is sampled on grids
    /// with that symmetry: `L[R E] = -R L[E]` (to rounding); and no energy is created
    /// (`|L|^2 <= |E|^2`: each level is a Fourier filter with `|M| <= 1`, weights summing to 1).
    #[test]
    fn quarter_turn_antisymmetry_and_no_energy_created(seed in any::<u64>()) {
        let grid = Grid::pupil_across(24).unwrap();
        let sampling = VortexSampling { window_radius: 4.0, levels: 4, ..Default::default() };
        let pupil = AmplitudeMask::new(grid, Array2::ones((24, 24))).unwrap();
        let stop = LyotStop::new(grid, Array2::ones((24, 24))).unwrap();
        let fqpm = Fqpm::new(pupil, sampling, stop, 24).unwrap();
        let e = random_wavefront(grid, 1.0, seed);
        let l = fqpm.lyot_field(&e).unwrap();
        let er = Wavefront::from_field(rotate(e.field()), grid, 1.0).unwrap();
        let lr = fqpm.lyot_field(&er).unwrap();
        let expected = rotate(l.field()).mapv(|v| -v);
        let scale = l.field().iter().fold(0.0f64, |m, v| m.max(v.norm()));
        let worst = max_difference(lr.field(), &expected);
        prop_assert!(worst <= 1e-12 * scale, "rotation: {worst:e} of {scale:e}");
        prop_assert!(l.power() <= e.power() * (1.0 + 1e-9), "{} > {}", l.power(), e.power());
    }
}
