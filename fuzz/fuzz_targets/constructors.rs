//! Library constructors fed from arbitrary bytes (any f64 including NaN and infinities, any
//! usize): they must return a value or a typed error, never panic.
#![no_main]
use libfuzzer_sys::fuzz_target;

fn f64_at(d: &[u8], i: usize) -> f64 {
    let mut b = [0u8; 8];
    for (k, v) in b.iter_mut().enumerate() {
        *v = *d.get(i * 8 + k).unwrap_or(&0);
    }
    f64::from_le_bytes(b)
}

fuzz_target!(|data: &[u8]| {
    let x = |i| f64_at(data, i);
    let small = |i: usize| (data.get(i).copied().unwrap_or(0) as usize) % 40;
    let n = small(0);
    let _ = optics_core::Grid::pupil(n, x(1));
    let _ = optics_core::Grid::focal(n, x(2));
    let _ = optics_core::Grid::new(n, x(1), x(3), optics_core::Plane::Focal);
    if let Ok(g) = optics_core::Grid::pupil_across(n.max(1)) {
        let _ = optics_core::FftPropagator::new(&g, small(5) + small(6));
        let _ = optics_core::FftPropagator::with_beam_ratio(&g, x(4));
        if let Ok(f) = optics_core::Grid::focal_centred(small(7), x(5)) {
            let _ = optics_core::MftPropagator::new(&g, &f);
        }
        let _ = optics_core::FocalPoints::new(&g, &[(x(6), x(7))]);
        let _ = pupil::circular_pupil(&g, small(8));
        if let Ok(w) = dm::SineWave::new(x(8), x(9), x(10), x(11)) {
            let _ = dm::SineWaveSet::new(vec![w], dm::Origin::Corner).phase_map(&g);
        }
    }
    let _ = optics_core::Wavefront::flat(optics_core::Grid::pupil_across(2).unwrap(), x(12));
    let _ = pupil::Circular::new(x(13));
    let _ = snwfc::null::bessel_amplitude(x(14), x(15));
    let v: Vec<f64> = (16..24).map(x).collect();
    let _ = optics_core::robust_sigma(&v);
    let _ = optics_core::mad_sigma(&v);
});
