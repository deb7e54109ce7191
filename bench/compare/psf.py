"""psf_512_in_2048: the PSF of the 512-px grey circular pupil (the exported map, supersampled
10x10 by snwfc) at beam ratio 4: zero-pad to 2048^2, FFT, |.|^2, with numpy, pyFFTW and HCIPy's
FraunhoferPropagator. Our image is normalised so that its sum is the pupil's sum of |E|^2
(unitary DFT): numpy and pyFFTW divide by N^2; HCIPy's `power` carries the pupil pixel's area,
so ours = HCIPy power / dx^2."""
import numpy as np

from common import fits, load_json, rel

ROW = "psf_512_in_2048"


def run(d, ctx):
    ref = load_json(d)
    pupil = fits(d, "pupil.fits")
    ours = fits(d, "image.fits")
    p, n = ref["pupil_pixels"], ref["image_size"]
    off = (n - p) // 2
    pad = np.zeros((n, n), dtype=np.complex128)

    def numpy_psf():
        pad[off:off + p, off:off + p] = pupil
        return np.fft.fftshift(np.abs(np.fft.fft2(pad)) ** 2) / (n * n)

    img = numpy_psf()
    peak = ref["peak"]
    ctx.check(ROW, "peak", abs(img.max() / peak - 1), 1e-6)
    ctx.check(ROW, "total", abs(img.sum() / ref["total"] - 1), 1e-6)
    ctx.check(ROW, "image max|diff|/peak (numpy)", rel(ours, img, peak), 1e-6)

    import pyfftw

    inp = pyfftw.zeros_aligned((n, n), dtype="complex128")
    out = pyfftw.empty_aligned((n, n), dtype="complex128")
    plan = pyfftw.FFTW(inp, out, axes=(0, 1), threads=ctx.threads, flags=("FFTW_MEASURE",))
    inp[:] = 0

    def pyfftw_psf():
        inp[off:off + p, off:off + p] = pupil
        plan()
        return np.fft.fftshift(np.abs(out) ** 2) / (n * n)

    ctx.check(ROW, "image max|diff|/peak (pyFFTW)", rel(ours, pyfftw_psf(), peak), 1e-6)

    import hcipy

    pg = hcipy.make_pupil_grid(p, 1)
    fg = hcipy.make_focal_grid(q=ref["beam_ratio"], num_airy=n / (2 * ref["beam_ratio"]))
    prop = hcipy.FraunhoferPropagator(pg, fg)
    wf = hcipy.Wavefront(hcipy.Field(pupil.ravel(), pg), wavelength=1)
    dx2 = (1.0 / p) ** 2

    def hcipy_psf():
        return prop(wf).power

    h = np.asarray(hcipy_psf()).reshape(n, n) / dx2
    ctx.check(ROW, "image max|diff|/peak (HCIPy)", rel(ours, h, peak), 1e-6)
    if ctx.check_only:
        return []
    return [
        ctx.result(ROW, f"numpy {np.__version__} pad, fft2, |.|^2 (1 thread)", numpy_psf),
        ctx.result(ROW, f"pyFFTW {pyfftw.__version__} ({ctx.threads} thr) + numpy |.|^2", pyfftw_psf),
        ctx.result(ROW, f"HCIPy {hcipy.__version__} FraunhoferPropagator power", hcipy_psf),
    ]


ROWS = {ROW: run}
