//! super_nyquist: being written.
