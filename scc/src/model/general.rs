//! The general Lyot-plane path of an [`SccModel`] (paper section 3, the SCC behind any
//! coronagraph): the coronagraph's full Lyot-plane field before its stop
//! ([`Coronagraph::lyot_field_into`]) on its Lyot grid, cut to the two windows the SCC stop
//! opens, the pupil window times the coronagraph's Lyot stop and the hole window times the
//! reference hole's grey stop; the image transform is the Babinet path's. The adjoint
//! ([`crate::operator`]) embeds the two stopped windows back on the Lyot grid and applies
//! [`Coronagraph::lyot_field_adjoint_into`].
//!
//! **Grids.** The reference hole lies outside the pupil, so the coronagraph's Lyot grid must
//! reach it: an APLC can be built with a Lyot grid larger than its entrance grid
//! ([`coronagraph::lyot_grid_for`]), a vortex or an FQPM propagates on its entrance grid, so
//! its entrance pupil and stop are zero-padded to the side the hole needs
//! ([`padded_for_hole`], [`lyot_side_for_hole`]) before the coronagraph is built on them. The
//! pupil window is the smallest centred square (the Lyot grid's parity) holding the stop's
//! non-zero samples, so a padded entrance grid is not one window.
//!
//! **The focal-plane mask removed** (`with_fpm = false`, the contrast normalisation): the
//! [`Coronagraph`] trait offers no mask-free Lyot field, so this path relays the entrance
//! field itself (zero-padded onto the Lyot grid): exact for every kind without pupil-plane
//! optics before the mask (classical Lyot, vortex, FQPM, perfect); an apodized APLC (kind
//! `"aplc"`) is refused there, and its SCC belongs on the Babinet path ([`SccModel::new`]).

use super::{check_image_size, check_wavelength, Frame, HoleWindow, SccModel};
use crate::error::{Error, Result};
use crate::geometry::ReferenceHole;
use coronagraph::{Coronagraph, LyotStop};
use ndarray::{s, Array2, Zip};
use num_complex::Complex64;
use optics_core::{AmplitudeMask, Grid, Plane, Scratch, Wavefront};
use std::sync::Mutex;

/// The coronagraph's scratch out of its `Mutex` (exclusive access: no lock; a poisoned mutex
/// still holds valid buffers, which every call overwrites).
fn scratch_of(slot: &mut Mutex<Scratch>) -> &mut Scratch {
    slot.get_mut()
        .unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// The general path: the coronagraph and where the windows lie on its Lyot grid.
pub(crate) struct General {
    coronagraph: Box<dyn Coronagraph>,
    lyot_grid: Grid,
    /// First Lyot-grid pixel (both axes) of the pupil window.
    window_at: usize,
    /// First Lyot-grid pixel `(row, col)` of the hole window.
    hole_at: (usize, usize),
    /// First Lyot-grid pixel (both axes) of the entrance grid.
    entrance_at: usize,
    /// First pixel (both axes) of the model's entrance grid on the coronagraph's entrance
    /// grid: 0 when they are one grid, else the zero-padding margin
    /// ([`SccModel::with_coronagraph_on`]).
    inner_at: usize,
    /// The entrance pupil on the model's entrance grid (the coronagraph's, cropped).
    pupil: Array2<f64>,
    /// The coronagraph's Lyot stop on the pupil window.
    window_stop: Array2<f64>,
    /// Whether the mask-removed Lyot field is the entrance field (module docs).
    relay: bool,
}

/// Buffers of the general path: the coronagraph's own scratch, a field on the coronagraph's
/// entrance grid (the model's entrance zero-padded into it) and a Lyot-grid field. The coronagraph's scratch sits in a `Mutex` only so that the buffers are
/// `Sync` (a camera's scratch lives in structs shared with Python); it is reached through
/// `get_mut`, which never locks.
pub(crate) struct GeneralScratch {
    coronagraph: Mutex<Scratch>,
    entrance: Wavefront,
    lyot: Wavefront,
}

impl SccModel {
    /// Builds the camera behind any coronagraph kind (the general path, module docs of
    /// `model::general`): `coronagraph` with its Lyot stop on its Lyot grid, which must hold
    /// the reference `hole` (else an error names the Lyot grid's side and the side the hole
    /// needs: build the coronagraph on a grid padded by [`padded_for_hole`]). The SCC image is
    /// `N x N` at `1 / (N dx)` lambda/D per pixel, `N` the coronagraph's image-grid side;
    /// `sideband_radius_d` as in [`SccModel::new`]. An APLC driven here gives the Babinet
    /// path's numbers to rounding (tested).
    ///
    /// ```
    /// use coronagraph::{Vortex, VortexSampling};
    /// use optics_core::{AmplitudeMask, Grid};
    /// use scc::{padded_for_hole, ReferenceHole, SccModel};
    /// let grid = Grid::pupil_across(32).unwrap();
    /// let pupil = AmplitudeMask::new(grid, pupil::circular_pupil(&grid, 4).unwrap()).unwrap();
    /// let stop = pupil.transmission().mapv(|t| if t > 0.999 { 1.0 } else { 0.0 });
    /// let hole = ReferenceHole::new(1.6, 0.1, 45.0).unwrap();
    /// let (pupil, stop) = padded_for_hole(&pupil, &stop, &hole).unwrap();
    /// let vortex = Vortex::new(pupil, 2, VortexSampling::default(), stop, 4 * 32).unwrap();
    /// let model = SccModel::with_coronagraph(Box::new(vortex), hole, 1.65e-6, None).unwrap();
    /// let image = model.image(&model.entrance(), true).unwrap();
    /// assert!(image.iter().all(|v| v.is_finite()));
    /// ```
    pub fn with_coronagraph(
        coronagraph: Box<dyn Coronagraph>,
        hole: ReferenceHole,
        wavelength: f64,
        sideband_radius_d: Option<f64>,
    ) -> Result<Self> {
        let grid = *coronagraph.input_grid();
        Self::with_coronagraph_on(coronagraph, &grid, hole, wavelength, sideband_radius_d)
    }

    /// [`SccModel::with_coronagraph`] with the model's entrance on `entrance`, a centred grid
    /// of the coronagraph's pixel scale no larger than its entrance grid: every entrance field
    /// is zero-padded onto the coronagraph's entrance grid (the adjoint crops back). A vortex or
    /// an FQPM built on the grid [`padded_for_hole`] gives then takes fields, aberrations and
    /// DM phases on the unpadded pupil grid, the same arrays an APLC's SCC takes.
    pub fn with_coronagraph_on(
        coronagraph: Box<dyn Coronagraph>,
        entrance: &Grid,
        hole: ReferenceHole,
        wavelength: f64,
        sideband_radius_d: Option<f64>,
    ) -> Result<Self> {
        let grid = *entrance;
        let outer = *coronagraph.input_grid();
        check_lyot_grid(&grid, &outer, "entrance")?;
        let inner_at = (outer.n() - grid.n()) / 2;
        let pupil = {
            let p = grid.n();
            let t = coronagraph.pupil().transmission();
            let inside = t.slice(s![inner_at..inner_at + p, inner_at..inner_at + p]);
            if t.iter().map(|v| v.abs()).sum::<f64>() > inside.iter().map(|v| v.abs()).sum::<f64>()
            {
                return Err(Error::Geometry {
                    context: "SCC entrance grid",
                    reason: format!(
                        "the coronagraph's pupil reaches outside the {p}-pixel entrance grid"
                    ),
                });
            }
            inside.to_owned()
        };
        let lyot_grid = *coronagraph.lyot_grid();
        check_lyot_grid(&grid, &lyot_grid, "Lyot")?;
        check_wavelength(wavelength)?;
        let (l, p) = (lyot_grid.n(), grid.n());
        let entrance_at = (l - p) / 2;
        let stop = match coronagraph.lyot_stop() {
            Some(stop) => {
                lyot_grid.check_same(stop.grid(), "SCC: the coronagraph's Lyot stop")?;
                stop.transmission().clone()
            }
            // No stop: everything the entrance grid holds passes.
            None => Array2::from_shape_fn((l, l), |(r, c)| {
                let inside = |i: usize| (entrance_at..entrance_at + p).contains(&i);
                f64::from(u8::from(inside(r) && inside(c)))
            }),
        };
        let (window_at, w) = support_window(&stop)?;
        let window = Grid::pupil(w, grid.pixel_scale())?;
        let window_stop = stop
            .slice(s![window_at..window_at + w, window_at..window_at + w])
            .to_owned();
        let n = coronagraph.image_grid().n();
        check_image_size(n, w)?;
        let name = "pupil window (the Lyot stop's extent)";
        let frame = Frame::new(&window, &window_stop, n, &hole, sideband_radius_d, name)?;
        let (r0, c0) = frame.hole_origin;
        let hs = frame.hole_side as isize;
        let at = |a0: isize| window_at as isize + a0;
        let inside = |a0: isize| at(a0) >= 0 && at(a0) + hs <= l as isize;
        if !(inside(r0) && inside(c0)) {
            let need = side_for_hole(&window, &hole);
            return Err(Error::Geometry {
                context: "SCC Lyot grid",
                reason: format!(
                    "the reference hole at {:.3} D needs a Lyot grid of at least {need} pixels \
                     (+-{:.3} D); the {} coronagraph's Lyot grid has {l} (+-{:.3} D): build it \
                     on an entrance grid padded to {need} pixels (scc::padded_for_hole)",
                    hole.separation_d(),
                    0.5 * need as f64 * grid.pixel_scale(),
                    coronagraph.kind(),
                    0.5 * l as f64 * grid.pixel_scale(),
                ),
            });
        }
        let general = General {
            relay: coronagraph.kind() != "aplc",
            coronagraph,
            lyot_grid,
            window_at,
            hole_at: (at(r0) as usize, at(c0) as usize),
            entrance_at,
            inner_at,
            pupil,
            window_stop,
        };
        let path = super::LyotPath::General(general);
        Ok(Self::assemble(
            grid, window, wavelength, path, hole, n, frame,
        ))
    }
}

impl General {
    /// The coronagraph.
    pub(crate) fn coronagraph(&self) -> &dyn Coronagraph {
        self.coronagraph.as_ref()
    }

    /// The coronagraph's Lyot stop on the pupil window.
    pub(crate) fn window_stop(&self) -> &Array2<f64> {
        &self.window_stop
    }

    /// The entrance pupil on the model's entrance grid.
    pub(crate) fn pupil(&self) -> &Array2<f64> {
        &self.pupil
    }

    /// Bytes of a [`GeneralScratch`].
    pub(crate) fn scratch_bytes(&self) -> usize {
        let (p, l) = (self.coronagraph.input_grid().n(), self.lyot_grid.n());
        self.coronagraph.scratch_bytes() + (p * p + l * l) * std::mem::size_of::<Complex64>()
    }

    /// Buffers for the windows and the adjoint, the entrance field on the coronagraph's
    /// entrance grid.
    pub(crate) fn make_scratch(&self) -> GeneralScratch {
        let field = |grid: &Grid| Wavefront::zeros(*grid, 1.0).expect("a positive wavelength");
        GeneralScratch {
            coronagraph: Mutex::new(self.coronagraph.make_scratch()),
            entrance: field(self.coronagraph.input_grid()),
            lyot: field(&self.lyot_grid),
        }
    }

    /// [`SccModel::lyot_windows`] on the general path (module docs).
    pub(super) fn lyot_windows(
        &self,
        model: &SccModel,
        entrance: &Array2<Complex64>,
        with_fpm: bool,
        s: &mut GeneralScratch,
        (pupil, hole): (&mut Array2<Complex64>, &mut Array2<Complex64>),
    ) -> Result<()> {
        if with_fpm {
            s.entrance
                .retarget(*self.coronagraph.input_grid(), model.wavelength);
            if self.inner_at == 0 {
                s.entrance.field_mut().assign(entrance);
            } else {
                let (a, p) = (self.inner_at, entrance.nrows());
                let mut field = s.entrance.field_mut();
                field.fill(Complex64::default());
                field.slice_mut(s![a..a + p, a..a + p]).assign(entrance);
            }
            self.coronagraph.lyot_field_into(
                &s.entrance,
                &mut s.lyot,
                scratch_of(&mut s.coronagraph),
            )?;
        } else {
            if !self.relay {
                return Err(Error::Geometry {
                    context: "SCC general path",
                    reason: "the focal-plane mask cannot be removed from an apodized APLC \
                             through the Coronagraph trait: build its SCC with SccModel::new"
                        .into(),
                });
            }
            s.lyot.retarget(self.lyot_grid, model.wavelength);
            let (e, p) = (self.entrance_at, entrance.nrows());
            let mut lyot = s.lyot.field_mut();
            lyot.fill(Complex64::default());
            lyot.slice_mut(s![e..e + p, e..e + p]).assign(entrance);
        }
        let lyot = s.lyot.field();
        let (a, w) = (self.window_at, self.window_stop.nrows());
        Zip::from(pupil)
            .and(lyot.slice(s![a..a + w, a..a + w]))
            .and(&self.window_stop)
            .for_each(|o, &f, &t| *o = f * t);
        let ((hr, hc), hs) = (self.hole_at, model.hole_side);
        Zip::from(hole)
            .and(lyot.slice(s![hr..hr + hs, hc..hc + hs]))
            .and(&model.hole_stop)
            .for_each(|o, &f, &t| *o = f * t);
        Ok(())
    }

    /// The adjoint of the windows: the stopped pupil-window and hole-window fields (`pupil`,
    /// `hole`, the stops already applied) embedded on the Lyot grid, then the coronagraph's
    /// Lyot-plane adjoint into `out` (the model's entrance grid: cropped from the
    /// coronagraph's when it is padded).
    pub(crate) fn adjoint(
        &self,
        pupil: &Array2<Complex64>,
        hole: &Array2<Complex64>,
        wavelength: f64,
        out: &mut Wavefront,
        s: &mut GeneralScratch,
    ) -> Result<()> {
        s.lyot.retarget(self.lyot_grid, wavelength);
        let mut lyot = s.lyot.field_mut();
        lyot.fill(Complex64::default());
        let (a, w) = (self.window_at, pupil.nrows());
        lyot.slice_mut(s![a..a + w, a..a + w]).assign(pupil);
        let ((hr, hc), hs) = (self.hole_at, hole.nrows());
        Zip::from(lyot.slice_mut(s![hr..hr + hs, hc..hc + hs]))
            .and(hole)
            .for_each(|o, &h| *o += h);
        let scratch = scratch_of(&mut s.coronagraph);
        if self.inner_at == 0 {
            return Ok(self
                .coronagraph
                .lyot_field_adjoint_into(&s.lyot, out, scratch)?);
        }
        s.entrance
            .retarget(*self.coronagraph.input_grid(), wavelength);
        self.coronagraph
            .lyot_field_adjoint_into(&s.lyot, &mut s.entrance, scratch)?;
        let (a, p) = (self.inner_at, out.grid().n());
        out.field_mut()
            .assign(&s.entrance.field().slice(s![a..a + p, a..a + p]));
        Ok(())
    }
}

/// The coronagraph's `which` grid (its Lyot grid, or its entrance grid around the model's)
/// the general path needs: centred pupil grids, the entrance pixel scale, at least the
/// entrance side, of its parity.
fn check_lyot_grid(entrance: &Grid, lyot: &Grid, which: &str) -> Result<()> {
    let (p, l) = (entrance.n(), lyot.n());
    let centred = |g: &Grid| (g.origin() - (g.n() as f64 - 1.0) / 2.0).abs() < 1e-9;
    let ok = entrance.plane() == Plane::Pupil
        && lyot.plane() == Plane::Pupil
        && l >= p
        && (l - p) % 2 == 0
        && (lyot.pixel_scale() - entrance.pixel_scale()).abs() <= 1e-12 * entrance.pixel_scale()
        && centred(entrance)
        && centred(lyot);
    if ok {
        Ok(())
    } else {
        Err(Error::Geometry {
            context: "SCC Lyot grid",
            reason: format!(
                "the coronagraph's {which} grid must be a centred pupil grid with the entrance \
                 pixel scale and at least as many pixels, of the same parity (entrance {p} px \
                 of {} D, {which} {l} px of {} D)",
                entrance.pixel_scale(),
                lyot.pixel_scale()
            ),
        })
    }
}

/// The smallest centred square (first index, side; the array's parity) holding the non-zero
/// samples of `stop`.
fn support_window(stop: &Array2<f64>) -> Result<(usize, usize)> {
    let l = stop.nrows();
    let mut margin = None::<usize>;
    for ((r, c), v) in stop.indexed_iter() {
        if *v != 0.0 {
            let m = r.min(c).min(l - 1 - r).min(l - 1 - c);
            margin = Some(margin.map_or(m, |a| a.min(m)));
        }
    }
    let margin = margin.ok_or_else(|| Error::Geometry {
        context: "SCC model",
        reason: "the Lyot stop is closed everywhere".into(),
    })?;
    Ok((margin, l - 2 * margin))
}

/// The side of the smallest grid centred on `grid` (its pixel scale and parity) that holds
/// the reference hole's window.
fn side_for_hole(grid: &Grid, hole: &ReferenceHole) -> usize {
    let p = grid.n() as isize;
    let h = HoleWindow::new(hole, grid.origin(), grid.pixel_scale());
    let hs = h.side as isize;
    let beyond = [0, -h.r0, -h.c0, h.r0 + hs - p, h.c0 + hs - p];
    (p + 2 * beyond.into_iter().max().unwrap_or(0)) as usize
}

/// The side (pixels) a Lyot grid centred on the entrance grid `grid` (its pixel scale and
/// parity) needs to hold the reference `hole`'s window: the side to pad a vortex's or an
/// FQPM's entrance pupil and stop to ([`padded_for_hole`]) for [`SccModel::with_coronagraph`].
pub fn lyot_side_for_hole(grid: &Grid, hole: &ReferenceHole) -> usize {
    side_for_hole(grid, hole)
}

/// `values` (square) zero-padded, centred, to `side` pixels (at least its side, same parity).
pub fn pad_to_side(values: &Array2<f64>, side: usize) -> Result<Array2<f64>> {
    let p = values.nrows();
    if values.ncols() != p || side < p || (side - p) % 2 != 0 {
        return Err(optics_core::ParamError::new(
            "side",
            side,
            format!(
                "at least the array's side {p}, of its parity ({:?} array)",
                values.dim()
            ),
        )
        .into());
    }
    let e = (side - p) / 2;
    let mut out = Array2::zeros((side, side));
    out.slice_mut(s![e..e + p, e..e + p]).assign(values);
    Ok(out)
}

/// The entrance `pupil` and a Lyot stop `lyot_stop` (on the pupil's grid) zero-padded to the
/// side [`lyot_side_for_hole`] gives for `hole`, on the padded grid (centred, same pixel
/// scale): the parts to build a coronagraph whose Lyot grid is its entrance grid (vortex,
/// FQPM) for [`SccModel::with_coronagraph`]. Entrance fields of that model live on the padded
/// grid (zero outside the pupil).
pub fn padded_for_hole(
    pupil: &AmplitudeMask,
    lyot_stop: &Array2<f64>,
    hole: &ReferenceHole,
) -> Result<(AmplitudeMask, LyotStop)> {
    let grid = pupil.grid();
    let side = lyot_side_for_hole(grid, hole);
    let padded = Grid::pupil(side, grid.pixel_scale())?;
    let mask = AmplitudeMask::new(padded, pad_to_side(pupil.transmission(), side)?)?;
    let stop = LyotStop::new(padded, pad_to_side(lyot_stop, side)?)?;
    Ok((mask, stop))
}
