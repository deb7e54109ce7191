//! PNG plots: log- or linear-scale images with axes and a colour bar (the paper's Fig. 2, 4
//! and 6 views), and line plots (Fig. 5, the contrast curves).

use anyhow::{bail, Context, Result};
use ndarray::{Array2, ArrayBase, Data, Ix2};
use optics_core::Grid;
use plotters::chart::ChartContext;
use plotters::coord::cartesian::Cartesian2d;
use plotters::coord::ranged1d::Ranged;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use std::path::Path;
use std::sync::Once;

static FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");
static REGISTER: Once = Once::new();

fn register_font() {
    REGISTER.call_once(|| {
        // The bundled DejaVu Sans is a valid TrueType font; failure would be a build defect.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

/// The central `+-half_width` lambda/D of a focal image at `beam_ratio` pixels per lambda/D
/// whose optical axis is [`Grid::focal`]'s (index `n / 2`); returns the view and the
/// coordinate of its outermost pixel centres.
pub fn crop_focal(
    img: &Array2<f64>,
    beam_ratio: f64,
    half_width: f64,
) -> Result<(Array2<f64>, f64)> {
    let n = img.nrows();
    let c = Grid::focal(n, 1.0 / beam_ratio)?.origin() as usize;
    let h = ((half_width * beam_ratio).round() as usize)
        .min(c.saturating_sub(1))
        .max(1);
    let view = img
        .slice(ndarray::s![c - h..=c + h, c - h..=c + h])
        .to_owned();
    Ok((view, h as f64 / beam_ratio))
}

/// Colour scaling of an image plot.
#[derive(Debug, Clone, Copy)]
pub enum Scale {
    /// `log10` of the value, clipped to `[lo, hi]` (values <= 0 show as `lo`).
    Log {
        /// Lower limit of the colour bar (data units, > 0).
        lo: f64,
        /// Upper limit of the colour bar.
        hi: f64,
    },
    /// Linear between `lo` and `hi` (negative values allowed).
    Linear {
        /// Lower limit.
        lo: f64,
        /// Upper limit.
        hi: f64,
    },
}

impl Scale {
    fn normalise(self, v: f64) -> f64 {
        match self {
            Scale::Log { lo, hi } => {
                let v = v.max(lo);
                ((v.log10() - lo.log10()) / (hi.log10() - lo.log10())).clamp(0.0, 1.0)
            }
            Scale::Linear { lo, hi } => ((v - lo) / (hi - lo)).clamp(0.0, 1.0),
        }
    }
}

/// A perceptual dark-to-bright colour map (black, purple, orange, yellow-white; like inferno).
fn colour(t: f64) -> RGBColor {
    const STOPS: [(f64, [f64; 3]); 6] = [
        (0.0, [0.0, 0.0, 4.0]),
        (0.2, [40.0, 11.0, 84.0]),
        (0.4, [101.0, 21.0, 110.0]),
        (0.6, [188.0, 55.0, 84.0]),
        (0.8, [249.0, 142.0, 9.0]),
        (1.0, [252.0, 255.0, 164.0]),
    ];
    let t = t.clamp(0.0, 1.0);
    for w in STOPS.windows(2) {
        let (t0, c0) = w[0];
        let (t1, c1) = w[1];
        if t <= t1 {
            let f = (t - t0) / (t1 - t0);
            let mix = |i: usize| (c0[i] + f * (c1[i] - c0[i])).round() as u8;
            return RGBColor(mix(0), mix(1), mix(2));
        }
    }
    RGBColor(252, 255, 164)
}

/// Options of an image plot.
#[derive(Debug, Clone)]
pub struct ImagePlot {
    /// Title above the image.
    pub title: String,
    /// Colour-bar label (units).
    pub bar_label: String,
    /// Axis label, e.g. "lambda/D".
    pub axis_label: String,
    /// Coordinate of the first and last pixel centre along both axes (axis units).
    pub extent: (f64, f64),
    /// Colour scaling.
    pub scale: Scale,
}

/// Renders `image` (row 0 at the bottom) to a PNG with axes and a colour bar; returns the bytes.
pub fn image_png_bytes<S: Data<Elem = f64>>(
    image: &ArrayBase<S, Ix2>,
    opts: &ImagePlot,
) -> Result<Vec<u8>> {
    register_font();
    let (rows, cols) = image.dim();
    if rows == 0 || cols == 0 {
        bail!("cannot plot an empty image");
    }
    // Display at most 800 px: each display pixel shows the maximum of the image pixels it
    // covers, so faint-but-real structure (a speckle) is not lost to decimation.
    let side = 800usize.min(rows.max(cols)).max(560);
    let (w, h) = (side as u32 + 240, side as u32 + 90);
    let mut buf = vec![0u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        root.fill(&WHITE)?;
        let (main, bar) = root.split_horizontally(side as u32 + 90);
        let mut chart = ChartBuilder::on(&main)
            .caption(&opts.title, ("sans-serif", 16))
            .margin(8)
            .x_label_area_size(38)
            .y_label_area_size(52)
            .build_cartesian_2d(opts.extent.0..opts.extent.1, opts.extent.0..opts.extent.1)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(&opts.axis_label)
            .y_desc(&opts.axis_label)
            .label_style(("sans-serif", 13))
            .draw()?;
        let plot_area = chart.plotting_area();
        let (pw, ph) = plot_area.dim_in_pixel();
        let (x0, y0) = (opts.extent.0, opts.extent.1);
        let span = y0 - x0;
        for py in 0..ph {
            for px in 0..pw {
                // Image rows covered by this display pixel (row 0 at the bottom).
                let r0 = ((ph - 1 - py) as usize * rows) / ph as usize;
                let r1 = (((ph - py) as usize * rows) / ph as usize)
                    .max(r0 + 1)
                    .min(rows);
                let c0 = (px as usize * cols) / pw as usize;
                let c1 = (((px + 1) as usize * cols) / pw as usize)
                    .max(c0 + 1)
                    .min(cols);
                let mut v = f64::NEG_INFINITY;
                for r in r0..r1 {
                    for c in c0..c1 {
                        v = v.max(image[[r, c]]);
                    }
                }
                let xc = x0 + span * (px as f64 + 0.5) / pw as f64;
                let yc = y0 - span * (py as f64 + 0.5) / ph as f64;
                plot_area.draw_pixel((xc, yc), &colour(opts.scale.normalise(v)))?;
            }
        }
        // Colour bar.
        let (lo, hi, log) = match opts.scale {
            Scale::Log { lo, hi } => (lo.log10(), hi.log10(), true),
            Scale::Linear { lo, hi } => (lo, hi, false),
        };
        let mut cb = ChartBuilder::on(&bar)
            .margin_top(34)
            .margin_bottom(46)
            .margin_right(60)
            .y_label_area_size(62)
            .build_cartesian_2d(0.0..1.0, lo..hi)?;
        let steps = 200;
        for i in 0..steps {
            let a = lo + (hi - lo) * i as f64 / steps as f64;
            let b = lo + (hi - lo) * (i + 1) as f64 / steps as f64;
            cb.draw_series(std::iter::once(Rectangle::new(
                [(0.25, a), (1.0, b)],
                colour(i as f64 / (steps - 1) as f64).filled(),
            )))?;
        }
        cb.configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .y_desc(if log {
                format!("log10 {}", opts.bar_label)
            } else {
                opts.bar_label.clone()
            })
            .label_style(("sans-serif", 12))
            // Trailing spaces keep the right-aligned tick labels clear of the bar.
            .y_label_formatter(&|v| {
                if log || *v == 0.0 || (1e-2..1e4).contains(&v.abs()) {
                    format!("{v:.1}    ")
                } else {
                    format!("{v:.1e}    ")
                }
            })
            .draw()?;
        root.present()?;
    }
    encode_png(&buf, w, h)
}

fn encode_png(rgb: &[u8], w: u32, h: u32) -> Result<Vec<u8>> {
    let img = image::RgbImage::from_raw(w, h, rgb.to_vec()).context("bitmap size mismatch")?;
    let mut out = std::io::Cursor::new(Vec::new());
    img.write_to(&mut out, image::ImageFormat::Png)?;
    Ok(out.into_inner())
}

/// Writes an image plot atomically.
pub fn write_image_png<S: Data<Elem = f64>>(
    path: &Path,
    image: &ArrayBase<S, Ix2>,
    opts: &ImagePlot,
) -> Result<()> {
    super::write_atomic(path, &image_png_bytes(image, opts)?)
}

/// One curve of a line plot.
#[derive(Debug, Clone)]
pub struct Curve {
    /// Legend label.
    pub label: String,
    /// Points `(x, y)`.
    pub points: Vec<(f64, f64)>,
}

/// Options of a line plot.
#[derive(Debug, Clone)]
pub struct LinePlot {
    /// Title.
    pub title: String,
    /// x-axis label.
    pub x_label: String,
    /// y-axis label.
    pub y_label: String,
    /// Logarithmic y-axis (non-positive values are dropped).
    pub log_y: bool,
}

/// Renders curves to a PNG line plot; returns the bytes.
pub fn line_png_bytes(curves: &[Curve], opts: &LinePlot) -> Result<Vec<u8>> {
    register_font();
    let (w, h) = (900u32, 600u32);
    let pts = |c: &Curve| -> Vec<(f64, f64)> {
        c.points
            .iter()
            .cloned()
            .filter(|(x, y)| x.is_finite() && y.is_finite() && (!opts.log_y || *y > 0.0))
            .collect()
    };
    let all: Vec<(f64, f64)> = curves.iter().flat_map(pts).collect();
    if all.is_empty() {
        bail!("nothing to plot in '{}'", opts.title);
    }
    let (mut x0, mut x1) = all
        .iter()
        .fold((f64::MAX, f64::MIN), |a, p| (a.0.min(p.0), a.1.max(p.0)));
    let (mut y0, mut y1) = all
        .iter()
        .fold((f64::MAX, f64::MIN), |a, p| (a.0.min(p.1), a.1.max(p.1)));
    if x1 <= x0 {
        x0 -= 0.5;
        x1 += 0.5;
    }
    if y1 <= y0 {
        y0 = if opts.log_y { y0 / 2.0 } else { y0 - 0.5 };
        y1 = if opts.log_y { y1 * 2.0 } else { y1 + 0.5 };
    }
    let mut buf = vec![0u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        root.fill(&WHITE)?;
        let mut builder = ChartBuilder::on(&root);
        builder
            .caption(&opts.title, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(44)
            .y_label_area_size(80);
        if opts.log_y {
            let mut chart = builder.build_cartesian_2d(x0..x1, (y0 / 1.5..y1 * 1.5).log_scale())?;
            chart
                .configure_mesh()
                .x_desc(&opts.x_label)
                .y_desc(&opts.y_label)
                .y_label_formatter(&|v| format!("{v:.0e}"))
                .label_style(("sans-serif", 14))
                .draw()?;
            draw_curves(&mut chart, curves, &pts)?;
        } else {
            let pad = 0.05 * (y1 - y0);
            let mut chart = builder.build_cartesian_2d(x0..x1, y0 - pad..y1 + pad)?;
            chart
                .configure_mesh()
                .x_desc(&opts.x_label)
                .y_desc(&opts.y_label)
                .label_style(("sans-serif", 14))
                .draw()?;
            draw_curves(&mut chart, curves, &pts)?;
        }
        root.present()?;
    }
    encode_png(&buf, w, h)
}

/// Draws each curve (its points through `pts`) in the next colour of the palette, and the
/// legend, on a chart with a linear or a logarithmic y-axis.
fn draw_curves<'a, 'b: 'a, Y: Ranged<ValueType = f64>>(
    chart: &mut ChartContext<'a, BitMapBackend<'b>, Cartesian2d<RangedCoordf64, Y>>,
    curves: &[Curve],
    pts: &dyn Fn(&Curve) -> Vec<(f64, f64)>,
) -> Result<()> {
    const PALETTE: [RGBColor; 5] = [
        RGBColor(31, 119, 180),
        RGBColor(214, 39, 40),
        RGBColor(44, 160, 44),
        RGBColor(148, 103, 189),
        RGBColor(255, 127, 14),
    ];
    for (i, c) in curves.iter().enumerate() {
        let col = PALETTE[i % PALETTE.len()];
        chart
            .draw_series(LineSeries::new(pts(c), col.stroke_width(2)))?
            .label(&c.label)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], col.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .draw()?;
    Ok(())
}

/// Writes a line plot atomically.
pub fn write_line_png(path: &Path, curves: &[Curve], opts: &LinePlot) -> Result<()> {
    super::write_atomic(path, &line_png_bytes(curves, opts)?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pngs_render() {
        let img = Array2::from_shape_fn((64, 64), |(r, c)| 1e-6 + ((r * c) as f64).sin().abs());
        let opts = ImagePlot {
            title: "test".into(),
            bar_label: "contrast".into(),
            axis_label: "lambda/D".into(),
            extent: (-8.0, 8.0),
            scale: Scale::Log { lo: 1e-6, hi: 1.0 },
        };
        let png = image_png_bytes(&img, &opts).unwrap();
        check_png(&png);
        let c = Curve {
            label: "a".into(),
            points: vec![(0.0, 1e-3), (1.0, 1e-5)],
        };
        let png = line_png_bytes(
            &[c],
            &LinePlot {
                title: "t".into(),
                x_label: "x".into(),
                y_label: "y".into(),
                log_y: true,
            },
        )
        .unwrap();
        check_png(&png);
    }

    /// Decodes `png` (an independent decoder path: `image`'s PNG reader) and checks it is a
    /// picture, not a blank: a sane size and many distinct colours (a colour map, a bar, text).
    fn check_png(png: &[u8]) {
        let img = image::load_from_memory_with_format(png, image::ImageFormat::Png)
            .unwrap()
            .to_rgb8();
        let (w, h) = img.dimensions();
        assert!(
            (200..=4000).contains(&w) && (200..=4000).contains(&h),
            "{w} x {h}"
        );
        let colours: std::collections::HashSet<[u8; 3]> = img.pixels().map(|p| p.0).collect();
        assert!(colours.len() > 16, "{} colours", colours.len());
    }
}
