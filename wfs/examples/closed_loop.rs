//! The lab's Shack-Hartmann closed loop (paper section 2.3): a 2.5 cycles-per-D sine wave
//! written on the 97-actuator ALPAO DM through the 29 x 29 sensor. With gain 0.5 and a
//! noiseless sensor the correctable slope residual falls as 0.5^k; the sine the DM holds at the
//! end is within a few percent of the one requested.
//!
//! Run: `cargo run --release --example closed_loop -p wfs`

use dm::{ActuatorDm, Origin, SineWave, SineWaveSet};
use optics_core::Grid;
use wfs::{ClosedLoop, EdgeLattice, EdgeRule, LoopConfig, ShackHartmann};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let lattice = EdgeLattice::new(4, EdgeRule::Simpson)?;
    let config = LoopConfig::default(); // 655 nm, gain 0.5, truncated SVD, noiseless
    let mut lp = ClosedLoop::new(
        &ShackHartmann::lab(),
        &lattice,
        ActuatorDm::alpao_dm97(),
        config,
    )?;
    let (amplitude, phase) = (0.3, 0.4);
    let wave = SineWave::new(amplitude, 30.0, 2.5, phase)?;
    let set = SineWaveSet::new(vec![wave], Origin::Corner);
    let target = lp.target_for(&set)?; // eq. 4 closed-form slopes of the wave
    let report = lp.run(&target, 8)?;
    println!("step  correctable rms (rad/D)  / first   0.5^k");
    let r = &report.residual_slope_rms;
    for (k, v) in r.iter().enumerate() {
        println!(
            "{k:4}  {v:23.3e}  {:7.2e}  {:6.2e}",
            v / r[0],
            0.5f64.powi(k as i32)
        );
    }
    println!(
        "whole residual (with the DM fitting error): {:.3e} rad/D",
        report
            .total_residual_slope_rms
            .last()
            .copied()
            .unwrap_or(f64::NAN)
    );
    let grid = Grid::pupil_across(128)?;
    let pupil = pupil::circular_pupil(&grid, 4)?;
    let fit = lp.achieved_sines(&set, &grid, &pupil)?[0];
    println!(
        "achieved sine: amplitude {:.4} rad (asked {amplitude}), phase {:.4} rad (asked {phase})",
        fit.amplitude, fit.phase
    );
    Ok(())
}
