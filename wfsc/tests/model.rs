//! Physics checks of the instrument model: the Jacobian against finite differences of the
//! nonlinear model, the matrix-free products against the explicit matrix, the mode sets
//! against their own maps, and the bytes of the parallel Jacobian.

mod common;

use common::{relative_norm, Setup};
use coronagraph::PerfectCoronagraph;
use ndarray::Array2;
use optics_core::testkit::{fixed_seed_config, random_field};
use optics_core::{AmplitudeMask, Grid, Operator, Wavefront};
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::sync::Arc;
use wfsc::{ActuatorPhaseModes, LinearModel, ModeMaps, PhaseModes};

/// Physics check: column m of the Jacobian is the central difference `(y(c + h e_m) - y(c -
/// h e_m)) / 2h` of the nonlinear model. Step `h = 1e-4` rad: the difference's truncation
/// error is `h^2 / 6 |y'''|`, with `|y'''| ~ |phi_m|^3 |y|` for unit-amplitude modes, a
/// relative `~2e-9`; its rounding error is `eps |y| / h`, relative `~1e-12 |y| / |J_m|`
/// (the column is `~|phi_m| |y|`, not smaller than 1e-2 |y| here). Both are far below the
/// tolerance 1e-6.
#[test]
fn physics_check_jacobian_columns_equal_central_differences() {
    let setup = Setup::new();
    let aberration = setup.random_command(0.005, 11);
    let model = setup.model(setup.aberrated_entrance(&aberration));
    let command = setup.random_command(0.002, 12);
    let jacobian = model.jacobian(&command).unwrap();
    let step = 1e-4;
    let mut worst: f64 = 0.0;
    for m in [0, 1, 37, 130, 254, 255] {
        let (mut plus, mut minus) = (command.clone(), command.clone());
        plus[m] += step;
        minus[m] -= step;
        let (yp, ym) = (model.field(&plus).unwrap(), model.field(&minus).unwrap());
        let difference: Vec<f64> = yp
            .iter()
            .zip(&ym)
            .map(|(p, q)| (p - q) / (2.0 * step))
            .zip(jacobian.response(m))
            .map(|(fd, j)| fd - j)
            .collect();
        let error = relative_norm(&difference, jacobian.response(m));
        worst = worst.max(error);
        assert!(error < 1e-6, "mode {m}: relative error {error:e}");
    }
    eprintln!("Jacobian vs central difference: worst relative error {worst:e}");
}

/// A small random model: a grey pupil and a random entrance field on an `n`-pixel grid, the
/// perfect coronagraph onto `image` pixels, `modes` random maps, random pixels.
fn random_model(n: usize, image: usize, modes: usize, pixels: usize, seed: u64) -> LinearModel {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let grid = Grid::pupil_across(n).unwrap();
    let transmission = Array2::from_shape_fn((n, n), |_| rng.gen_range(0.0..1.0));
    let mask = AmplitudeMask::new(grid, transmission).unwrap();
    let coronagraph: Arc<dyn Operator> = Arc::new(PerfectCoronagraph::new(mask, image).unwrap());
    let entrance = Wavefront::from_field(random_field(n, seed ^ 7), grid, 1e-6).unwrap();
    let maps = (0..modes)
        .map(|_| Array2::from_shape_fn((n, n), |_| rng.gen_range(-1.0..1.0)))
        .collect();
    let modes: Arc<dyn PhaseModes> = Arc::new(ModeMaps::new(grid, maps).unwrap());
    let pixels = (0..pixels)
        .map(|_| rng.gen_range(0..image * image))
        .collect();
    LinearModel::new(
        coronagraph,
        entrance,
        modes,
        pixels,
        rng.gen_range(0.1..10.0),
    )
    .unwrap()
}

proptest! {
    #![proptest_config(fixed_seed_config(24, 0x3f5c_0a11, "proptest-regressions/model.txt"))]

    /// Physics check: the adjoint product `J^T v` (one backward propagation, then the modes'
    /// transpose) equals `J^T v` from the stored Jacobian, and `J dc` (one forward
    /// propagation of `i phi(dc) E`) equals the matrix times `dc`, over random small models
    /// (grids 6 to 20, 1 to 8 modes, 1 to 40 pixels, repeats allowed) and random vectors.
    /// Both sides are the same sums in another order: they differ by rounding, `~n eps`
    /// relative to the sums of magnitudes; 1e-10 leaves room for the FFT's `log n eps`.
    #[test]
    fn physics_check_matrix_free_products_equal_the_explicit_jacobian(
        n in 6usize..=20,
        extra in 0usize..=12,
        modes in 1usize..=8,
        pixels in 1usize..=40,
        seed in any::<u64>(),
    ) {
        let model = random_model(n, n + extra, modes, pixels, seed);
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0xabcd);
        let command: Vec<f64> = (0..modes).map(|_| rng.gen_range(-0.5..0.5)).collect();
        let v: Vec<f64> = (0..model.measurements()).map(|_| rng.gen_range(-1.0..1.0)).collect();
        let dc: Vec<f64> = (0..modes).map(|_| rng.gen_range(-1.0..1.0)).collect();
        let jacobian = model.jacobian(&command).unwrap();
        let explicit: Vec<f64> = (0..modes)
            .map(|m| jacobian.response(m).iter().zip(&v).map(|(j, x)| j * x).sum())
            .collect();
        let mut adjoint = vec![0.0; modes];
        model.adjoint_product(&command, &v, &mut adjoint).unwrap();
        let difference: Vec<f64> = adjoint.iter().zip(&explicit).map(|(a, b)| a - b).collect();
        prop_assert!(relative_norm(&difference, &explicit) < 1e-10,
            "J^T v: {:e}", relative_norm(&difference, &explicit));
        let explicit = jacobian.apply(&dc).unwrap();
        let mut product = vec![0.0; model.measurements()];
        model.jacobian_product(&command, &dc, &mut product).unwrap();
        let difference: Vec<f64> = product.iter().zip(&explicit).map(|(a, b)| a - b).collect();
        prop_assert!(relative_norm(&difference, &explicit) < 1e-10,
            "J dc: {:e}", relative_norm(&difference, &explicit));
    }
}

/// Physics check of the products on the coronagraphic setup (256 Fourier modes, their
/// separable transpose): the same identities as the property test, at the size of the loop
/// tests; prints the measured errors. Tolerance as there (rounding only).
#[test]
fn physics_check_matrix_free_products_on_the_coronagraphic_setup() {
    let setup = Setup::new();
    let model = setup.model(setup.aberrated_entrance(&setup.random_command(0.005, 3)));
    let command = setup.random_command(0.01, 4);
    let jacobian = model.jacobian(&command).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let v: Vec<f64> = (0..model.measurements())
        .map(|_| rng.gen_range(-1.0..1.0))
        .collect();
    let explicit: Vec<f64> = (0..model.mode_count())
        .map(|m| {
            jacobian
                .response(m)
                .iter()
                .zip(&v)
                .map(|(j, x)| j * x)
                .sum()
        })
        .collect();
    let mut adjoint = vec![0.0; model.mode_count()];
    model.adjoint_product(&command, &v, &mut adjoint).unwrap();
    let difference: Vec<f64> = adjoint.iter().zip(&explicit).map(|(a, b)| a - b).collect();
    let adjoint_error = relative_norm(&difference, &explicit);
    let dc = setup.random_command(1.0, 6);
    let explicit = jacobian.apply(&dc).unwrap();
    let mut product = vec![0.0; model.measurements()];
    model.jacobian_product(&command, &dc, &mut product).unwrap();
    let difference: Vec<f64> = product.iter().zip(&explicit).map(|(a, b)| a - b).collect();
    let product_error = relative_norm(&difference, &explicit);
    eprintln!("J^T v relative error {adjoint_error:e}, J dc relative error {product_error:e}");
    assert!(adjoint_error < 1e-10 && product_error < 1e-10);
}

/// The Jacobian's bytes, and those of the matrix-free products, do not depend on the number
/// of threads (each column, coefficient and synthesised row is computed by the same
/// operations on whichever thread takes it).
#[test]
fn the_jacobian_and_its_products_have_the_same_bytes_for_any_thread_count() {
    let setup = Setup::new();
    let model = setup.model(setup.aberrated_entrance(&setup.random_command(0.005, 8)));
    let command = setup.random_command(0.01, 9);
    let v: Vec<f64> = (0..model.measurements())
        .map(|i| (i as f64).sin())
        .collect();
    let dc = setup.random_command(1.0, 10);
    let on = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut adjoint = vec![0.0; model.mode_count()];
            model.adjoint_product(&command, &v, &mut adjoint).unwrap();
            let mut product = vec![0.0; model.measurements()];
            model.jacobian_product(&command, &dc, &mut product).unwrap();
            let mut all = model.jacobian(&command).unwrap().data().to_vec();
            all.extend(adjoint);
            all.extend(product);
            all
        })
    };
    let one = on(1);
    let three = on(3);
    assert!(one
        .iter()
        .zip(&three)
        .all(|(a, b)| a.to_bits() == b.to_bits()));
}

/// The Fourier set's maps are `dm::FourierMode::phase_map` bit for bit at amplitude 1 and
/// scale with the amplitude; its separable transpose and the set's synthesis agree with sums
/// over the explicit maps to rounding (`modes n^2 eps` relative to the sums of magnitudes:
/// 1e-11 on this 64^2 grid of 256 modes).
#[test]
fn the_fourier_set_matches_its_own_maps() {
    let setup = Setup::new();
    let set = setup.modes.set().clone();
    let unit = wfsc::FourierPhaseModes::new(set.clone(), setup.grid, 1.0).unwrap();
    let n = setup.grid.n();
    let mut map = Array2::zeros((n, n));
    for (m, mode) in set.modes().iter().enumerate().step_by(17) {
        unit.mode_into(m, &mut map).unwrap();
        assert_eq!(map, mode.phase_map(&setup.grid), "mode {m}");
    }
    let scaled = wfsc::FourierPhaseModes::new(set, setup.grid, 0.25).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    let target = Array2::from_shape_fn((n, n), |_| rng.gen_range(-1.0..1.0));
    let mut fast = vec![0.0; scaled.len()];
    scaled.transpose_into(&target, &mut fast).unwrap();
    let coefficients = setup.random_command(1.0, 22);
    let mut combined = Array2::zeros((n, n));
    scaled.combine_into(&coefficients, &mut combined).unwrap();
    let mut sum = Array2::zeros((n, n));
    for m in 0..scaled.len() {
        scaled.mode_into(m, &mut map).unwrap();
        let explicit: f64 = map.iter().zip(target.iter()).map(|(a, b)| a * b).sum();
        assert!(
            (fast[m] - explicit).abs() < 1e-11 * n as f64 * n as f64 * 0.25,
            "mode {m}"
        );
        sum.scaled_add(coefficients[m], &map);
    }
    let worst = (&combined - &sum)
        .iter()
        .fold(0.0f64, |a, v| a.max(v.abs()));
    assert!(worst < 1e-11, "synthesis differs by {worst:e}");
}

/// The actuator set's maps carry the set's reference amplitude (read back at construction):
/// their combination equals the set's own `phase_into` to rounding, and its transpose
/// through the actuators equals the sums over its maps.
#[test]
fn the_actuator_set_means_what_its_phase_into_means() {
    let grid = Grid::pupil_across(48).unwrap();
    let set = dm::FourierModeSet::half_nyquist(8, 0.0, 0.5).unwrap();
    let actuators = dm::ActuatorModes::new(&set, &grid, 0.3, 0.3).unwrap();
    let modes = ActuatorPhaseModes::new(actuators.clone(), grid).unwrap();
    assert!((modes.amplitude() - 0.3).abs() < 1e-14);
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let coefficients: Vec<f64> = (0..modes.len()).map(|_| rng.gen_range(-1.0..1.0)).collect();
    let mut direct = Array2::zeros((48, 48));
    actuators.phase_into(&coefficients, &mut direct).unwrap();
    let (mut map, mut sum) = (Array2::zeros((48, 48)), Array2::<f64>::zeros((48, 48)));
    for (m, c) in coefficients.iter().enumerate() {
        modes.mode_into(m, &mut map).unwrap();
        sum.scaled_add(*c, &map);
    }
    let worst = (&direct - &sum).iter().fold(0.0f64, |a, v| a.max(v.abs()));
    assert!(worst < 1e-12, "{worst:e}");
    // The transpose through the actuators (the influence read back from the set's surfaces)
    // against the sums over the explicit maps: rounding, relative to the sums of magnitudes.
    let target = Array2::from_shape_fn((48, 48), |_| rng.gen_range(-1.0..1.0));
    let mut fast = vec![0.0; modes.len()];
    modes.transpose_into(&target, &mut fast).unwrap();
    for (m, value) in fast.iter().enumerate() {
        modes.mode_into(m, &mut map).unwrap();
        let explicit: f64 = map.iter().zip(target.iter()).map(|(a, b)| a * b).sum();
        let magnitude: f64 = map
            .iter()
            .zip(target.iter())
            .map(|(a, b)| (a * b).abs())
            .sum();
        assert!((value - explicit).abs() < 1e-12 * magnitude, "mode {m}");
    }
}

/// Bad input is an error naming the parameter, not a panic.
#[test]
fn bad_input_is_an_error() {
    let setup = Setup::new();
    let operator: Arc<dyn Operator> = setup.coronagraph.clone();
    let modes: Arc<dyn PhaseModes> = setup.modes.clone();
    let entrance = setup.aberrated_entrance(&vec![0.0; setup.modes.len()]);
    let bad_pixel = LinearModel::new(
        operator.clone(),
        entrance.clone(),
        modes.clone(),
        vec![128 * 128],
        1.0,
    )
    .unwrap_err();
    assert!(bad_pixel.to_string().contains("16383"), "{bad_pixel}");
    let bad_scale = LinearModel::new(operator, entrance, modes, vec![0], f64::NAN).unwrap_err();
    assert!(bad_scale.to_string().contains("scale"), "{bad_scale}");
    let model = setup.model(setup.aberrated_entrance(&vec![0.0; setup.modes.len()]));
    assert!(model.field(&[0.0; 3]).is_err());
    let mut map = Array2::zeros((64, 64));
    assert!(setup.modes.mode_into(256, &mut map).is_err());
}

/// The controllers', the plant's and the probes' parameters are checked, each error naming
/// its parameter.
#[test]
fn bad_parameters_name_themselves() {
    use control::{Method, Regularisation};
    let setup = Setup::new();
    let model = setup.model(setup.aberrated_entrance(&vec![0.0; setup.modes.len()]));
    let zero = vec![0.0; setup.modes.len()];
    let tikhonov = Regularisation::Tikhonov { alpha: 1e-6 };
    let gain = wfsc::Efc::new(model.clone(), tikhonov, Method::Svd, 2.5, &zero).unwrap_err();
    assert!(gain.to_string().contains("gain"), "{gain}");
    let short = wfsc::Efc::new(model.clone(), tikhonov, Method::Svd, 1.0, &zero[1..]);
    assert!(short.is_err());
    let settings = wfsc::ConjugateGradient {
        tolerance: 2.0,
        ..Default::default()
    };
    let cg = wfsc::JacobianFreeEfc::new(model.clone(), 1e-6, 1.0, settings, &zero).unwrap_err();
    assert!(
        cg.to_string().contains("conjugate_gradient.tolerance"),
        "{cg}"
    );
    let probes = wfsc::ProbeSet::pokes(setup.modes.len(), &[3, 4], 1e-3).unwrap();
    let condition = wfsc::PairwiseProbing::new(model, probes, 0.5).unwrap_err();
    assert!(
        condition.to_string().contains("max_condition"),
        "{condition}"
    );
    let mut plant = setup.plant(setup.aberrated_entrance(&zero));
    assert!(control::Plant::add_command(&mut plant, &[f64::NAN; 256]).is_err());
    assert!(control::Camera::frame(&mut plant, Some(&[0.0; 3]), 0).is_err());
    let mut out = vec![0.0; 2];
    assert!(control::TrueField::true_field_into(&mut plant, &[1 << 20], &mut out).is_err());
}
