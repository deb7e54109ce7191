//! The working precision of [`super::FftPropagator`] (the `fft` module docs, "Precision"):
//! [`FftFloat`], sealed, for `f64` and `f32`, with the per-precision operations the kernel needs
//! (the streaming store is in `unsafe_ops`), and [`Precision`], the same choice at run time.

use super::unsafe_ops::{stream_store_c32, stream_store_c64};
use num_complex::{Complex, Complex64};

mod sealed {
    use num_complex::{Complex, Complex64};

    /// The kernel's per-precision operations; private, so that [`super::FftFloat`] is sealed
    /// and these stay out of the public API.
    pub trait Sealed: Sized {
        /// `values` as this precision's complex type, where that is `Complex64` itself (`f64`), so
        /// that a `Complex64` output can hold the intermediate of the in-place forward kernel;
        /// `None` for `f32`.
        fn as_working_mut(values: &mut [Complex64]) -> Option<&mut [Complex<Self>]>;
        /// Writes `dst[i] = value(i)` with non-temporal (streaming) stores where the target has
        /// them (x86_64) and `dst` is aligned for them, with ordinary stores otherwise. For big
        /// arrays that will not be read again before they leave the cache: the stores skip the
        /// read of each cache line that an ordinary store makes. The streaming stores are weakly
        /// ordered: call `store_fence` before another thread may read `dst`.
        fn stream_store(dst: &mut [Complex<Self>], value: impl Fn(usize) -> Complex<Self>);
    }
}

/// The working precision of an [`FftPropagator`](super::FftPropagator): `f64` or `f32` (sealed).
pub trait FftFloat: rustfft::FftNum + sealed::Sealed {
    /// `"f64"` or `"f32"`.
    const NAME: &'static str;
    /// Rounds an `f64` to this precision.
    fn of_f64(v: f64) -> Self;
    /// Widens to `f64` (exact).
    fn as_f64(self) -> f64;
}

impl FftFloat for f64 {
    const NAME: &'static str = "f64";
    fn of_f64(v: f64) -> Self {
        v
    }
    fn as_f64(self) -> f64 {
        self
    }
}

impl sealed::Sealed for f64 {
    fn as_working_mut(values: &mut [Complex64]) -> Option<&mut [Complex<Self>]> {
        Some(values)
    }
    #[inline(always)]
    fn stream_store(dst: &mut [Complex<Self>], value: impl Fn(usize) -> Complex<Self>) {
        stream_store_c64(dst, value);
    }
}

impl FftFloat for f32 {
    const NAME: &'static str = "f32";
    fn of_f64(v: f64) -> Self {
        v as f32
    }
    fn as_f64(self) -> f64 {
        self as f64
    }
}

impl sealed::Sealed for f32 {
    fn as_working_mut(_: &mut [Complex64]) -> Option<&mut [Complex<Self>]> {
        None
    }
    #[inline(always)]
    fn stream_store(dst: &mut [Complex<Self>], value: impl Fn(usize) -> Complex<Self>) {
        stream_store_c32(dst, value);
    }
}

/// A `Complex64` rounded to the working precision.
#[inline(always)]
pub(super) fn narrow<T: FftFloat>(c: Complex64) -> Complex<T> {
    Complex::new(T::of_f64(c.re), T::of_f64(c.im))
}

/// A working-precision complex value widened to `Complex64`.
#[inline(always)]
pub(super) fn widen<T: FftFloat>(c: Complex<T>) -> Complex64 {
    Complex64::new(c.re.as_f64(), c.im.as_f64())
}

/// The working precision of a propagation, as a run-time choice (for options and configs).
///
/// `F64` is the default and the reference. `F32` halves the memory moved by the FFT; its
/// rounding (about `1e-7` of the field's peak per sample) limits the *intensity* it can resolve
/// to roughly `1e-14` of the peak intensity in a single pixel, but in a coronagraphic image the
/// error is relative to the residual (not the star's) field, so where f32 is good enough depends
/// on the optics: see the measured levels in the coronagraph crate's `Aplc` docs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Hash)]
pub enum Precision {
    /// Double precision (the default).
    #[default]
    F64,
    /// Single precision.
    F32,
}
