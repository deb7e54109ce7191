//! The SCC reference hole and the MTF side lobe it makes (paper section 3; Mazoyer et al.
//! 2014).
//!
//! A small hole of diameter `D_R` at separation `epsilon0` from the centre of the Lyot stop
//! (position angle `theta`, counter-clockwise from +x) lets through starlight diffracted by the
//! focal-plane mask; in the image it interferes with the speckles, which fringe. The Fourier
//! transform of the image (the optical transfer function, "MTF" in the paper) then holds a
//! central peak (the autocorrelation of the stop, radius `D_L`) and two side lobes centred at
//! `+-epsilon0` of radius `(D_L + D_R) / 2`, the cross-correlations of the stop's field with the
//! hole's. The paper's defaults are `epsilon0 > 1.5 D` and `D_R < 1.22 sqrt(2) / N_act D`
//! ([`ReferenceHole::mazoyer`] takes the bounds themselves).
//!
//! **Sampling.** An `N`-pixel image at `beam_ratio` pixels per lambda/D samples the transfer
//! function over `+-beam_ratio / 2` D only. With beam ratio 4 the lobe of a hole at 1.5 D along
//! an axis reaches `1.5 + 0.52 = 2.02 D > 2 D` and wraps to the opposite edge, where it meets
//! the tip of the other lobe ([`SidebandReport::wraps`]); raising the sampling, or placing the
//! hole on a diagonal (where the lobe reaches only `1.06 + 0.52 = 1.58 D` along each axis),
//! avoids it.

use crate::error::{Error, Result};
use optics_core::error::{check, ParamError};

/// The off-axis reference hole in the Lyot stop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReferenceHole {
    separation: f64,
    diameter: f64,
    angle_deg: f64,
}

impl ReferenceHole {
    /// A hole at `separation_d` (in (0, 16] D) from the stop centre, of `diameter_d` (in
    /// (0, 0.5] D), at position angle `angle_deg` (finite, degrees counter-clockwise from +x).
    pub fn new(separation_d: f64, diameter_d: f64, angle_deg: f64) -> Result<Self> {
        check(
            "reference_hole.separation_d",
            separation_d,
            separation_d.is_finite() && separation_d > 0.0 && separation_d <= 16.0,
            "(0, 16] pupil diameters",
        )?;
        check(
            "reference_hole.diameter_d",
            diameter_d,
            diameter_d.is_finite() && diameter_d > 0.0 && diameter_d <= 0.5,
            "(0, 0.5] pupil diameters",
        )?;
        if !angle_deg.is_finite() {
            return Err(
                ParamError::new("reference_hole.angle_deg", angle_deg, "finite degrees").into(),
            );
        }
        Ok(Self {
            separation: separation_d,
            diameter: diameter_d,
            angle_deg,
        })
    }

    /// Mazoyer et al. (2014)'s bounds as the paper quotes them, for a DM with `n_act` actuators
    /// across: `epsilon0 = 1.5 D`, `D_R = 1.22 sqrt(2) / n_act D`, along +x.
    pub fn mazoyer(n_act: usize) -> Result<Self> {
        if n_act < 4 {
            return Err(ParamError::new("n_act", n_act, ">= 4 actuators across").into());
        }
        Self::new(1.5, Self::mazoyer_diameter(n_act), 0.0)
    }

    /// `1.22 sqrt(2) / n_act` D: the largest hole whose reference PSF still covers the DM's
    /// control region (first null at `n_act / sqrt(2)` lambda/D).
    pub fn mazoyer_diameter(n_act: usize) -> f64 {
        1.22 * std::f64::consts::SQRT_2 / n_act as f64
    }

    /// Separation `epsilon0`, D.
    pub fn separation_d(&self) -> f64 {
        self.separation
    }

    /// Diameter `D_R`, D.
    pub fn diameter_d(&self) -> f64 {
        self.diameter
    }

    /// Position angle, degrees.
    pub fn angle_deg(&self) -> f64 {
        self.angle_deg
    }

    /// Centre `(x, y)` in D from the stop centre.
    pub fn centre(&self) -> (f64, f64) {
        let a = self.angle_deg.to_radians();
        (self.separation * a.cos(), self.separation * a.sin())
    }

    /// Errors unless the hole lies wholly outside a stop of outer radius `stop_radius_d`
    /// (plus `guard_d`).
    pub fn check_clear_of_stop(&self, stop_radius_d: f64, guard_d: f64) -> Result<()> {
        let inner_edge = self.separation - 0.5 * self.diameter;
        if inner_edge <= stop_radius_d + guard_d {
            return Err(Error::Geometry {
                context: "reference hole",
                reason: format!(
                    "the hole (separation {:.4} D, diameter {:.4} D) overlaps the Lyot stop (outer \
                     radius {:.4} D): reference_hole.separation_d must exceed {:.4} D",
                    self.separation,
                    self.diameter,
                    stop_radius_d,
                    stop_radius_d + guard_d + 0.5 * self.diameter
                ),
            });
        }
        Ok(())
    }
}

/// Where the side lobe lies and whether the image's sampling holds it (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SidebandReport {
    /// Lobe centre `(x, y)`, D (the hole's offset from the stop centre).
    pub centre_d: (f64, f64),
    /// Radius of the lobe's support `(D_L + D_R) / 2`, D (from the sampled stop and hole).
    pub lobe_radius_d: f64,
    /// Radius of the mask cut around the lobe to extract `I-`, D.
    pub mask_radius_d: f64,
    /// Radius of the central peak's support (the stop's autocorrelation), D.
    pub central_radius_d: f64,
    /// The farthest the lobe reaches along x or y, D.
    pub reach_d: f64,
    /// Half the transfer function's sampled extent, `N dx / 2` = beam ratio / 2, D.
    pub limit_d: f64,
    /// Whether the lobe's support passes `limit_d` and wraps onto the other side.
    pub wraps: bool,
}

impl SidebandReport {
    /// The report for a hole centre, the stop's outer radius and the hole's radius (D), the
    /// mask radius and the sampled extent.
    pub fn new(
        centre_d: (f64, f64),
        stop_radius_d: f64,
        hole_radius_d: f64,
        mask_radius_d: f64,
        limit_d: f64,
    ) -> Self {
        let lobe = stop_radius_d + hole_radius_d;
        let reach = centre_d.0.abs().max(centre_d.1.abs()) + lobe;
        Self {
            centre_d,
            lobe_radius_d: lobe,
            mask_radius_d,
            central_radius_d: 2.0 * stop_radius_d,
            reach_d: reach,
            limit_d,
            wraps: reach > limit_d,
        }
    }

    /// A one-line warning with the numbers when the lobe wraps, `None` otherwise.
    pub fn warning(&self) -> Option<String> {
        self.wraps.then(|| {
            format!(
                "SCC side lobe wraps: it reaches {:.3} D but the image samples the transfer \
                 function only to +-{:.3} D (beam ratio {:.2}); the tip of the other lobe leaks \
                 into I-. Raise the sampling above {:.2} pixels per lambda/D or move the hole",
                self.reach_d,
                self.limit_d,
                2.0 * self.limit_d,
                2.0 * self.reach_d
            )
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mazoyer_defaults() {
        let h = ReferenceHole::mazoyer(32).unwrap();
        assert!((h.diameter_d() - 0.0539).abs() < 1e-4);
        assert_eq!(h.centre(), (1.5, 0.0));
    }

    #[test]
    fn paper_geometry_wraps_at_beam_ratio_4_but_not_on_the_diagonal() {
        // The default configuration's stop (the 080m12_04's outer radius as the model measures
        // it on the 253-px pupil, 0.496 D) and Mazoyer's hole (0.0539 D): the reach is the
        // README geometry table's 2.023 D.
        let r = SidebandReport::new((1.5, 0.0), 0.496, 0.0539 / 2.0, 0.5, 2.0);
        assert!(r.wraps, "{r:?}");
        assert!((r.reach_d - 2.023).abs() < 1e-3);
        assert!(r.warning().unwrap().contains("2.023"));
        let d = 1.5 / std::f64::consts::SQRT_2;
        assert!(!SidebandReport::new((d, d), 0.4915, 0.027, 0.5, 2.0).wraps);
        assert!(!SidebandReport::new((1.5, 0.0), 0.4915, 0.027, 0.5, 3.0).wraps);
    }

    #[test]
    fn overlap_and_bad_values_are_errors() {
        let h = ReferenceHole::new(0.5, 0.05, 0.0).unwrap();
        let e = h.check_clear_of_stop(0.49, 0.0).unwrap_err().to_string();
        assert!(e.contains("overlaps the Lyot stop"), "{e}");
        assert!(ReferenceHole::new(1.5, 0.0, 0.0).is_err());
        assert!(ReferenceHole::new(f64::NAN, 0.05, 0.0).is_err());
        assert!(ReferenceHole::new(1.5, 0.05, f64::INFINITY).is_err());
    }
}
