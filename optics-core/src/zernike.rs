//! Zernike polynomials (Noll order) and their least-squares removal (issue 4). Being written.
