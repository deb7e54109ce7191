//! Wavefront control with the self-coherent camera (paper section 3) on a small model: a
//! 64-px clear pupil with a smooth apodizer, a 4 lambda/D occulting disk, a 16x16 DM and the
//! reference hole at 1.5 D. Three sine-wave aberrations put speckles in the half dark hole
//! (3-7 lambda/D); each iteration measures I- from the SCC frame and applies the least-squares
//! DM command. The dark hole falls to the coronagraph's own floor.
//!
//! Run: `cargo run --release --example scc_correction -p scc`

use dm::{FourierModeSet, Origin, SineWave, SineWaveSet};
use ndarray::{Array2, Zip};
use num_complex::Complex64;
use optics_core::{AmplitudeMask, Grid};
use scc::{mean_contrast, Calibration, Extractor, HalfDarkHole, LinearResponse, Method};
use scc::{Reconstructor, ReferenceHole, Region, Regularisation, SccModel};

type Res<T> = Result<T, Box<dyn std::error::Error>>;

fn main() -> Res<()> {
    let (p, n_act, wavelength) = (64, 16, 1.65e-6);
    let grid = Grid::pupil_across(p)?;
    let apodizer = Array2::from_shape_fn((p, p), |(r, c)| {
        (1.0 - 4.0 * (grid.coord(r).powi(2) + grid.coord(c).powi(2))).max(0.0).powi(2)
    });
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
    let half = |x0, x1, w| -> Res<Region> {
        let dh = HalfDarkHole::new((0.0, 0.0), 0.0, (x0, x1), w)?;
        Ok(Region::from_half_dark_hole(&model.image_grid(), &dh, &[], "dark_hole")?)
    };
    let (control, score) = (half(2.0, 8.0, 8.0)?, half(3.0, 7.0, 7.0)?);
    // Calibration without aberrations: the exact linear response of each Fourier mode.
    let ex = model.extractor(&control)?;
    let modes = FourierModeSet::half_nyquist(n_act, 0.0, 0.5)?;
    let amplitude_rad = 2.0 * std::f64::consts::PI * 21e-9 / wavelength;
    let lr = LinearResponse::new(&model, &ex, model.entrance())?;
    let im = lr.interaction_matrix(&modes, amplitude_rad, &|| ())?;
    let reg = Regularisation::Truncated { rcond: 1e-4 };
    let solution = Reconstructor::new(&im, reg, Method::NormalEquations)?;
    println!("calibrated {} modes on {} dark-hole pixels", modes.len(), ex.pixels().len());
    let calibration = Calibration { modes, amplitude_rad, solution };
    // Three sine waves whose +1 copies land at about (4.3, 1.2), (4.8, -2.8), (4.6, 3.9) lambda/D.
    let waves = SineWaveSet::new(
        vec![
            SineWave::new(0.03, -15.0, 4.5, 0.3)?,
            SineWave::new(0.02, 30.0, 5.5, 1.1)?,
            SineWave::new(0.02, -40.0, 6.0, 2.0)?,
        ],
        Origin::Centre,
    );
    let phase = waves.phase_map(model.grid())?;
    let field = |dm: &Array2<f64>| {
        Zip::from(model.pupil()).and(&phase).and(dm).map_collect(|t, p, d| Complex64::from_polar(*t, p + d))
    };
    let peak = model.reference_peak()?;
    let floor = mean_contrast(&model.image(&model.entrance(), false)?, &score, peak);
    let mut dm = Array2::zeros(phase.dim());
    for k in 0..=3 {
        let science = model.image(&field(&dm), false)?;
        println!("iteration {k}: mean contrast {:.3e} (floor {floor:.3e})", mean_contrast(&science, &score, peak));
        let frame = model.image(&field(&dm), true)?; // the SCC frame, reference hole open
        let y = Extractor::measurement(&ex.extract_dh(&frame)?);
        dm = dm + calibration.phase(model.grid(), &calibration.coefficients(&y, 1.0)?)?;
    }
    Ok(())
}
