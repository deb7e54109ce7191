//! Physics checks of the segmented pupils: binned open areas against the
//! exact geometry, segment counts, the segmented mirror's phase (only inside the segment moved,
//! `exp(i 2 pi m h / lambda)` there) and adjoint, Lyot stops from the same geometry, and the
//! one-line parameter errors.

use optics_core::testkit::{assert_adjoint, fixed_seed_config, random_wavefront};
use optics_core::{Complex64, Grid, Operator, Passage, Wavefront};
use proptest::prelude::*;
use pupil::segmented::gmt;
use pupil::{
    elt, keck, tmt, Aperture, GmtAperture, HexLayout, HexOrientation, HexSegmentedAperture,
    LyotMargins, OuterClip, SegmentPose, SegmentedAperture, SegmentedMirror, SegmentedPupil,
};
use std::f64::consts::PI;

const LAMBDA: f64 = 1.65e-6;

/// Relative error of the binned open area against the exact one.
fn area_error(ap: &impl SegmentedAperture, n: usize, s: usize) -> f64 {
    let g = Grid::pupil_across(n).unwrap();
    let p = SegmentedPupil::sample(&g, ap, s).unwrap();
    let exact = ap.analytic_area();
    (p.open_area() - exact) / exact
}

/// The open area to 1e-4 at supersampling 8. The binning error is set by the straight
/// edges that run along the sampling rows and columns (the flat-top hexagons' top and bottom
/// flats, the vertical spiders): each is off by up to half a sub-pixel, `D / (2 n s)`, times its
/// length, and the ELT has ~1100 m of such flats. At 512 px the ELT and Keck miss 1e-4
/// (measured 1.35e-4 and -2.2e-4); at 1024 px x 8 (sub-pixels of 4.9 mm on the ELT, 3.7 mm on
/// the TMT, 1.3 mm on Keck, against 4, 2.5 and 3 mm gaps) all four are within 1e-4: measured
/// ELT +3.0e-6, TMT -6.4e-5 (its two vertical spiders' edges on the column lattice),
/// Keck +4.8e-5, GMT -4.0e-7. 67 M samples per pupil, so this runs in release only.
#[test]
#[cfg_attr(
    debug_assertions,
    ignore = "1024^2 pixels x 64 sub-pixels per pupil: run with --release"
)]
fn open_area_matches_the_exact_geometry_at_supersampling_8() {
    for (name, err) in [
        ("ELT", area_error(&elt::aperture(), 1024, 8)),
        ("TMT", area_error(&tmt::aperture(), 1024, 8)),
        ("Keck", area_error(&keck::aperture(), 1024, 8)),
        ("GMT", area_error(&GmtAperture::new(), 1024, 8)),
    ] {
        assert!(err.abs() < 1e-4, "{name}: relative area error {err:e}");
    }
}

#[test]
fn the_exact_areas_are_the_segments_minus_what_covers_them() {
    // Bare layout: the count times a hexagon of inradius f/2, 2 sqrt(3) (f/2)^2.
    for ap in [elt::aperture(), tmt::aperture(), keck::aperture()] {
        let bare = HexSegmentedAperture::new(ap.layout().clone(), 0.0, vec![]).unwrap();
        let f = ap.layout().flat_to_flat();
        let hexes = ap.segment_count() as f64 * 2.0 * 3f64.sqrt() * (f / 2.0).powi(2);
        assert!((bare.analytic_area() - hexes).abs() < 1e-12 * hexes);
        // The spiders run along lattice directions through the segments' centres, crossing
        // each segment flat to flat (their width is below a side, f / sqrt(3)): each removes
        // exactly `width x f` per segment crossed; the ELT's cross rings 5 to 15 (11 segments,
        // the corner cut stops them at 15 pitches), the TMT's rings 2 to 11 (11 pitches is
        // 13.7 m, 12 is beyond the 14.7 m clip).
        let crossed = match ap.segment_count() {
            798 => Some(11.0),
            492 => Some(10.0),
            _ => None,
        };
        if let Some(k) = crossed {
            let spiders_only =
                HexSegmentedAperture::new(ap.layout().clone(), 0.0, ap.spiders().to_vec()).unwrap();
            let w = ap.spiders()[0].width();
            let removed = hexes - spiders_only.analytic_area();
            let expected = ap.spiders().len() as f64 * k * w * f;
            assert!(
                (removed - expected).abs() < 1e-12,
                "{removed} vs {expected}"
            );
        }
        assert!(ap.analytic_area() < bare.analytic_area());
    }
    // ELT in m^2: 798 segments of 1.45 m corners, 1.3659 m^2 each, less 6 x 0.4 m spiders.
    let d = elt::diameter_m();
    let seg = 3f64.sqrt() / 2.0 * 1.45f64.powi(2) * 0.75;
    let total = elt::aperture().analytic_area() * d * d;
    assert!(total < 798.0 * seg && total > 798.0 * seg - 6.0 * 0.4 * 14.7);
    // GMT: pi (R^2 - r^2) + 6 pi a b in m^2.
    let tilt = gmt::OFF_AXIS_TILT_DEG.to_radians();
    let (r0, rh, b) = (8.293 / 2.0, 3.495 / 2.0, 8.350 / 2.0);
    let expected = PI * (r0 * r0 - rh * rh) + 6.0 * PI * b * b * tilt.cos();
    let got = GmtAperture::new().analytic_area() * gmt::DIAMETER_M.powi(2);
    assert!(
        (got - expected).abs() < 1e-9 * expected,
        "{got} vs {expected}"
    );
}

#[test]
fn segment_counts_and_every_segment_in_the_index_map() {
    assert_eq!(elt::aperture().segment_count(), 798);
    assert_eq!(tmt::aperture().segment_count(), 492);
    assert_eq!(keck::aperture().segment_count(), 36);
    assert_eq!(GmtAperture::new().segment_count(), 7);
    assert_eq!(elt::SEGMENT_COUNT, 798);
    // Every segment owns pixels of the map at 256 px (an ELT segment is 8 px across).
    let g = Grid::pupil_across(256).unwrap();
    for (count, p) in [
        (
            798,
            SegmentedPupil::sample(&g, &elt::aperture(), 2).unwrap(),
        ),
        (
            492,
            SegmentedPupil::sample(&g, &tmt::aperture(), 2).unwrap(),
        ),
        (
            36,
            SegmentedPupil::sample(&g, &keck::aperture(), 2).unwrap(),
        ),
        (
            7,
            SegmentedPupil::sample(&g, &GmtAperture::new(), 2).unwrap(),
        ),
    ] {
        assert_eq!(p.segment_count(), count);
        assert_eq!(p.segments_present(), count);
        // The map is 0 exactly where nothing transmits.
        for (t, id) in p.transmission().iter().zip(p.segment_map()) {
            assert_eq!(*t == 0.0, *id == 0);
        }
    }
}

#[test]
fn the_map_gives_a_split_pixel_to_the_majority() {
    // Two segments of a one-ring layout with a wide gap: a pixel straddling the gap between
    // segments 1 (centre) and its right neighbour goes to whichever holds more sub-pixels.
    let layout = HexLayout::new(1, 0.2, 0.05, HexOrientation::PointyTop).unwrap();
    let ap = HexSegmentedAperture::new(layout, 0.0, vec![]).unwrap();
    let g = Grid::pupil(8, 0.1).unwrap();
    let p = SegmentedPupil::sample(&g, &ap, 16).unwrap();
    for r in 0..8 {
        for c in 0..8 {
            let (x, y) = (g.coord(c), g.coord(r));
            let mut counts = vec![0usize; ap.segment_count() + 1];
            for ky in 0..16 {
                for kx in 0..16 {
                    let dx = 0.1 * ((kx as f64 + 0.5) / 16.0 - 0.5);
                    let dy = 0.1 * ((ky as f64 + 0.5) / 16.0 - 0.5);
                    counts[ap.segment_at(x + dx, y + dy) as usize] += 1;
                }
            }
            counts[0] = 0;
            let best = *counts.iter().max().unwrap();
            let expected = if best == 0 {
                0
            } else {
                counts.iter().position(|&k| k == best).unwrap() as u32
            };
            assert_eq!(p.segment_map()[[r, c]], expected, "pixel {r},{c}");
        }
    }
}

/// The TMT pupil at 256 px and a flat mirror on it.
fn tmt_mirror(passage: Passage) -> (SegmentedPupil, SegmentedMirror) {
    let g = Grid::pupil_across(256).unwrap();
    let ap = tmt::aperture();
    let p = SegmentedPupil::sample(&g, &ap, 4).unwrap();
    let m = SegmentedMirror::new(&p, &ap, passage).unwrap();
    (p, m)
}

#[test]
fn a_piston_on_one_segment_changes_the_field_only_inside_it() {
    let ap = tmt::aperture();
    for (passage, path) in [(Passage::Reflected, 2.0), (Passage::Transmitted, 1.0)] {
        let (p, mut mirror) = tmt_mirror(passage);
        let id = 137;
        let piston = 123e-9;
        mirror
            .set_pose(id, SegmentPose::piston_only(piston).unwrap())
            .unwrap();
        let x = random_wavefront(*p.grid(), LAMBDA, 7);
        let y = mirror.forward(&x).unwrap();
        let expected = Complex64::from_polar(1.0, 2.0 * PI * path * piston / LAMBDA);
        let (c, f2f) = (ap.segment_centre(id).unwrap(), ap.layout().flat_to_flat());
        let g = p.grid();
        let mut inside = 0;
        for ((r, col), &seg) in p.segment_map().indexed_iter() {
            let (a, b) = (x.field()[[r, col]], y.field()[[r, col]]);
            if seg == id {
                inside += 1;
                assert!((b - a * expected).norm() < 1e-12, "phase at {r},{col}");
                // The pixel lies on the segment: within its circumradius plus half a pixel
                // diagonal of its centre.
                let d = (g.coord(col) - c.0).hypot(g.coord(r) - c.1);
                assert!(d < f2f / 3f64.sqrt() + g.pixel_scale() / 2f64.sqrt());
            } else {
                assert_eq!(a, b, "pixel {r},{col} outside segment {id} changed");
            }
        }
        // About the segment's area in pixels: 2 sqrt(3) (f/2)^2 / dx^2.
        let px = 2.0 * 3f64.sqrt() * (f2f / 2.0).powi(2) / g.pixel_scale().powi(2);
        assert!((inside as f64 - px).abs() < 0.25 * px, "{inside} vs {px}");
    }
}

#[test]
fn tip_and_tilt_are_height_differences_across_the_segment() {
    let (p, mut mirror) = tmt_mirror(Passage::Reflected);
    let ap = tmt::aperture();
    let id = 60;
    let (tip, tilt) = (40e-9, -25e-9);
    mirror
        .set_pose(id, SegmentPose::new(0.0, tip, tilt).unwrap())
        .unwrap();
    let flat = Wavefront::flat(*p.grid(), LAMBDA).unwrap();
    let out = mirror.forward(&flat).unwrap();
    let (c, s) = (ap.segment_centre(id).unwrap(), ap.layout().flat_to_flat());
    let g = p.grid();
    for ((r, col), &seg) in p.segment_map().indexed_iter() {
        if seg == id {
            let (x, y) = (g.coord(col) - c.0, g.coord(r) - c.1);
            let h = tip * x / s + tilt * y / s;
            assert!((out.field()[[r, col]].arg() - 4.0 * PI * h / LAMBDA).abs() < 1e-12);
        }
    }
    assert_eq!(mirror.pose(id).unwrap().tip(), tip);
    assert!(mirror.pose(0).is_err());
}

#[test]
fn the_segmented_mirror_passes_the_dot_product_test() {
    let (_, mut mirror) = tmt_mirror(Passage::Reflected);
    let poses: Vec<SegmentPose> = (0..mirror.segment_count())
        .map(|k| {
            let v = 1e-8 * ((k * 37 % 101) as f64 - 50.0);
            SegmentPose::new(v, -0.3 * v, 0.7 * v).unwrap()
        })
        .collect();
    mirror.set_poses(&poses).unwrap();
    assert_adjoint(&mirror, LAMBDA, 21, 1e-12);
    // Unitary on the field: backward undoes forward.
    let x = random_wavefront(*mirror.input_grid(), LAMBDA, 22);
    let back = mirror.backward(&mirror.forward(&x).unwrap()).unwrap();
    optics_core::testkit::assert_field_close(back.field(), x.field(), 1e-15);
}

/// Every pixel centre of `grid` where `inner` is open is open in `outer`.
fn contained(grid: &Grid, inner: &impl Aperture, outer: &impl Aperture) -> bool {
    (0..grid.n()).all(|r| {
        (0..grid.n()).all(|c| {
            let (x, y) = (grid.coord(c), grid.coord(r));
            !inner.contains(x, y) || outer.contains(x, y)
        })
    })
}

#[test]
fn lyot_stops_follow_the_pupil_geometry() {
    let g = Grid::pupil_across(384).unwrap();
    let zero = LyotMargins::new(0.0, 0.0, 0.0).unwrap();
    // Below half the ELT's pitch (0.0157 D), as a hexagonal stop requires.
    let margins = LyotMargins::new(0.005, 0.01, 0.002).unwrap();
    for ap in [elt::aperture(), tmt::aperture(), keck::aperture()] {
        let full = ap.lyot_stop(zero).unwrap();
        let stop = ap.lyot_stop(margins).unwrap();
        // Zero margins: the stop closes the gaps only, so it holds the whole pupil.
        assert!(contained(&g, &ap, &full));
        assert!(contained(&g, &stop, &full));
        // The undersized edge: no open stop point within the outer margin of the pupil's
        // outermost vertex radius, nor inside the grown obscuration.
        for r in 0..g.n() {
            for c in 0..g.n() {
                let (x, y) = (g.coord(c), g.coord(r));
                if stop.contains(x, y) {
                    assert!(x.hypot(y) < ap.extent_radius() - 0.005);
                    let hole = 0.5 * ap.obscuration_diameter() + 0.01;
                    assert!(ap.obscuration_diameter() == 0.0 || x.hypot(y) >= hole);
                }
            }
        }
        let (a_full, a_stop) = (
            full.mask(&g, 2).unwrap().sum(),
            stop.mask(&g, 2).unwrap().sum(),
        );
        assert!(a_stop < a_full);
    }
    // The GMT stop: the same seven segments, shrunk, inside the pupil, its binned area its own
    // exact one.
    let gmt = GmtAperture::new();
    let stop = gmt.lyot_stop(margins).unwrap();
    assert!(contained(&g, &stop, &gmt));
    let m = stop.mask(&g, 8).unwrap().sum() * g.pixel_scale().powi(2);
    assert!((m - stop.analytic_area()).abs() < 1e-3 * stop.analytic_area());
    assert!(stop.analytic_area() < gmt.analytic_area());
}

/// The error's one line, which must name `name`.
fn one_line<T: std::fmt::Debug>(r: pupil::Result<T>, name: &str) {
    let text = r.unwrap_err().to_string();
    assert!(!text.contains('\n'), "{text}");
    assert!(text.starts_with(name) && text.contains("allowed"), "{text}");
}

#[test]
fn bad_parameters_give_the_one_line_error() {
    use HexOrientation::FlatTop;
    one_line(HexLayout::new(65, 0.1, 0.0, FlatTop), "rings");
    one_line(
        HexLayout::new(3, -0.1, 0.0, FlatTop),
        "segment flat_to_flat",
    );
    one_line(HexLayout::new(3, 0.1, f64::NAN, FlatTop), "segment gap");
    let l = HexLayout::new(3, 0.1, 0.01, FlatTop).unwrap();
    one_line(l.clone().with_removed_inner_rings(4), "removed_inner_rings");
    one_line(
        l.clone().with_outer_clip(OuterClip::CentreRadius(-1.0)),
        "outer clip distance",
    );
    let none_left = l
        .clone()
        .with_outer_clip(OuterClip::CentreRadius(1e-9))
        .unwrap();
    let none_left = none_left.with_removed_inner_rings(1).unwrap();
    one_line(
        HexSegmentedAperture::new(none_left, 0.0, vec![]),
        "outer clip distance",
    );
    one_line(
        HexSegmentedAperture::new(l.clone(), 20.0, vec![]),
        "obscuration_diameter",
    );
    one_line(SegmentPose::new(f64::NAN, 0.0, 0.0), "segment piston");
    one_line(SegmentPose::new(0.0, 2e-3, 0.0), "segment tip");
    one_line(LyotMargins::new(0.3, 0.0, 0.0), "lyot outer margin");
    let big = LyotMargins::new(0.2, 0.0, 0.0).unwrap();
    one_line(elt::aperture().lyot_stop(big), "lyot outer margin");
    one_line(GmtAperture::new().lyot_stop(big), "lyot outer margin");
    // A grid narrower than the pupil, and a bad supersampling.
    let small = Grid::pupil(64, 0.5 / 64.0).unwrap();
    one_line(
        SegmentedPupil::sample(&small, &keck::aperture(), 2),
        "grid extent",
    );
    let g = Grid::pupil_across(32).unwrap();
    one_line(
        SegmentedPupil::sample(&g, &keck::aperture(), 0),
        "supersampling",
    );
    let (_, mut mirror) = tmt_mirror(Passage::Reflected);
    one_line(mirror.set_pose(493, SegmentPose::default()), "segment id");
    one_line(mirror.set_poses(&[]), "number of segment poses");
}

proptest! {
    #![proptest_config(fixed_seed_config(24, 0x5eed1601, "proptest-regressions/segmented.txt"))]
    /// The hexagonal-ring builder keeps `3 n (n + 1) + 1` cells less the `3 k (k - 1) + 1`
    /// of the `k` removed inner rings, and every open point belongs to the segment whose
    /// centre is within a circumradius of it.
    #[test]
    fn ring_builder_counts_and_locates_segments(
        n in 0usize..=20,
        k_frac in 0.0f64..1.0,
        flat in 0.01f64..0.05,
        gap_frac in 0.0f64..0.2,
        pointy in any::<bool>(),
        points in proptest::collection::vec((-0.6f64..0.6, -0.6f64..0.6), 64),
    ) {
        let k = ((n + 1) as f64 * k_frac) as usize;
        let orientation = if pointy { HexOrientation::PointyTop } else { HexOrientation::FlatTop };
        let layout = HexLayout::new(n, flat, gap_frac * flat, orientation)
            .unwrap()
            .with_removed_inner_rings(k)
            .unwrap();
        let removed = if k == 0 { 0 } else { 3 * k * (k - 1) + 1 };
        let expected = 3 * n * (n + 1) + 1 - removed;
        match HexSegmentedAperture::new(layout, 0.0, vec![]) {
            Ok(ap) => {
                prop_assert_eq!(ap.segment_count(), expected);
                for (x, y) in points {
                    let id = ap.segment_at(x, y);
                    if id != 0 {
                        let c = ap.segment_centre(id).unwrap();
                        prop_assert!((x - c.0).hypot(y - c.1) <= flat / 3f64.sqrt() + 1e-15);
                    }
                }
            }
            Err(_) => prop_assert_eq!(expected, 0),
        }
    }
}
