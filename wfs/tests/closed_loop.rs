//! The lab's closed loop: a 2.5 cpa sine wave written on the 97-actuator ALPAO DM
//! through the 29 x 29 Shack-Hartmann.

use dm::{ActuatorDm, Origin, SineWave, SineWaveSet};
use optics_core::Grid;
use wfs::{ClosedLoop, EdgeLattice, EdgeRule, LoopConfig, ShackHartmann};

fn lab_loop(config: LoopConfig) -> ClosedLoop {
    let lattice = EdgeLattice::new(4, EdgeRule::Simpson).unwrap();
    ClosedLoop::new(
        &ShackHartmann::lab(),
        &lattice,
        ActuatorDm::alpao_dm97(),
        config,
    )
    .unwrap()
}

/// Documented convergence: with gain 0.5 and a noiseless sensor the correctable residual falls
/// as 0.5^k, so by 100x within 8 iterations (0.5^7 = 1/128); the achieved amplitude of the
/// 2.5 cpa sine on the DM is within 5% of the request and its phase within 0.05 rad.
#[test]
fn loop_converges_on_a_2_5_cpa_sine() {
    let mut lp = lab_loop(LoopConfig::default());
    assert_eq!(lp.reconstructor().modes(), 97);
    let wave = SineWave::new(0.3, 30.0, 2.5, 0.4).unwrap();
    let set = SineWaveSet::new(vec![wave], Origin::Corner);
    let target = lp.target_for(&set).unwrap();
    let rep = lp.run(&target, 8).unwrap();
    let r = &rep.residual_slope_rms;
    assert!(r[8] < r[0] / 100.0, "residual {:?}", r);
    // Monotone decrease.
    assert!(r.windows(2).all(|w| w[1] < w[0]), "{r:?}");
    // The whole residual tends to the DM fitting error: below the signal, but not zero (a
    // Gaussian-influence DM with 4.4 actuators per period ripples between actuators, and slopes
    // are a high-pass measure of it; measured: 22% of the signal rms, mostly at the pupil edge).
    let total = rep.total_residual_slope_rms.last().copied().unwrap();
    let signal = wfs::Slopes::from_vector(&target).rms();
    assert!(
        total < 0.35 * signal && total > 1e-3 * signal,
        "fitting error {total} of {signal}"
    );
    let g = Grid::pupil_across(128).unwrap();
    let pupil = pupil::circular_pupil(&g, 4).unwrap();
    let fit = lp.achieved_sines(&set, &g, &pupil).unwrap()[0];
    assert!(
        (fit.amplitude / 0.3 - 1.0).abs() < 0.05,
        "achieved amplitude {}",
        fit.amplitude
    );
    assert!(
        (fit.phase - 0.4).abs() < 0.05,
        "achieved phase {}",
        fit.phase
    );
}

/// With sensor noise the loop still converges, to a noise floor set by the slope noise; same
/// seed, same commands.
#[test]
fn noisy_loop_is_seeded_and_reaches_a_noise_floor() {
    let cfg = LoopConfig {
        slope_noise: 0.05,
        seed: 11,
        ..Default::default()
    };
    let wave = SineWave::new(0.3, 30.0, 2.5, 0.4).unwrap();
    let set = SineWaveSet::new(vec![wave], Origin::Corner);
    let run = || {
        let mut lp = lab_loop(cfg);
        let t = lp.target_for(&set).unwrap();
        let rep = lp.run(&t, 15).unwrap();
        (lp.dm().commands().to_vec(), rep)
    };
    let (c1, rep) = run();
    let (c2, _) = run();
    assert_eq!(c1, c2);
    let r = &rep.residual_slope_rms;
    assert!(r[15] < r[0] / 10.0, "{r:?}");
}

/// Bad input: a sine above the DM's Nyquist frequency (5.5 cpa) is refused.
#[test]
fn sine_above_dm_nyquist_is_refused() {
    let lp = lab_loop(LoopConfig::default());
    let set = SineWaveSet::new(
        vec![SineWave::new(0.1, 0.0, 5.6, 0.0).unwrap()],
        Origin::Corner,
    );
    let e = lp.target_for(&set).unwrap_err().to_string();
    assert!(e.contains("5.6") && e.contains("5.5"), "{e}");
    assert!(ClosedLoop::new(
        &ShackHartmann::lab(),
        &EdgeLattice::new(4, EdgeRule::Simpson).unwrap(),
        ActuatorDm::alpao_dm97(),
        LoopConfig {
            gain: 2.5,
            ..Default::default()
        }
    )
    .is_err());
}
