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

/// The design is an amplitude mask (issue "the designed apodizer is never checked to be
/// non-negative"): on the GPI pupil the top eigenfunction is a zero-mean mode with a pi-phase
/// lobe (its minimum is far below 0); the largest-eigenvalue criterion refuses it, naming the
/// minimum, and the max-peak-throughput criterion skips every candidate with a negative lobe
/// and returns one whose minimum over the open pupil is not below the tolerance.
#[test]
fn candidates_with_negative_lobes_are_rejected() {
    let pupil = gpi_pupil(48, 2);
    let fpm = FocalPlaneMask::occulting_disk(4.0, 3.0).unwrap();
    let e = design_apodizer(&pupil, &fpm, DesignCriterion::LargestEigenvalue, 3).unwrap_err();
    assert!(e.to_string().contains("negative lobe"), "{e}");
    let crit = DesignCriterion::MaxPeakThroughput { candidates: 6 };
    let d = design_apodizer(&pupil, &fpm, crit, 3).unwrap();
    let tol = coronagraph::NEGATIVE_LOBE_TOLERANCE;
    assert!(d.minimum >= -tol, "chosen minimum {}", d.minimum);
    assert!(
        d.candidate_minima.iter().any(|&m| m < -0.1),
        "{:?}",
        d.candidate_minima
    );
    // The reported minimum is the apodizer's own over the open pupil.
    let own = d
        .apodizer
        .transmission()
        .iter()
        .zip(pupil.transmission())
        .filter(|(_, &p)| p > 0.0)
        .fold(f64::INFINITY, |m, (&a, _)| m.min(a));
    assert_eq!(own, d.minimum);
    // Every candidate the criterion could pick is non-negative; the chosen one has the largest
    // peak throughput among them.
    let best = d
        .candidates
        .iter()
        .zip(&d.candidate_minima)
        .filter(|(_, &m)| m >= -tol)
        .map(|(c, _)| c.1)
        .fold(0.0, f64::max);
    assert_eq!(best, d.peak_throughput);
}
