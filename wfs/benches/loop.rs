//! Hot paths of the lab's closed loop: interaction matrix and reconstructor for the
//! 97-actuator DM and the 29 x 29 sensor, one loop iteration, and the slopes. Goal (not
//! asserted): one loop iteration under 1 ms.

use criterion::{black_box, criterion_main, Criterion};
use dm::{ActuatorDm, Origin, SineWave, SineWaveSet};
use wfs::{
    ClosedLoop, DmOnSensor, EdgeLattice, EdgeRule, LoopConfig, Method, Reconstructor,
    Regularisation, ShackHartmann,
};

fn bench(c: &mut Criterion) {
    let sensor = ShackHartmann::lab();
    let lattice = EdgeLattice::new(4, EdgeRule::Simpson).unwrap();
    let dm = ActuatorDm::alpao_dm97();
    c.bench_function(
        "interaction matrix + tsvd reconstructor (97 act, 29x29)",
        |b| {
            b.iter(|| {
                let model = DmOnSensor::new(&sensor, &lattice, &dm, 655e-9).unwrap();
                let im = model.interaction_matrix(&dm, 10e-9).unwrap();
                black_box(Reconstructor::new(&im, Regularisation::default(), Method::Svd).unwrap())
            })
        },
    );
    let mut lp = ClosedLoop::new(
        &sensor,
        &lattice,
        dm.clone(),
        LoopConfig {
            slope_noise: 0.1,
            ..Default::default()
        },
    )
    .unwrap();
    let set = SineWaveSet::new(
        vec![
            SineWave::new(0.13, 1.0, 4.0, 0.0).unwrap(),
            SineWave::new(0.064, 28.7, 2.95, 0.0).unwrap(),
        ],
        Origin::Corner,
    );
    let target = lp.target_for(&set).unwrap();
    c.bench_function(
        "one loop iteration (measure + reconstruct + integrate)",
        |b| b.iter(|| black_box(lp.step(&target).unwrap())),
    );
    c.bench_function("closed-form slopes, 2 waves, 29x29", |b| {
        b.iter(|| black_box(sensor.closed_form_slopes(&set)))
    });
    let fine = EdgeLattice::new(16, EdgeRule::Simpson).unwrap();
    let phase = sensor.sample_sine_set(&fine, &set);
    c.bench_function("numeric slopes, 16 intervals per subaperture", |b| {
        b.iter(|| black_box(sensor.numeric_slopes(&fine, &phase).unwrap()))
    });
}

/// Criterion's generated group function lives in a private module, so it needs no docs.
mod group {
    criterion::criterion_group!(benches, super::bench);
}
criterion_main!(group::benches);
