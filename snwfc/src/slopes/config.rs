//! The configuration of `snwfc slopes`: the expected Shack-Hartmann slopes (eq. 4) of any set
//! of sine waves (eq. 5), for lab users preparing a closed loop (paper section 2.3). The typed
//! fields, their declared bounds ([`BOUNDS`]) and the validation that builds the sensor, the
//! edge lattice and the waves.

use crate::bounds::{check, declare_bounds};
use crate::error::{config_error, Result};
use crate::lab::physics::wfs_error;
use crate::null::{OriginChoice, SineSpec};
use dm::{SineWave, SineWaveSet};
use serde::{Deserialize, Serialize};
use wfs::{EdgeLattice, EdgeRule, ShackHartmann, UsedCriterion};

declare_bounds! {
    /// The bounds of `snwfc slopes`'s numeric fields (the README's "Validated parameters").
    pub BOUNDS {
        SUBAPERTURES = Bound::int("subapertures_across", ClosedCoupled(2.0), Closed(256.0), "subapertures");
        LATTICE = Bound::int("lattice_intervals", Closed(2.0), Closed(64.0), "intervals (even)");
        DM_ACTUATORS = Bound::int("dm_actuators_across", ClosedCoupled(1.0), Closed(128.0), "actuators");
    }
}

/// Which subapertures are used.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Used {
    /// At least half the subaperture inside the pupil.
    HalfIlluminated,
    /// The centre inside the pupil.
    CentreInside,
}

fn default_n() -> usize {
    29
}
fn default_used() -> Used {
    Used::HalfIlluminated
}
fn default_intervals() -> usize {
    16
}
fn default_origin() -> OriginChoice {
    OriginChoice::Corner
}

/// Config of `snwfc slopes` (`configs/slopes-lab.toml`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SlopesConfig {
    /// Subapertures across D.
    #[serde(default = "default_n")]
    pub subapertures_across: usize,
    /// Used-subaperture rule.
    #[serde(default = "default_used")]
    pub used: Used,
    /// Edge-lattice intervals per subaperture side for the numeric slopes (even, Simpson).
    #[serde(default = "default_intervals")]
    pub lattice_intervals: usize,
    /// Origin of eq. 5.
    #[serde(default = "default_origin")]
    pub origin: OriginChoice,
    /// If set, every wave must also be below this DM's Nyquist frequency (actuators / 2).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dm_actuators_across: Option<usize>,
    /// The sine waves.
    pub waves: Vec<SineSpec>,
}

/// The validated sensor, edge lattice and waves of a [`SlopesConfig`].
pub struct SlopesSetup {
    /// The Shack-Hartmann.
    pub sensor: ShackHartmann,
    /// The edge lattice of the numeric slopes.
    pub lattice: EdgeLattice,
    /// The sine waves.
    pub waves: SineWaveSet,
}

impl SlopesConfig {
    /// The lab's spot and speckle (Table 1, Airy ring) for the 29-across sensor behind the
    /// DM97 (`configs/slopes-lab.toml`).
    pub fn lab() -> Self {
        let lab = crate::lab::LabConfig::paper();
        Self {
            subapertures_across: 29,
            used: Used::HalfIlluminated,
            lattice_intervals: 16,
            origin: OriginChoice::Corner,
            dm_actuators_across: Some(11),
            waves: vec![lab.spot, lab.speckle],
        }
    }

    /// One 2.5 cpa wave (0.3 rad, 30 degrees, phase 0.4 rad), the closed-loop convergence case
    /// (`configs/slopes-2.5cpa.toml`).
    pub fn single_wave() -> Self {
        Self {
            waves: vec![SineSpec {
                amplitude_rad: 0.3,
                angle_deg: 30.0,
                cpa: 2.5,
                phase_rad: 0.4,
            }],
            ..Self::lab()
        }
    }

    /// Checks every field (errors name the field and the allowed range) and builds the sensor,
    /// the lattice and the waves.
    pub fn setup(&self) -> Result<SlopesSetup> {
        SUBAPERTURES.check_int(self.subapertures_across)?;
        LATTICE.check_int(self.lattice_intervals)?;
        check(
            self.lattice_intervals % 2 == 0,
            LATTICE.key,
            self.lattice_intervals,
            "an even integer in [2, 64]",
        )?;
        let count = self.waves.len();
        check(
            (1..=64).contains(&count),
            "waves",
            count,
            "1 to 64 [[waves]] tables",
        )?;
        if let Some(n) = self.dm_actuators_across {
            DM_ACTUATORS.check_int(n)?;
        }
        let nyquist = self.subapertures_across as f64 / 2.0;
        let mut waves: Vec<SineWave> = Vec::new();
        for (i, spec) in self.waves.iter().enumerate() {
            let w = spec.wave(&format!("waves[{i}]"))?;
            if w.cpa() >= nyquist {
                return Err(config_error(
                    format!("waves[{i}].cpa"),
                    w.cpa(),
                    format!(
                        "< {nyquist} (the Nyquist frequency of {} subapertures across)",
                        self.subapertures_across
                    ),
                ));
            }
            if let Some(n) = self.dm_actuators_across {
                let dm_nyquist = n as f64 / 2.0;
                if w.cpa() >= dm_nyquist {
                    return Err(config_error(
                        format!("waves[{i}].cpa"),
                        w.cpa(),
                        format!(
                            "< {dm_nyquist} (the Nyquist frequency of the {n}x{n}-actuator DM)"
                        ),
                    ));
                }
            }
            waves.push(w);
        }
        let criterion = match self.used {
            Used::HalfIlluminated => UsedCriterion::IlluminatedFraction(0.5),
            Used::CentreInside => UsedCriterion::CentreInside,
        };
        Ok(SlopesSetup {
            sensor: ShackHartmann::new(self.subapertures_across, criterion).map_err(wfs_error)?,
            lattice: EdgeLattice::new(self.lattice_intervals, EdgeRule::Simpson)
                .map_err(wfs_error)?,
            waves: SineWaveSet::new(waves, self.origin.origin()),
        })
    }

    /// Peak memory of `snwfc slopes`, bytes: the two slope maps (`n x n` f64 for `n`
    /// subapertures across) and the larger of the phase sampled on the edge lattice
    /// (`(n i + 1)^2` f64 for `i` intervals; the numeric slopes read it in place, then it is
    /// freed) and the writing stage (the buffers of the two maps' PNG renderings,
    /// [`crate::memory::png_render_bytes`], and FITS, [`crate::memory::write_buffers`]), plus the
    /// process baseline. The closed-form slopes are two values per subaperture.
    pub fn peak_memory_bytes(&self) -> u64 {
        use crate::memory::PROCESS_BASELINE_BYTES;
        use crate::memory::{fits_write_bytes, png_render_bytes, write_buffers};
        let len = (self.subapertures_across * self.lattice_intervals + 1) as u64;
        let n = self.subapertures_across;
        let maps = 2 * 8 * (n * n) as u64;
        let (png, fits) = (png_render_bytes(n, n), fits_write_bytes((n * n) as u64));
        PROCESS_BASELINE_BYTES + maps + (8 * len * len).max(write_buffers(&[png, png, fits, fits]))
    }
}
