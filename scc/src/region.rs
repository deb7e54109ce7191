//! Dark-hole regions on the image (paper section 3): half dark holes on either side of the
//! star (sub-Nyquist) or of the super-Nyquist spot, and the contrast statistic.
//!
//! A [`HalfDarkHole`] is the rectangle `along in [a0, a1]`, `|across| <= w` in the frame of a
//! direction `d` from a centre `c` (lambda/D): the sub-Nyquist half dark hole of an `N_act`
//! DM is `c = 0`, `[a0, a1] = [0, N_act / 2]`, `w = N_act / 2`; the paper's super-Nyquist one
//! is the same rectangle from the plate's spot, on the side away from the star. A [`Region`]
//! is the list of image pixels inside it (minus excluded discs), ordered column by column (by
//! `x`, then `y`), which is the order of the SCC measurement vectors.
//!
//! The paper's contrast: the robust standard deviation of the image normalised to the
//! non-coronagraphic peak, over the half dark hole with 1 lambda/D removed from each edge and
//! 5 lambda/D around the super-Nyquist spot ([`contrast`]).

use crate::error::{Error, Result};
use ndarray::Array2;
use optics_core::error::{check, ParamError};
use optics_core::{Grid, RobustStd};

/// A rectangle in the frame of a direction from a centre (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HalfDarkHole {
    /// Centre `(u, v)`, lambda/D.
    pub centre: (f64, f64),
    /// Direction of the half plane, degrees counter-clockwise from +x.
    pub direction_deg: f64,
    /// Range along the direction from the centre, lambda/D.
    pub along: (f64, f64),
    /// Half width across the direction, lambda/D.
    pub half_width: f64,
}

impl HalfDarkHole {
    /// The rectangle, validated (finite values, `a0 < a1`, `half_width > 0`).
    pub fn new(
        centre: (f64, f64),
        direction_deg: f64,
        along: (f64, f64),
        half_width: f64,
    ) -> Result<Self> {
        for (name, v) in [
            ("dark_hole.centre", centre.0),
            ("dark_hole.centre", centre.1),
            ("dark_hole.direction_deg", direction_deg),
        ] {
            if !v.is_finite() {
                return Err(ParamError::new(name, v, "finite").into());
            }
        }
        check(
            "dark_hole.along",
            along.1 - along.0,
            along.0.is_finite() && along.1.is_finite() && along.1 > along.0,
            "a finite range [a0, a1] with a1 > a0 (lambda/D)",
        )?;
        check(
            "dark_hole.half_width",
            half_width,
            half_width.is_finite() && half_width > 0.0,
            "> 0 lambda/D",
        )?;
        Ok(Self {
            centre,
            direction_deg,
            along,
            half_width,
        })
    }

    /// `(along, across)` coordinates of the point `(u, v)`.
    pub fn frame(&self, u: f64, v: f64) -> (f64, f64) {
        let a = self.direction_deg.to_radians();
        let (du, dv) = (u - self.centre.0, v - self.centre.1);
        (du * a.cos() + dv * a.sin(), -du * a.sin() + dv * a.cos())
    }

    /// Whether `(u, v)` lies inside.
    pub fn contains(&self, u: f64, v: f64) -> bool {
        let (p, q) = self.frame(u, v);
        p >= self.along.0 && p <= self.along.1 && q.abs() <= self.half_width
    }

    /// The rectangle with `edge` lambda/D removed from each of its four edges.
    pub fn shrunk(&self, edge: f64) -> Result<Self> {
        Self::new(
            self.centre,
            self.direction_deg,
            (self.along.0 + edge, self.along.1 - edge),
            self.half_width - edge,
        )
    }

    /// The four corners `(u, v)`.
    pub fn corners(&self) -> [(f64, f64); 4] {
        let a = self.direction_deg.to_radians();
        let (c, s) = (a.cos(), a.sin());
        let pt = |p: f64, q: f64| (self.centre.0 + p * c - q * s, self.centre.1 + p * s + q * c);
        let w = self.half_width;
        [
            pt(self.along.0, -w),
            pt(self.along.0, w),
            pt(self.along.1, -w),
            pt(self.along.1, w),
        ]
    }

    /// Range of `x` and `y` covered, lambda/D: `((x0, x1), (y0, y1))`.
    pub fn ranges(&self) -> ((f64, f64), (f64, f64)) {
        let c = self.corners();
        let f = |g: fn(&(f64, f64)) -> f64| {
            let v: Vec<f64> = c.iter().map(g).collect();
            (
                v.iter().cloned().fold(f64::INFINITY, f64::min),
                v.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
            )
        };
        (f(|p| p.0), f(|p| p.1))
    }
}

/// Image pixels of a region, ordered by column then row.
#[derive(Debug, Clone, PartialEq)]
pub struct Region {
    n: usize,
    pixels: Vec<(usize, usize)>,
}

impl Region {
    /// The pixels of `image_grid` (a focal grid) inside `dh` and outside every excluded disc
    /// `(centre, radius)` (lambda/D). Errors when a corner of `dh` lies outside the image (the
    /// error names `field`) or when no pixel remains.
    pub fn from_half_dark_hole(
        image_grid: &Grid,
        dh: &HalfDarkHole,
        exclude: &[((f64, f64), f64)],
        field: &'static str,
    ) -> Result<Self> {
        let n = image_grid.n();
        let lo = image_grid.coord(0);
        let hi = image_grid.coord(n - 1);
        for (u, v) in dh.corners() {
            if u < lo || u > hi || v < lo || v > hi {
                return Err(Error::Geometry {
                    context: field,
                    reason: format!(
                        "the dark hole reaches ({u:.2}, {v:.2}) lambda/D, outside the image \
                         ([{lo:.2}, {hi:.2}] lambda/D on each axis)"
                    ),
                });
            }
        }
        let mut pixels = Vec::new();
        for c in 0..n {
            let u = image_grid.coord(c);
            for r in 0..n {
                let v = image_grid.coord(r);
                if dh.contains(u, v)
                    && exclude
                        .iter()
                        .all(|((x, y), rad)| (u - x).hypot(v - y) > *rad)
                {
                    pixels.push((r, c));
                }
            }
        }
        if pixels.is_empty() {
            return Err(Error::Geometry {
                context: field,
                reason: "the dark hole holds no pixel".into(),
            });
        }
        Ok(Self { n, pixels })
    }

    /// A region from an explicit pixel list `(row, col)` on an `n x n` image (sorted here).
    pub fn from_pixels(n: usize, mut pixels: Vec<(usize, usize)>) -> Result<Self> {
        if pixels.iter().any(|(r, c)| *r >= n || *c >= n) || pixels.is_empty() {
            return Err(ParamError::new(
                "region pixels",
                pixels.len(),
                format!("a non-empty list of pixels inside the {n}x{n} image"),
            )
            .into());
        }
        pixels.sort_by_key(|(r, c)| (*c, *r));
        pixels.dedup();
        Ok(Self { n, pixels })
    }

    /// Image side.
    pub fn image_size(&self) -> usize {
        self.n
    }

    /// The pixels `(row, col)`, by column then row.
    pub fn pixels(&self) -> &[(usize, usize)] {
        &self.pixels
    }

    /// Number of pixels.
    pub fn len(&self) -> usize {
        self.pixels.len()
    }

    /// Whether empty (never, for a constructed region).
    pub fn is_empty(&self) -> bool {
        self.pixels.is_empty()
    }

    /// The region as a 0/1 image.
    pub fn mask(&self) -> Array2<f64> {
        let mut m = Array2::zeros((self.n, self.n));
        for &(r, c) in &self.pixels {
            m[[r, c]] = 1.0;
        }
        m
    }

    /// The values of `image` in the region, in region order.
    pub fn values(&self, image: &Array2<f64>) -> Vec<f64> {
        self.pixels.iter().map(|&(r, c)| image[[r, c]]).collect()
    }
}

/// The paper's contrast: `estimator` of `image / peak` over `region`.
pub fn contrast(image: &Array2<f64>, region: &Region, peak: f64, estimator: RobustStd) -> f64 {
    let v: Vec<f64> = region.values(image).iter().map(|x| x / peak).collect();
    estimator.of(&v)
}

/// The mean of `image / peak` over `region`.
pub fn mean_contrast(image: &Array2<f64>, region: &Region, peak: f64) -> f64 {
    let v = region.values(image);
    v.iter().sum::<f64>() / v.len() as f64 / peak
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn half_dark_hole_pixels() {
        let g = Grid::focal(128, 0.25).unwrap();
        let dh = HalfDarkHole::new((0.0, 0.0), 0.0, (0.0, 8.0), 8.0).unwrap();
        let r = Region::from_half_dark_hole(&g, &dh, &[], "dark_hole").unwrap();
        // 33 columns (0..=8 at 0.25) x 65 rows.
        assert_eq!(r.len(), 33 * 65);
        assert!(r
            .pixels()
            .windows(2)
            .all(|w| (w[0].1, w[0].0) < (w[1].1, w[1].0)));
        let ex = Region::from_half_dark_hole(&g, &dh, &[((4.0, 0.0), 1.0)], "dark_hole").unwrap();
        assert!(ex.len() < r.len());
        let ((x0, x1), (y0, y1)) = dh.ranges();
        assert_eq!((x0, x1, y0, y1), (0.0, 8.0, -8.0, 8.0));
    }

    #[test]
    fn outside_the_image_is_an_error() {
        let g = Grid::focal(64, 0.25).unwrap();
        let dh = HalfDarkHole::new((0.0, 0.0), 0.0, (0.0, 9.0), 4.0).unwrap();
        let e = Region::from_half_dark_hole(&g, &dh, &[], "dark_hole").unwrap_err();
        assert!(e.to_string().contains("outside the image"), "{e}");
        assert!(HalfDarkHole::new((0.0, 0.0), 0.0, (2.0, 1.0), 4.0).is_err());
    }
}
