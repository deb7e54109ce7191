//! A segmented mirror: piston, tip and tilt per segment as a phase operator on a
//! [`super::SegmentedPupil`]'s index map.
//!
//! Segment `k` (centre `(x_k, y_k)`, size `s_k`: flat-to-flat for a hexagon, diameter for a
//! circular segment, [`super::SegmentedAperture::segment_size`]) has the map
//!
//! `h(x, y) = piston + tip (x - x_k) / s_k + tilt (y - y_k) / s_k`   (metres),
//!
//! so `tip` and `tilt` are the height differences across the segment's size along x and y
//! (slopes `tip / s_k` in metres per D). How the light meets the map is a parameter,
//! [`optics_core::Passage`]: `Reflected` reads `h` as the segment's surface displacement and
//! the optical path is `2 h` (`phi = 4 pi h / lambda`), `Transmitted` reads `h` as the optical
//! path difference itself (`phi = 2 pi h / lambda`). The phase is taken at each wavefront's
//! wavelength ([`optics_core::OpdElement`]). Pixels whose id is 0 have `h = 0` and are left
//! unchanged, bit for bit.

use super::{SegmentedAperture, SegmentedPupil};
use crate::error::Result;
use ndarray::{Array2, Zip};
use optics_core::error::check;
use optics_core::{Element, Grid, OpdElement, Passage, Wavefront};

/// Largest piston, tip or tilt accepted, m (1 mm: anything larger is a unit error).
pub const MAX_POSE_M: f64 = 1e-3;

/// Piston, tip and tilt of one segment, metres (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SegmentPose {
    piston: f64,
    tip: f64,
    tilt: f64,
}

impl SegmentPose {
    /// A pose of `piston`, `tip`, `tilt` metres, each finite with `|v| <= 1e-3`.
    pub fn new(piston: f64, tip: f64, tilt: f64) -> Result<Self> {
        for (name, v) in [
            ("segment piston", piston),
            ("segment tip", tip),
            ("segment tilt", tilt),
        ] {
            check(
                name,
                v,
                v.is_finite() && v.abs() <= MAX_POSE_M,
                "finite, |value| <= 1e-3 m",
            )?;
        }
        Ok(Self { piston, tip, tilt })
    }

    /// A pure piston, metres.
    pub fn piston_only(piston: f64) -> Result<Self> {
        Self::new(piston, 0.0, 0.0)
    }

    /// Piston, m.
    pub fn piston(&self) -> f64 {
        self.piston
    }

    /// Height difference across the segment along x, m.
    pub fn tip(&self) -> f64 {
        self.tip
    }

    /// Height difference across the segment along y, m.
    pub fn tilt(&self) -> f64 {
        self.tilt
    }
}

/// The segmented mirror: an [`Element`] (hence an [`optics_core::Operator`]) whose adjoint
/// multiplies by the conjugate phase.
#[derive(Debug, Clone)]
pub struct SegmentedMirror {
    segments: Array2<u32>,
    centres: Vec<(f64, f64)>,
    sizes: Vec<f64>,
    poses: Vec<SegmentPose>,
    map: Array2<f64>,
    element: OpdElement,
}

impl SegmentedMirror {
    /// A flat mirror on `pupil`'s index map; `aperture` (the one sampled) gives the segments'
    /// centres and sizes; `passage` says how the light meets the map (module docs).
    pub fn new(
        pupil: &SegmentedPupil,
        aperture: &impl SegmentedAperture,
        passage: Passage,
    ) -> Result<Self> {
        let count = aperture.segment_count();
        check(
            "aperture segment count",
            count,
            count == pupil.segment_count(),
            format!("the sampled pupil's {}", pupil.segment_count()),
        )?;
        let ids = 1..=count as u32;
        let centres = ids
            .clone()
            .map(|id| aperture.segment_centre(id).unwrap_or_default())
            .collect();
        let sizes = ids
            .map(|id| aperture.segment_size(id).unwrap_or(1.0))
            .collect();
        let grid = *pupil.grid();
        let map = Array2::zeros((grid.n(), grid.n()));
        Ok(Self {
            segments: pupil.segment_map().clone(),
            centres,
            sizes,
            poses: vec![SegmentPose::default(); count],
            element: OpdElement::with_passage(grid, map.clone(), passage)?,
            map,
        })
    }

    /// Number of segments.
    pub fn segment_count(&self) -> usize {
        self.poses.len()
    }

    /// The pose of segment `id` (1-based).
    pub fn pose(&self, id: u32) -> Result<SegmentPose> {
        self.check_id(id)?;
        Ok(self.poses[id as usize - 1])
    }

    /// Every segment's pose, segment 1 first.
    pub fn poses(&self) -> &[SegmentPose] {
        &self.poses
    }

    /// Sets segment `id` (in `1..=segment_count()`).
    pub fn set_pose(&mut self, id: u32, pose: SegmentPose) -> Result<()> {
        self.check_id(id)?;
        self.poses[id as usize - 1] = pose;
        self.rebuild()
    }

    /// Sets every segment (`poses.len()` must be the segment count).
    pub fn set_poses(&mut self, poses: &[SegmentPose]) -> Result<()> {
        check(
            "number of segment poses",
            poses.len(),
            poses.len() == self.poses.len(),
            format!("the segment count {}", self.poses.len()),
        )?;
        self.poses.copy_from_slice(poses);
        self.rebuild()
    }

    /// The map `h` per pixel, m (module docs).
    pub fn map(&self) -> &Array2<f64> {
        &self.map
    }

    /// How the light meets the map.
    pub fn passage(&self) -> Passage {
        self.element.passage()
    }

    /// The optical path difference per pixel, m (`2 h` for a reflection).
    pub fn opd(&self) -> Array2<f64> {
        self.element.opd()
    }

    fn check_id(&self, id: u32) -> Result<()> {
        let n = self.poses.len();
        check(
            "segment id",
            id,
            id >= 1 && id as usize <= n,
            format!("an integer in [1, {n}]"),
        )?;
        Ok(())
    }

    fn rebuild(&mut self) -> Result<()> {
        let grid = *self.element.grid();
        let (centres, sizes, poses) = (&self.centres, &self.sizes, &self.poses);
        Zip::indexed(&mut self.map)
            .and(&self.segments)
            .for_each(|(r, c), h, &id| {
                *h = match id {
                    0 => 0.0,
                    id => {
                        let k = id as usize - 1;
                        let p = poses[k];
                        let (x, y) = (grid.coord(c), grid.coord(r));
                        p.piston
                            + p.tip * (x - centres[k].0) / sizes[k]
                            + p.tilt * (y - centres[k].1) / sizes[k]
                    }
                };
            });
        self.element.assign_map(&self.map)?;
        Ok(())
    }
}

impl Element for SegmentedMirror {
    fn grid(&self) -> &Grid {
        self.element.grid()
    }

    fn forward_in_place(&self, wf: &mut Wavefront) -> optics_core::Result<()> {
        self.element.forward_in_place(wf)
    }

    fn backward_in_place(&self, wf: &mut Wavefront) -> optics_core::Result<()> {
        self.element.backward_in_place(wf)
    }
}
