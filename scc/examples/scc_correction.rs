//! Wavefront control with the self-coherent camera (paper section 3), small: a 64-px pupil with
//! a smooth apodizer, a 4 lambda/D occulting disk, a 16x16 DM, the reference hole at 1.5 D.
//! Sine-wave aberrations put speckles in the half dark hole (3-7 lambda/D); each iteration
//! measures I- from the SCC frame and applies the least-squares DM command. The mean contrast
//! falls more than 10x, below the coronagraph's own uncorrected floor (the DM corrects it too).
//!
//! Run: `cargo run --release --example scc_correction -p scc`

use dm::{FourierModeSet, Origin, SineWave, SineWaveSet};
use ndarray::{Array2, Zip};
use optics_core::{AmplitudeMask, Complex64, Grid};
use scc::{mean_contrast, Calibration, Extractor, HalfDarkHole, LinearResponse, Method};
use scc::{Reconstructor, ReferenceHole, Region, Regularisation, SccModel};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let (p, n_act, wavelength) = (64, 16, 1.65e-6);
    let grid = Grid::pupil_across(p)?;
    let rho2 = |r, c| 4.0 * (grid.coord(r) * grid.coord(r) + grid.coord(c) * grid.coord(c));
    let apodizer = Array2::from_shape_fn((p, p), |(r, c)| (1.0 - rho2(r, c)).max(0.0).powi(2));
    let stop = pupil::grey_mask(&grid, &pupil::Circular::new(0.95)?, 4)?;
    let aplc = coronagraph::Aplc::new(
        AmplitudeMask::new(grid, pupil::circular_pupil(&grid, 4)?)?,
        coronagraph::Apodizer::new(grid, apodizer)?,
        coronagraph::FocalPlaneMask::occulting_disk_supersampled(4.0, 4.0, 8)?,
        coronagraph::LyotStop::new(grid, stop)?,
        256,
    )?;
    let hole = ReferenceHole::new(1.5, ReferenceHole::mazoyer_diameter(n_act), 45.0)?;
    let model = SccModel::new(aplc, hole, wavelength, None)?;
    let mut regions = Vec::new();
    for (x0, x1) in [(2.0, 8.0), (3.0, 7.0)] {
        let dh = HalfDarkHole::new((0.0, 0.0), 0.0, (x0, x1), x1)?;
        let g = model.image_grid();
        regions.push(Region::from_half_dark_hole(&g, &dh, &[], "dh")?);
    }
    let (ex, score) = (model.extractor(&regions[0])?, &regions[1]);
    // Calibration without aberrations: the exact linear response of each Fourier mode.
    let (modes, amplitude_rad) = (FourierModeSet::half_nyquist(n_act, 0.0, 0.5)?, 0.08);
    let lr = LinearResponse::new(&model, &ex, model.entrance())?;
    let im = lr.interaction_matrix(&modes, amplitude_rad, &|| ())?;
    let reg = Regularisation::Truncated { rcond: 1e-4 };
    let solution = Reconstructor::new(&im, reg, Method::NormalEquations)?;
    #[rustfmt::skip]
    let calibration = Calibration { modes, amplitude_rad, solution };
    // Two sine waves whose +1 copies land at about (4.3, 1.2) and (4.8, -2.8) lambda/D.
    let w1 = SineWave::new(0.03, -15.0, 4.5, 0.3)?;
    let w2 = SineWave::new(0.02, 30.0, 5.5, 1.1)?;
    let phase = SineWaveSet::new(vec![w1, w2], Origin::Centre).phase_map(model.grid())?;
    let at = |t: &f64, p: &f64, d: &f64| Complex64::from_polar(*t, p + d);
    let field = |dm: &Array2<f64>| Zip::from(model.pupil()).and(&phase).and(dm).map_collect(at);
    let peak = model.reference_peak()?;
    let floor = mean_contrast(&model.image(&model.entrance(), false)?, score, peak);
    let mut dm = Array2::zeros(phase.dim());
    for k in 0..=3 {
        let contrast = mean_contrast(&model.image(&field(&dm), false)?, score, peak);
        println!("iteration {k}: dark-hole mean contrast {contrast:.3e} (floor {floor:.3e})");
        let frame = model.image(&field(&dm), true)?; // the SCC frame, reference hole open
        let y = Extractor::measurement(&ex.extract_dh(&frame)?);
        dm = dm + calibration.phase(model.grid(), &calibration.coefficients(&y, 1.0)?)?;
    }
    Ok(())
}
