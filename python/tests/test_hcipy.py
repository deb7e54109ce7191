"""Physics checks against HCIPy 0.7.1 computed in the test (the correctness oracle of
bench/compare/): the PSF of the `psf` experiment (grey circular pupil with a sine wave of
eq. 5) and the image of a GPI APLC built from a `coronagraph` config, each equal to HCIPy's
FraunhoferPropagator (and LyotCoronagraph) on the same pupil maps to 1e-6 of the peak (the
bench's tolerance: both are double-precision DFTs of the same samples; HCIPy's `power`
carries the pupil pixel's area, so ours = power / dx^2)."""
import numpy as np
import pytest

import snwfc

hcipy = pytest.importorskip("hcipy")


def rel(ours, theirs, scale=None):
    s = np.max(np.abs(ours)) if scale is None else scale
    return float(np.max(np.abs(ours - theirs)) / s)


def test_psf_with_a_sine_wave_equals_hcipy():
    n, q, ss, wl = 256, 4.0, 4, 655e-9
    wave = {"amplitude_rad": 0.1, "angle_deg": 10.0, "cpa": 12.0, "phase_rad": 0.3}
    r = snwfc.psf(None, {"image_size": n, "beam_ratio": q, "supersampling": ss,
                         "wavelength_m": wl, "sine_waves": [wave]})
    p = int(round(n / q))
    grid = snwfc.Grid.pupil_across(p)
    pupil = snwfc.circular_pupil(grid, ss)
    phase = snwfc.sine_phase([snwfc.SineWave(0.1, 10.0, 12.0, 0.3)], grid)
    field = pupil * np.exp(1j * phase)
    pg = hcipy.make_pupil_grid(p, 1)
    fg = hcipy.make_focal_grid(q=q, num_airy=n / (2 * q))
    prop = hcipy.FraunhoferPropagator(pg, fg)
    wf = hcipy.Wavefront(hcipy.Field(field.ravel(), pg), wavelength=1)
    h = np.asarray(prop(wf).power).reshape(n, n) * p * p
    ours = r.images["psf"]
    assert rel(ours, h, r.summary["peak"]) < 1e-6
    # The library path (Wavefront -> fraunhofer operator) gives the same image.
    op = snwfc.fraunhofer(grid, snwfc.Grid.focal(n, 1.0 / q), wl)
    lib = op.forward(snwfc.Wavefront(field.astype(complex), grid, wl)).intensity()
    assert rel(lib, h, r.summary["peak"]) < 1e-6


def test_aplc_image_equals_hcipy():
    c = snwfc.Coronagraph.from_config(None, {"pupil_pixels": 64, "image_size": 256,
                                             "supersampling": 2})
    maps = c.maps()
    g, fg = c.grid, c.focal_mask_grid
    wf = c.entrance()
    ours = c.image(wf)
    p, n = g.n, ours.shape[0]
    q = n * g.pixel_scale  # image pixels per lambda/D (one pupil across p pixels)
    pg = hcipy.make_pupil_grid(p, p * g.pixel_scale)
    mg = hcipy.make_uniform_grid([fg.n, fg.n], fg.n * fg.pixel_scale)
    apodizer = hcipy.Apodizer(hcipy.Field(maps["apodizer"].ravel(), pg))
    coro = hcipy.LyotCoronagraph(pg, hcipy.Field(1.0 - maps["blocked"].ravel(), mg),
                                 hcipy.Field(maps["lyot_stop"].ravel(), pg))
    ig = hcipy.make_focal_grid(q=q, num_airy=n / (2 * q))
    prop = hcipy.FraunhoferPropagator(pg, ig)
    hw = hcipy.Wavefront(hcipy.Field(c.pupil.ravel().astype(np.complex128), pg), wavelength=1)
    h = np.asarray(prop(coro(apodizer(hw))).power).reshape(n, n) / g.pixel_scale ** 2
    assert rel(ours, h) < 1e-6
    # The contrast's reference: HCIPy's image without the focal mask.
    lyot = hcipy.Field(maps["lyot_stop"].ravel(), pg)
    hn = np.asarray(prop(hcipy.Wavefront(apodizer(hw).electric_field * lyot, wavelength=1)).power)
    hn = hn.reshape(n, n) / g.pixel_scale ** 2
    assert abs(c.reference_peak() / hn.max() - 1) < 1e-6
