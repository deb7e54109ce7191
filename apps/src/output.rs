//! Every file the CLI writes goes through here: FITS images (with header cards for DS9 and
//! astropy), log-scale PNG images with a colour bar, line plots, CSV tables and JSON summaries.
//!
//! All writes are atomic ([`write_atomic`]): bytes go to a temporary dot-file in the same
//! folder, are `fsync`ed, renamed over the target, and the folder is `fsync`ed, so a crash
//! never leaves a half-written file under a final name.

use anyhow::{bail, Context, Result};
use fitsio_pure::header::Card;
use fitsio_pure::image_writer::ImageWriter;
use fitsio_pure::io::Cursor;
use fitsio_pure::value::Value;
use ndarray::Array2;
use optics_core::Grid;
use plotters::prelude::*;
use std::path::Path;
use std::sync::Once;

static FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");
static REGISTER: Once = Once::new();

fn register_font() {
    REGISTER.call_once(|| {
        // The bundled DejaVu Sans is a valid TrueType font; failure would be a build defect.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

/// Writes `bytes` to `path` atomically through the workspace's one atomic-write path,
/// [`scc::cache::write_atomic`] (the calibration cache uses it too): a temporary dot-file
/// `.<name>.<pid>.tmp` in the same folder, fsync, rename over `path`, fsync of the folder.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    scc::cache::write_atomic(path, bytes)
        .with_context(|| format!("cannot write {}", path.display()))
}

/// A FITS header card to add to an image: keyword (<= 8 upper-case chars), value, comment.
#[derive(Debug, Clone)]
pub enum HeaderValue {
    /// A real number.
    Float(f64),
    /// An integer.
    Int(i64),
    /// A string.
    Text(String),
    /// A logical.
    Bool(bool),
}

/// One header card.
#[derive(Debug, Clone)]
pub struct HeaderCard {
    /// Keyword, 1-8 characters of `A-Z0-9_-`.
    pub keyword: &'static str,
    /// Value.
    pub value: HeaderValue,
    /// Comment shown after the value.
    pub comment: &'static str,
}

impl HeaderCard {
    /// A real-valued card.
    pub fn float(keyword: &'static str, value: f64, comment: &'static str) -> Self {
        Self {
            keyword,
            value: HeaderValue::Float(value),
            comment,
        }
    }
    /// A string card.
    pub fn text(keyword: &'static str, value: impl Into<String>, comment: &'static str) -> Self {
        Self {
            keyword,
            value: HeaderValue::Text(value.into()),
            comment,
        }
    }
    /// A logical card.
    pub fn logical(keyword: &'static str, value: bool, comment: &'static str) -> Self {
        Self {
            keyword,
            value: HeaderValue::Bool(value),
            comment,
        }
    }
    /// An integer card.
    pub fn int(keyword: &'static str, value: i64, comment: &'static str) -> Self {
        Self {
            keyword,
            value: HeaderValue::Int(value),
            comment,
        }
    }
}

/// The cards that place an `n x n` focal-plane image at `beam_ratio` pixels per lambda/D,
/// made by the FFT propagator, in lambda/D for DS9 and astropy: `BEAMRAT`, `WAVELEN`,
/// `CDELT1/2`, `CRPIX1/2`, `CRVAL1/2`, `CUNIT1/2`. `CRPIX` is the optical axis of
/// [`Grid::focal`] (index `n / 2`, integer division: the centre pixel for odd `n`, the pixel
/// right of the centre for even `n`), 1-based (FITS pixel `p` is array index `p - 1`), so the
/// world coordinate `(p - CRPIX) * CDELT` of every pixel is [`Grid::coord`] of its index.
pub fn focal_plane_cards(n: usize, beam_ratio: f64, wavelength: f64) -> Result<Vec<HeaderCard>> {
    let axis = Grid::focal(n, 1.0 / beam_ratio)?.origin() + 1.0;
    Ok(vec![
        HeaderCard::float("BEAMRAT", beam_ratio, "pixels per lambda/D"),
        HeaderCard::float("WAVELEN", wavelength, "wavelength (m)"),
        HeaderCard::float("CDELT1", 1.0 / beam_ratio, "lambda/D per pixel along x"),
        HeaderCard::float("CDELT2", 1.0 / beam_ratio, "lambda/D per pixel along y"),
        HeaderCard::float("CRPIX1", axis, "optical axis pixel (1-based)"),
        HeaderCard::float("CRPIX2", axis, "optical axis pixel (1-based)"),
        HeaderCard::float("CRVAL1", 0.0, "lambda/D"),
        HeaderCard::float("CRVAL2", 0.0, "lambda/D"),
        HeaderCard::text("CUNIT1", "lambda/D", ""),
        HeaderCard::text("CUNIT2", "lambda/D", ""),
    ])
}

/// The central `+-half_width` lambda/D of a focal image whose axis is at index `n / 2`
/// ([`Grid::focal`]);
/// returns the view and the coordinate of its outermost pixel centres.
pub fn crop_focal(img: &Array2<f64>, beam_ratio: f64, half_width: f64) -> (Array2<f64>, f64) {
    let n = img.nrows();
    let c = n / 2;
    let h = ((half_width * beam_ratio).round() as usize)
        .min(c.saturating_sub(1))
        .max(1);
    let view = img
        .slice(ndarray::s![c - h..=c + h, c - h..=c + h])
        .to_owned();
    (view, h as f64 / beam_ratio)
}

/// Encodes `image` (`[row, col]`, row 0 written first, i.e. shown at the bottom by DS9) as a
/// FITS primary HDU of 64-bit floats with the given header cards.
pub fn fits_bytes(image: &Array2<f64>, cards: &[HeaderCard]) -> Result<Vec<u8>> {
    let (rows, cols) = image.dim();
    let mut extra = Vec::new();
    for c in cards {
        let value = match &c.value {
            HeaderValue::Float(v) => {
                if !v.is_finite() {
                    bail!("FITS card {} is not finite ({v})", c.keyword);
                }
                Value::Float(*v)
            }
            HeaderValue::Int(v) => Value::Integer(*v),
            HeaderValue::Text(s) => Value::String(s.clone()),
            HeaderValue::Bool(b) => Value::Logical(*b),
        };
        let mut card = Card::new(c.keyword, value)
            .map_err(|e| anyhow::anyhow!("FITS keyword {}: {e:?}", c.keyword))?;
        if !c.comment.is_empty() {
            card.comment = Some(c.comment.to_string());
        }
        extra.push(card);
    }
    if image.iter().any(|v| !v.is_finite()) {
        bail!("refusing to write a FITS image with NaN or infinite pixels");
    }
    let sink = Cursor::new(Vec::with_capacity(rows * cols * 8 + 5760));
    let mut w = ImageWriter::primary(sink, -64, &[cols, rows], &extra)
        .map_err(|e| anyhow::anyhow!("FITS header: {e:?}"))?;
    let std_layout = image.as_standard_layout();
    let data = std_layout.as_slice().expect("standard layout");
    w.write_samples(data)
        .map_err(|e| anyhow::anyhow!("FITS data: {e:?}"))?;
    let sink = w.finish().map_err(|e| anyhow::anyhow!("FITS: {e:?}"))?;
    Ok(sink.into_inner())
}

/// Writes a FITS image atomically.
pub fn write_fits(path: &Path, image: &Array2<f64>, cards: &[HeaderCard]) -> Result<()> {
    write_atomic(path, &fits_bytes(image, cards)?)
}

/// Writes any serialisable value as pretty JSON, atomically.
pub fn write_json<T: serde::Serialize>(path: &Path, value: &T) -> Result<()> {
    let mut s = serde_json::to_string_pretty(value)?;
    s.push('\n');
    write_atomic(path, s.as_bytes())
}

/// Writes a CSV table (header + rows of numbers), atomically.
pub fn write_csv(path: &Path, header: &[&str], rows: &[Vec<f64>]) -> Result<()> {
    let mut s = header.join(",");
    s.push('\n');
    for r in rows {
        let line: Vec<String> = r.iter().map(|v| format!("{v:.10e}")).collect();
        s.push_str(&line.join(","));
        s.push('\n');
    }
    write_atomic(path, s.as_bytes())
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
pub struct ImagePlot<'a> {
    /// Title above the image.
    pub title: &'a str,
    /// Colour-bar label (units).
    pub bar_label: &'a str,
    /// Axis label, e.g. "lambda/D".
    pub axis_label: &'a str,
    /// Coordinate of the first and last pixel centre along both axes (axis units).
    pub extent: (f64, f64),
    /// Colour scaling.
    pub scale: Scale,
}

/// Renders `image` (row 0 at the bottom) to a PNG with axes and a colour bar; returns the bytes.
pub fn image_png_bytes(image: &Array2<f64>, opts: &ImagePlot) -> Result<Vec<u8>> {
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
            .caption(opts.title, ("sans-serif", 16))
            .margin(8)
            .x_label_area_size(38)
            .y_label_area_size(52)
            .build_cartesian_2d(opts.extent.0..opts.extent.1, opts.extent.0..opts.extent.1)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(opts.axis_label)
            .y_desc(opts.axis_label)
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
                opts.bar_label.to_string()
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
pub fn write_image_png(path: &Path, image: &Array2<f64>, opts: &ImagePlot) -> Result<()> {
    write_atomic(path, &image_png_bytes(image, opts)?)
}

/// One curve of a line plot.
#[derive(Debug, Clone)]
pub struct Curve<'a> {
    /// Legend label.
    pub label: &'a str,
    /// Points `(x, y)`.
    pub points: Vec<(f64, f64)>,
}

/// Options of a line plot.
#[derive(Debug, Clone)]
pub struct LinePlot<'a> {
    /// Title.
    pub title: &'a str,
    /// x-axis label.
    pub x_label: &'a str,
    /// y-axis label.
    pub y_label: &'a str,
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
        let palette = [
            RGBColor(31, 119, 180),
            RGBColor(214, 39, 40),
            RGBColor(44, 160, 44),
            RGBColor(148, 103, 189),
            RGBColor(255, 127, 14),
        ];
        let mut builder = ChartBuilder::on(&root);
        builder
            .caption(opts.title, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(44)
            .y_label_area_size(80);
        if opts.log_y {
            let mut chart = builder.build_cartesian_2d(x0..x1, (y0 / 1.5..y1 * 1.5).log_scale())?;
            chart
                .configure_mesh()
                .x_desc(opts.x_label)
                .y_desc(opts.y_label)
                .y_label_formatter(&|v| format!("{v:.0e}"))
                .label_style(("sans-serif", 14))
                .draw()?;
            for (i, c) in curves.iter().enumerate() {
                let col = palette[i % palette.len()];
                chart
                    .draw_series(LineSeries::new(pts(c), col.stroke_width(2)))?
                    .label(c.label)
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], col.stroke_width(2))
                    });
            }
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .label_font(("sans-serif", 14))
                .draw()?;
        } else {
            let pad = 0.05 * (y1 - y0);
            let mut chart = builder.build_cartesian_2d(x0..x1, y0 - pad..y1 + pad)?;
            chart
                .configure_mesh()
                .x_desc(opts.x_label)
                .y_desc(opts.y_label)
                .label_style(("sans-serif", 14))
                .draw()?;
            for (i, c) in curves.iter().enumerate() {
                let col = palette[i % palette.len()];
                chart
                    .draw_series(LineSeries::new(pts(c), col.stroke_width(2)))?
                    .label(c.label)
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], col.stroke_width(2))
                    });
            }
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .label_font(("sans-serif", 14))
                .draw()?;
        }
        root.present()?;
    }
    encode_png(&buf, w, h)
}

/// Writes a line plot atomically.
pub fn write_line_png(path: &Path, curves: &[Curve], opts: &LinePlot) -> Result<()> {
    write_atomic(path, &line_png_bytes(curves, opts)?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fits_round_trips_through_fitsio_pure() {
        let img = Array2::from_shape_fn((3, 5), |(r, c)| r as f64 * 10.0 + c as f64);
        let bytes = fits_bytes(
            &img,
            &[HeaderCard::float("BEAMRAT", 4.0, "pixels per lambda/D")],
        )
        .unwrap();
        assert_eq!(bytes.len() % 2880, 0);
        let parsed = fitsio_pure::hdu::parse_fits(&bytes).unwrap();
        let hdu = &parsed.hdus[0];
        let data = fitsio_pure::image::read_image_physical(&bytes, hdu).unwrap();
        assert_eq!(data, img.iter().cloned().collect::<Vec<_>>());
        let text = String::from_utf8_lossy(&bytes[..2880]).to_string();
        assert!(text.contains("NAXIS1  =                    5"));
        assert!(text.contains("BEAMRAT"));
    }

    #[test]
    fn non_finite_images_are_refused() {
        let mut img = Array2::zeros((2, 2));
        img[[0, 1]] = f64::NAN;
        assert!(fits_bytes(&img, &[]).is_err());
    }

    #[test]
    fn pngs_render() {
        let img = Array2::from_shape_fn((64, 64), |(r, c)| 1e-6 + ((r * c) as f64).sin().abs());
        let opts = ImagePlot {
            title: "test",
            bar_label: "contrast",
            axis_label: "lambda/D",
            extent: (-8.0, 8.0),
            scale: Scale::Log { lo: 1e-6, hi: 1.0 },
        };
        let png = image_png_bytes(&img, &opts).unwrap();
        check_png(&png);
        let c = Curve {
            label: "a",
            points: vec![(0.0, 1e-3), (1.0, 1e-5)],
        };
        let png = line_png_bytes(
            &[c],
            &LinePlot {
                title: "t",
                x_label: "x",
                y_label: "y",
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
