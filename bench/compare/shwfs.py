"""The 29x29 Shack-Hartmann slopes of the bench's two sine waves, in numpy.

- shwfs_slopes_closed_form: eq. 4 closed form, the wave's gradient at each used subaperture's
  centre times sinc(pi kx d) sinc(pi ky d) (wfs/src/shack_hartmann.rs), vectorised over the
  used subapertures.
- shwfs_slopes_numeric: the difference of the opposite edge integrals (Simpson, 16 intervals
  per subaperture side) of the exported phase sampled on the edge lattice, over the area.

HCIPy's ShackHartmannWavefrontSensor images the spots and centroids them: different work
(a lenslet-imaging model, which snwfc's lab loop has separately), so it is not compared here.
"""
import numpy as np

from common import fits, load_json, rel


def closed_form(ref):
    d = ref["subaperture_side"]
    xy = np.asarray(ref["centres"])
    shift = ref["set"]["shift"]
    x, y = xy[:, 0] + shift, xy[:, 1] + shift
    waves = ref["set"]["waves"]

    def slopes():
        sx = np.zeros(len(x))
        sy = np.zeros(len(x))
        for w in waves:
            kx = w["cpa"] * np.cos(w["angle_rad"])
            ky = -w["cpa"] * np.sin(w["angle_rad"])
            factor = np.sinc(kx * d) * np.sinc(ky * d)  # np.sinc(t) = sin(pi t) / (pi t)
            c = w["amplitude"] * np.cos(2 * np.pi * (kx * x + ky * y) - w["phase"]) * 2 * np.pi
            sx += c * kx * factor
            sy += c * ky * factor
        return sx, sy

    return slopes


def run_closed(d, ctx):
    ref = load_json(d)
    return check_and_time(ctx, "shwfs_slopes_closed_form", ref, closed_form(ref), "vectorised closed form")


def check_and_time(ctx, row, ref, slopes, how):
    """Checks `slopes()` against our slopes in `ref` (row `row`), then times it unless check-only."""
    sx, sy = slopes()
    ours = np.concatenate([ref["sx"], ref["sy"]])
    ctx.check(row, "slopes max|diff|/max", rel(ours, np.concatenate([sx, sy])), 1e-6)
    if ctx.check_only:
        return []
    return [ctx.result(row, f"numpy {np.__version__} {how}", slopes, repeats=max(ctx.repeats, 50))]


def simpson(m):
    w = np.where(np.arange(m + 1) % 2 == 1, 4.0 / 3.0, 2.0 / 3.0)
    w[0] = w[-1] = 1.0 / 3.0
    return w


def run_numeric(d, ctx):
    ref = load_json(d)
    phase = fits(d, "phase.fits")
    m, n = ref["intervals"], ref["n_across"]
    used = np.asarray(ref["used"])
    r0, c0 = used[:, 0] * m, used[:, 1] * m
    k = np.arange(m + 1)
    w = simpson(m)
    scale = n / m
    rk = r0[:, None] + k[None, :]
    ck = c0[:, None] + k[None, :]

    def slopes():
        sx = (phase[rk, (c0 + m)[:, None]] - phase[rk, c0[:, None]]) @ w
        sy = (phase[(r0 + m)[:, None], ck] - phase[r0[:, None], ck]) @ w
        return sx * scale, sy * scale

    return check_and_time(ctx, "shwfs_slopes_numeric", ref, slopes, "fancy-indexed edge integrals")


ROWS = {"shwfs_slopes_closed_form": run_closed, "shwfs_slopes_numeric": run_numeric}
