//! Fraunhofer propagation between a pupil plane and a focal plane: the convention shared by the
//! propagator [`crate::Operator`]s.
//!
//! Normalisation (shared by [`crate::FftPropagator`] and [`crate::MftPropagator`]): with pupil
//! pixels of `dx` D and focal pixels of `du` lambda/D,
//!
//! `F(u, v) = dx du * sum_{x, y} E(x, y) exp(-2 pi i (u x + v y))`,
//!
//! with `x, y` the pupil [`crate::Grid`] coordinates and `u, v` the focal ones. When the focal
//! sampling covers the whole FFT period (`n_focal * du * dx = 1`) this is unitary: Parseval's
//! `sum |F|^2 = sum |E|^2` holds to rounding. `backward` is the exact adjoint (conjugate
//! transpose) of `forward`, which for the FFT propagator is also its inverse on the pupil window.
