"""fft_2048_c64: the full 2D FFT of a 2048^2 complex128 field with our normalisation and phase
factors (optics-core's FftPropagator: F = dx du sum E exp(-2 pi i (u x + v y)), pixel centres
from the grids), with numpy.fft (pocketfft, one thread) and with pyFFTW (FFTW_MEASURE, the same
threads as rayon)."""
import numpy as np

from common import load_json, rel


def check_field(n):
    """The integer formula of bench/src/compare/export.rs `fft_check_field`."""
    r, c = np.indices((n, n), dtype=np.int64)
    k = (r * r * 7 + c * 13 + r * c * 3) % 1009
    theta = 2.0 * np.pi * k / 1009.0
    amp = 1.0 + 0.5 * np.sin(0.01 * (r + 2 * c))
    return amp * (np.cos(theta) + 1j * np.sin(theta))


def factors(ref):
    """Input factor a (per padded index) and output factor b (per focal index, with the
    sqrt(dx du) normalisation), as in optics-core/src/fft/."""
    n = ref["n"]
    g, f = ref["grid"], ref["focal"]
    dx, du = g["pixel_scale"], f["pixel_scale"]
    h = n // 2
    j = np.arange(n)
    a = np.exp(2j * np.pi * h * j / n)
    p0 = g["origin"]  # the pupil fills the grid: no padding offset
    b = np.sqrt(dx * du) * np.exp(2j * np.pi * (j - h) * p0 / n)
    return np.outer(a, a), np.outer(b, b)


def run(d, ctx):
    ref = load_json(d)
    n = ref["n"]
    aa, bb = factors(ref)
    e = check_field(n)

    def numpy_fft():
        return bb * np.fft.fft2(e * aa)

    f = numpy_fft()
    s = np.array(ref["samples"])
    rows, cols = s[:, 0].astype(int), s[:, 1].astype(int)
    ours = s[:, 2] + 1j * s[:, 3]
    scale = ref["max_abs"]
    ctx.check("fft_2048_c64", "64 samples (numpy)", rel(ours, f[rows, cols], scale), 1e-6)
    ctx.check("fft_2048_c64", "power", abs(np.sum(np.abs(f) ** 2) / ref["power"] - 1), 1e-6)

    import pyfftw

    inp = pyfftw.empty_aligned((n, n), dtype="complex128")
    out = pyfftw.empty_aligned((n, n), dtype="complex128")
    plan = pyfftw.FFTW(inp, out, axes=(0, 1), threads=ctx.threads, flags=("FFTW_MEASURE",))

    def pyfftw_fft():
        np.multiply(e, aa, out=inp)
        plan()
        np.multiply(out, bb, out=out)
        return out

    g = pyfftw_fft()
    ctx.check("fft_2048_c64", "64 samples (pyFFTW)", rel(ours, g[rows, cols], scale), 1e-6)
    if ctx.check_only:
        return []
    return [
        ctx.result("fft_2048_c64", f"numpy {np.__version__} fft2 (1 thread) + phase factors", numpy_fft),
        ctx.result("fft_2048_c64", f"pyFFTW {pyfftw.__version__} ({ctx.threads} thr) + numpy phase factors", pyfftw_fft),
    ]


ROWS = {"fft_2048_c64": run}
