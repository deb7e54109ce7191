//! Cross-crate checks of the Shack-Hartmann model: the imaging sensor (lenslet spots
//! and centre of gravity) against eq. 4, and the interaction matrix against the DM it pokes.

use dm::{ActuatorDm, Origin, SineWave, SineWaveSet};
use ndarray::Array2;
use wfs::{DmOnSensor, EdgeLattice, EdgeRule, LensletImager, ShackHartmann, Slopes};

/// On fully illuminated subapertures, the centroids of the lenslet spots of a sine wave agree
/// with the eq. 4 closed form (the centroid of a spot is the mean phase gradient over a uniformly
/// lit subaperture, up to the finite window and sampling): within 3% of the slope rms.
#[test]
fn lenslet_centroids_follow_eq4_for_a_sine() {
    let sensor = ShackHartmann::lab();
    let imager = LensletImager::new(&sensor, 8, 4, 32).unwrap();
    let p = imager.pupil_pixels();
    let wave = SineWave::new(0.3, 30.0, 2.5, 0.4).unwrap();
    let set = SineWaveSet::new(vec![wave], Origin::Corner);
    // Pixel centres of Grid::pupil_across(p) in corner coordinates: (j + 1/2) / p.
    let phase = Array2::from_shape_fn((p, p), |(r, c)| {
        wave.value((c as f64 + 0.5) / p as f64, (r as f64 + 0.5) / p as f64)
    });
    let amplitude = Array2::from_elem((p, p), 1.0);
    let measured = imager.slopes_noiseless(&amplitude, &phase).unwrap();
    let closed = sensor.closed_form_slopes(&set);
    let (mut err, mut sig, mut n) = (0.0, 0.0, 0);
    for i in 0..sensor.n_used() {
        if sensor.illuminated_fraction(i) < 1.0 {
            continue;
        }
        err += (measured.x[i] - closed.x[i]).powi(2) + (measured.y[i] - closed.y[i]).powi(2);
        sig += closed.x[i].powi(2) + closed.y[i].powi(2);
        n += 1;
    }
    assert!(n > 500, "{n} fully lit subapertures");
    let rel = (err / sig).sqrt();
    eprintln!("lenslet centroids vs eq. 4 closed form: {rel:.2e} of the slope rms");
    assert!(rel < 0.03, "centroid vs eq. 4: {rel}");
}

/// The interaction matrix is the DM seen by the sensor: `M c` equals the numeric slopes of the
/// DM phase for any command (linearity of the whole chain).
#[test]
fn interaction_matrix_predicts_the_slopes_of_any_command() {
    let sensor = ShackHartmann::lab();
    let lattice = EdgeLattice::new(4, EdgeRule::Simpson).unwrap();
    let dm = ActuatorDm::alpao_dm97();
    let model = DmOnSensor::new(&sensor, &lattice, &dm, 655e-9).unwrap();
    let im = model.interaction_matrix(&dm, 10e-9).unwrap();
    let c: Vec<f64> = (0..dm.n_actuators())
        .map(|k| 20e-9 * ((k as f64 * 0.77).sin() + 0.3 * (k as f64 * 2.3).cos()))
        .collect();
    let mut direct = Slopes::zeros(sensor.n_used());
    model.slopes_into(&dm, &c, &mut direct);
    let predicted = im.apply(&c).unwrap();
    let d = direct.to_vector();
    let scale = Slopes::from_vector(&d).rms();
    let worst = d
        .iter()
        .zip(&predicted)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1e-9 * scale, "{worst} vs rms {scale}");
}
