//! Segment phasing errors on a segmented pupil (the paper's conclusion names
//! "using a segmented pupil" as the next step): `aberrations.segment_piston_rms_m` puts one
//! Gaussian piston per segment of the `[coronagraph]` table's segmented pupil (ELT, TMT,
//! Keck, GMT) on its segment index map ([`pupil::SegmentedPupil`]), through the pupil crate's
//! [`pupil::SegmentedMirror`].
//!
//! - **Convention.** The piston is the segment's *surface* displacement, met in reflection
//!   ([`Passage::Reflected`], the primary mirror): the optical path is `2 p` and the phase
//!   inside segment `k` is `4 pi p_k / lambda`, the same constant over the whole segment.
//! - **Draw.** `p_k = sigma (g_k - mean g) / rms(g - mean g)` over the aperture's `N` segments
//!   (`g_k` standard normal from a ChaCha8 stream seeded `aberrations.seed +`
//!   [`SEGMENT_SEED_OFFSET`], drawn only when `sigma > 0`, so no other screen's stream
//!   moves): the pistons have zero mean and an rms over the segments of exactly `sigma`.
//!   Over the pupil the map's transmission-weighted rms differs from `sigma` only through the
//!   segments' unequal sampled areas (spiders, gaps and the pixel binning).
//! - **Broadband.** It is an OPD: it joins the phase screen in radians at `lambda_ref`
//!   ([`super::Aberrations::phase`]), which the broadband entrance scales by
//!   `lambda_ref / lambda` per wavelength.
//! - **Calibration.** It is part of the target phase, so the calibration sees it as the
//!   `control.calibration` model sees the phase screen: `full` the whole piston map,
//!   `unaberrated` none of it, `static` the fraction `static_fraction` of it (the static
//!   phase `f phi + sqrt(f (1 - f)) n` with `n` the independent screen, which carries no
//!   piston).
//! - `sigma = 0` (the default) draws nothing and leaves the phase untouched, bit for bit.

use super::config::SccConfig;
use crate::coronagraph::PupilKind;
use crate::error::{config_error, Result};
use ndarray::Array2;
use optics_core::{Grid, Passage};
use pupil::SegmentedPupil;
use pupil::{elt, keck, tmt, GmtAperture, SegmentPose, SegmentedAperture, SegmentedMirror};
use rand::SeedableRng;
use rand_distr::Distribution;

/// Offset of the segment pistons' seed from `aberrations.seed` (the phase screen takes `seed`,
/// the amplitude `seed + 1`, the static split `seed + 1000000` and `seed + 1000001`).
pub const SEGMENT_SEED_OFFSET: u64 = 2_000_000;

/// The `count` segment pistons of rms `rms_m` (module docs: zero mean, rms over the segments
/// exactly `rms_m`), drawn from `seed`.
pub fn segment_pistons(count: usize, rms_m: f64, seed: u64) -> Vec<f64> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let g: Vec<f64> = (0..count)
        .map(|_| rand_distr::StandardNormal.sample(&mut rng))
        .collect();
    let n = count.max(1) as f64;
    let mean = g.iter().sum::<f64>() / n;
    let rms = (g.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n).sqrt();
    if rms == 0.0 {
        return vec![0.0; count];
    }
    g.iter().map(|v| rms_m * (v - mean) / rms).collect()
}

/// The sampled pupil and the mirror carrying `pistons` (segment 1 first) for `aperture`.
fn mirror_of(
    aperture: &impl SegmentedAperture,
    grid: &Grid,
    supersampling: usize,
    rms_m: f64,
    seed: u64,
) -> Result<(SegmentedPupil, SegmentedMirror)> {
    let pupil = SegmentedPupil::sample(grid, aperture, supersampling)?;
    let mut mirror = SegmentedMirror::new(&pupil, aperture, Passage::Reflected)?;
    let poses = segment_pistons(aperture.segment_count(), rms_m, seed)
        .into_iter()
        .map(SegmentPose::piston_only)
        .collect::<std::result::Result<Vec<_>, _>>()?;
    mirror.set_poses(&poses)?;
    Ok((pupil, mirror))
}

/// The sampled segmented pupil of `c` and its mirror with the configured pistons; `None`
/// when `segment_piston_rms_m` is 0. A non-segmented pupil with a non-zero rms is refused
/// (one line naming the field; [`SccConfig::validate`] refuses it first).
pub fn segment_mirror(
    c: &SccConfig,
    grid: &Grid,
) -> Result<Option<(SegmentedPupil, SegmentedMirror)>> {
    let a = &c.aberrations;
    let rms = a.segment_piston_rms_m;
    if rms == 0.0 {
        return Ok(None);
    }
    let seed = a.seed.wrapping_add(SEGMENT_SEED_OFFSET);
    let ss = c.supersampling.get();
    let built = match c.coronagraph.pupil {
        PupilKind::Elt => mirror_of(&elt::aperture(), grid, ss, rms, seed)?,
        PupilKind::Tmt => mirror_of(&tmt::aperture(), grid, ss, rms, seed)?,
        PupilKind::Keck => mirror_of(&keck::aperture(), grid, ss, rms, seed)?,
        PupilKind::Gmt => mirror_of(&GmtAperture::new(), grid, ss, rms, seed)?,
        other => return Err(not_segmented(rms, other)),
    };
    Ok(Some(built))
}

/// The refusal of segment pistons on a pupil without segments.
pub(crate) fn not_segmented(rms: f64, pupil: PupilKind) -> crate::Error {
    config_error(
        "aberrations.segment_piston_rms_m",
        rms,
        format!(
            "0 for coronagraph.pupil = \"{}\" (segment phasing errors need a segmented pupil: \
             elt, tmt, keck or gmt)",
            pupil.name()
        ),
    )
}

/// The segment pistons' phase in radians at the configuration's wavelength (`4 pi p /
/// lambda_ref` inside each segment, 0 outside), `None` when the rms is 0.
pub fn segment_piston_phase(c: &SccConfig, grid: &Grid) -> Result<Option<Array2<f64>>> {
    let k = optics_core::units::wavenumber(c.wavelength_m.get());
    Ok(segment_mirror(c, grid)?.map(|(_, m)| m.opd().mapv(|v| k * v)))
}
