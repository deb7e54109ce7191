//! Obstructed pupils with spiders, the Gemini South / GPI entrance pupil and GPI Lyot stops
//! (paper section 3: "We used the GPI aperture and apodized Lyot coronagraph").
//!
//! An [`ObstructedAperture`] is an annulus (outer and inner diameters) crossed by any number of
//! [`Spider`] vanes. Every length is in units of the pupil diameter `D` (the grid's unit), with
//! `x, y` from the pupil centre, x along columns and y along rows (up). Grey-scale masks come
//! from [`crate::grey_mask`] (supersampled binning), as for the circular pupil.
//!
//! ## Spider convention (that of `poppy.AsymmetricSecondaryObscuration`, used by `gpipsfs`)
//! A spider is a half-infinite strip of width `w` that starts at its *offset point*
//! `(offset_x, offset_y)` and runs outwards along the direction at `angle` degrees measured
//! **counter-clockwise from +y**, i.e. along `(-sin angle, cos angle)`. A point belongs to the
//! vane when its coordinate along that direction, measured from the offset point, is positive and
//! its distance from the vane's centre line is below `w / 2`.
//!
//! ## The GPI pupil ([`gpi`], literature.md section 1, from `gpipsfs/main.py`)
//! Primary 7.701 m, central obscuration 1.2968 m, four vanes at 90-43.1, 90+43.1, 270-43.1 and
//! 270+43.1 deg from +y (46.9, 133.1, 226.9, 313.1 deg), widths 0.014, 0.01, 0.01, 0.01 m, offset
//! in **y only** by +0.2179, -0.2179, -0.2179, +0.2179 m (the offsets are the strip start points,
//! not a perpendicular shift of the vanes). So the two vanes that open upwards start at
//! `y = +0.2179 m`, the two that open downwards at `y = -0.2179 m`, and each vane makes 46.9 deg
//! with the y axis (43.1 deg with the x axis). The pupil is symmetric under `x -> -x`, `y -> -y`
//! and the point reflection except for the thicker (0.014 m) laser vane at 46.9 deg.

use crate::error::Result;
use crate::grey::{grey_mask, Aperture};
use ndarray::Array2;
use optics_core::error::{check, ParamError};
use optics_core::Grid;

/// Largest diameter accepted (in D): an aperture wider than 16 pupils is a typo.
const MAX_DIAMETER: f64 = 16.0;

/// One spider vane: a half-infinite strip (see the module docs for the convention).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spider {
    angle_deg: f64,
    width: f64,
    offset_x: f64,
    offset_y: f64,
    /// Unit vector along the vane.
    dir: (f64, f64),
}

impl Spider {
    /// A vane at `angle_deg` counter-clockwise from +y, of `width` (D, in `[0, 1]`), starting at
    /// `(offset_x, offset_y)` (D, each finite with `|offset| <= 16`).
    pub fn new(angle_deg: f64, width: f64, offset_x: f64, offset_y: f64) -> Result<Self> {
        check(
            "spider angle",
            angle_deg,
            (-720.0..=720.0).contains(&angle_deg),
            "finite, in [-720, 720] degrees",
        )?;
        check(
            "spider width",
            width,
            (0.0..=1.0).contains(&width),
            "finite, in [0, 1] pupil diameters",
        )?;
        check(
            "spider offset_x",
            offset_x,
            (-MAX_DIAMETER..=MAX_DIAMETER).contains(&offset_x),
            "finite, |offset| <= 16 D",
        )?;
        check(
            "spider offset_y",
            offset_y,
            (-MAX_DIAMETER..=MAX_DIAMETER).contains(&offset_y),
            "finite, |offset| <= 16 D",
        )?;
        let a = angle_deg.to_radians();
        Ok(Self {
            angle_deg,
            width,
            offset_x,
            offset_y,
            dir: (-a.sin(), a.cos()),
        })
    }

    /// The same vane with another width (a Lyot stop's oversized spiders).
    pub fn with_width(&self, width: f64) -> Result<Self> {
        Self::new(self.angle_deg, width, self.offset_x, self.offset_y)
    }

    /// Angle of the vane in degrees, counter-clockwise from +y.
    pub fn angle_deg(&self) -> f64 {
        self.angle_deg
    }

    /// Width in D.
    pub fn width(&self) -> f64 {
        self.width
    }

    /// Start point `(x, y)` in D.
    pub fn offset(&self) -> (f64, f64) {
        (self.offset_x, self.offset_y)
    }

    /// True when `(x, y)` lies on the vane.
    #[inline]
    pub fn covers(&self, x: f64, y: f64) -> bool {
        let (dx, dy) = (x - self.offset_x, y - self.offset_y);
        let along = dx * self.dir.0 + dy * self.dir.1;
        let across = -dx * self.dir.1 + dy * self.dir.0;
        along > 0.0 && across.abs() < 0.5 * self.width
    }

    /// `(a, b)`: the offset point's coordinates along and across the vane (from the centre).
    fn start_in_vane_frame(&self) -> (f64, f64) {
        let a = self.offset_x * self.dir.0 + self.offset_y * self.dir.1;
        let b = -self.offset_x * self.dir.1 + self.offset_y * self.dir.0;
        (a, b)
    }
}

/// An annular aperture with spiders: the general obstructed pupil (and Lyot stop).
#[derive(Debug, Clone, PartialEq)]
pub struct ObstructedAperture {
    outer_diameter: f64,
    inner_diameter: f64,
    spiders: Vec<Spider>,
}

impl ObstructedAperture {
    /// An annulus of `outer_diameter` (D, in (0, 16]) and `inner_diameter` (D, in
    /// `[0, outer_diameter)`; 0 for no central obscuration) crossed by `spiders`.
    pub fn new(outer_diameter: f64, inner_diameter: f64, spiders: Vec<Spider>) -> Result<Self> {
        check(
            "outer_diameter",
            outer_diameter,
            outer_diameter.is_finite() && outer_diameter > 0.0 && outer_diameter <= MAX_DIAMETER,
            "finite, in (0, 16] pupil diameters",
        )?;
        if !(inner_diameter.is_finite() && inner_diameter >= 0.0 && inner_diameter < outer_diameter)
        {
            return Err(ParamError::new(
                "inner_diameter",
                inner_diameter,
                format!("finite, in [0, outer_diameter = {outer_diameter})"),
            )
            .into());
        }
        Ok(Self {
            outer_diameter,
            inner_diameter,
            spiders,
        })
    }

    /// Outer diameter in D.
    pub fn outer_diameter(&self) -> f64 {
        self.outer_diameter
    }

    /// Inner (central obscuration) diameter in D.
    pub fn inner_diameter(&self) -> f64 {
        self.inner_diameter
    }

    /// Central obscuration ratio `inner / outer` (linear).
    pub fn obscuration_ratio(&self) -> f64 {
        self.inner_diameter / self.outer_diameter
    }

    /// The spider vanes.
    pub fn spiders(&self) -> &[Spider] {
        &self.spiders
    }

    /// A Lyot stop made from this aperture: same spider angles and offsets, the given outer and
    /// inner diameters and one `spider_width` for every vane (all in D).
    pub fn lyot_stop(
        &self,
        outer_diameter: f64,
        inner_diameter: f64,
        spider_width: f64,
    ) -> Result<Self> {
        let spiders = self
            .spiders
            .iter()
            .map(|s| s.with_width(spider_width))
            .collect::<Result<Vec<_>>>()?;
        Self::new(outer_diameter, inner_diameter, spiders)
    }

    /// The analytic open area in D^2: the annulus minus, for each vane, the exact area of its
    /// strip inside the annulus. Exact when each vane's start (its flat end) lies inside the
    /// central obscuration, the vane crosses the obscuration's edge along its whole width, and
    /// vanes do not overlap inside the annulus (all true for GPI pupils and stops).
    pub fn analytic_area(&self) -> f64 {
        let ro = 0.5 * self.outer_diameter;
        let ri = 0.5 * self.inner_diameter;
        let annulus = std::f64::consts::PI * (ro * ro - ri * ri);
        // Along the vane from its start, the circle of radius R is reached at
        // s(t) = sqrt(R^2 - (t + b)^2) - a for lateral offset t, so the strip area between the
        // two circles is the integral of sqrt(ro^2 - u^2) - sqrt(ri^2 - u^2) over the width.
        let blocked: f64 = self
            .spiders
            .iter()
            .map(|s| {
                let (_, b) = s.start_in_vane_frame();
                let (u0, u1) = (b - 0.5 * s.width, b + 0.5 * s.width);
                chord_integral(ro, u0, u1) - chord_integral(ri, u0, u1)
            })
            .sum();
        annulus - blocked
    }

    /// The grey-scale transmission on `grid` by supersampled binning.
    pub fn mask(&self, grid: &Grid, supersampling: usize) -> Result<Array2<f64>> {
        let half_extent = 0.5 * grid.extent();
        if 0.5 * self.outer_diameter > half_extent + 1e-12 {
            return Err(ParamError::new(
                "outer_diameter",
                self.outer_diameter,
                format!(
                    "at most the array's extent {} D (the aperture must fit the grid)",
                    (grid.extent() * 1e9).round() / 1e9
                ),
            )
            .into());
        }
        grey_mask(grid, self, supersampling)
    }

    /// [`ObstructedAperture::mask`] as an amplitude element (self-adjoint).
    pub fn element(&self, grid: &Grid, supersampling: usize) -> Result<optics_core::AmplitudeMask> {
        crate::grey::as_element(grid, self.mask(grid, supersampling)?)
    }
}

/// `int_{u0}^{u1} sqrt(max(R^2 - u^2, 0)) du`.
fn chord_integral(r: f64, u0: f64, u1: f64) -> f64 {
    let f = |u: f64| {
        let u = u.clamp(-r, r);
        if r == 0.0 {
            return 0.0;
        }
        0.5 * (u * (r * r - u * u).max(0.0).sqrt() + r * r * (u / r).asin())
    };
    f(u1) - f(u0)
}

impl Aperture for ObstructedAperture {
    #[inline]
    fn contains(&self, x: f64, y: f64) -> bool {
        let r2 = x * x + y * y;
        let ro = 0.5 * self.outer_diameter;
        let ri = 0.5 * self.inner_diameter;
        r2 < ro * ro && r2 >= ri * ri && !self.spiders.iter().any(|s| s.covers(x, y))
    }
}

/// The Gemini South / GPI geometry (literature.md section 1, `gpipsfs`), in metres and as
/// apertures in units of the primary diameter.
pub mod gpi {
    use super::{ObstructedAperture, Spider};
    use crate::error::Result;
    use ndarray::Array2;
    use optics_core::Grid;

    /// Primary diameter (projected M2 baffle), m: the unit D of every GPI aperture.
    pub const PRIMARY_DIAMETER_M: f64 = 7.701;
    /// Central obscuration (projected inner oversized hole of M2), m.
    pub const OBSCURATION_DIAMETER_M: f64 = 1.2968;
    /// Spider angles, degrees counter-clockwise from +y.
    pub const SPIDER_ANGLES_DEG: [f64; 4] = [90.0 - 43.1, 90.0 + 43.1, 270.0 - 43.1, 270.0 + 43.1];
    /// Spider widths, m (the first, laser, vane is thicker).
    pub const SPIDER_WIDTHS_M: [f64; 4] = [0.014, 0.01, 0.01, 0.01];
    /// Spider start points along y, m (x offsets are zero).
    pub const SPIDER_OFFSETS_Y_M: [f64; 4] = [0.2179, -0.2179, -0.2179, 0.2179];
    /// Lyot-plane pupil diameter of the GPI Lyot masks, mm.
    pub const LYOT_PUPIL_MM: f64 = 9.825;
    /// The primary diameter gpipsfs associates with [`LYOT_PUPIL_MM`], m (gpipsfs uses 7.7701
    /// here but 7.701 for the primary; we keep its numbers and scale mm -> m with 7.7701).
    pub const LYOT_PUPIL_EQUIVALENT_M: f64 = 7.7701;
    /// Lyot stop 080m12_04 (H band): outer radius, mm.
    pub const LYOT_080M12_04_ROUT_MM: f64 = 4.786;
    /// Lyot stop 080m12_04: inner radius, mm.
    pub const LYOT_080M12_04_RIN_MM: f64 = 1.388;
    /// Lyot stop 080m12_04: spider width, mm.
    pub const LYOT_080M12_04_SPIDER_MM: f64 = 0.404;

    /// The spiders of the primary with the given widths in metres.
    fn spiders(widths_m: [f64; 4]) -> Result<Vec<Spider>> {
        (0..4)
            .map(|i| {
                Spider::new(
                    SPIDER_ANGLES_DEG[i],
                    widths_m[i] / PRIMARY_DIAMETER_M,
                    0.0,
                    SPIDER_OFFSETS_Y_M[i] / PRIMARY_DIAMETER_M,
                )
            })
            .collect()
    }

    /// The GPI entrance pupil in units of D = 7.701 m (outer diameter 1).
    pub fn pupil_aperture() -> ObstructedAperture {
        ObstructedAperture::new(
            1.0,
            OBSCURATION_DIAMETER_M / PRIMARY_DIAMETER_M,
            spiders(SPIDER_WIDTHS_M).expect("GPI spider constants are valid"),
        )
        .expect("GPI pupil constants are valid")
    }

    /// The GPI pupil with four equal 0.01 m vanes (symmetric under both reflections), for tests
    /// and comparisons.
    pub fn symmetric_pupil_aperture() -> ObstructedAperture {
        ObstructedAperture::new(
            1.0,
            OBSCURATION_DIAMETER_M / PRIMARY_DIAMETER_M,
            spiders([0.01; 4]).expect("GPI spider constants are valid"),
        )
        .expect("GPI pupil constants are valid")
    }

    /// The grey-scale GPI pupil filling `grid` (1 D = 7.701 m), binned from a binary mask
    /// `supersampling` times finer (gpipsfs: 4).
    pub fn pupil(grid: &Grid, supersampling: usize) -> Result<Array2<f64>> {
        pupil_aperture().mask(grid, supersampling)
    }

    /// Converts a Lyot-plane length in mm to units of D, with gpipsfs' scale.
    pub fn lyot_mm_to_d(mm: f64) -> f64 {
        mm / LYOT_PUPIL_MM * LYOT_PUPIL_EQUIVALENT_M / PRIMARY_DIAMETER_M
    }

    /// The H-band Lyot stop 080m12_04: outer diameter 7.570 m (0.983 D), inner 2.195 m, spiders
    /// 0.320 m at the primary's angles and offsets. The four bad-actuator tabs (radius 0.428 mm,
    /// positions not in our sources) are not modelled.
    pub fn lyot_stop_080m12_04() -> ObstructedAperture {
        pupil_aperture()
            .lyot_stop(
                lyot_mm_to_d(2.0 * LYOT_080M12_04_ROUT_MM),
                lyot_mm_to_d(2.0 * LYOT_080M12_04_RIN_MM),
                lyot_mm_to_d(LYOT_080M12_04_SPIDER_MM),
            )
            .expect("GPI Lyot constants are valid")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grey::open_area;
    use proptest::prelude::*;

    #[test]
    fn regression_pin_gpi_pupil_area_and_physics_of_the_vanes() {
        let ap = gpi::pupil_aperture();
        let g = Grid::pupil_across(253).unwrap();
        let m = ap.mask(&g, 4).unwrap();
        let a = ap.analytic_area();
        let rel = (open_area(&g, &m) - a) / a;
        // Regression pin (README section 3 table, at its printed precision): the binned area is
        // 45.11545 m^2 against the analytic 45.11594 m^2, a relative error of -1.1e-5. The
        // physics bound of 1e-3 that stood here let that move 100-fold unnoticed.
        let m2 = gpi::PRIMARY_DIAMETER_M.powi(2);
        let round = |v: f64, digits: i32| (v * 10f64.powi(digits)).round() / 10f64.powi(digits);
        assert_eq!(
            round(open_area(&g, &m) * m2, 5),
            45.11545,
            "binned area, m^2"
        );
        assert_eq!(round(a * m2, 5), 45.11594, "analytic area, m^2");
        assert_eq!(
            format!("{rel:.1e}"),
            "-1.1e-5",
            "relative area error {rel:e}"
        );
        // The spiders do remove area: the analytic value is below the bare annulus by about the
        // vanes' total width times their length across the annulus.
        let ro = 0.5;
        let ri = 0.5 * ap.inner_diameter();
        let annulus = std::f64::consts::PI * (ro * ro - ri * ri);
        let vane_len = ro - ri;
        let approx_vanes = (0.014 + 0.03) / gpi::PRIMARY_DIAMETER_M * vane_len;
        assert!(((annulus - a) - approx_vanes).abs() < 0.05 * approx_vanes);
    }

    #[test]
    fn gpi_lyot_stop_geometry() {
        let l = gpi::lyot_stop_080m12_04();
        assert!((l.outer_diameter() * gpi::PRIMARY_DIAMETER_M - 7.570).abs() < 2e-3);
        assert!((l.inner_diameter() * gpi::PRIMARY_DIAMETER_M - 2.195).abs() < 2e-3);
        assert!((l.spiders()[0].width() * gpi::PRIMARY_DIAMETER_M - 0.3195).abs() < 1e-3);
        // The stop is inside the pupil: every open stop point is open in the pupil.
        let p = gpi::pupil_aperture();
        let g = Grid::pupil_across(128).unwrap();
        for r in 0..128 {
            for c in 0..128 {
                let (x, y) = (g.coord(c), g.coord(r));
                if l.contains(x, y) {
                    assert!(
                        p.contains(x, y),
                        "stop open where the pupil is not at {x},{y}"
                    );
                }
            }
        }
    }

    proptest! {
        #![proptest_config(optics_core::testkit::fixed_seed_config(8, 0x5eed0201, "proptest-regressions/obstructed.txt"))]
        /// The analytic area agrees with the binned mask for any vane width and obscuration.
        #[test]
        fn analytic_area_matches_binning(w in 0.001f64..0.05, inner in 0.15f64..0.4, n in 96usize..160) {
            let ap = gpi::pupil_aperture().lyot_stop(0.98, inner, w).unwrap();
            let g = Grid::pupil_across(n).unwrap();
            let m = ap.mask(&g, 6).unwrap();
            let a = ap.analytic_area();
            prop_assert!((open_area(&g, &m) - a).abs() / a < 2e-3);
        }
    }

    #[test]
    fn equal_vanes_give_a_mirror_symmetric_pupil_and_the_laser_vane_breaks_it_only_locally() {
        let g = Grid::pupil_across(120).unwrap();
        let n = 120;
        let sym = gpi::symmetric_pupil_aperture().mask(&g, 4).unwrap();
        for r in 0..n {
            for c in 0..n {
                let v = sym[[r, c]];
                assert!(
                    (v - sym[[n - 1 - r, c]]).abs() < 1e-12,
                    "y mirror at {r},{c}"
                );
                assert!(
                    (v - sym[[r, n - 1 - c]]).abs() < 1e-12,
                    "x mirror at {r},{c}"
                );
            }
        }
        // The real GPI pupil differs from the symmetric one only along the 46.9 deg vane, and by
        // the extra 4 mm of its width.
        let real = gpi::pupil(&g, 4).unwrap();
        let diff_area: f64 = (&sym - &real).sum() * g.pixel_scale().powi(2);
        let ap = gpi::pupil_aperture();
        let expected = gpi::symmetric_pupil_aperture().analytic_area() - ap.analytic_area();
        assert!(
            (diff_area - expected).abs() < 0.05 * expected,
            "{diff_area} vs {expected}"
        );
        let s0 = ap.spiders()[0];
        for r in 0..n {
            for c in 0..n {
                if (sym[[r, c]] - real[[r, c]]).abs() > 0.0 {
                    let (x, y) = (g.coord(c), g.coord(r));
                    let (ox, oy) = s0.offset();
                    let a = s0.angle_deg().to_radians();
                    let across = -(x - ox) * a.cos() - (y - oy) * a.sin();
                    assert!(across.abs() < 0.5 * s0.width() + g.pixel_scale());
                }
            }
        }
    }

    #[test]
    fn bad_geometry_is_rejected() {
        assert!(ObstructedAperture::new(1.0, 1.0, vec![]).is_err());
        assert!(ObstructedAperture::new(-1.0, 0.0, vec![]).is_err());
        assert!(ObstructedAperture::new(1.0, f64::NAN, vec![]).is_err());
        assert!(Spider::new(0.0, -0.1, 0.0, 0.0).is_err());
        assert!(Spider::new(f64::INFINITY, 0.1, 0.0, 0.0).is_err());
        let g = Grid::pupil_across(64).unwrap();
        let big = ObstructedAperture::new(1.5, 0.2, vec![]).unwrap();
        let e = big.mask(&g, 2).unwrap_err();
        assert!(e.to_string().contains("outer_diameter"));
    }
}
