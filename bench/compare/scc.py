"""The SCC rows (paper section 3) in plain numpy, at the paper's size (configs/scc-gpi.toml:
253-px GPI pupil, APLC, SCC reference hole at 1.5 D, 1012^2 images), from the exported maps.

The SCC image: E_Lyot = aE - MFT^H[b MFT[aE]] on the pupil window (times the Lyot stop), and
-MFT^H[b MFT[aE]] on the reference hole's small window (times the hole's grey stop, rebuilt
here from its exported geometry with 8x8 subsamples as in scc/src/model.rs); both windows
placed in the 1012^2 pupil-plane extent, FFT, |.|^2 / N^2. I- = IFFT[M FFT[I]] with M the
exported side-lobe mask; the measurement is [Re I-, Im I-] at the dark-hole pixels.

- scc_calibration_mode: one interaction-matrix column the straightforward way, two SCC images
  of E0 exp(+-i a phi_m), each extracted, half their difference; compared with our
  `interaction_matrix_by_differences`. The whole calibration in numpy is *estimated* as this
  time times the number of modes (stated as an estimate in the report).
- scc_correction_step: the first correction of the run: SCC image with the hole open, I-,
  coefficients -g S y with the exported solution matrix S, the DM phase from the Fourier
  modes, the science image with the hole closed; compared with the run's own DM phase and
  corrected image.
- scc_frame: the run's first SCC frame (hole open, DM flat); compared with ours.
- scc_run_cold, scc_run_cached: the whole `snwfc scc` run, *estimated* from the timed pieces:
  the science images before correction (two with the phase plate: with and without it), then
  per iteration a frame, a correction step and a science image; the setup as far as numpy has
  it: reading the maps and building the MFT matrices (`SccNumpy`), a dense symmetric
  eigensolve of the apodizer's size (`scipy.linalg.eigh`, 949^2) and, cached, reading the
  113 MB solution back (astropy). Cold adds the calibration estimate instead of the read. Not
  counted: forming the apodizer operator, the mode basis, the aberrations and the contrast
  statistics, so the estimate is low: the ratio it gives is a lower bound on our speed-up.
"""
import numpy as np

from common import fits, fits_complex, load_json, rel


class SccNumpy:
    def __init__(self, d):
        ref = self.ref = load_json(d)
        g, fg = ref["grid"], ref["fpm_grid"]
        self.p, self.n = g["n"], ref["image_size"]
        dx, origin = g["pixel_scale"], g["origin"]
        self.x = (np.arange(self.p) - origin) * dx
        u = (np.arange(fg["n"]) - fg["origin"]) * fg["pixel_scale"]
        self.c = dx * fg["pixel_scale"]
        self.a = np.exp(-2j * np.pi * np.outer(u, self.x))  # M x P
        self.ah, self.ac = self.a.conj().T, self.a.conj()
        self.pupil = fits(d, "pupil.fits")
        self.apod = fits(d, "apodizer.fits")
        self.blocked = fits(d, "blocked.fits")
        self.stop = fits(d, "lyot_stop.fits")
        h = ref["hole"]
        (hx, hy), diam, s = h["centre_d"], h["diameter_d"], h["supersampling"]
        self.r0, self.c0 = h["origin"]
        hs = self.hs = h["side"]
        cx, cy, rad = origin + hx / dx, origin + hy / dx, 0.5 * diam / dx
        sub = (np.arange(s) + 0.5) / s - 0.5
        px = self.c0 + np.arange(hs)
        py = self.r0 + np.arange(hs)
        ox = (px[:, None] + sub[None, :]).ravel()  # hs*s subsample x
        oy = (py[:, None] + sub[None, :]).ravel()
        inside = np.hypot(ox[None, :] - cx, oy[:, None] - cy) < rad
        self.hole_stop = inside.reshape(hs, s, hs, s).mean(axis=(1, 3))
        yh = (py - origin) * dx
        xh = (px - origin) * dx
        self.by = np.exp(2j * np.pi * np.outer(yh, u))  # hs x M
        self.bxt = np.exp(2j * np.pi * np.outer(u, xh))  # M x hs
        self.off = (self.n - self.p) // 2
        self.mask = np.asarray(ref["sideband_mask"])
        self.mrow = self.mask[:, 0].astype(int)
        self.mcol = self.mask[:, 1].astype(int)
        self.mw = self.mask[:, 2]
        dh = np.asarray(ref["dark_hole"])
        self.dr, self.dc = dh[:, 0], dh[:, 1]
        self.pad = np.zeros((self.n, self.n), dtype=np.complex128)

    def image(self, e, hole_open, with_fpm=True):
        p, o, hs = self.p, self.off, self.hs
        ap = e * self.apod
        self.pad[:] = 0
        if with_fpm:
            f = self.c * (self.a @ ap @ self.a.T) * self.blocked
            self.pad[o:o + p, o:o + p] = (ap - self.c * (self.ah @ f @ self.ac)) * self.stop
            if hole_open:
                hole = -self.c * (self.by @ f @ self.bxt) * self.hole_stop
                self.pad[o + self.r0:o + self.r0 + hs, o + self.c0:o + self.c0 + hs] += hole
        else:
            self.pad[o:o + p, o:o + p] = ap * self.stop
        return np.fft.fftshift(np.abs(np.fft.fft2(self.pad)) ** 2) / (self.n * self.n)

    def i_minus_dh(self, img):
        spec = np.fft.fft2(img)
        masked = np.zeros_like(spec)
        masked[self.mrow, self.mcol] = spec[self.mrow, self.mcol] * self.mw
        return np.fft.ifft2(masked)[self.dr, self.dc]

    def mode_phase(self, fx, fy, is_sin):
        arg = 2 * np.pi * (fy * self.x[:, None] + fx * self.x[None, :])
        return np.sin(arg) if is_sin else np.cos(arg)


def run_mode(d, ctx):
    row = "scc_calibration_mode"
    m = SccNumpy(d)
    ref = m.ref
    e0 = fits_complex(d, "e0")
    fx, fy, is_sin = ref["modes"][ref["mode_index"]]
    phi = m.mode_phase(fx, fy, is_sin)
    ctx.check(row, "mode phase map", rel(fits(d, "mode_phase.fits"), phi), 1e-9)
    amp = ref["amplitude_rad"]

    def column():
        col = np.zeros(len(m.dr), dtype=np.complex128)
        for sign in (1.0, -1.0):
            col += 0.5 * sign * m.i_minus_dh(m.image(e0 * np.exp(1j * sign * amp * phi), True))
        return np.concatenate([col.real, col.imag])

    col = column()
    ctx.check(row, "interaction-matrix column max|diff|/max", rel(np.asarray(ref["column"]), col), 1e-6)
    if ctx.check_only:
        return []
    one = ctx.result(row, f"numpy {np.__version__} 2 images + 2 extractions", column)
    modes = len(ref["modes"])
    whole = dict(one)
    whole.update(row="scc_calibration", estimate=True,
                 tool=f"numpy {np.__version__} one mode x {modes}",
                 median_ms=one["median_ms"] * modes, min_ms=one["min_ms"] * modes)
    return [one, whole]


def run_correction(d, ctx):
    row = "scc_correction_step"
    m = SccNumpy(d)
    ref = m.ref
    e = fits_complex(d, "aberrated")
    s = fits(d, "solution.fits")  # modes x measurements
    modes = np.asarray(ref["modes"])
    fx, fy, is_sin = modes[:, 0], modes[:, 1], modes[:, 2] == 1
    ex = np.exp(2j * np.pi * np.outer(fx, m.x))  # modes x P (columns, x)
    ey = np.exp(2j * np.pi * np.outer(fy, m.x))  # modes x P (rows, y)
    amp, gain = ref["amplitude_rad"], ref["gain"]
    peak = m.image(m.pupil.astype(np.complex128), False, with_fpm=False).max()
    ctx.check(row, "reference peak", abs(peak / ref["peak"] - 1), 1e-6)

    # The timed step is the same work as our scc_correction_step row: I- at the dark hole from
    # the camera frame, the least-squares product and the DM phase. The frame (our scc_frame
    # row) and the science image are made outside it, as in ours.
    frame = m.image(e, True)

    def step():
        v = m.i_minus_dh(frame)
        y = np.concatenate([v.real, v.imag])
        coeffs = -gain * (s @ y)
        w = np.where(is_sin, -1j * coeffs * amp, coeffs * amp)
        return (ey.T @ (w[:, None] * ex)).real

    # The run's contrast normalisation: the paper's "peak value in the initial
    # non-coronagraphic image" (the aberrated entrance with the plate, no focal mask), computed
    # here from the same field, or the unaberrated peak above.
    initial = m.image(e, False, with_fpm=False).max()
    ctx.check(row, "initial / unaberrated peak",
              abs(initial / peak / ref["initial_over_unaberrated"] - 1), 1e-6)
    norm = initial if ref.get("normalisation", "unaberrated") == "initial" else peak

    dm = step()
    after = m.image(e * np.exp(1j * dm), False) / norm
    ctx.check(row, "DM phase max|diff|/max", rel(fits(d, "dm_phase.fits"), dm), 1e-6)
    ours = fits(d, "after_first.fits")
    ctx.check(row, "corrected image max|diff|/max", rel(ours, after), 1e-6)
    sc = np.asarray(ref["score"])
    mean = after[sc[:, 0], sc[:, 1]].mean()
    ctx.check(row, "dark-hole mean contrast", abs(mean / ref["after_first_score_mean"] - 1), 1e-6)
    ctx.check("scc_frame", "SCC frame max|diff|/max", rel(fits(d, "frame.fits"), frame), 1e-6)
    if ctx.check_only:
        return []
    step_row = ctx.result(row, f"numpy {np.__version__} I- (full FFT), S y ({ctx.threads} thr), DM phase", step)
    frame_row = ctx.result("scc_frame", f"numpy {np.__version__} SCC image (MFTs, fft2, |.|^2)",
                           lambda: m.image(e, True))
    science = ctx.result("scc_science", "science image", lambda: m.image(e, False))
    return [step_row, frame_row, science]


_MEMO = {}


def _all(d, ctx):
    """Every SCC result for folder `d`, computed once: the rows share their timed pieces (and
    a failure: the rows after the first re-raise it instead of recomputing)."""
    if isinstance(_MEMO.get(d), Exception):
        raise _MEMO[d]
    if d not in _MEMO:
        try:
            mode = run_mode(d, ctx)
            corr = run_correction(d, ctx)
        except Exception as e:  # noqa: BLE001 (re-raised, and kept for the other SCC rows)
            _MEMO[d] = e
            raise
        by = {r["row"]: r for r in mode + corr}
        out = [r for r in mode + corr if r["row"] != "scc_science"]
        if not ctx.check_only:
            ref = load_json(d)
            its = int(ref.get("run_iterations", 1))
            before = 2 if ref.get("run_plate", True) else 1
            parts = {"scc_science": before + its, "scc_frame": its, "scc_correction_step": its}

            import scipy.linalg
            unknowns = 949  # the GPI apodizer design's size (our apodizer_design_gpi row)
            rng = np.random.default_rng(1)
            a = rng.standard_normal((unknowns, unknowns))
            sym = a + a.T
            by["setup"] = ctx.result("scc_setup", "setup", lambda: (SccNumpy(d),
                                     scipy.linalg.eigh(sym)))
            by["read"] = ctx.result("scc_read", "read", lambda: fits(d, "solution.fits"))

            def total(key, extra):
                pieces = dict(parts, setup=1, **{extra: 1})
                return sum(by[r][key] * k for r, k in pieces.items())

            tool = (f"numpy {np.__version__}: maps, MFTs, eigh {unknowns}^2; {before + its} "
                    f"science images, {its} x (frame + step)")
            cached = dict(by["scc_correction_step"], row="scc_run_cached", estimate=True,
                          tool=tool + "; solution read",
                          median_ms=total("median_ms", "read"), min_ms=total("min_ms", "read"))
            cold = dict(cached, row="scc_run_cold", tool=tool + "; calibration estimate",
                        median_ms=total("median_ms", "scc_calibration"),
                        min_ms=total("min_ms", "scc_calibration"))
            out += [cold, cached]
        _MEMO[d] = out
    return _MEMO[d]


def _rows(*keys):
    return lambda d, ctx: [r for r in _all(d, ctx) if r["row"] in keys]




ROWS = {
    "scc_calibration_mode": _rows("scc_calibration_mode", "scc_calibration"),
    "scc_correction_step": _rows("scc_correction_step"),
    "scc_frame": _rows("scc_frame"),
    "scc_run_cold": _rows("scc_run_cold"),
    "scc_run_cached": _rows("scc_run_cached"),
}
