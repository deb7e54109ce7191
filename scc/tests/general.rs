//! Physics checks of the general Lyot-plane path (`SccModel::with_coronagraph`): an APLC
//! driven through it gives the Babinet path's image, `I-`, linear response and true field to
//! rounding (two independent computations of the same Lyot-plane field: the Babinet kernel on
//! a larger Lyot grid against the model's own hole MFTs); its operator has an adjoint; an SCC
//! behind a charge-2 vortex and behind an FQPM runs, and its `I-` is the product of the true
//! science field and the conjugate reference field at the dark-hole pixels, as the APLC's is.

mod common;

use common::{field, half_dh, phase_screen, reference_hole, rel};
use coronagraph::{
    lyot_grid_for, Aplc, Apodizer, Coronagraph, FocalPlaneMask, Fqpm, LyotStop, Vortex,
    VortexSampling,
};
use ndarray::Array2;
use num_complex::Complex64;
use optics_core::testkit::assert_adjoint;
use optics_core::{AmplitudeMask, Grid};
use scc::{
    lyot_side_for_hole, pad_to_side, padded_for_hole, LinearResponse, ReferenceHole, SccModel,
    TrueField,
};

const WAVELENGTH: f64 = 1.65e-6;

/// The parts of a small APLC: a clear circular pupil of `p` pixels, a `(1 - 4 r^2)` apodizer
/// (`clear`: none), a Lyot stop undersized to 0.9, a 3 lambda/D occulting disk.
fn aplc_parts(p: usize, clear: bool) -> (AmplitudeMask, Apodizer, FocalPlaneMask, Array2<f64>) {
    let grid = Grid::pupil_across(p).unwrap();
    let pupil = pupil::circular_pupil(&grid, 4).unwrap();
    let stop = pupil::grey_mask(&grid, &pupil::Circular::new(0.9).unwrap(), 4).unwrap();
    let apodizer = if clear {
        Apodizer::clear(grid)
    } else {
        let map = Array2::from_shape_fn((p, p), |(r, c)| {
            (1.0 - 4.0 * (grid.coord(r).powi(2) + grid.coord(c).powi(2))).max(0.0)
        });
        Apodizer::new(grid, map).unwrap()
    };
    let fpm = FocalPlaneMask::occulting_disk_supersampled(3.0, 4.0, 8).unwrap();
    (
        AmplitudeMask::new(grid, pupil).unwrap(),
        apodizer,
        fpm,
        stop,
    )
}

/// The same APLC on both paths: the Babinet path (stop on the entrance grid) and the general
/// path (the stop zero-padded onto the Lyot grid the hole needs).
fn both_paths(p: usize, n: usize, clear: bool, hole: ReferenceHole) -> (SccModel, SccModel) {
    let (pupil, apodizer, fpm, stop) = aplc_parts(p, clear);
    let grid = *pupil.grid();
    let fast = Aplc::new(
        pupil.clone(),
        apodizer.clone(),
        fpm.clone(),
        LyotStop::new(grid, stop.clone()).unwrap(),
        n,
    )
    .unwrap();
    let side = lyot_side_for_hole(&grid, &hole);
    assert!(side > p);
    let lyot_grid = lyot_grid_for(&grid, side).unwrap();
    let padded = LyotStop::new(lyot_grid, pad_to_side(&stop, side).unwrap()).unwrap();
    let general = Aplc::new(pupil, apodizer, fpm, padded, n).unwrap();
    (
        SccModel::new(fast, hole, WAVELENGTH, None).unwrap(),
        SccModel::with_coronagraph(Box::new(general), hole, WAVELENGTH, None).unwrap(),
    )
}

/// Largest `|a - b|` over the largest `|b|`.
fn max_rel(a: &Array2<f64>, b: &Array2<f64>) -> f64 {
    let max = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let diff = a
        .iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    diff / max
}

#[test]
fn an_aplc_through_the_general_path_equals_the_babinet_path() {
    for clear in [false, true] {
        let (fast, general) = both_paths(32, 192, clear, reference_hole(1.7, 0.1, 20.0));
        assert!(fast.aplc().is_some() && general.aplc().is_none());
        assert_eq!(fast.sideband_mask(), general.sideband_mask());
        assert_eq!(fast.sideband(), general.sideband());
        let e = field(&fast, &phase_screen(&fast, 0.05, 8.0, 3));
        for hole_open in [true, false] {
            let (a, b) = (
                general.image(&e, hole_open).unwrap(),
                fast.image(&e, hole_open).unwrap(),
            );
            let r = max_rel(&a, &b);
            println!("clear {clear}, hole {hole_open}: image {r:e}");
            assert!(r < 1e-12, "clear {clear}, hole {hole_open}: image {r:e}");
        }
        let region = half_dh(&fast, 1.0, 12.0, 12.0);
        let (ef, eg) = (
            fast.extractor(&region).unwrap(),
            general.extractor(&region).unwrap(),
        );
        let i_fast = ef.extract_dh(&fast.image(&e, true).unwrap()).unwrap();
        let i_general = eg.extract_dh(&general.image(&e, true).unwrap()).unwrap();
        let r = rel(&i_general, &i_fast);
        println!("clear {clear}: I- {r:e}");
        assert!(r < 1e-12, "clear {clear}: I- {r:e}");
        // The linear response to one DM mode.
        let phi = dm::FourierModeSet::half_nyquist(8, 0.0, 0.5)
            .unwrap()
            .modes()[5]
            .phase_map(fast.grid());
        let de = ndarray::Zip::from(&e)
            .and(&phi)
            .map_collect(|e, p| e * Complex64::new(0.0, 0.01 * p));
        let (lf, lg) = (
            LinearResponse::new(&fast, &ef, e.clone()).unwrap(),
            LinearResponse::new(&general, &eg, e.clone()).unwrap(),
        );
        let (mut sf, mut sg) = (lf.make_scratch(), lg.make_scratch());
        let r_fast = lf.response(&de, &mut sf).unwrap().to_vec();
        let r = rel(lg.response(&de, &mut sg).unwrap(), &r_fast);
        println!("clear {clear}: linear response {r:e}");
        assert!(r < 1e-12, "clear {clear}: linear response {r:e}");
        // The perfect estimator's true field.
        let measure = |model: &SccModel| {
            let truth = TrueField::new(model, region.pixels()).unwrap();
            let mut y = vec![0.0; 2 * region.len()];
            let mut s = truth.make_scratch(model);
            truth.measure(model, &e, &mut s, &mut y).unwrap();
            y
        };
        let (yf, yg) = (measure(&fast), measure(&general));
        let norm = yf.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let d = yf
            .iter()
            .zip(&yg)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        println!("clear {clear}: true field {:e}", d / norm);
        assert!(d < 1e-12 * norm, "clear {clear}: true field {:e}", d / norm);
    }
}

#[test]
fn the_mask_removed_path_relays_the_entrance_field_and_refuses_an_apodized_aplc() {
    // Clear apodizer: the relay is the Babinet path's mask-removed field, so the contrast
    // normalisations agree; with an apodizer the general path cannot see it and says so.
    let (fast, general) = both_paths(32, 192, true, reference_hole(1.7, 0.1, 20.0));
    let (a, b) = (
        general.reference_peak().unwrap(),
        fast.reference_peak().unwrap(),
    );
    assert!((a - b).abs() < 1e-12 * b, "{a} vs {b}");
    let (_, apodized) = both_paths(32, 192, false, reference_hole(1.7, 0.1, 20.0));
    let err = apodized.reference_peak().unwrap_err().to_string();
    assert!(err.contains("SccModel::new"), "{err}");
}

#[test]
fn the_general_path_has_an_adjoint() {
    for angle in [0.0, 30.0] {
        let (_, general) = both_paths(24, 96, false, reference_hole(1.5, 0.1, angle));
        assert_adjoint(&general, WAVELENGTH, 7, 1e-12);
        for kind in ["vortex", "fqpm"] {
            let (_, model) = padded_model(kind, 32, 4, reference_hole(1.6, 0.12, angle));
            assert_adjoint(&model, WAVELENGTH, 11, 1e-12);
        }
    }
}

#[test]
fn a_lyot_grid_without_the_hole_is_refused_with_the_side_it_needs() {
    let (pupil, apodizer, fpm, stop) = aplc_parts(24, true);
    let grid = *pupil.grid();
    let hole = reference_hole(1.5, 0.1, 0.0);
    let aplc = Aplc::new(pupil, apodizer, fpm, LyotStop::new(grid, stop).unwrap(), 96).unwrap();
    let err = SccModel::with_coronagraph(Box::new(aplc), hole, WAVELENGTH, None)
        .err()
        .unwrap()
        .to_string();
    let need = lyot_side_for_hole(&grid, &hole);
    assert!(err.contains(&format!("at least {need} pixels")), "{err}");
    assert!(err.contains("Lyot grid has 24"), "{err}");
}

/// The coronagraphs behind which the SCC is checked on a padded grid: a charge-2 vortex and
/// the FQPM, from the padded pupil, stop and image side.
fn build(kind: &str, pupil: AmplitudeMask, stop: LyotStop, n: usize) -> Box<dyn Coronagraph> {
    let sampling = VortexSampling::default();
    match kind {
        "vortex" => Box::new(Vortex::new(pupil, 2, sampling, stop, n).unwrap()),
        _ => Box::new(Fqpm::new(pupil, sampling, stop, n).unwrap()),
    }
}

/// An SCC behind `kind` ([`build`]) on a clear circular pupil of `p` pixels (Lyot stop 0.95 of
/// the pupil), padded to the side `hole` needs, `beam_ratio` pixels per lambda/D; and the
/// unpadded pupil grid.
fn padded_model(kind: &str, p: usize, beam_ratio: usize, hole: ReferenceHole) -> (Grid, SccModel) {
    let grid = Grid::pupil_across(p).unwrap();
    let pupil = AmplitudeMask::new(grid, pupil::circular_pupil(&grid, 4).unwrap()).unwrap();
    let stop = pupil::grey_mask(&grid, &pupil::Circular::new(0.95).unwrap(), 4).unwrap();
    let (pupil, stop) = padded_for_hole(&pupil, &stop, &hole).unwrap();
    let side = pupil.grid().n();
    let coronagraph = build(kind, pupil, stop, beam_ratio * p);
    assert!(side > p && coronagraph.lyot_grid().n() == side);
    assert_eq!(coronagraph.kind(), kind);
    let model = SccModel::with_coronagraph(coronagraph, hole, WAVELENGTH, None).unwrap();
    (grid, model)
}

/// `rel(I-, A_S conj A_R)` at the dark-hole pixels of `model` for the entrance field `e`: `I-`
/// extracted from the SCC image, `A_S` the perfect estimator's true science field, `A_R` the
/// reference field.
fn i_minus_against_true_field(model: &SccModel, e: &Array2<Complex64>) -> f64 {
    let region = half_dh(model, 1.0, 12.0, 12.0);
    let i_minus = model
        .extractor(&region)
        .unwrap()
        .extract_dh(&model.image(e, true).unwrap())
        .unwrap();
    let truth = TrueField::new(model, region.pixels()).unwrap();
    let npix = region.len();
    let mut y = vec![0.0; 2 * npix];
    let mut s = truth.make_scratch(model);
    truth.measure(model, e, &mut s, &mut y).unwrap();
    let reference = model.reference_field(e, region.pixels()).unwrap();
    let expected: Vec<Complex64> = (0..npix)
        .map(|k| Complex64::new(y[k], y[npix + k]) * reference[k].conj())
        .collect();
    rel(&i_minus, &expected)
}

/// The SCC behind `kind` on a 32-pixel pupil at beam ratio 6 with a hole at 1.7 D: its image
/// is finite, the coronagraph rejects the unaberrated star (dark hole below `floor` of the
/// peak), and `rel(I-, A_S conj A_R)` at the dark-hole pixels, returned.
fn check_behind(kind: &str, floor: f64) -> f64 {
    // Beam ratio 6: the lobe of a hole at 1.7 D (radius ~ 0.5 D) fits the +-3 D sampled, so
    // the mask holds all of it and I- is the product of the fields to the FFT's rounding.
    let hole = reference_hole(1.7, 0.1, 0.0);
    let (grid, model) = padded_model(kind, 32, 6, hole);
    assert!(grid.n() < model.grid().n());
    assert!(!model.sideband().wraps);
    assert_eq!(model.general_coronagraph().unwrap().kind(), kind);
    assert!(model.aplc().is_none());
    // The entrance field lives on the padded grid: the phase screen over the pupil.
    let e = field(&model, &phase_screen(&model, 0.05, 8.0, 3));
    let image = model.image(&e, true).unwrap();
    assert!(image.iter().all(|v| v.is_finite()));
    let peak = model.reference_peak().unwrap();
    let star = model.image(&model.entrance(), false).unwrap();
    let region = half_dh(&model, 1.0, 12.0, 12.0);
    let dh = region
        .pixels()
        .iter()
        .fold(0.0f64, |m, &(r, c)| m.max(star[[r, c]]));
    println!("{kind}: unaberrated dark hole {:e} of the peak", dh / peak);
    assert!(
        dh < floor * peak,
        "{kind}: dark hole {:e} of the peak",
        dh / peak
    );
    i_minus_against_true_field(&model, &e)
}

#[test]
fn an_scc_behind_a_vortex_or_an_fqpm_measures_the_true_field() {
    // The APLC case, the same check (classical Lyot on the same pupil, Babinet path).
    let hole = reference_hole(1.7, 0.1, 0.0);
    let aplc = common::lyot_model(32, 192, 0.9, 3.0, hole);
    let e_aplc = field(&aplc, &phase_screen(&aplc, 0.05, 8.0, 3));
    let r_aplc = i_minus_against_true_field(&aplc, &e_aplc);
    println!("I- against A_S conj A_R: APLC {r_aplc:e}");
    assert!(r_aplc < 1e-9, "{r_aplc:e}");
    for kind in ["vortex", "fqpm"] {
        let r = check_behind(kind, 1e-3);
        println!("I- against A_S conj A_R: {kind} {r:e}");
        assert!(r < 1e-9, "{kind}: {r:e}");
    }
}

/// A model built on the unpadded pupil grid (`SccModel::with_coronagraph_on`) is the padded
/// model with the zero-padding inside: its image of a field on the pupil grid equals, bit for
/// bit, the padded model's image of that field zero-padded (the same floating-point
/// operations on the same arrays); its pupil is the padded pupil cropped; its operator has an
/// adjoint (the crop is the padding's adjoint).
#[test]
fn a_model_on_the_unpadded_grid_pads_inside() {
    let hole = reference_hole(1.6, 0.12, 30.0);
    for kind in ["vortex", "fqpm"] {
        let (grid, padded) = padded_model(kind, 32, 4, hole);
        let side = padded.grid().n();
        // The same coronagraph as `padded_model`'s (its own is not reachable by value).
        let pupil = AmplitudeMask::new(grid, pupil::circular_pupil(&grid, 4).unwrap()).unwrap();
        let stop = pupil::grey_mask(&grid, &pupil::Circular::new(0.95).unwrap(), 4).unwrap();
        let (pp, ps) = padded_for_hole(&pupil, &stop, &hole).unwrap();
        let inner = SccModel::with_coronagraph_on(
            build(kind, pp, ps, 4 * 32),
            &grid,
            hole,
            WAVELENGTH,
            None,
        )
        .unwrap();
        assert_eq!(inner.grid().n(), 32);
        let a = (side - 32) / 2;
        assert_eq!(
            inner.pupil(),
            &padded
                .pupil()
                .slice(ndarray::s![a..a + 32, a..a + 32])
                .to_owned()
        );
        let e_small = field(&inner, &phase_screen(&inner, 0.05, 8.0, 3));
        let e_padded = pad_to_side(&e_small.mapv(|v| v.re), side)
            .unwrap()
            .mapv(|v| Complex64::new(v, 0.0))
            + pad_to_side(&e_small.mapv(|v| v.im), side)
                .unwrap()
                .mapv(|v| Complex64::new(0.0, v));
        for hole_open in [true, false] {
            assert_eq!(
                inner.image(&e_small, hole_open).unwrap(),
                padded.image(&e_padded, hole_open).unwrap(),
                "{kind}, hole {hole_open}"
            );
        }
        assert_eq!(
            inner.reference_peak().unwrap(),
            padded.reference_peak().unwrap()
        );
        assert_adjoint(&inner, WAVELENGTH, 13, 1e-12);
    }
}
