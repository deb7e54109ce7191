"""Driver of the comparison: `python bench/compare/run.py --ref DIR [--rows a,b] [--repeats N]
[--threads T] [--check-only]`, where DIR was written by `snwfc bench --export DIR`.

For each row: the agreement checks first (the script's numbers against ours, tolerances in
each module); a row that disagrees is not timed and is listed under "failures" (one line on
stderr too). Prints one JSON report on stdout; exits 3 if any row disagreed, 0 otherwise.
"""
import argparse
import json
import os
import platform
import sys

here = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, here)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--ref", required=True)
    ap.add_argument("--rows", default="")
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--threads", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--check-only", action="store_true")
    a = ap.parse_args()
    # BLAS (numpy matmul) gets the same threads as pyFFTW and rayon; set before numpy loads.
    for v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "NUMEXPR_NUM_THREADS"):
        os.environ[v] = str(a.threads)
    import common
    import fft, psf, shwfs, aplc, scc, null

    rows = {}
    for m in (fft, psf, shwfs, aplc, scc, null):
        rows.update(m.ROWS)
    wanted = [r for r in a.rows.split(",") if r] or list(rows)
    ctx = common.Context(max(1, a.repeats), max(1, a.threads), a.check_only)
    results, failures = [], []
    for key in wanted:
        if key not in rows:
            failures.append(f"{key}: no comparison script for this row")
            continue
        d = os.path.join(a.ref, "scc" if key.startswith("scc_") else key)
        try:
            results.extend(rows[key](d, ctx))
        except common.Disagreement as e:
            failures.append(f"agreement check failed, not timed: {e}")
            print(f"bench/compare: agreement check failed, not timed: {e}", file=sys.stderr)
    versions = {}
    for name in ("numpy", "scipy", "hcipy", "pyfftw", "astropy"):
        try:
            versions[name] = __import__(name).__version__
        except ImportError:
            versions[name] = "missing"
    report = {
        "python": f"{platform.python_implementation()} {platform.python_version()}",
        "packages": versions,
        "threads": ctx.threads,
        "rows": results,
        "failures": failures,
        "checks": ctx.checks,
    }
    json.dump(report, sys.stdout, indent=1)
    print()
    return 3 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
