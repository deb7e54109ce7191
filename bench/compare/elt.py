"""elt_pupil_1024_ss8: the ELT pupil (798 hexagonal segments, central hole, six spiders) binned
on 1024 x 1024 pixels with supersampling 8, one pupil across: HCIPy's
``evaluate_supersampled(make_elt_aperture(), grid, 8)`` on the same grid (in metres, D the
circumscribed diameter of the kept segments), against ours (``pupil::elt``, whose geometry
follows HCIPy's stated dimensions).

Agreement: both bin the same geometry by the fraction of open sub-pixel centres, so they agree
to the sub-pixel quantum (1/64) except where a sub-pixel centre lies within rounding of an edge
(spider and gap edges run along exact sub-pixel lines at some angles), and where the two
geometries differ in rounding of the segment layout; the checks are the open area (1e-4: the
row's issue asks 1e-4 against the analytic area at supersampling >= 8) and the fraction of
pixels that differ by more than one sub-pixel (1e-3).
"""
import numpy as np

from common import fits, load_json

ROW = "elt_pupil_1024_ss8"


def run(d, ctx):
    ref = load_json(d)
    ours = fits(d, "pupil.fits")
    import hcipy

    n, ss, dm = ref["grid"]["n"], ref["supersampling"], ref["diameter_m"]
    grid = hcipy.make_pupil_grid(n, dm)
    aperture = hcipy.make_elt_aperture()

    def hcipy_pupil():
        return hcipy.evaluate_supersampled(aperture, grid, ss)

    theirs = np.asarray(hcipy_pupil()).reshape(n, n)
    area = ours.sum() / n ** 2
    ctx.check(ROW, "open area vs analytic (ours)", abs(area / ref["analytic_area_d2"] - 1), 1e-4,
              "binning error of the edges at supersampling 8")
    ctx.check(ROW, "open area (HCIPy vs ours)", abs(theirs.sum() / ours.sum() - 1), 1e-4,
              "same geometry, same binning; sub-pixel ties only")
    off = float(np.mean(np.abs(theirs - ours) > 1.5 / ss ** 2))
    ctx.check(ROW, "pixels differing by more than one sub-pixel", off, 1e-3,
              "sub-pixel centres within rounding of an edge")
    if ctx.check_only:
        return []
    return [ctx.result(ROW, f"HCIPy {hcipy.__version__} evaluate_supersampled(make_elt_aperture(), grid, 8)",
                       hcipy_pupil, repeats=min(ctx.repeats, 3))]


ROWS = {ROW: run}
