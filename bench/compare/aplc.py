"""aplc_gpi_253_in_1012: one APLC image at the paper's section 3 size (253-px GPI pupil, the
designed apodizer, 5.6 lambda/D occulting disk sampled at 6 per lambda/D, GPI Lyot stop, 1012^2
image), from the exported maps, with the semi-analytic method (Soummer et al. 2007):
E_Lyot = aE - MFT^H[b MFT[aE]], then a zero-padded FFT of the stopped field.

- numpy: the two MFTs as matrix products (BLAS, the same threads as rayon), FFT by pocketfft.
- HCIPy: Apodizer, LyotCoronagraph (which does the same semi-analytic MFTs) and a
  FraunhoferPropagator to the 1012^2 image.
"""
import numpy as np

from common import fits, load_json, rel

ROW = "aplc_gpi_253_in_1012"


def coords(g):
    return (np.arange(g["n"]) - g["origin"]) * g["pixel_scale"]


def setup(d):
    ref = load_json(d)
    g, fg = ref["grid"], ref["fpm_grid"]
    x, u = coords(g), coords(fg)
    a = np.exp(-2j * np.pi * np.outer(u, x))  # M x P
    c = g["pixel_scale"] * fg["pixel_scale"]
    maps = {k: fits(d, k + ".fits") for k in ("pupil", "apodizer", "blocked", "lyot_stop")}
    return ref, a, c, maps


def numpy_image_fn(ref, a, c, maps, with_mask=True):
    p, n = ref["grid"]["n"], ref["image_size"]
    off = (n - p) // 2
    ah, ac = a.conj().T, a.conj()
    apod = maps["pupil"] * maps["apodizer"]
    pad = np.zeros((n, n), dtype=np.complex128)

    def image():
        e = apod.astype(np.complex128)
        if with_mask:
            f = c * (a @ e @ a.T) * maps["blocked"]
            e = e - c * (ah @ f @ ac)
        pad[off:off + p, off:off + p] = e * maps["lyot_stop"]
        return np.fft.fftshift(np.abs(np.fft.fft2(pad)) ** 2) / (n * n)

    return image


def annulus_mean(img, peak, q, r0, r1):
    n = img.shape[0]
    r, c = np.indices(img.shape)
    rad = np.hypot(r - n // 2, c - n // 2) / q
    sel = (rad >= r0) & (rad <= r1)
    return float(np.mean(img[sel] / peak))


def run(d, ctx):
    ref, a, c, maps = setup(d)
    ours = fits(d, "image.fits")
    image = numpy_image_fn(ref, a, c, maps)
    img = image()
    peak = numpy_image_fn(ref, a, c, maps, with_mask=False)().max()
    q = ref["beam_ratio"]  # image pixels per lambda/D
    r0, r1 = ref["annulus_lambda_d"]
    ctx.check(ROW, "reference peak", abs(peak / ref["reference_peak"] - 1), 1e-6)
    ctx.check(ROW, "image max|diff|/max (numpy)", rel(ours, img), 1e-6)
    ctx.check(ROW, "3-20 lambda/D mean contrast (numpy)",
              abs(annulus_mean(img, peak, q, r0, r1) / ref["annulus_mean_contrast"] - 1), 1e-6)

    import hcipy

    p, n = ref["grid"]["n"], ref["image_size"]
    fg = ref["fpm_grid"]
    pg = hcipy.make_pupil_grid(p, p * ref["grid"]["pixel_scale"])
    mg = hcipy.make_uniform_grid([fg["n"], fg["n"]], fg["n"] * fg["pixel_scale"])
    apodizer = hcipy.Apodizer(hcipy.Field(maps["apodizer"].ravel(), pg))
    coro = hcipy.LyotCoronagraph(pg, hcipy.Field(1.0 - maps["blocked"].ravel(), mg),
                                 hcipy.Field(maps["lyot_stop"].ravel(), pg))
    ig = hcipy.make_focal_grid(q=q, num_airy=n / (2 * q))
    prop = hcipy.FraunhoferPropagator(pg, ig)
    wf = hcipy.Wavefront(hcipy.Field(maps["pupil"].ravel().astype(np.complex128), pg), wavelength=1)
    dx2 = ref["grid"]["pixel_scale"] ** 2

    def hcipy_image():
        return prop(coro(apodizer(wf))).power

    h = np.asarray(hcipy_image()).reshape(n, n) / dx2
    ctx.check(ROW, "image max|diff|/max (HCIPy)", rel(ours, h), 1e-6)
    ctx.check(ROW, "3-20 lambda/D mean contrast (HCIPy)",
              abs(annulus_mean(h, peak, q, r0, r1) / ref["annulus_mean_contrast"] - 1), 1e-6)
    if ctx.check_only:
        return []
    return [
        ctx.result(ROW, f"numpy {np.__version__} MFT matmuls ({ctx.threads} thr) + fft2", image),
        ctx.result(ROW, f"HCIPy {hcipy.__version__} LyotCoronagraph + Fraunhofer", hcipy_image),
    ]


ROWS = {ROW: run}
