"""Driver of the comparison: `python bench/compare/run.py --ref DIR [--rows a,b] [--repeats N]
[--threads T] [--check-only [--require-checks]]`, where DIR was written by
`snwfc-bench --export DIR`.

For each row: the agreement checks first (the script's numbers against ours, tolerances in
each module); a row that disagrees is not timed and is listed under "failures" (one line on
stderr too). A row whose script raises anything else (a missing or unreadable export, a shape
mismatch) is listed the same way as "crashed". With `--require-checks` (CI), a wanted row that
recorded no agreement check at all is a failure too, so a script that silently stops checking
cannot pass. Prints one JSON report on stdout; exits 4 if any row crashed, else 3 if any row
disagreed (or recorded no check), 0 otherwise.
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
    ap.add_argument("--require-checks", action="store_true")
    a = ap.parse_args()
    # BLAS (numpy matmul) gets the same threads as pyFFTW and rayon; set before numpy loads.
    for v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "NUMEXPR_NUM_THREADS"):
        os.environ[v] = str(a.threads)
    import common
    import fft, psf, shwfs, aplc, scc, null, elt

    rows = {}
    for m in (fft, psf, shwfs, aplc, scc, null, elt):
        rows.update(m.ROWS)
    wanted = [r for r in a.rows.split(",") if r] or list(rows)
    ctx = common.Context(max(1, a.repeats), max(1, a.threads), a.check_only)
    results, failures = [], []
    crashed = False

    def fail(line):
        failures.append(line)
        print(f"bench/compare: {line}", file=sys.stderr)

    for key in wanted:
        if key not in rows:
            fail(f"{key}: no comparison script for this row")
            continue
        d = os.path.join(a.ref, "scc" if key.startswith("scc_") else key)
        try:
            results.extend(rows[key](d, ctx))
        except common.Disagreement as e:
            # The SCC rows share one script: name the row too when the check was another's.
            shared = "" if str(e).startswith(f"{key}:") else f" (row {key} shares that script)"
            fail(f"agreement check failed, not timed: {e}{shared}")
            continue
        except Exception as e:  # noqa: BLE001 (any other error of a row's script is reported)
            crashed = True
            fail(f"{key}: crashed: {type(e).__name__}: {e}")
            continue
        if a.require_checks and not ctx.checks.get(key):
            fail(f"{key}: recorded no agreement check (--require-checks)")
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
    return 4 if crashed else 3 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
