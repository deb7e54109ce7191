//! The Shack-Hartmann rows of section 2.3: eq. 4's slopes in closed form and by edge
//! integrals, the interaction matrix and reconstructor of the 97-actuator DM, one closed-loop
//! iteration.

use super::Plan;
use crate::report::Row;
use crate::timing::time;
use anyhow::Result;
use dm::{ActuatorDm, Origin, SineWave, SineWaveSet};
use wfs::{
    ClosedLoop, DmOnSensor, EdgeLattice, EdgeRule, LoopConfig, Reconstructor, Regularisation,
    ShackHartmann,
};

/// The rows' sensor and waves (29x29 lab sensor, two sine waves, corner origin); the export of
/// `bench/compare/` uses the same.
pub fn sensor_and_waves() -> Result<(ShackHartmann, SineWaveSet)> {
    let set = SineWaveSet::new(
        vec![
            SineWave::new(0.13, 1.0, 4.0, 0.0)?,
            SineWave::new(0.064, 28.7, 2.95, 0.0)?,
        ],
        Origin::Corner,
    );
    Ok((ShackHartmann::lab(), set))
}

/// `shwfs_slopes_closed_form`, `shwfs_slopes_numeric`,
/// `loop_interaction_matrix_and_reconstructor`, `loop_iteration`.
pub fn rows(plan: &Plan, rows: &mut Vec<Row>) -> Result<()> {
    if !(plan.wanted)("shwfs") && !(plan.wanted)("loop") {
        return Ok(());
    }
    let reps = plan.repeats;
    let (sensor, set) = sensor_and_waves()?;
    let lattice = EdgeLattice::new(4, EdgeRule::Simpson)?;
    let dm97 = ActuatorDm::alpao_dm97();
    let t = time(reps, || {
        std::hint::black_box(sensor.closed_form_slopes(&set));
        Ok(())
    })?;
    rows.push(Row::ours(
        "shwfs_slopes_closed_form (2 waves, 29x29)",
        t,
        reps,
        "eq. 4 closed form: two sinc factors per subaperture",
    ));
    let fine = EdgeLattice::new(16, EdgeRule::Simpson)?;
    let phase = sensor.sample_sine_set(&fine, &set);
    let t = time(reps, || {
        std::hint::black_box(sensor.numeric_slopes(&fine, &phase)?);
        Ok(())
    })?;
    rows.push(Row::ours(
        "shwfs_slopes_numeric (16 intervals per subaperture)",
        t,
        reps,
        "exact edge integrals of the sampled phase",
    ));
    let t = time(reps, || {
        let model = DmOnSensor::new(&sensor, &lattice, &dm97, 655e-9)?;
        let im = model.interaction_matrix(&dm97, 10e-9)?;
        std::hint::black_box(Reconstructor::new(
            &im,
            Regularisation::default(),
            wfs::Method::Svd,
        )?);
        Ok(())
    })?;
    rows.push(Row::ours(
        "loop_interaction_matrix_and_reconstructor (97 act)",
        t,
        reps,
        "97 pokes and a thin SVD (faer) of 1330 x 97",
    ));
    let mut lp = ClosedLoop::new(
        &sensor,
        &lattice,
        dm97.clone(),
        LoopConfig {
            slope_noise: 0.1,
            ..Default::default()
        },
    )?;
    let target = lp.target_for(&set)?;
    let t = time(reps.max(50), || {
        std::hint::black_box(lp.step(&target)?);
        Ok(())
    })?;
    rows.push(Row::ours(
        "loop_iteration (measure, reconstruct, integrate)",
        t,
        reps.max(50),
        "one matrix-vector product and the DM surface on the sensor lattice",
    ));
    Ok(())
}
