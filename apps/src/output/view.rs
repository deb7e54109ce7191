//! The PNG views of an experiment's focal-plane images (the paper's Fig. 2, 4 and 6): the
//! central part of an image in lambda/D with a "contrast" colour bar and the experiment's
//! marks ([`FocalView`]), and the colour range a user sets for every such image with
//! `--vmin` / `--vmax` ([`ColourRange`]).

use super::plot::{crop_focal, ImagePlot, Marker, Scale};
use super::Artefact;
use crate::failure::BadInput;
use anyhow::Result;
use ndarray::Array2;

/// Half width of the views of the nulling experiments (`null`, `lab`), lambda/D.
const POINT_VIEW_HALF_WIDTH: f64 = 8.0;

/// How an experiment draws its focal-plane images: the central `+-half_width` lambda/D of
/// images at `beam_ratio` pixels per lambda/D, on `scale`, with `markers` over them.
#[derive(Debug, Clone)]
pub struct FocalView {
    /// Pixels per lambda/D of the images.
    pub beam_ratio: f64,
    /// Half width of the view, lambda/D.
    pub half_width: f64,
    /// Colour scaling (the user's `--vmin` / `--vmax` replace its ends).
    pub scale: Scale,
    /// Marks drawn over every view.
    pub markers: Vec<Marker>,
}

impl FocalView {
    /// The views of the nulling experiments: `+-8` lambda/D with the point of interest (the
    /// point the anti-speckle nulls, lambda/D) ringed.
    pub fn around_point(point: [f64; 2], beam_ratio: f64, scale: Scale) -> Self {
        Self {
            beam_ratio,
            half_width: POINT_VIEW_HALF_WIDTH,
            scale,
            markers: vec![Marker::Point(point[0], point[1])],
        }
    }

    /// The view of `image` titled `title` and its plot options.
    pub fn plot(&self, image: &Array2<f64>, title: String) -> Result<(Array2<f64>, ImagePlot)> {
        let (view, half) = crop_focal(image, self.beam_ratio, self.half_width)?;
        Ok((
            view,
            ImagePlot {
                title,
                bar_label: "contrast".into(),
                axis_label: "lambda/D".into(),
                extent: (-half, half),
                scale: self.scale,
                markers: self.markers.clone(),
                fixed_scale: false,
            },
        ))
    }

    /// The PNG `name` of the view of `image` titled `title`.
    pub fn image(&self, name: &str, image: &Array2<f64>, title: String) -> Result<Artefact> {
        let (view, plot) = self.plot(image, title)?;
        Ok(Artefact::image(name, view, plot))
    }
}

/// The ends of the colour bar of every image PNG of a run whose scale is not fixed
/// ([`ImagePlot::fixed_scale`]), from `--vmin` / `--vmax`: in the units of the plotted
/// quantity, as matplotlib's `vmin` / `vmax` and DS9's scale limits (a log-scale image shows
/// `log10` of the value between `log10 vmin` and `log10 vmax`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ColourRange {
    /// Value at the dark end of the colour map.
    pub vmin: f64,
    /// Value at the bright end.
    pub vmax: f64,
}

impl ColourRange {
    /// The range of `--vmin` / `--vmax` (both or neither; each finite, parsed by clap), for
    /// images on a log scale when `log` (then `vmin` must be > 0). Bad input names the
    /// parameter and its allowed range.
    pub fn from_args(vmin: Option<f64>, vmax: Option<f64>, log: bool) -> Result<Option<Self>> {
        let (vmin, vmax) = match (vmin, vmax) {
            (None, None) => return Ok(None),
            (Some(vmin), Some(vmax)) => (vmin, vmax),
            (Some(v), None) => {
                return Err(
                    BadInput(format!("--vmin = {v} needs --vmax (set both or neither)")).into(),
                )
            }
            (None, Some(v)) => {
                return Err(
                    BadInput(format!("--vmax = {v} needs --vmin (set both or neither)")).into(),
                )
            }
        };
        if log && vmin <= 0.0 {
            return Err(BadInput(format!(
                "--vmin = {vmin} out of range: must be > 0 (this experiment's images are on a log scale)"
            ))
            .into());
        }
        if vmin >= vmax {
            return Err(BadInput(format!(
                "--vmax = {vmax} out of range: must be > --vmin ({vmin})"
            ))
            .into());
        }
        Ok(Some(Self { vmin, vmax }))
    }

    /// `scale` with these ends (its kind, log or linear, kept).
    fn apply(self, scale: &mut Scale) {
        *scale = match scale {
            Scale::Log { .. } => Scale::Log {
                lo: self.vmin,
                hi: self.vmax,
            },
            Scale::Linear { .. } => Scale::Linear {
                lo: self.vmin,
                hi: self.vmax,
            },
        };
    }

    /// Sets the range on every image plot of `artefact` whose scale is not fixed.
    pub fn set(self, artefact: &mut Artefact) {
        let plots: Vec<&mut ImagePlot> = match artefact {
            Artefact::Image { plot, .. } => vec![plot],
            Artefact::Panels { panels, .. } => panels.iter_mut().map(|(_, p)| p).collect(),
            _ => Vec::new(),
        };
        for plot in plots.into_iter().filter(|p| !p.fixed_scale) {
            self.apply(&mut plot.scale);
        }
    }
}

/// Parses a finite number (`--vmin`, `--vmax`).
pub fn parse_finite(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err("must be a finite number".into()),
    }
}
