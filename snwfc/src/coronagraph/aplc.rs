//! The `[coronagraph]` table ([`AplcConfig`]) that `snwfc coronagraph` and `snwfc scc` share
//! (paper section 3: "We used the GPI aperture and apodized Lyot coronagraph (APLC) design"):
//! its bounds, its one validation, and the elements it builds (the grey pupil, the occulting
//! disk, the designed apodizer, the Lyot stop) with the `coronagraph` crate's physics.

use super::config::{
    AplcConfig, ApodizerConfig, ApodizerKind, Criterion, FocalMaskConfig, LyotStopConfig,
    LyotStopKind, PupilKind,
};
use crate::bounds::{check, declare_bounds, Bound, End};
use crate::error::{config_error, Result};
use coronagraph::fpm::MAX_MASK_GRID;
use coronagraph::{design_apodizer, Apodizer, ApodizerDesign, DesignCriterion};
use coronagraph::{FocalPlaneMask, LyotStop};
use ndarray::Array2;
use optics_core::{ensure_finite, AmplitudeMask, Grid};
use pupil::SegmentedAperture;
use pupil::{elt, gpi, keck, tmt, GmtAperture, LyotMargins, ObstructedAperture};

declare_bounds! {
    /// The bounds of the `[coronagraph]` table's focal mask and apodizer (both experiments).
    pub APLC_MASK_BOUNDS {
        FPM_DIAMETER = Bound::real(
            "coronagraph.focal_mask.diameter_lambda_d",
            Closed(1.0),
            Depends("min(pupil_pixels, 1022/samples_per_lambda_d)", true),
            "λ/D (eigen apodizer: at most 6000 blocked mask samples, diameter × samples_per_lambda_d ≲ 87)"
        );
        FPM_SAMPLES = Bound::real(
            "coronagraph.focal_mask.samples_per_lambda_d",
            Closed(2.0),
            ClosedCoupled(64.0),
            "samples per λ/D (eigen apodizer: diameter × samples_per_lambda_d ≲ 87)"
        );
        CANDIDATES = Bound::int("coronagraph.apodizer.candidates", Closed(1.0), Closed(100.0), "eigenfunctions");
    }
}

declare_bounds! {
    /// The bounds of the `[coronagraph]` table's Lyot stop after its outer diameter (both
    /// experiments; the outer diameter's upper end is each experiment's Lyot grid,
    /// [`lyot_outer_bound`]).
    pub APLC_STOP_BOUNDS {
        INNER = Bound::real("coronagraph.lyot_stop.inner_diameter", Closed(0.0), Depends("outer_diameter", false), "D");
        SPIDER = Bound::real("coronagraph.lyot_stop.spider_width", Closed(0.0), Closed(1.0), "D");
    }
}

declare_bounds! {
    /// The bounds of the `segmented` Lyot stop's margins (`snwfc coronagraph` only: the SCC
    /// refuses the segmented pupils).
    pub SEGMENTED_STOP_BOUNDS {
        OUTER_MARGIN = Bound::real("coronagraph.lyot_stop.outer_margin", Closed(0.0), Closed(0.25), "D (segmented stop)");
        INNER_MARGIN = Bound::real("coronagraph.lyot_stop.inner_margin", Closed(0.0), Closed(0.25), "D (segmented stop)");
        SPIDER_MARGIN = Bound::real("coronagraph.lyot_stop.spider_margin", Closed(0.0), Closed(0.25), "D (segmented stop)");
    }
}

/// Default margins of the `segmented` Lyot stop, D: outer, inner, spider.
pub const DEFAULT_SEGMENTED_MARGINS: [f64; 3] = [0.01, 0.01, 0.005];

/// The bound of `coronagraph.lyot_stop.outer_diameter` on a Lyot grid `hi` across (in D):
/// `snwfc coronagraph`'s grid is `lyot_pixels/pupil_pixels` wide, `snwfc scc`'s stop is on the
/// entrance grid (1 D).
pub const fn lyot_outer_bound(hi: End) -> Bound {
    Bound::real(
        "coronagraph.lyot_stop.outer_diameter",
        End::Open(0.0),
        hi,
        "D",
    )
}

impl AplcConfig {
    /// Checks every field of the table: the disk against the image field of view
    /// (`pupil_pixels` lambda/D wide) and the eigen design's size, the apodizer, and the Lyot
    /// stop against its grid (`max_outer_d` D across). This is the SCC's check (`snwfc scc`),
    /// which refuses the segmented pupils with one line; `snwfc coronagraph` takes them
    /// ([`AplcConfig::validate_with_segmented`]).
    pub fn validate(&self, pupil_pixels: usize, max_outer_d: f64) -> Result<()> {
        if self.pupil.is_segmented() {
            return Err(config_error(
                "coronagraph.pupil",
                self.pupil.name(),
                "gpi, gpi-symmetric or circular here (the segmented pupils elt, tmt, keck, gmt \
                 are available in snwfc coronagraph)",
            ));
        }
        self.validate_with_segmented(pupil_pixels, max_outer_d)
    }

    /// [`AplcConfig::validate`] with the segmented pupils allowed: a segmented pupil takes the
    /// `segmented` stop (or `pupil`, its own geometry with no margin), never GPI's or an
    /// annulus; the `segmented` stop takes only a segmented pupil.
    pub fn validate_with_segmented(&self, pupil_pixels: usize, max_outer_d: f64) -> Result<()> {
        let kind = self.lyot_stop.kind;
        let segmented_stop = matches!(kind, LyotStopKind::Segmented | LyotStopKind::Pupil);
        if self.pupil.is_segmented() && !segmented_stop {
            return Err(config_error(
                "coronagraph.lyot_stop.kind",
                kind.name(),
                format!(
                    "\"segmented\" or \"pupil\" for pupil = \"{}\" (a stop from its own \
                     geometry)",
                    self.pupil.name()
                ),
            ));
        }
        if kind == LyotStopKind::Segmented && !self.pupil.is_segmented() {
            return Err(config_error(
                "coronagraph.lyot_stop.kind",
                kind.name(),
                "gpi-080m12_04, pupil or annular for a non-segmented pupil",
            ));
        }
        self.focal_mask.validate(pupil_pixels as f64)?;
        self.apodizer.validate()?;
        if self.apodizer.design == ApodizerKind::Eigen {
            self.focal_mask.check_design_samples()?;
        }
        self.lyot_stop.validate(max_outer_d)
    }
}

impl AplcConfig {
    /// The Lyot stop on `lyot_grid` for this table's pupil: a segmented pupil's from its own
    /// geometry (`segmented`: with the margins; `pupil`: none), else
    /// [`LyotStopConfig::build`] with the GPI `aperture`.
    pub fn build_lyot_stop(
        &self,
        lyot_grid: &Grid,
        aperture: Option<&ObstructedAperture>,
        supersampling: usize,
    ) -> Result<LyotStop> {
        if !self.pupil.is_segmented() {
            return self.lyot_stop.build(lyot_grid, aperture, supersampling);
        }
        let margins = match self.lyot_stop.kind {
            LyotStopKind::Segmented => self.lyot_stop.margins()?,
            _ => LyotMargins::new(0.0, 0.0, 0.0)?,
        };
        let map = match self.pupil {
            PupilKind::Elt => elt::aperture()
                .lyot_stop(margins)?
                .mask(lyot_grid, supersampling)?,
            PupilKind::Tmt => tmt::aperture()
                .lyot_stop(margins)?
                .mask(lyot_grid, supersampling)?,
            PupilKind::Keck => keck::aperture()
                .lyot_stop(margins)?
                .mask(lyot_grid, supersampling)?,
            _ => GmtAperture::new()
                .lyot_stop(margins)?
                .mask(lyot_grid, supersampling)?,
        };
        Ok(LyotStop::new(*lyot_grid, map)?)
    }
}

impl PupilKind {
    /// The analytic open area in D^2 of the pupils that have one (the circle and the segmented
    /// pupils; the GPI pupils report theirs through their aperture).
    pub fn analytic_area(self) -> Option<f64> {
        Some(match self {
            PupilKind::Circular => std::f64::consts::PI / 4.0,
            PupilKind::Elt => elt::aperture().analytic_area(),
            PupilKind::Tmt => tmt::aperture().analytic_area(),
            PupilKind::Keck => keck::aperture().analytic_area(),
            PupilKind::Gmt => GmtAperture::new().analytic_area(),
            PupilKind::Gpi | PupilKind::GpiSymmetric => return None,
        })
    }

    /// The grey pupil on `grid` and, for the GPI pupils, its aperture (for analytic areas and
    /// Lyot stops with the same vanes).
    pub fn build(
        self,
        grid: &Grid,
        supersampling: usize,
    ) -> Result<(Array2<f64>, Option<ObstructedAperture>)> {
        Ok(match self {
            PupilKind::Gpi => {
                let ap = gpi::pupil_aperture();
                (ap.mask(grid, supersampling)?, Some(ap))
            }
            PupilKind::GpiSymmetric => {
                let ap = gpi::symmetric_pupil_aperture();
                (ap.mask(grid, supersampling)?, Some(ap))
            }
            PupilKind::Circular => (pupil::circular_pupil(grid, supersampling)?, None),
            PupilKind::Elt => (elt::aperture().mask(grid, supersampling)?, None),
            PupilKind::Tmt => (tmt::aperture().mask(grid, supersampling)?, None),
            PupilKind::Keck => (keck::aperture().mask(grid, supersampling)?, None),
            PupilKind::Gmt => (GmtAperture::new().mask(grid, supersampling)?, None),
        })
    }
}

impl FocalMaskConfig {
    /// Checks the disk against the image field of view, `field_lambda_d` lambda/D.
    pub fn validate(&self, field_lambda_d: f64) -> Result<()> {
        let s = self.samples_per_lambda_d;
        FPM_SAMPLES.check(s)?;
        let d = self.diameter_lambda_d;
        FPM_DIAMETER.check(d)?;
        // The mask grid (disk plus one guard sample each side) must fit MAX_MASK_GRID samples.
        let max_d = (MAX_MASK_GRID as f64 - 3.0) / s;
        let hi = max_d.min(field_lambda_d);
        check(
            d <= hi,
            FPM_DIAMETER.key,
            d,
            &format!(
                "finite, in [1, {hi}] lambda/D (the image field of view, pupil_pixels = \
                 {field_lambda_d} lambda/D, and {max_d} lambda/D at {s} samples per lambda/D)"
            ),
        )
    }

    /// The occulting disk.
    pub fn build(&self) -> Result<FocalPlaneMask> {
        Ok(FocalPlaneMask::occulting_disk(
            self.diameter_lambda_d,
            self.samples_per_lambda_d,
        )?)
    }

    /// Checks that the eigen apodizer design can take this mask: its unknowns are the blocked
    /// samples, at most [`coronagraph::apodizer::MAX_DESIGN_SAMPLES`] (about
    /// `diameter x samples_per_lambda_d < 87`). The mask is built (milliseconds) only when its
    /// grid could hold more.
    pub fn check_design_samples(&self) -> Result<()> {
        let max = coronagraph::apodizer::MAX_DESIGN_SAMPLES;
        let half = (0.5 * self.diameter_lambda_d * self.samples_per_lambda_d).ceil() as usize + 1;
        if (2 * half + 1).pow(2) <= max {
            return Ok(());
        }
        let n = self.build()?.n_blocked_samples();
        if n <= max {
            return Ok(());
        }
        Err(config_error(
            FPM_DIAMETER.key,
            self.diameter_lambda_d,
            format!(
                "a mask of at most {max} blocked samples for the eigen apodizer design ({n} at \
                 {} samples per lambda/D): diameter x samples per lambda/D below about 87",
                self.samples_per_lambda_d
            ),
        ))
    }
}

impl ApodizerConfig {
    /// Checks `coronagraph.apodizer.*`.
    pub fn validate(&self) -> Result<()> {
        CANDIDATES.check_int(self.candidates)
    }

    /// The design criterion.
    pub fn criterion(&self) -> DesignCriterion {
        match self.criterion {
            Criterion::LargestEigenvalue => DesignCriterion::LargestEigenvalue,
            Criterion::MaxPeakThroughput => DesignCriterion::MaxPeakThroughput {
                candidates: self.candidates,
            },
        }
    }

    /// The apodizer for `pupil` and `fpm`: the designed one (and its design, with six
    /// eigenvalues reported) or a clear one.
    pub fn build(
        &self,
        pupil: &AmplitudeMask,
        fpm: &FocalPlaneMask,
    ) -> Result<(Apodizer, Option<ApodizerDesign>)> {
        self.validate()?;
        match self.design {
            ApodizerKind::Eigen => {
                let d = design_apodizer(pupil, fpm, self.criterion(), 6)?;
                ensure_finite("apodizer design", d.apodizer.transmission())?;
                Ok((d.apodizer.clone(), Some(d)))
            }
            ApodizerKind::Clear => Ok((Apodizer::clear(*pupil.grid()), None)),
        }
    }
}

impl LyotStopConfig {
    /// Checks `coronagraph.lyot_stop.*`; the annular stop's diameters are in D, the outer one
    /// at most `max_outer_d` (the Lyot grid's width).
    pub fn validate(&self, max_outer_d: f64) -> Result<()> {
        if self.kind == LyotStopKind::Annular {
            for (b, v) in [
                (lyot_outer_bound(End::Infinite), self.outer_diameter),
                (INNER, self.inner_diameter),
                (SPIDER, self.spider_width),
            ] {
                if v.is_none() {
                    return Err(config_error(
                        b.key,
                        "missing",
                        "required for kind = \"annular\"",
                    ));
                }
            }
        }
        if let Some(o) = self.outer_diameter {
            // The declared bound with this grid's width as its upper end.
            let outer = lyot_outer_bound(End::Closed(max_outer_d));
            check(
                outer.admits(o),
                outer.key,
                o,
                &format!("finite, in (0, {max_outer_d}] D (the Lyot grid)"),
            )?;
        }
        if let Some(i) = self.inner_diameter {
            let o = self.outer_diameter.unwrap_or(max_outer_d);
            INNER.check(i)?;
            check(
                i < o,
                INNER.key,
                i,
                &format!("finite, in [0, {o}) D (below the outer diameter)"),
            )?;
        }
        if let Some(w) = self.spider_width {
            SPIDER.check(w)?;
        }
        for (b, v) in [
            (OUTER_MARGIN, self.outer_margin),
            (INNER_MARGIN, self.inner_margin),
            (SPIDER_MARGIN, self.spider_margin),
        ] {
            if let Some(v) = v {
                b.check(v)?;
            }
        }
        Ok(())
    }

    /// The `segmented` stop's margins (the defaults [`DEFAULT_SEGMENTED_MARGINS`] where not
    /// given).
    pub fn margins(&self) -> Result<LyotMargins> {
        let [o, i, w] = DEFAULT_SEGMENTED_MARGINS;
        Ok(LyotMargins::new(
            self.outer_margin.unwrap_or(o),
            self.inner_margin.unwrap_or(i),
            self.spider_margin.unwrap_or(w),
        )?)
    }

    /// The stop on `lyot_grid`; `aperture` is the entrance pupil's (its vanes for `annular`,
    /// its shape for `pupil`; the GPI pupil's vanes and a clear disk when `None`).
    pub fn build(
        &self,
        lyot_grid: &Grid,
        aperture: Option<&ObstructedAperture>,
        supersampling: usize,
    ) -> Result<LyotStop> {
        self.validate(lyot_grid.n() as f64 * lyot_grid.pixel_scale())?;
        Ok(match self.kind {
            LyotStopKind::Gpi080m12_04 => LyotStop::gpi_080m12_04(lyot_grid, supersampling)?,
            LyotStopKind::Pupil => {
                let map = match aperture {
                    Some(ap) => ap.mask(lyot_grid, supersampling)?,
                    None => pupil::circular_pupil(lyot_grid, supersampling)?,
                };
                LyotStop::new(*lyot_grid, map)?
            }
            LyotStopKind::Annular => {
                let template = aperture.cloned().unwrap_or_else(gpi::pupil_aperture);
                let (o, i, w) = (
                    self.outer_diameter.unwrap_or_default(),
                    self.inner_diameter.unwrap_or_default(),
                    self.spider_width.unwrap_or_default(),
                );
                LyotStop::annular(lyot_grid, &template, o, i, w, supersampling)?
            }
            LyotStopKind::Segmented => {
                return Err(config_error(
                    "coronagraph.lyot_stop.kind",
                    self.kind.name(),
                    "a segmented pupil (build it with AplcConfig::build_lyot_stop)",
                ))
            }
        })
    }
}
