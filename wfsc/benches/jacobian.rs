//! The model Jacobian at realistic sizes and the propagations it is made of: a 930-mode
//! Fourier set (`half_nyquist(31)`, the half plane x > 0) and the 1156 modes of a 34x34
//! actuator DM (`ActuatorModes` of `half_nyquist(34)`), through (a) the perfect coronagraph
//! on a 256-px circular pupil onto a 1024^2 image (4 pixels per lambda/D) and (b) the GPI
//! APLC (253-px GPI pupil, 5.6 lambda/D mask, 080m12_04 stop, 1012^2 image, the paper's
//! size). The dark hole is the half plane 2 to 15 lambda/D in x, |y| <= 15 lambda/D.
//!
//! Criterion measures one forward propagation, one adjoint propagation, `J dc` and `J^T v`;
//! each full Jacobian is timed once (one call is tens of seconds) and printed with the
//! matrix's memory. `cargo bench -p wfsc`. Benchmarks never assert times.

use coronagraph::{design_apodizer, Aplc, DesignCriterion, FocalPlaneMask, LyotStop};
use criterion::Criterion;
use dm::{ActuatorModes, FourierModeSet};
use ndarray::Array2;
use optics_core::{AmplitudeMask, Grid, Operator, Wavefront};
use std::sync::Arc;
use std::time::Instant;
use wfsc::{ActuatorPhaseModes, FourierPhaseModes, LinearModel, PhaseModes};

const WAVELENGTH: f64 = 1.65e-6;

/// The dark-hole pixels of `focal` (module docs).
fn dark_hole(focal: &Grid) -> Vec<usize> {
    let n = focal.n();
    (0..n * n)
        .filter(|p| {
            let (x, y) = (focal.coord(p % n), focal.coord(p / n));
            (2.0..=15.0).contains(&x) && y.abs() <= 15.0
        })
        .collect()
}

fn perfect() -> (Arc<dyn Operator>, AmplitudeMask) {
    let grid = Grid::pupil_across(256).unwrap();
    let pupil = Array2::from_shape_fn((256, 256), |(r, c)| {
        f64::from(u8::from(grid.coord(c).hypot(grid.coord(r)) <= 0.5))
    });
    let mask = AmplitudeMask::new(grid, pupil).unwrap();
    let coronagraph = coronagraph::PerfectCoronagraph::new(mask.clone(), 1024).unwrap();
    (Arc::new(coronagraph), mask)
}

fn gpi_aplc() -> (Arc<dyn Operator>, AmplitudeMask) {
    let grid = Grid::pupil_across(253).unwrap();
    let mask = AmplitudeMask::new(grid, pupil::gpi::pupil(&grid, 2).unwrap()).unwrap();
    let fpm = FocalPlaneMask::occulting_disk(5.6, 4.0).unwrap();
    let criterion = DesignCriterion::MaxPeakThroughput { candidates: 6 };
    let design = design_apodizer(&mask, &fpm, criterion, 3).unwrap();
    let stop = LyotStop::gpi_080m12_04(&grid, 2).unwrap();
    let aplc = Aplc::new(mask.clone(), design.apodizer, fpm, stop, 1012).unwrap();
    (Arc::new(aplc), mask)
}

fn model(
    operator: &Arc<dyn Operator>,
    mask: &AmplitudeMask,
    modes: Arc<dyn PhaseModes>,
) -> LinearModel {
    let entrance = Wavefront::from_field(
        mask.transmission().mapv(|t| t.into()),
        *mask.grid(),
        WAVELENGTH,
    )
    .unwrap();
    let pixels = dark_hole(operator.output_grid());
    LinearModel::new(operator.clone(), entrance, modes, pixels, 1.0).unwrap()
}

fn fourier(grid: &Grid) -> Arc<dyn PhaseModes> {
    let set = FourierModeSet::half_nyquist(31, 0.0, 0.5).unwrap();
    Arc::new(FourierPhaseModes::new(set, *grid, 1.0).unwrap())
}

fn actuators(grid: &Grid) -> Arc<dyn PhaseModes> {
    let set = FourierModeSet::half_nyquist(34, 0.0, 0.5).unwrap();
    let modes = ActuatorModes::new(&set, grid, 1.0, dm::actuator_modes::DEFAULT_COUPLING).unwrap();
    Arc::new(ActuatorPhaseModes::new(modes, *grid).unwrap())
}

/// Criterion groups of one coronagraph: a propagation each way, `J dc`, `J^T v`.
fn propagations(c: &mut Criterion, name: &str, operator: &Arc<dyn Operator>, mask: &AmplitudeMask) {
    let mut group = c.benchmark_group(name);
    group.sample_size(10);
    let entrance = Wavefront::from_field(
        mask.transmission().mapv(|t| t.into()),
        *mask.grid(),
        WAVELENGTH,
    )
    .unwrap();
    let mut scratch = operator.make_scratch();
    let mut focal = Wavefront::zeros(*operator.output_grid(), WAVELENGTH).unwrap();
    let mut back = entrance.clone();
    group.bench_function("forward", |b| {
        b.iter(|| {
            operator
                .forward_into(&entrance, &mut focal, &mut scratch)
                .unwrap()
        })
    });
    group.bench_function("backward", |b| {
        b.iter(|| {
            operator
                .backward_into(&focal, &mut back, &mut scratch)
                .unwrap()
        })
    });
    for (label, modes) in [
        ("fourier_930", fourier(mask.grid())),
        ("actuator_1156", actuators(mask.grid())),
    ] {
        let model = model(operator, mask, modes);
        let command = vec![0.0; model.mode_count()];
        let mut linear = model.linearise(&command).unwrap();
        let dc: Vec<f64> = (0..model.mode_count())
            .map(|m| 1e-3 * (m as f64).sin())
            .collect();
        let v: Vec<f64> = (0..model.measurements())
            .map(|i| (i as f64).cos())
            .collect();
        let (mut field, mut coefficients) = (vec![0.0; model.measurements()], dc.clone());
        group.bench_function(format!("jacobian_product_{label}"), |b| {
            b.iter(|| linear.product_into(&dc, &mut field).unwrap())
        });
        group.bench_function(format!("adjoint_product_{label}"), |b| {
            b.iter(|| linear.adjoint_product_into(&v, &mut coefficients).unwrap())
        });
    }
    group.finish();
}

/// One full Jacobian of each mode set, timed once and printed with its memory.
fn full_jacobians(name: &str, operator: &Arc<dyn Operator>, mask: &AmplitudeMask) {
    for (label, modes) in [
        ("fourier_930", fourier(mask.grid())),
        ("actuator_1156", actuators(mask.grid())),
    ] {
        let model = model(operator, mask, modes);
        let command = vec![0.0; model.mode_count()];
        let start = Instant::now();
        let jacobian = model.jacobian(&command).unwrap();
        let seconds = start.elapsed().as_secs_f64();
        let megabytes = (jacobian.data().len() * 8) as f64 / 1e6;
        println!(
            "{name}/jacobian_{label}: {seconds:.2} s for {} modes ({:.1} ms per mode, {} threads), \
             {} x {} = {megabytes:.0} MB",
            model.mode_count(),
            1e3 * seconds / model.mode_count() as f64,
            rayon::current_num_threads(),
            jacobian.measurements(),
            jacobian.modes(),
        );
        // The stored solution the explicit EFC builds from it (normal equations: the path
        // for thousands of measurements per mode).
        let start = Instant::now();
        let regularisation = control::Regularisation::Tikhonov { alpha: 1e-6 };
        let solution = control::Reconstructor::new(
            &jacobian,
            regularisation,
            control::Method::NormalEquations,
        )
        .unwrap();
        println!(
            "{name}/solution_{label}: {:.2} s (normal equations, {} kept)",
            start.elapsed().as_secs_f64(),
            solution.kept()
        );
    }
}

fn main() {
    let mut criterion = Criterion::default().configure_from_args();
    let (perfect_operator, perfect_mask) = perfect();
    propagations(
        &mut criterion,
        "perfect_256_1024",
        &perfect_operator,
        &perfect_mask,
    );
    let start = Instant::now();
    let (aplc_operator, aplc_mask) = gpi_aplc();
    println!(
        "GPI APLC built (apodizer design included) in {:.2} s",
        start.elapsed().as_secs_f64()
    );
    propagations(
        &mut criterion,
        "gpi_aplc_253_1012",
        &aplc_operator,
        &aplc_mask,
    );
    criterion.final_summary();
    full_jacobians("perfect_256_1024", &perfect_operator, &perfect_mask);
    full_jacobians("gpi_aplc_253_1012", &aplc_operator, &aplc_mask);
}
