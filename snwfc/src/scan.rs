//! The coarse-to-fine one-dimensional scan of the nulling procedure (paper section 2.1-2.2):
//! the anti-speckle phase is scanned over `[-pi, pi)`, then the fudge factor of eq. 1 over
//! `[fudge_min, fudge_max]`, each coarse to fine: a first level of evenly spaced samples, then
//! levels of the same number of samples over one previous step either side of the best so far.
//!
//! One scan serves both experiments, generic over what is measured: [`crate::null`] measures a
//! noiseless figure of merit from its fast engine, [`crate::lab`] writes each sample through the
//! closed loop and reads the noisy camera (and stops at the noise floor). [`CoarseToFine`] gives
//! the sample positions level by level; [`minimise`] runs the levels with a measurement and a
//! stopping rule.

use crate::bounds::declare_bounds;
use std::f64::consts::PI;
use std::ops::ControlFlow;

declare_bounds! {
    /// The bounds of the scan settings that `null` and `lab` share (`[scan]`: the samples per
    /// level of each scan, the samples of the noiseless curves and the fudge-factor range of
    /// eq. 1, checked by `fudge_range`).
    pub SCAN_BOUNDS {
        PHASE_POINTS: PhasePoints = Bound::int("scan.phase_points", Closed(3.0), Closed(1e4), "samples");
        FUDGE_POINTS: FudgePoints = Bound::int("scan.fudge_points", Closed(3.0), Closed(1e4), "samples");
        CURVE_POINTS: CurvePoints = Bound::int("scan.curve_points", Closed(2.0), Closed(1e5), "samples");
        FUDGE_MIN = Bound::real("scan.fudge_min", Open(0.0), Depends("fudge_max", false), "—");
        FUDGE_MAX = Bound::real("scan.fudge_max", Depends("fudge_min", false), Closed(10.0), "—");
    }
}

/// The outcome of a one-dimensional coarse-to-fine scan.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Scan {
    /// The best parameter found.
    pub best: f64,
    /// The figure of merit there.
    pub value: f64,
    /// Every `(parameter, value)` evaluated, in order.
    pub curve: Vec<(f64, f64)>,
    /// Number of evaluations.
    pub evaluations: usize,
}

/// How a refined level of a periodic scan sizes its window of two previous steps.
///
/// The two experiments have always formed it differently, and the pinned numbers depend on the
/// last bit of every sample: [`crate::null`] takes the difference of the window's ends (as for
/// a clamped interval), [`crate::lab`] twice the step. They differ by rounding only.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PeriodicWindow {
    /// `(centre + step) - (centre - step)`.
    EndsDifference,
    /// `2 step`.
    TwiceStep,
}

/// The sample positions of a coarse-to-fine scan, one level at a time.
#[derive(Debug, Clone)]
pub struct CoarseToFine {
    lo: f64,
    hi: f64,
    points: usize,
    periodic: Option<PeriodicWindow>,
    /// The spacing of the previous level (the half width of the next level's window).
    step: f64,
    /// The first sample and the spacing of the current level.
    start: f64,
    spacing: f64,
    level: usize,
}

impl CoarseToFine {
    /// A scan of a `2 pi`-periodic parameter over `[-pi, pi)` with `points >= 3` samples per
    /// level; refined levels wrap around into `[-pi, pi)`.
    pub fn phase(points: usize, window: PeriodicWindow) -> Self {
        Self::new(-PI, PI, points, Some(window))
    }

    /// A scan of `[lo, hi]` with `points >= 2` samples per level, both ends included; refined
    /// levels are clamped to the interval.
    pub fn interval(lo: f64, hi: f64, points: usize) -> Self {
        Self::new(lo, hi, points, None)
    }

    fn new(lo: f64, hi: f64, points: usize, periodic: Option<PeriodicWindow>) -> Self {
        let step = if periodic.is_some() {
            (hi - lo) / points as f64
        } else {
            (hi - lo) / (points - 1) as f64
        };
        Self {
            lo,
            hi,
            points,
            periodic,
            step,
            start: lo,
            spacing: step,
            level: 0,
        }
    }

    /// Samples per level.
    pub fn points(&self) -> usize {
        self.points
    }

    /// Moves to the next level around `best` (the first call sets up level 0 and ignores it).
    pub fn begin_level(&mut self, best: f64) {
        if self.level > 0 {
            let step = self.step;
            let (a, width) = match self.periodic {
                Some(PeriodicWindow::EndsDifference) => {
                    let (a, b) = (best - step, best + step);
                    (a, b - a)
                }
                Some(PeriodicWindow::TwiceStep) => (best - step, 2.0 * step),
                None => {
                    let (a, b) = ((best - step).max(self.lo), (best + step).min(self.hi));
                    (a, b - a)
                }
            };
            self.start = a;
            self.spacing = width / (self.points - 1) as f64;
            self.step = self.spacing;
        }
        self.level += 1;
    }

    /// Sample `i` of the current level.
    pub fn sample(&self, i: usize) -> f64 {
        let x = self.start + i as f64 * self.spacing;
        if self.periodic.is_some() && self.level > 1 {
            wrap_phase(x)
        } else {
            x
        }
    }
}

/// The best `(parameter, value)` so far, the levels done and whether the stopping rule ended
/// the scan.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Minimum {
    /// The best parameter.
    pub best: f64,
    /// The measured value there.
    pub value: f64,
    /// Levels done.
    pub levels: usize,
    /// Whether `after_level` stopped the scan before its last level.
    pub stopped: bool,
}

/// Runs up to `levels` levels of `axis`, starting from the best `start = (parameter, value)`:
/// `measure(level, x)` (level 0-based) gives the value at each sample, a strictly smaller
/// value is the new best, and `after_level(level, best, value)` may stop the scan after a
/// level.
pub fn minimise<E>(
    mut axis: CoarseToFine,
    levels: usize,
    start: (f64, f64),
    mut measure: impl FnMut(usize, f64) -> Result<f64, E>,
    mut after_level: impl FnMut(usize, f64, f64) -> ControlFlow<()>,
) -> Result<Minimum, E> {
    let mut best = start;
    for level in 0..levels {
        axis.begin_level(best.0);
        for i in 0..axis.points() {
            let x = axis.sample(i);
            let v = measure(level, x)?;
            if v < best.1 {
                best = (x, v);
            }
        }
        if after_level(level, best.0, best.1).is_break() {
            return Ok(Minimum {
                best: best.0,
                value: best.1,
                levels: level + 1,
                stopped: true,
            });
        }
    }
    Ok(Minimum {
        best: best.0,
        value: best.1,
        levels,
        stopped: false,
    })
}

/// Minimises `f` over `[lo, hi]`: `points` evenly spaced samples, then `levels - 1` times the
/// same number of samples over one coarse step either side of the best (clamped to the range).
pub fn scan_coarse_to_fine(
    f: impl FnMut(f64) -> f64,
    lo: f64,
    hi: f64,
    points: usize,
    levels: usize,
) -> Scan {
    recorded(CoarseToFine::interval(lo, hi, points.max(2)), levels, f)
}

/// Minimises a `2 pi`-periodic `f` over `[-pi, pi)`, coarse to fine; refinements wrap around.
pub fn scan_phase(f: impl FnMut(f64) -> f64, points: usize, levels: usize) -> Scan {
    let axis = CoarseToFine::phase(points.max(3), PeriodicWindow::EndsDifference);
    recorded(axis, levels, f)
}

/// [`minimise`] of a noiseless `f` over every level, keeping the curve.
fn recorded(axis: CoarseToFine, levels: usize, mut f: impl FnMut(f64) -> f64) -> Scan {
    let lo = axis.lo;
    let mut curve = Vec::new();
    let found = minimise::<std::convert::Infallible>(
        axis,
        levels.max(1),
        (lo, f64::INFINITY),
        |_, x| {
            let v = f(x);
            curve.push((x, v));
            Ok(v)
        },
        |_, _, _| ControlFlow::Continue(()),
    );
    let Ok(m) = found;
    let evaluations = curve.len();
    Scan {
        best: m.best,
        value: m.value,
        curve,
        evaluations,
    }
}

/// `x` wrapped into `[-pi, pi)`.
pub fn wrap_phase(x: f64) -> f64 {
    let y = (x + PI).rem_euclid(2.0 * PI) - PI;
    if y >= PI {
        -PI
    } else {
        y
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scans_find_the_minimum_of_smooth_functions() {
        let s = scan_coarse_to_fine(|x| (x - 1.2345).powi(2), 0.5, 2.0, 16, 6);
        assert!((s.best - 1.2345).abs() < 1e-5);
        for target in [3.1, -3.13] {
            let s = scan_phase(|p| 1.0 - (p - target).cos(), 24, 6);
            assert!((s.best - target).abs() < 1e-5, "{}", s.best);
        }
    }

    /// Brute force: the samples of every level are the closed forms of the module docs.
    #[test]
    fn levels_sample_the_window_around_the_best() {
        let mut axis = CoarseToFine::interval(0.5, 2.0, 4);
        axis.begin_level(0.0);
        let level0: Vec<f64> = (0..4).map(|i| axis.sample(i)).collect();
        assert_eq!(level0, [0.5, 1.0, 1.5, 2.0]);
        axis.begin_level(2.0);
        for (i, want) in [1.5, 1.5 + 0.5 / 3.0, 1.5 + 1.0 / 3.0, 2.0]
            .iter()
            .enumerate()
        {
            assert!((axis.sample(i) - want).abs() < 1e-15, "{i}");
        }
        let mut phase = CoarseToFine::phase(4, PeriodicWindow::TwiceStep);
        phase.begin_level(0.0);
        assert_eq!(phase.sample(3), -PI + 3.0 * PI / 2.0);
        phase.begin_level(PI - 0.1);
        // The window [pi - 0.1 - pi/2, pi - 0.1 + pi/2] wraps past pi.
        assert!((phase.sample(3) - (-PI - 0.1 + PI / 2.0)).abs() < 1e-15);
    }

    #[test]
    fn the_stopping_rule_ends_the_scan_after_its_level() {
        let axis = CoarseToFine::interval(0.0, 1.0, 3);
        let mut calls = 0;
        let m = minimise::<()>(
            axis,
            5,
            (0.5, 10.0),
            |_, x| {
                calls += 1;
                Ok(x)
            },
            |level, _, _| {
                if level == 1 {
                    ControlFlow::Break(())
                } else {
                    ControlFlow::Continue(())
                }
            },
        )
        .unwrap();
        assert_eq!(
            (m.levels, m.stopped, calls, m.best, m.value),
            (2, true, 6, 0.0, 0.0)
        );
    }
}
