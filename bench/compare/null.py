"""null_table1_airy: Table 1's Airy-ring nulling case end to end (paper section 2.1-2.2), as a
plain numpy script would do it: every evaluation of the figure of merit during the phase and
fudge-factor scans is a full 2048^2 image of the pupil with the three sine waves (pupil field,
pad, FFT, |.|^2, normalised by its own on-axis peak), then the before and after images are
written as FITS.

This is an **estimate** and a different algorithm: the time of one image times the number of
evaluations our run made, plus two images and the FITS writes. Ours evaluates each scan step
in microseconds through the Jacobi-Anger expansion (snwfc/src/null.rs), so the ratio measures
the algorithm as much as the code. The agreement check is on the image: the numpy image with
our final anti-speckle equals our `after` image.
"""
import os
import tempfile
import time

import numpy as np

from common import fits, load_json, rel

ROW = "null_table1_airy"


def run(d, ctx):
    ref = load_json(d)
    amp = fits(d, "pupil.fits")
    ours = fits(d, "after.fits")
    g = ref["grid"]
    p, n = g["n"], ref["image_size"]
    x = (np.arange(p) - g["origin"]) * g["pixel_scale"] + ref["origin_offset"]
    off = (n - p) // 2
    pad = np.zeros((n, n), dtype=np.complex128)

    def image(waves):
        phase = np.zeros((p, p))
        for w in waves:
            kx = w["cpa"] * np.cos(w["angle_rad"])
            ky = -w["cpa"] * np.sin(w["angle_rad"])
            phase += w["amplitude"] * np.sin(2 * np.pi * (kx * x[None, :] + ky * x[:, None]) - w["phase"])
        pad[off:off + p, off:off + p] = amp * np.exp(1j * phase)
        img = np.fft.fftshift(np.abs(np.fft.fft2(pad)) ** 2)
        return img / img[n // 2, n // 2]

    after = image(ref["waves"])
    ctx.check(ROW, "after image max|diff|/max", rel(ours, after), 1e-6)
    q = ref["beam_ratio"]
    u, v = ref["nearest_pixel_lambda_d"]
    pix = after[n // 2 + int(round(v * q)), n // 2 + int(round(u * q))]
    # Ours comes from the Jacobi-Anger engine, not from the image: the same number by another
    # exact route (truncated where J_n < 1e-17).
    ctx.check(ROW, "final contrast at the nearest pixel (ours: engine)",
              abs(pix / ref["final_pixel_contrast"] - 1), 1e-6)
    if ctx.check_only:
        return []
    from astropy.io import fits as pyfits

    with tempfile.TemporaryDirectory() as tmp:
        def write():
            for name in ("before.fits", "after.fits"):
                pyfits.writeto(os.path.join(tmp, name), after, overwrite=True)

        def one_image():
            image(ref["waves"])

        evals = ref["evaluations"]
        r_img = ctx.result(ROW, "", one_image)
        t0 = time.perf_counter()
        write()
        t_write = (time.perf_counter() - t0) * 1e3
    factor = evals + 2
    r_img.update(
        tool=f"numpy {np.__version__} image per scan step x {evals} + 2 + FITS",
        median_ms=r_img["median_ms"] * factor + t_write,
        min_ms=r_img["min_ms"] * factor + t_write,
        estimate=True,
    )
    return [r_img]


ROWS = {ROW: run}
