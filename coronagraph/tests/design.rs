//! The apodizer design's small real eigenproblem against the dense operator it stands for.

use coronagraph::{design_apodizer, DesignCriterion, FocalPlaneMask};
use faer::{Mat, Side};
use num_complex::Complex64;
use optics_core::{AmplitudeMask, Grid};

fn gpi_pupil(n: usize, ss: usize) -> AmplitudeMask {
    let g = Grid::pupil_across(n).unwrap();
    AmplitudeMask::new(g, pupil::gpi::pupil(&g, ss).unwrap()).unwrap()
}

/// The small real eigenproblem (sums and differences of one MFT, half-plane unknowns) has the
/// spectrum of the dense `npix x npix` operator `Re(B^H B) = P K P` built sample by sample.
#[test]
fn small_eigenproblem_matches_the_dense_operator() {
    let n = 14;
    let pupil = gpi_pupil(n, 4);
    let g = *pupil.grid();
    let fpm = FocalPlaneMask::occulting_disk(2.5, 3.0).unwrap();
    let d = design_apodizer(&pupil, &fpm, DesignCriterion::LargestEigenvalue, 5).unwrap();
    // Dense B: rows = blocked focal samples, columns = pupil pixels.
    let fg = *fpm.grid();
    let c = g.pixel_scale() * fg.pixel_scale();
    let mut rows = Vec::new();
    for ((r, cc), b) in fpm.blocked().indexed_iter() {
        if *b > 0.0 {
            rows.push((fg.coord(cc), fg.coord(r), b.sqrt()));
        }
    }
    assert_eq!(rows.len(), d.mask_samples);
    let npix = n * n;
    let b_mat: Vec<Vec<Complex64>> = rows
        .iter()
        .map(|&(u, v, sb)| {
            (0..npix)
                .map(|j| {
                    let (y, x) = (g.coord(j / n), g.coord(j % n));
                    let ph = -2.0 * std::f64::consts::PI * (u * x + v * y);
                    Complex64::from_polar(sb * c * pupil.transmission()[[j / n, j % n]], ph)
                })
                .collect()
        })
        .collect();
    let k = Mat::<f64>::from_fn(npix, npix, |i, j| {
        b_mat
            .iter()
            .map(|row| (row[i].conj() * row[j]).re)
            .sum::<f64>()
    });
    let mut dense: Vec<f64> = k.self_adjoint_eigenvalues(Side::Lower).unwrap();
    dense.reverse();
    assert_eq!(d.top_eigenvalues.len(), 5);
    for (a, b) in d.top_eigenvalues.iter().zip(dense.iter()) {
        assert!((a - b).abs() < 1e-10, "eigenvalue {a} vs dense {b}");
    }
    assert!(d.residual < 1e-10);
}
