//! The instrument's band path against the experiments' own paths, bit for bit (regression
//! guards of the port: the same plans, the same operations in the same order). The old paths
//! stay exercised elsewhere (`snwfc::coronagraph::contrast_images`, `aplc_broadband`,
//! `vortex_broadband`: the reproduction and the Python package; optics-core's `Polychromatic`).

use optics_core::{Operator, Polychromatic, Wavefront};
use snwfc::coronagraph::{
    aplc_broadband, vortex_broadband, vortex_contrast_images, CoronagraphConfig, CoronagraphKind,
    VortexConfig,
};
use snwfc::null::BandpassConfig;
use snwfc::psf::PsfConfig;

fn small(kind: CoronagraphKind, band: bool) -> CoronagraphConfig {
    let mut c = CoronagraphConfig::gpi_paper();
    c.pupil_pixels = 64;
    c.image_size = 256;
    c.kind = kind;
    if kind == CoronagraphKind::Vortex {
        c.vortex = Some(VortexConfig::default());
    }
    if band {
        c.bandpass = Some(BandpassConfig::uniform(0.1, 3));
    }
    c
}

#[test]
fn coronagraph_images_through_the_instrument_are_the_old_images_bit_for_bit() {
    for kind in [CoronagraphKind::Aplc, CoronagraphKind::Vortex] {
        let c = small(kind, true);
        let run = c.run_instrument().unwrap();
        let band = snwfc::null::optional_bandpass(&c.bandpass, c.wavelength_m.get())
            .unwrap()
            .unwrap();
        let (old, old_bb) = if kind == CoronagraphKind::Aplc {
            let setup = c.build().unwrap();
            let ab = c.aberrations(&setup).unwrap();
            let im = c.images(&setup, &ab).unwrap();
            (im, aplc_broadband(setup, band, &ab).unwrap())
        } else {
            let setup = c.build_vortex().unwrap();
            let ab = c.aberrations_on(&setup.grid, &setup.pupil).unwrap();
            let wl = c.wavelength_m.get();
            let im = vortex_contrast_images(&setup.vortex, wl, &ab.phase, &ab.amplitude).unwrap();
            (im, vortex_broadband(setup, band, &ab).unwrap())
        };
        let (new, new_bb) = (&run.images, run.broadband.as_ref().unwrap());
        assert_eq!(new.peak, old.peak, "{kind:?}");
        assert_eq!(new.image, old.image, "{kind:?}");
        assert_eq!(new.image_aberrated, old.image_aberrated, "{kind:?}");
        assert_eq!(new.field, old.field, "{kind:?}");
        assert_eq!(new.field_aberrated, old.field_aberrated, "{kind:?}");
        assert_eq!(new_bb.peak, old_bb.peak, "{kind:?}");
        assert_eq!(new_bb.image, old_bb.image, "{kind:?}");
        assert_eq!(new_bb.image_aberrated, old_bb.image_aberrated, "{kind:?}");
        assert_eq!(new_bb.cube, old_bb.cube, "{kind:?}");
        assert_eq!(new_bb.cube_aberrated, old_bb.cube_aberrated, "{kind:?}");
    }
}

#[test]
fn psf_through_the_instrument_is_polychromatic_bit_for_bit() {
    let mut c: PsfConfig = toml::from_str(
        "image_size = 256\nbeam_ratio = 4\n[[sine_waves]]\namplitude_rad = 0.3\nangle_deg = 20\ncpa = 10\n",
    )
    .unwrap();
    c.bandpass = Some(BandpassConfig::uniform(0.2, 3));
    let out = snwfc::psf::run_with_cube(&c).unwrap();
    let grid = c.validate().unwrap();
    let optics = c.broadband_optics().unwrap();
    let focal = *c.propagator().unwrap().output_grid_ref();
    let band = snwfc::null::optional_bandpass(&c.bandpass, c.wavelength_m.get())
        .unwrap()
        .unwrap();
    let poly = Polychromatic::new(&grid, &focal, band).unwrap();
    let old = poly
        .intensity_cube(|l| optics.forward(&Wavefront::flat(grid, l)?))
        .unwrap();
    assert_eq!(out.image, old.image);
    assert_eq!(out.cube.unwrap().images, old.per_wavelength);
    // Monochromatic: the FFT image of the pupil optics with the phase screen.
    c.bandpass = None;
    let (image, _) = snwfc::psf::run(&c).unwrap();
    let field = c
        .pupil_optics()
        .unwrap()
        .forward(&Wavefront::flat(grid, c.wavelength_m.get()).unwrap())
        .unwrap();
    assert_eq!(image, c.propagator().unwrap().intensity(&field).unwrap());
}

#[test]
fn every_registered_kind_images_through_the_instrument() {
    // Physics checks: the perfect coronagraph removes the unaberrated star (to rounding),
    // every kind dims it below its own off-axis peak, the aberrations add light.
    let c = small(CoronagraphKind::Aplc, false);
    for entry in snwfc::coronagraph::KINDS {
        let parts = c.parts(entry.name).unwrap();
        let coronagraph = (entry.build)(&c.kind_options(), &parts).unwrap();
        assert_eq!(coronagraph.kind(), entry.name);
        let wl = c.wavelength_m.get();
        let instrument = snwfc::coronagraph::coronagraph_instrument(coronagraph, wl).unwrap();
        let ab = c.aberrations_on(&parts.grid, &parts.pupil).unwrap();
        let aberration = snwfc::coronagraph::entrance_aberration(parts.grid, &ab, wl).unwrap();
        let im = snwfc::coronagraph::instrument_contrast_images(&instrument, aberration).unwrap();
        let max = |a: &ndarray::Array2<f64>| a.iter().cloned().fold(0.0, f64::max);
        assert!(max(&im.image) < 0.1, "{}: {}", entry.name, max(&im.image));
        assert!(im.image_aberrated.sum() > im.image.sum(), "{}", entry.name);
        if entry.name == "perfect" {
            assert!(max(&im.image) < 1e-20, "perfect: {}", max(&im.image));
        }
    }
    assert!(snwfc::coronagraph::kind_entry("lyot-classic").is_err());
}
