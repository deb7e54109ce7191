//! Contrast statistics of a coronagraphic image: azimuthal profiles (mean and robust standard
//! deviation per annulus) and annulus means, with the image normalised to a reference peak
//! (paper section 3: "normalise by the peak of the non-coronagraphic image").

use ndarray::Array2;
use optics_core::{robust_sigma, Grid};

/// One annulus of a radial contrast profile.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RadialBin {
    /// Centre radius of the annulus, lambda/D.
    pub r_lambda_d: f64,
    /// Mean contrast in the annulus.
    pub mean: f64,
    /// Robust standard deviation (Tukey biweight, IDL `ROBUST_SIGMA`) of the contrast.
    pub robust_std: f64,
    /// Number of pixels.
    pub pixels: usize,
}

/// Radius in lambda/D of every pixel of a focal `grid`, row-major.
fn radii(grid: &Grid) -> impl Iterator<Item = (usize, usize, f64)> + '_ {
    let n = grid.n();
    (0..n).flat_map(move |r| (0..n).map(move |c| (r, c, grid.coord(c).hypot(grid.coord(r)))))
}

/// Contrast values (intensity / `peak`) of the pixels with `r_in <= r < r_out` lambda/D.
pub fn annulus_values(
    image: &Array2<f64>,
    grid: &Grid,
    peak: f64,
    r_in: f64,
    r_out: f64,
) -> Vec<f64> {
    radii(grid)
        .filter(|&(_, _, r)| r >= r_in && r < r_out)
        .map(|(row, col, _)| image[[row, col]] / peak)
        .collect()
}

/// Mean contrast over `r_in <= r < r_out` lambda/D (NaN when the annulus holds no pixel).
pub fn annulus_mean(image: &Array2<f64>, grid: &Grid, peak: f64, r_in: f64, r_out: f64) -> f64 {
    let v = annulus_values(image, grid, peak, r_in, r_out);
    v.iter().sum::<f64>() / v.len() as f64
}

/// Azimuthal profile in annuli of `width` lambda/D from 0 to `r_max`: mean and robust std.
pub fn radial_profile(
    image: &Array2<f64>,
    grid: &Grid,
    peak: f64,
    width: f64,
    r_max: f64,
) -> Vec<RadialBin> {
    let nbins = (r_max / width).floor().max(0.0) as usize;
    let mut bins: Vec<Vec<f64>> = vec![Vec::new(); nbins];
    for (row, col, r) in radii(grid) {
        let k = (r / width).floor() as usize;
        if k < nbins {
            bins[k].push(image[[row, col]] / peak);
        }
    }
    bins.into_iter()
        .enumerate()
        .filter(|(_, v)| !v.is_empty())
        .map(|(k, v)| RadialBin {
            r_lambda_d: (k as f64 + 0.5) * width,
            mean: v.iter().sum::<f64>() / v.len() as f64,
            robust_std: if v.len() >= 3 {
                robust_sigma(&v)
            } else {
                f64::NAN
            },
            pixels: v.len(),
        })
        .collect()
}
