//! NumPy `.npy` files (format version 1.0, through `ndarray-npy`) beside the FITS images: the
//! same array in C order, `[row, col]` (`[plane, row, col]` for a cube), so that
//! `numpy.load("x.npy")` equals `astropy.io.fits.getdata("x.fits")`; complex fields as
//! `complex128` (`<c16`).

use anyhow::{Context, Result};
use ndarray::{ArrayBase, Data, Dimension};
use ndarray_npy::{WritableElement, WriteNpyExt};
use std::path::Path;

/// The `.npy` bytes of `data`.
pub fn npy_bytes<A, S, D>(data: &ArrayBase<S, D>) -> Result<Vec<u8>>
where
    A: WritableElement + Clone,
    S: Data<Elem = A>,
    D: Dimension,
{
    let mut bytes = Vec::with_capacity(std::mem::size_of::<A>() * data.len() + 128);
    data.as_standard_layout()
        .write_npy(&mut bytes)
        .context("npy encoding")?;
    Ok(bytes)
}

/// Writes `data` as a `.npy` file atomically.
pub fn write_npy<A, S, D>(path: &Path, data: &ArrayBase<S, D>) -> Result<()>
where
    A: WritableElement + Clone,
    S: Data<Elem = A>,
    D: Dimension,
{
    super::write_atomic(path, &npy_bytes(data)?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use ndarray::Array2;
    use num_complex::Complex64;

    #[test]
    fn complex_fields_are_complex128_in_c_order() {
        let a = Array2::from_shape_fn((2, 3), |(r, c)| Complex64::new(r as f64, c as f64));
        let bytes = npy_bytes(&a.t()).unwrap();
        let text = String::from_utf8_lossy(&bytes[..128]).to_string();
        assert!(text.contains("'descr': '<c16'"), "{text}");
        assert!(text.contains("'fortran_order': False"), "{text}");
        assert!(text.contains("'shape': (3, 2)"), "{text}");
        let back: Array2<Complex64> = ndarray_npy::ReadNpyExt::read_npy(&bytes[..]).unwrap();
        assert_eq!(back, a.t());
    }
}
