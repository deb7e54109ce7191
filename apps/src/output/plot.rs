//! PNG plots: log- or linear-scale images with axes and a colour bar (the paper's Fig. 2, 4
//! and 6 views), and line plots (Fig. 5, the contrast curves).

use anyhow::{bail, Context, Result};
use ndarray::{ArcArray2, Array2, ArrayBase, Data, Ix2};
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

/// The colour map of every image plot: matplotlib's perceptually uniform `magma`, as the
/// `colorous` crate evaluates it (`t` in `[0, 1]`, dark to bright).
fn colour(t: f64) -> RGBColor {
    let c = colorous::MAGMA.eval_continuous(t.clamp(0.0, 1.0));
    RGBColor(c.r, c.g, c.b)
}

/// The colour of the marks drawn over an image (visible on every shade of `magma`).
const MARK: RGBColor = RGBColor(0, 230, 230);

/// A mark drawn over an image plot, in axis units.
#[derive(Debug, Clone)]
pub enum Marker {
    /// A ring around the point `(x, y)`: the point of interest.
    Point(f64, f64),
    /// Line segments: a region's outline, from [`mask_outline`].
    Segments(Vec<[(f64, f64); 2]>),
}

/// The outline of the pixels of `mask` (row 0 at the bottom) for which `inside` holds, as the
/// edges between an inside pixel and an outside one (or the image border), in the axis units
/// of an image plot of `extent` (pixel edges placed as the plot places its pixels).
pub fn mask_outline(
    mask: &Array2<f64>,
    inside: impl Fn(f64) -> bool,
    extent: (f64, f64),
) -> Marker {
    let (rows, cols) = mask.dim();
    let span = extent.1 - extent.0;
    let x = |c: usize| extent.0 + span * c as f64 / cols as f64;
    let y = |r: usize| extent.0 + span * r as f64 / rows as f64;
    let at = |r: isize, c: isize| {
        r >= 0
            && c >= 0
            && (r as usize) < rows
            && (c as usize) < cols
            && inside(mask[[r as usize, c as usize]])
    };
    let mut segments = Vec::new();
    for ((r, c), _) in mask.indexed_iter().filter(|(_, v)| inside(**v)) {
        let (ri, ci) = (r as isize, c as isize);
        if !at(ri - 1, ci) {
            segments.push([(x(c), y(r)), (x(c + 1), y(r))]);
        }
        if !at(ri + 1, ci) {
            segments.push([(x(c), y(r + 1)), (x(c + 1), y(r + 1))]);
        }
        if !at(ri, ci - 1) {
            segments.push([(x(c), y(r)), (x(c), y(r + 1))]);
        }
        if !at(ri, ci + 1) {
            segments.push([(x(c + 1), y(r)), (x(c + 1), y(r + 1))]);
        }
    }
    Marker::Segments(segments)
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
    /// Marks drawn over the image (point of interest, dark-hole outline).
    pub markers: Vec<Marker>,
    /// The scale is the map's own (a transmission, a region number), not the run's
    /// `--vmin` / `--vmax` ([`super::ColourRange`]).
    pub fixed_scale: bool,
}

/// The display pixels of `image` (row 0 at the bottom) on a `pw` x `ph` plot area, as RGB
/// bytes, top row first: each display pixel shows the maximum of the image pixels it covers,
/// so faint-but-real structure (a speckle) is not lost to decimation.
fn blit<S: Data<Elem = f64>>(image: &ArrayBase<S, Ix2>, scale: Scale, pw: u32, ph: u32) -> Vec<u8> {
    use rayon::prelude::*;
    let image = image.view();
    let (rows, cols) = image.dim();
    let (pw, ph) = (pw as usize, ph as usize);
    let columns: Vec<(usize, usize)> = (0..pw)
        .map(|px| {
            let c0 = (px * cols) / pw;
            (c0, (((px + 1) * cols) / pw).max(c0 + 1).min(cols))
        })
        .collect();
    let mut rgb = vec![0u8; pw * ph * 3];
    // Each display row is its own block of image rows: rendered in parallel, the same bytes
    // (each pixel's maximum runs over its block in the same order).
    rgb.par_chunks_mut(3 * pw.max(1))
        .enumerate()
        .for_each(|(py, line)| {
            let r0 = ((ph - 1 - py) * rows) / ph;
            let r1 = (((ph - py) * rows) / ph).max(r0 + 1).min(rows);
            for (&(c0, c1), px) in columns.iter().zip(line.chunks_exact_mut(3)) {
                let mut v = f64::NEG_INFINITY;
                for r in r0..r1 {
                    for c in c0..c1 {
                        v = v.max(image[[r, c]]);
                    }
                }
                let RGBColor(r, g, b) = colour(scale.normalise(v));
                px.copy_from_slice(&[r, g, b]);
            }
        });
    rgb
}

/// Renders `image` (row 0 at the bottom) with axes, colour bar and marks; returns the RGB
/// bytes and the width and height.
fn image_rgb<S: Data<Elem = f64>>(
    image: &ArrayBase<S, Ix2>,
    opts: &ImagePlot,
) -> Result<(Vec<u8>, u32, u32)> {
    register_font();
    let (rows, cols) = image.dim();
    if rows == 0 || cols == 0 {
        bail!("cannot plot an empty image");
    }
    // Display at most 800 px.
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
        let (pw, ph) = chart.plotting_area().dim_in_pixel();
        let base = chart.plotting_area().get_base_pixel();
        let pixels =
            BitMapElement::with_owned_buffer(base, (pw, ph), blit(image, opts.scale, pw, ph))
                .context("plot area bitmap size mismatch")?;
        root.draw(&pixels)?;
        for m in &opts.markers {
            match m {
                Marker::Point(x, y) => {
                    chart.draw_series(std::iter::once(Circle::new(
                        (*x, *y),
                        9,
                        MARK.stroke_width(2),
                    )))?;
                }
                Marker::Segments(segs) => {
                    chart.draw_series(
                        segs.iter()
                            .map(|s| PathElement::new(s.to_vec(), MARK.stroke_width(1))),
                    )?;
                }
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
    Ok((buf, w, h))
}

/// Renders `image` (row 0 at the bottom) to a PNG with axes and a colour bar; returns the bytes.
pub fn image_png_bytes<S: Data<Elem = f64>>(
    image: &ArrayBase<S, Ix2>,
    opts: &ImagePlot,
) -> Result<Vec<u8>> {
    let (rgb, w, h) = image_rgb(image, opts)?;
    encode_png(&rgb, w, h)
}

/// Renders image plots side by side (left to right, top-aligned on white) into one PNG;
/// returns the bytes.
pub fn panels_png_bytes(panels: &[(ArcArray2<f64>, ImagePlot)]) -> Result<Vec<u8>> {
    let rendered = panels
        .iter()
        .map(|(img, opts)| image_rgb(img, opts))
        .collect::<Result<Vec<_>>>()?;
    if rendered.is_empty() {
        bail!("no image panels to plot");
    }
    let w: u32 = rendered.iter().map(|p| p.1).sum();
    let h = rendered.iter().map(|p| p.2).max().unwrap_or(0);
    let mut rgb = vec![255u8; (w * h * 3) as usize];
    let mut x0 = 0usize;
    for (buf, pw, ph) in &rendered {
        let row = *pw as usize * 3;
        for y in 0..*ph as usize {
            let dst = (y * w as usize + x0) * 3;
            rgb[dst..dst + row].copy_from_slice(&buf[y * row..(y + 1) * row]);
        }
        x0 += *pw as usize;
    }
    encode_png(&rgb, w, h)
}

/// Writes side-by-side image plots atomically.
pub fn write_panels_png(path: &Path, panels: &[(ArcArray2<f64>, ImagePlot)]) -> Result<()> {
    super::write_atomic(path, &panels_png_bytes(panels)?)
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
            let (lo, hi, labels) = log_axis(y0, y1);
            let mut chart = builder.build_cartesian_2d(x0..x1, (lo..hi).log_scale())?;
            chart
                .configure_mesh()
                .x_desc(&opts.x_label)
                .y_desc(&opts.y_label)
                .y_labels(labels)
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

/// The log y-axis of a line plot holding `[y0, y1]` (positive): whole decades with a 20% margin
/// (plotters labels a log axis from its first power of ten up, so a range that starts inside
/// a decade left its lowest curve unlabelled), and the number of labels to ask for: every
/// `k 10^n` (k = 1..9) over one or two decades, the powers of ten beyond.
fn log_axis(y0: f64, y1: f64) -> (f64, f64, usize) {
    let lo = 10f64.powf((y0 / 1.2).log10().floor());
    let hi = 10f64.powf((y1 * 1.2).log10().ceil());
    let decades = (hi / lo).log10().round() as usize;
    (lo, hi, if decades <= 2 { 10 * decades + 1 } else { 10 })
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

    /// A log-scale contrast plot from 1e-6 to 1 over `+-half` lambda/D with `markers`.
    fn log_plot(half: f64, markers: Vec<Marker>) -> ImagePlot {
        ImagePlot {
            title: "test".into(),
            bar_label: "contrast".into(),
            axis_label: "lambda/D".into(),
            extent: (-half, half),
            scale: Scale::Log { lo: 1e-6, hi: 1.0 },
            markers,
            fixed_scale: false,
        }
    }

    #[test]
    fn pngs_render() {
        let img = Array2::from_shape_fn((64, 64), |(r, c)| 1e-6 + ((r * c) as f64).sin().abs());
        let opts = log_plot(
            8.0,
            vec![
                Marker::Point(1.0, -2.0),
                mask_outline(&img, |v| v > 0.5, (-8.0, 8.0)),
            ],
        );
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

    /// The log axis spans whole decades around the data (2.5e-7 to 1.8e-6: 1e-7 to 1e-5,
    /// labelled at every k 10^n), and beyond two decades asks for the powers of ten only.
    #[test]
    fn log_axis_spans_whole_decades() {
        let (lo, hi, n) = log_axis(2.5e-7, 1.8e-6);
        assert!((lo / 1e-7 - 1.0).abs() < 1e-12 && (hi / 1e-5 - 1.0).abs() < 1e-12);
        assert_eq!(n, 21);
        let (lo, hi, n) = log_axis(1e-5, 1e-3);
        assert!((lo / 1e-6 - 1.0).abs() < 1e-12 && (hi / 1e-2 - 1.0).abs() < 1e-12);
        assert_eq!(n, 10);
    }

    /// The colour map is the crate's `magma` end to end, and its endpoints are matplotlib's
    /// published `magma` values (0.001462, 0.000466, 0.013866) and (0.987053, 0.991438,
    /// 0.749504), rounded to 8 bits.
    #[test]
    fn colour_map_is_magma() {
        for t in [0.0, 1.0] {
            let c = colorous::MAGMA.eval_continuous(t);
            assert_eq!(colour(t), RGBColor(c.r, c.g, c.b));
        }
        assert_eq!(colour(0.0), RGBColor(0, 0, 4));
        assert_eq!(colour(1.0), RGBColor(252, 253, 191));
        // Out-of-range values clip to the endpoints.
        assert_eq!(colour(-1.0), colour(0.0));
        assert_eq!(colour(2.0), colour(1.0));
    }

    /// Side-by-side panels: the PNG decodes, is as wide as the panels together, and each half
    /// is the single-panel rendering.
    #[test]
    fn panels_render_side_by_side() {
        let img = Array2::from_shape_fn((40, 40), |(r, c)| 1e-6 + (r + c) as f64 / 80.0);
        let opts = log_plot(4.0, vec![Marker::Point(0.0, 0.0)]);
        let one = image_rgb(&img, &opts).unwrap();
        let png = panels_png_bytes(&[
            (img.clone().into_shared(), opts.clone()),
            (img.into_shared(), opts),
        ])
        .unwrap();
        check_png(&png);
        let both = image::load_from_memory_with_format(&png, image::ImageFormat::Png)
            .unwrap()
            .to_rgb8();
        assert_eq!(both.dimensions(), (2 * one.1, one.2));
        for (x, y, p) in both.enumerate_pixels() {
            let i = ((y * one.1 + x % one.1) * 3) as usize;
            assert_eq!(
                p.0,
                [one.0[i], one.0[i + 1], one.0[i + 2]],
                "pixel ({x}, {y})"
            );
        }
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
