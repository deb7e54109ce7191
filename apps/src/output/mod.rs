//! Every file the CLI writes goes through here. An experiment declares its files as
//! [`Artefact`]s (FITS images and cubes with their [`Header`] and `.npy` twins, complex fields
//! as `complex128` `.npy`, PNG images and line plots, CSV tables, JSON); [`Artefact::write`] encodes and writes each one.
//!
//! All writes are atomic ([`write_atomic`]): bytes go to a temporary dot-file of their own in
//! the same folder ([`temporary`]), are `fsync`ed, renamed over the target, and the folder is
//! `fsync`ed, so a crash never leaves a half-written file under a final name.

mod fits;
mod header;
mod npy;
mod plot;
pub mod temporary;
mod view;

pub use fits::write_fits;
pub use header::{Header, HeaderCard, Provenance, Quantity};
use npy::write_npy;
pub use plot::{
    crop_focal, mask_outline, write_image_png, write_line_png, write_panels_png, Curve, ImagePlot,
    LinePlot, Marker, Scale,
};
pub use view::{parse_finite, ColourRange, FocalView};

use anyhow::{Context, Result};
use ndarray::{ArcArray, ArcArray2, Array, Array2, Dimension, IxDyn};
use num_complex::Complex64;
use std::path::Path;

/// Writes `bytes` to `path` atomically ([`temporary::write_atomic`]): a fresh temporary
/// dot-file `.<name>.<host>.<pid>.<serial>.tmp` in the same folder, opened with `create_new`,
/// fsync, rename over `path`, fsync of the folder.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    temporary::write_atomic(path, bytes).with_context(|| format!("cannot write {}", path.display()))
}

/// Writes any serialisable value as pretty JSON, atomically.
pub fn write_json<T: serde::Serialize>(path: &Path, value: &T) -> Result<()> {
    write_atomic(path, json_text(value)?.as_bytes())
}

fn json_text<T: serde::Serialize>(value: &T) -> Result<String> {
    let mut s = serde_json::to_string_pretty(value)?;
    s.push('\n');
    Ok(s)
}

fn csv_text(header: &[String], rows: &[Vec<f64>]) -> String {
    let mut s = header.join(",");
    s.push('\n');
    for r in rows {
        let line: Vec<String> = r.iter().map(|v| format!("{v:.10e}")).collect();
        s.push_str(&line.join(","));
        s.push('\n');
    }
    s
}

/// One declared output of an experiment: what to write, not how.
#[derive(Debug, Clone)]
pub enum Artefact {
    /// `<stem>.fits` (an image `[row, col]` or a cube `[plane, row, col]` with its header)
    /// and `<stem>.npy`, the same array.
    Fits {
        /// File name without extension.
        stem: String,
        /// The pixels (shared with a PNG view of the same image, not copied).
        data: ArcArray<f64, IxDyn>,
        /// World coordinates, unit and experiment cards.
        header: Header,
    },
    /// A PNG image plot.
    Image {
        /// File name.
        name: String,
        /// The (cropped) image, row 0 at the bottom.
        data: ArcArray2<f64>,
        /// Title, axes, colour scale.
        plot: ImagePlot,
    },
    /// A PNG of image plots side by side (e.g. before and after on one colour scale).
    Panels {
        /// File name.
        name: String,
        /// The (cropped) images, row 0 at the bottom, each with its plot options.
        panels: Vec<(ArcArray2<f64>, ImagePlot)>,
    },
    /// A PNG line plot.
    Lines {
        /// File name.
        name: String,
        /// The curves.
        curves: Vec<Curve>,
        /// Title, axes.
        plot: LinePlot,
    },
    /// A CSV table of numbers.
    Csv {
        /// File name.
        name: String,
        /// Column names.
        header: Vec<String>,
        /// Rows.
        rows: Vec<Vec<f64>>,
    },
    /// `<name>.npy` of a complex field as `complex128`, `[row, col]` (no FITS twin: FITS has
    /// no complex image type; the field's intensity is the matching FITS image).
    ComplexNpy {
        /// File name without extension.
        stem: String,
        /// The field.
        data: Array2<Complex64>,
    },
    /// A JSON document (serialised when declared, so its key order is the type's).
    Json {
        /// File name.
        name: String,
        /// The text.
        text: String,
    },
}

impl Artefact {
    /// A FITS image (and its `.npy`) `stem` of `data` with `header`.
    pub fn fits<D: Dimension>(stem: &str, data: Array<f64, D>, header: Header) -> Self {
        Self::fits_shared(stem, data.into_shared(), header)
    }

    /// [`Artefact::fits`] of an array shared with other artefacts.
    pub fn fits_shared<D: Dimension>(stem: &str, data: ArcArray<f64, D>, header: Header) -> Self {
        Self::Fits {
            stem: stem.into(),
            data: data.into_dyn(),
            header,
        }
    }

    /// A wavelength cube `stem` (`[plane, row, col]`, `NAXIS3` = wavelengths) of the
    /// per-wavelength images `planes` of `band` (the band's order): `header`, the band's axis
    /// ([`Header::wavelength_axis`]: `CTYPE3 = 'WAVE'` with `CRVAL3` / `CDELT3` for a uniform
    /// band, `WAVEnnn` cards for an explicit list; `WGHTnnn` either way), then `quantity`.
    pub fn wavelength_cube(
        stem: &str,
        planes: &[Array2<f64>],
        band: &optics_core::Bandpass,
        header: Header,
        quantity: Quantity,
    ) -> Self {
        let (rows, cols) = planes.first().map_or((0, 0), |p| p.dim());
        let mut data = ndarray::Array3::<f64>::zeros((planes.len(), rows, cols));
        for (mut plane, img) in data.outer_iter_mut().zip(planes) {
            plane.assign(img);
        }
        let samples: Vec<(f64, f64)> = band.samples().collect();
        Self::fits(
            stem,
            data,
            header
                .wavelength_axis(band.uniform_axis(), &samples)
                .quantity(quantity),
        )
    }

    /// A PNG image plot.
    pub fn image(name: &str, data: Array2<f64>, plot: ImagePlot) -> Self {
        Self::image_shared(name, data.into_shared(), plot)
    }

    /// [`Artefact::image`] of an array shared with other artefacts.
    pub fn image_shared(name: &str, data: ArcArray2<f64>, plot: ImagePlot) -> Self {
        Self::Image {
            name: name.into(),
            data,
            plot,
        }
    }

    /// A PNG of image plots side by side, left to right.
    pub fn panels(name: &str, panels: Vec<(ArcArray2<f64>, ImagePlot)>) -> Self {
        Self::Panels {
            name: name.into(),
            panels,
        }
    }

    /// A PNG line plot.
    pub fn lines(name: &str, curves: Vec<Curve>, plot: LinePlot) -> Self {
        Self::Lines {
            name: name.into(),
            curves,
            plot,
        }
    }

    /// A CSV table.
    pub fn csv(name: &str, header: &[&str], rows: Vec<Vec<f64>>) -> Self {
        Self::Csv {
            name: name.into(),
            header: header.iter().map(|h| h.to_string()).collect(),
            rows,
        }
    }

    /// `<stem>.npy` of the complex field `data` (complex128).
    pub fn complex_npy(stem: &str, data: Array2<Complex64>) -> Self {
        Self::ComplexNpy {
            stem: stem.into(),
            data,
        }
    }

    /// A JSON document of `value`.
    pub fn json<T: serde::Serialize>(name: &str, value: &T) -> Result<Self> {
        Ok(Self::Json {
            name: name.into(),
            text: json_text(value)?,
        })
    }

    /// The bytes the artefact's largest encoded file holds in memory while it is written, in
    /// order of magnitude (the order [`crate::experiment`] writes the files in): the FITS or
    /// `.npy` bytes of the array, three bytes per pixel of a plot's canvas (image plots at
    /// least 560 pixels across, the size of a line plot), the text of a table or a document.
    pub fn size_hint(&self) -> usize {
        let canvas = |rows: usize, cols: usize| {
            let side = rows.max(cols).clamp(560, 800);
            3 * (side + 240) * (side + 90)
        };
        match self {
            Self::Fits { data, .. } => 8 * data.len(),
            Self::ComplexNpy { data, .. } => 16 * data.len(),
            Self::Image { data, .. } => canvas(data.nrows(), data.ncols()),
            Self::Panels { panels, .. } => panels
                .iter()
                .map(|(d, _)| canvas(d.nrows(), d.ncols()))
                .sum(),
            Self::Lines { .. } => 3 * 900 * 600,
            Self::Csv { rows, .. } => 24 * rows.iter().map(Vec::len).sum::<usize>(),
            Self::Json { text, .. } => text.len(),
        }
    }

    /// The names of the files the artefact writes (a FITS image also writes its `.npy`).
    pub fn file_names(&self) -> Vec<String> {
        match self {
            Self::Fits { stem, .. } => vec![format!("{stem}.fits"), format!("{stem}.npy")],
            Self::ComplexNpy { stem, .. } => vec![format!("{stem}.npy")],
            Self::Image { name, .. }
            | Self::Panels { name, .. }
            | Self::Lines { name, .. }
            | Self::Csv { name, .. }
            | Self::Json { name, .. } => vec![name.clone()],
        }
    }

    /// Writes the artefact into the folder `out`, atomically; FITS headers get the run's
    /// `provenance` cards (then the checksums).
    pub fn write(&self, out: &Path, provenance: &Provenance) -> Result<()> {
        match self {
            Self::Fits { stem, data, header } => {
                let cards: Vec<HeaderCard> = header
                    .cards()
                    .iter()
                    .cloned()
                    .chain(provenance.cards())
                    .collect();
                write_fits(&out.join(format!("{stem}.fits")), data, &cards)?;
                write_npy(&out.join(format!("{stem}.npy")), data)
            }
            Self::Image { name, data, plot } => write_image_png(&out.join(name), data, plot),
            Self::Panels { name, panels } => write_panels_png(&out.join(name), panels),
            Self::Lines { name, curves, plot } => write_line_png(&out.join(name), curves, plot),
            Self::Csv { name, header, rows } => {
                write_atomic(&out.join(name), csv_text(header, rows).as_bytes())
            }
            Self::ComplexNpy { stem, data } => write_npy(&out.join(format!("{stem}.npy")), data),
            Self::Json { name, text } => write_atomic(&out.join(name), text.as_bytes()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_rows_are_scientific_with_ten_digits() {
        let s = csv_text(&["a".into(), "b".into()], &[vec![1.0, -0.25]]);
        assert_eq!(s, "a,b\n1.0000000000e0,-2.5000000000e-1\n");
    }
}
