//! The bounds of the quantities that several experiments share: one bound per physical
//! quantity, declared once and listed by each experiment that reads it (each experiment's row
//! of the README's "Validated parameters" is rendered from the same
//! [`Bound`](crate::bounds::Bound)).
//!
//! - `wavelength_m`: 10 nm to 1 mm, the range in which the experiments' radian conversions
//!   ([`optics_core::units`]) stay finite for every other bounded length (a wavelength of
//!   1e-300 m made an infinite rms).
//! - `[aberrations]`: the phase screen's rms up to 500 nm of wavefront, the amplitude
//!   screen's up to 0.5 (the PSD law of [`optics_core::PowerLawScreen`], its exponent in
//!   [-6, 0]), and up to 231 Noll Zernikes removed (the first 21 radial orders).

use crate::bounds::declare_bounds;

declare_bounds! {
    /// The shared bounds, in the order the experiments list them.
    pub SHARED_BOUNDS {
        WAVELENGTH: Wavelength = Bound::real("wavelength_m", Closed(1e-8), Open(1e-3), "m");
        PHASE_RMS = Bound::real("aberrations.phase_rms_nm", Closed(0.0), Closed(500.0), "nm of wavefront");
        AMPLITUDE_RMS = Bound::real("aberrations.amplitude_rms", Closed(0.0), Closed(0.5), "fraction");
        EXPONENT = Bound::real("aberrations.exponent", Closed(-6.0), Closed(0.0), "PSD power law");
        ZERNIKES = Bound::int("aberrations.zernikes_removed", Closed(0.0), Closed(231.0), "Noll modes");
    }
}
