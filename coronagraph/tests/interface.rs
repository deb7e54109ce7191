//! Physics checks of the [`Coronagraph`] implementations: the Lyot-plane access of every kind
//! has its adjoint (`<L x, y> = <x, L* y>` on random complex fields, 1e-12 relative, and the
//! scratch-reusing calls give the same numbers twice into junk-filled buffers), and the trait's
//! reference peak is the inherent one bit for bit (the trait delegates). Also the kind names
//! and the planes each kind reports.

mod common;
use common::{small_vortex, LyotAccess};
use coronagraph::{Aplc, Apodizer, Coronagraph, FocalPlaneMask, LyotStop, PerfectCoronagraph};
use ndarray::Array2;
use optics_core::{AmplitudeMask, Grid, Operator, Wavefront};

const WAVELENGTH: f64 = 1.65e-6;

fn circular_pupil(p: usize) -> AmplitudeMask {
    let grid = Grid::pupil_across(p).unwrap();
    AmplitudeMask::new(grid, pupil::circular_pupil(&grid, 2).unwrap()).unwrap()
}

/// A small APLC (grey apodizer unless `clear`) with a grey stop on an `l`-pixel Lyot grid.
fn small_aplc(p: usize, l: usize, clear: bool) -> Aplc {
    let pupil = circular_pupil(p);
    let grid = *pupil.grid();
    let apodizer = if clear {
        Apodizer::clear(grid)
    } else {
        let apod =
            Array2::from_shape_fn((p, p), |(r, c)| 0.5 + 0.5 * ((r * 3 + c) % 7) as f64 / 7.0);
        Apodizer::new(grid, apod).unwrap()
    };
    let lyot = coronagraph::lyot_grid_for(&grid, l).unwrap();
    let stop = Array2::from_shape_fn((l, l), |(r, c)| ((r + 2 * c) % 5) as f64 / 4.0);
    Aplc::new(
        pupil,
        apodizer,
        FocalPlaneMask::occulting_disk(3.0, 3.0).unwrap(),
        LyotStop::new(lyot, stop).unwrap(),
        2 * l,
    )
    .unwrap()
}

fn assert_lyot_adjoint(c: &impl Coronagraph, seed: u64) {
    optics_core::testkit::assert_adjoint(&LyotAccess(c), WAVELENGTH, seed, 1e-12);
}

#[test]
fn the_lyot_access_of_every_kind_has_its_adjoint() {
    for (p, l) in [(16, 16), (16, 22)] {
        assert_lyot_adjoint(&small_aplc(p, l, false), 41);
        assert_lyot_adjoint(&small_aplc(p, l, true), 42);
    }
    for charge in [2, 4, 6] {
        assert_lyot_adjoint(&small_vortex(charge), 43);
    }
    assert_lyot_adjoint(
        &PerfectCoronagraph::new(circular_pupil(16), 40).unwrap(),
        44,
    );
}

#[test]
fn the_trait_reference_peak_is_the_inherent_one() {
    let aplc = small_aplc(16, 22, false);
    let want = aplc.reference_peak(WAVELENGTH).unwrap();
    assert_eq!(
        Coronagraph::reference_peak(&aplc, WAVELENGTH)
            .unwrap()
            .to_bits(),
        want.to_bits()
    );
    let vortex = small_vortex(2);
    let want = vortex.reference_peak(WAVELENGTH).unwrap();
    assert_eq!(
        Coronagraph::reference_peak(&vortex, WAVELENGTH)
            .unwrap()
            .to_bits(),
        want.to_bits()
    );
    let perfect = PerfectCoronagraph::new(circular_pupil(16), 40).unwrap();
    let want = perfect.reference_peak(WAVELENGTH).unwrap();
    assert_eq!(
        Coronagraph::reference_peak(&perfect, WAVELENGTH)
            .unwrap()
            .to_bits(),
        want.to_bits()
    );
}

/// The trait's Lyot field is the inherent `lyot_field` bit for bit, for every kind, and the
/// trait's entrance field is the inherent one.
#[test]
fn the_trait_lyot_field_is_the_inherent_one() {
    fn through_trait(c: &impl Coronagraph, e: &Wavefront) -> Wavefront {
        let mut s = c.make_scratch();
        let mut out = Wavefront::zeros(Grid::pupil_across(3).unwrap(), 1.0).unwrap();
        c.lyot_field_into(e, &mut out, &mut s).unwrap();
        assert_eq!(out.grid(), c.lyot_grid());
        out
    }
    let random = |g: &Grid| optics_core::testkit::random_wavefront(*g, WAVELENGTH, 7);
    let aplc = small_aplc(16, 22, false);
    let e = random(aplc.pupil_grid());
    assert_eq!(
        through_trait(&aplc, &e).field(),
        aplc.lyot_field(&e).unwrap().field()
    );
    let vortex = small_vortex(4);
    let e = random(vortex.pupil_grid());
    assert_eq!(
        through_trait(&vortex, &e).field(),
        vortex.lyot_field(&e).unwrap().field()
    );
    let perfect = PerfectCoronagraph::new(circular_pupil(16), 40).unwrap();
    let e = random(perfect.input_grid());
    assert_eq!(
        through_trait(&perfect, &e).field(),
        perfect.lyot_field(&e).unwrap().field()
    );
    let want = aplc.entrance(WAVELENGTH).unwrap();
    assert_eq!(
        Coronagraph::entrance(&aplc, WAVELENGTH).unwrap().field(),
        want.field()
    );
}

/// Kind names, the stop and the planes each kind reports.
#[test]
fn every_kind_names_itself_and_its_planes() {
    let aplc = small_aplc(16, 22, false);
    assert_eq!(aplc.kind(), "aplc");
    assert_eq!(Coronagraph::lyot_grid(&aplc).n(), 22);
    assert_eq!(Coronagraph::image_grid(&aplc), aplc.image_grid());
    assert!(Coronagraph::lyot_stop(&aplc).is_some());
    assert_eq!(small_aplc(16, 16, true).kind(), "lyot");
    let vortex = small_vortex(2);
    assert_eq!(vortex.kind(), "vortex");
    assert_eq!(Coronagraph::lyot_grid(&vortex), vortex.pupil_grid());
    let perfect = PerfectCoronagraph::new(circular_pupil(16), 40).unwrap();
    assert_eq!(perfect.kind(), "perfect");
    assert_eq!(Coronagraph::lyot_grid(&perfect), perfect.input_grid());
    assert!(Coronagraph::lyot_stop(&perfect).is_none());
}

/// A scratch made by another coronagraph is an error, not undefined behaviour.
#[test]
fn a_scratch_of_another_kind_is_an_error() {
    let vortex = small_vortex(2);
    let aplc = small_aplc(16, 16, false);
    let mut s = Operator::make_scratch(&vortex);
    let e = aplc.entrance(WAVELENGTH).unwrap();
    let mut out = e.clone();
    assert!(aplc.lyot_field_into(&e, &mut out, &mut s).is_err());
    assert!(aplc.lyot_field_adjoint_into(&e, &mut out, &mut s).is_err());
}
