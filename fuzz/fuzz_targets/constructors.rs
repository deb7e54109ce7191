//! The public constructors of every library crate (optics-core, pupil, dm, wfs, coronagraph,
//! scc) fed from arbitrary bytes: any f64 (NaN, infinities, subnormals included), any usize
//! (huge ones included), any grid size. Each must return a value or a typed error, never panic.
//! Sizes that would allocate are either small (< 48) or beyond the crates' limits, so no input
//! builds a paper-size array.
#![no_main]
use libfuzzer_sys::fuzz_target;
use ndarray::Array2;
use num_complex::Complex64;

/// Reads values from the fuzzer's bytes (zeros past the end).
struct Input<'a> {
    data: &'a [u8],
    at: usize,
}

impl Input<'_> {
    fn byte(&mut self) -> u8 {
        let b = self.data.get(self.at).copied().unwrap_or(0);
        self.at += 1;
        b
    }
    /// Any f64: raw bits, or a special value the fuzzer reaches in one byte.
    fn f64(&mut self) -> f64 {
        match self.byte() % 8 {
            0 => f64::NAN,
            1 => f64::INFINITY,
            2 => f64::NEG_INFINITY,
            3 => 0.0,
            4 => self.byte() as f64 / 8.0 - 8.0,
            5 => f64::MIN_POSITIVE * self.byte() as f64,
            _ => {
                let mut b = [0u8; 8];
                for v in &mut b {
                    *v = self.byte();
                }
                f64::from_le_bytes(b)
            }
        }
    }
    /// A size that allocates little: in [0, 48).
    fn small(&mut self) -> usize {
        self.byte() as usize % 48
    }
    /// Any usize, for constructors that validate before they allocate: small, or huge.
    fn size(&mut self) -> usize {
        let b = self.byte();
        if b < 128 {
            b as usize % 48
        } else {
            let mut v = [0u8; 8];
            for x in &mut v {
                *x = self.byte();
            }
            // Huge: beyond every crate's limit (the largest grid is 16384).
            (u64::from_le_bytes(v) as usize) | (1 << 20)
        }
    }
    fn array(&mut self, n: usize) -> Array2<f64> {
        let mut a = Array2::from_elem((n, n), self.f64());
        if n > 0 {
            let (r, c) = (self.small() % n, self.small() % n);
            a[[r, c]] = self.f64();
        }
        a
    }
}

fn optics_core_ctors(x: &mut Input) {
    use optics_core::*;
    let _ = Grid::pupil(x.size(), x.f64());
    let _ = Grid::focal(x.size(), x.f64());
    let _ = Grid::focal_centred(x.size(), x.f64());
    let _ = Grid::new(x.size(), x.f64(), x.f64(), Plane::Focal);
    let _ = Grid::pupil_across(x.size());
    let n = x.small();
    let Ok(g) = Grid::pupil_across(n.max(1)) else {
        return;
    };
    let _ = FftPropagator::new(&g, x.size());
    if let Ok(f) = FftPropagator::with_beam_ratio(&g, x.f64()) {
        let _ = f.output_grid_ref().n();
    }
    if let Ok(f) = Grid::focal_centred(x.small(), x.f64()) {
        if let Ok(m) = MftPropagator::new(&g, &f) {
            if let Ok(w) = Wavefront::flat(g, 1.0) {
                let mut out = Wavefront::zeros(f, 1.0).unwrap();
                let _ = m.forward_into(&w, &mut out, &mut Operator::make_scratch(&m));
            }
        }
    }
    let _ = FocalPoints::new(&g, &[(x.f64(), x.f64())]);
    let _ = Wavefront::flat(g, x.f64());
    let _ = Wavefront::zeros(g, x.f64());
    let _ = Wavefront::from_field(Array2::zeros((x.small(), x.small())), g, x.f64());
    let m = x.small();
    let _ = AmplitudeMask::new(g, x.array(m));
    let _ = PhaseScreen::new(g, x.array(n.max(1)));
    let _ = Detector::new(x.f64(), x.f64(), x.f64(), x.f64(), x.size());
    let _ = ZernikeBasis::new(&g, x.size(), x.f64());
    let _ = noll_to_nm(x.size());
    if let Ok(s) = PowerLawScreen::new(x.f64(), x.f64()) {
        let s = s.with_band(RmsBand::Below { cutoff_cpa: x.f64() });
        let s = s.and_then(|s| s.with_outer_scale(x.f64()));
        let s = s.and_then(|s| s.with_inner_scale(x.f64()));
        let s = s.and_then(|s| s.with_oversize(x.byte() as usize % 6));
        if let Ok(s) = s {
            let w = x.array(g.n());
            let _ = s.generate(&g, &w, x.byte() as u64);
        }
    }
    let v: Vec<f64> = (0..x.small()).map(|_| x.f64()).collect();
    let _ = robust_sigma(&v);
    let _ = mad_sigma(&v);
    let _ = median(&v);
    let _ = ensure_finite("fuzz", &v);
    let _ = optics_core::bessel::bessel_j_all(x.small(), x.f64());
    let _ = optics_core::bessel::airy_intensity(x.f64());
}

fn pupil_ctors(x: &mut Input) {
    let _ = pupil::Circular::new(x.f64());
    let _ = pupil::grey::check_supersampling(x.size());
    let spider = pupil::Spider::new(x.f64(), x.f64(), x.f64(), x.f64());
    let spiders = spider.into_iter().collect::<Vec<_>>();
    let ap = pupil::ObstructedAperture::new(x.f64(), x.f64(), spiders);
    let Ok(g) = optics_core::Grid::pupil_across(x.small().max(1)) else {
        return;
    };
    let ss = x.size();
    let _ = pupil::circular_pupil(&g, ss.min(1 << 30) % 9);
    if let Ok(ap) = ap {
        let _ = ap.mask(&g, x.byte() as usize % 9);
        let _ = ap.lyot_stop(x.f64(), x.f64(), x.f64());
    }
    let _ = pupil::gpi::pupil(&g, x.size());
}

fn dm_ctors(x: &mut Input) {
    if let Ok(w) = dm::SineWave::new(x.f64(), x.f64(), x.f64(), x.f64()) {
        if let Ok(g) = optics_core::Grid::pupil_across(x.small().max(1)) {
            let _ = dm::SineWaveSet::new(vec![w], dm::Origin::Centre).phase_map(&g);
        }
    }
    let _ = dm::FourierModeSet::half_nyquist(x.size(), x.f64(), x.f64());
    let cfg = dm::ActuatorDmConfig {
        actuators_across: x.size(),
        pupil_diameter_pitches: x.f64(),
        coupling: x.f64(),
        max_stroke: x.f64(),
        stroke_policy: dm::StrokePolicy::Clip,
    };
    let _ = dm::ActuatorDm::new(cfg);
}

fn wfs_ctors(x: &mut Input) {
    let crit = if x.byte() % 2 == 0 {
        wfs::UsedCriterion::CentreInside
    } else {
        wfs::UsedCriterion::IlluminatedFraction(x.f64())
    };
    let sh = wfs::ShackHartmann::new(x.size(), crit);
    let rule = if x.byte() % 2 == 0 {
        wfs::EdgeRule::Trapezoid
    } else {
        wfs::EdgeRule::Simpson
    };
    let lattice = wfs::EdgeLattice::new(x.size(), rule);
    let _ = wfs::LensletNoise::new(x.f64(), x.f64());
    if let Ok(sh) = &sh {
        let _ = wfs::LensletImager::new(sh, x.size(), x.size(), x.size());
        if let Ok(lat) = &lattice {
            let cfg = dm::ActuatorDmConfig {
                actuators_across: x.small() % 12,
                pupil_diameter_pitches: x.f64(),
                coupling: x.f64(),
                max_stroke: x.f64(),
                stroke_policy: dm::StrokePolicy::Clip,
            };
            if let Ok(d) = dm::ActuatorDm::new(cfg) {
                if sh.n_across() <= 16 && lat.intervals() <= 8 {
                    let _ = wfs::DmOnSensor::new(sh, lat, &d, x.f64());
                }
            }
        }
    }
}

fn coronagraph_ctors(x: &mut Input) {
    let fpm = coronagraph::FocalPlaneMask::occulting_disk(x.f64(), x.f64());
    let Ok(g) = optics_core::Grid::pupil_across(x.small().max(1)) else {
        return;
    };
    let _ = coronagraph::lyot_grid_for(&g, x.size());
    let _ = coronagraph::Apodizer::new(g, x.array(g.n()));
    let k = x.small();
    let _ = coronagraph::LyotStop::new(g, x.array(k));
    let _ = coronagraph::LyotStop::gpi_080m12_04(&g, x.size());
    let _ = coronagraph::LyotStop::annular(
        &g,
        &pupil::gpi::pupil_aperture(),
        x.f64(),
        x.f64(),
        x.f64(),
        x.byte() as usize % 5,
    );
    let Ok(pm) = optics_core::AmplitudeMask::new(g, x.array(g.n())) else {
        return;
    };
    let _ = coronagraph::PerfectCoronagraph::new(pm.clone(), x.size());
    if let Ok(fpm) = fpm {
        if fpm.n_blocked_samples() <= 400 {
            let crit = coronagraph::DesignCriterion::MaxPeakThroughput {
                candidates: x.size(),
            };
            let _ = coronagraph::design_apodizer(&pm, &fpm, crit, x.size().min(1 << 16));
        }
        let stop = coronagraph::LyotStop::new(g, pm.transmission().clone()).unwrap();
        let _ = coronagraph::Aplc::new(
            pm.clone(),
            coronagraph::Apodizer::clear(g),
            fpm,
            stop,
            x.size(),
        );
    }
}

fn scc_ctors(x: &mut Input) {
    let _ = scc::ReferenceHole::new(x.f64(), x.f64(), x.f64());
    let _ = scc::ReferenceHole::mazoyer(x.size());
    if let Ok(h) = scc::HalfDarkHole::new((x.f64(), x.f64()), x.f64(), (x.f64(), x.f64()), x.f64())
    {
        let _ = h.shrunk(x.f64());
        if let Ok(g) = optics_core::Grid::focal(x.small().max(1), 0.25) {
            let _ = scc::Region::from_half_dark_hole(&g, &h, &[((x.f64(), x.f64()), x.f64())], "f");
        }
    }
    let n = x.size();
    let px = vec![(x.size(), x.size())];
    let _ = scc::Region::from_pixels(n, px);
    let (r, c) = (x.size(), x.size());
    let len = x.small();
    let _ = scc::InteractionMatrix::from_responses(r, c, (0..len).map(|_| x.f64()).collect());
    let _ = coronagraph::FocalPlaneMask::occulting_disk_supersampled(x.f64(), x.f64(), 8);
    let _ = scc::fourier::smooth_size(x.size());
    let _ = scc::fourier::Fft2::new(x.size());
}

fuzz_target!(|data: &[u8]| {
    let mut x = Input { data, at: 1 };
    match data.first().copied().unwrap_or(0) % 6 {
        0 => optics_core_ctors(&mut x),
        1 => pupil_ctors(&mut x),
        2 => dm_ctors(&mut x),
        3 => wfs_ctors(&mut x),
        4 => coronagraph_ctors(&mut x),
        _ => scc_ctors(&mut x),
    }
    let _ = snwfc::null::bessel_amplitude(x.f64(), x.f64());
    let _ = Complex64::new(0.0, 0.0);
});
