"""Shared helpers of the comparison scripts: reading what `snwfc-bench --export DIR` wrote,
checking agreement with our numbers before any timing, timing with median and minimum.

Every row module exposes ``ROWS = {key: function}``; ``function(ref_dir, ctx)`` first runs its
agreement checks through ``ctx.check`` (which raises ``Disagreement``), then, unless
``ctx.check_only``, returns a list of timed results made by ``ctx.result``.
"""
import json
import os
import time

import numpy as np


class Disagreement(Exception):
    """Our numbers and the script's differ beyond the stated tolerance."""


def load_json(d, name="ref.json"):
    with open(os.path.join(d, name)) as f:
        return json.load(f)


def fits(d, name):
    """A FITS image written by snwfc (64-bit floats, row 0 first) as a native float64 array."""
    from astropy.io import fits as pyfits

    with pyfits.open(os.path.join(d, name), memmap=False) as h:
        return np.array(h[0].data, dtype=np.float64)


def fits_complex(d, stem):
    return fits(d, stem + "_re.fits") + 1j * fits(d, stem + "_im.fits")


def rel(ours, theirs, scale=None):
    """max |ours - theirs| / scale (default: max |ours|)."""
    ours = np.asarray(ours)
    theirs = np.asarray(theirs)
    s = np.max(np.abs(ours)) if scale is None else scale
    return float(np.max(np.abs(ours - theirs)) / s)


def timed(f, repeats):
    """Warm-up call, then `repeats` timed calls: (median ms, min ms)."""
    f()
    t = []
    for _ in range(repeats):
        s = time.perf_counter()
        f()
        t.append((time.perf_counter() - s) * 1e3)
    t.sort()
    return t[len(t) // 2], t[0]


class Context:
    def __init__(self, repeats, threads, check_only):
        self.repeats = repeats
        self.threads = threads
        self.check_only = check_only
        self.checks = {}

    def check(self, row, what, err, tol, reason="identical math, rounding only"):
        """Records `what` (a relative error `err`) for `row`; raises if it exceeds `tol`."""
        line = f"{what} {err:.1e} <= {tol:.0e} ({reason})"
        if not (err <= tol):  # also catches NaN
            raise Disagreement(f"{row}: {what}: relative difference {err:.3e} exceeds {tol:.0e}")
        self.checks.setdefault(row, []).append(line)

    def result(self, row, tool, f, repeats=None, estimate_factor=None, tool_note=""):
        """Times `f`; with `estimate_factor` the reported time is the timed one times it."""
        reps = repeats or self.repeats
        med, mn = timed(f, reps)
        out = {
            "row": row,
            "tool": tool + tool_note,
            "median_ms": med,
            "min_ms": mn,
            "repeats": reps,
            "estimate": False,
            "agreement": "; ".join(self.checks.get(row, [])),
        }
        if estimate_factor is not None:
            out["median_ms"] *= estimate_factor
            out["min_ms"] *= estimate_factor
            out["estimate"] = True
        return out


def np_version():
    return np.__version__
