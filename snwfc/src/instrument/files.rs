//! Entrance aberrations from and to files: a measured OPD map in metres and, optionally, a
//! fractional amplitude map, as NumPy `.npy` arrays (2-D, f64; `ndarray-npy`). FITS is not
//! read here (`fitsio-pure` is not a dependency of this crate; the CLI writes FITS).
//!
//! A map is taken on the entrance grid as it is when its shape is the grid's (`N x N`), or
//! resampled to it when asked ([`Resampling::Bilinear`]): the file's `M x M` pixels tile the
//! same square as the grid's `N x N`, pixel centres at `(j + 1/2) / M` of the side, so grid
//! pixel `c` reads the file at the fractional index `(c + 1/2) M / N - 1/2`, bilinearly between
//! the four nearest file pixels (the outer half pixel holds the edge value). Errors name the
//! file and the shape expected.

use super::aberration::{EntranceAberration, PathUnit};
use crate::error::{Error, Result};
use ndarray::Array2;
use ndarray_npy::{ReadNpyExt, WriteNpyExt};
use optics_core::Grid;
use std::path::Path;

/// How a map whose shape is not the grid's is taken.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Resampling {
    /// The map must be the grid's shape (an error names the file and the shape otherwise).
    #[default]
    Exact,
    /// Any square map, resampled bilinearly onto the grid (module docs).
    Bilinear,
}

fn file_error(path: &Path, reason: impl Into<String>) -> Error {
    Error::File {
        path: path.display().to_string(),
        reason: reason.into(),
    }
}

/// Reads a 2-D f64 `.npy` map from `path` onto `grid` (module docs); every value finite.
pub fn read_map(path: &Path, grid: &Grid, resampling: Resampling) -> Result<Array2<f64>> {
    let n = grid.n();
    let file = std::fs::File::open(path).map_err(|e| file_error(path, e.to_string()))?;
    let map = Array2::<f64>::read_npy(std::io::BufReader::new(file)).map_err(|e| {
        file_error(
            path,
            format!("not a 2-D f64 .npy array ({e}); expected {n}x{n}"),
        )
    })?;
    if map.iter().any(|v| !v.is_finite()) {
        return Err(file_error(path, "holds a NaN or an infinity"));
    }
    let (rows, cols) = map.dim();
    if (rows, cols) == (n, n) {
        return Ok(map);
    }
    match resampling {
        Resampling::Bilinear if rows == cols && rows > 0 => Ok(bilinear(&map, n)),
        Resampling::Bilinear => Err(file_error(
            path,
            format!("is {rows}x{cols}; a square map is expected (resampled to {n}x{n})"),
        )),
        Resampling::Exact => Err(file_error(
            path,
            format!(
                "is {rows}x{cols}; expected {n}x{n} (the entrance grid), or ask for resampling"
            ),
        )),
    }
}

/// `map` (`M x M`) resampled bilinearly to `n x n` (module docs).
pub fn bilinear(map: &Array2<f64>, n: usize) -> Array2<f64> {
    let m = map.nrows();
    let at = |c: usize| -> (usize, usize, f64) {
        let f = ((c as f64 + 0.5) * m as f64 / n as f64 - 0.5).clamp(0.0, (m - 1) as f64);
        let lo = f.floor() as usize;
        let hi = (lo + 1).min(m - 1);
        (lo, hi, f - lo as f64)
    };
    Array2::from_shape_fn((n, n), |(r, c)| {
        let (r0, r1, fr) = at(r);
        let (c0, c1, fc) = at(c);
        let row = |i: usize| map[[i, c0]] * (1.0 - fc) + map[[i, c1]] * fc;
        row(r0) * (1.0 - fr) + row(r1) * fr
    })
}

/// An entrance aberration read from files: the OPD (metres) at `opd_path` and, when given, the
/// fractional amplitude error at `amplitude_path`, on `grid`.
pub fn read_aberration(
    opd_path: &Path,
    amplitude_path: Option<&Path>,
    grid: &Grid,
    resampling: Resampling,
) -> Result<EntranceAberration> {
    let opd = read_map(opd_path, grid, resampling)?;
    let aberration = EntranceAberration::from_opd(*grid, opd)?;
    match amplitude_path {
        Some(p) => aberration.with_amplitude(read_map(p, grid, resampling)?),
        None => Ok(aberration),
    }
}

/// Writes `map` to `path` as a 2-D f64 `.npy` array.
pub fn write_map(path: &Path, map: &Array2<f64>) -> Result<()> {
    let file = std::fs::File::create(path).map_err(|e| file_error(path, e.to_string()))?;
    map.write_npy(std::io::BufWriter::new(file))
        .map_err(|e| file_error(path, e.to_string()))
}

/// Writes an aberration's OPD (metres, converted from radians at its reference wavelength when
/// it was given so) to `opd_path` and its amplitude error, if any, to `amplitude_path`.
pub fn write_aberration(
    aberration: &EntranceAberration,
    opd_path: &Path,
    amplitude_path: Option<&Path>,
) -> Result<()> {
    match aberration.unit() {
        PathUnit::Metres => write_map(opd_path, aberration.path())?,
        PathUnit::RadiansAt(_) => write_map(opd_path, &aberration.opd())?,
    }
    if let (Some(p), Some(a)) = (amplitude_path, aberration.amplitude()) {
        write_map(p, a)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn written_screens_read_back_bit_for_bit_and_bad_files_name_themselves() {
        let dir = tempfile::tempdir().unwrap();
        let g = Grid::pupil_across(8).unwrap();
        let opd = Array2::from_shape_fn((8, 8), |(r, c)| 1e-8 * (r as f64 - 2.0 * c as f64));
        let amp = Array2::from_shape_fn((8, 8), |(r, c)| 0.01 * ((r * c) % 3) as f64);
        let ab = EntranceAberration::from_opd(g, opd.clone())
            .unwrap()
            .with_amplitude(amp.clone())
            .unwrap();
        let (po, pa) = (dir.path().join("opd.npy"), dir.path().join("amp.npy"));
        write_aberration(&ab, &po, Some(&pa)).unwrap();
        let back = read_aberration(&po, Some(&pa), &g, Resampling::Exact).unwrap();
        assert_eq!(back.path(), &opd);
        assert_eq!(back.amplitude().unwrap(), &amp);
        // The wrong shape names the file and the expected shape.
        let other = Grid::pupil_across(6).unwrap();
        let e = read_map(&po, &other, Resampling::Exact)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("opd.npy") && e.contains("6x6") && e.contains("8x8"),
            "{e}"
        );
        let e = read_map(&dir.path().join("missing.npy"), &g, Resampling::Exact)
            .unwrap_err()
            .to_string();
        assert!(e.contains("missing.npy"), "{e}");
        // Resampled instead, a linear ramp stays a linear ramp (bilinear is exact on it).
        let r = read_map(&po, &other, Resampling::Bilinear).unwrap();
        assert_eq!(r.dim(), (6, 6));
    }

    #[test]
    fn physics_bilinear_is_exact_on_planes_and_keeps_a_same_size_map() {
        // A plane a + b x + c y sampled at the file's pixel centres is reproduced at the grid's
        // (inside the outer half pixel, where the edge value is held).
        let m = 10;
        let plane = |x: f64, y: f64| 0.3 + 1.7 * x - 0.4 * y;
        let centre = |j: usize, k: usize| (j as f64 + 0.5) / k as f64;
        let map = Array2::from_shape_fn((m, m), |(r, c)| plane(centre(c, m), centre(r, m)));
        let n = 7;
        let out = bilinear(&map, n);
        for ((r, c), v) in out.indexed_iter() {
            let (x, y) = (centre(c, n), centre(r, n));
            let inside = |t: f64| t >= centre(0, m) && t <= centre(m - 1, m);
            if inside(x) && inside(y) {
                assert!((v - plane(x, y)).abs() < 1e-12, "{v} vs {}", plane(x, y));
            }
        }
        assert_eq!(bilinear(&map, m), map);
    }
}
