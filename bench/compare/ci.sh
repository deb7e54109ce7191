#!/usr/bin/env bash
# CI step of the independent oracles: correctness only, no timing.
#   bash bench/compare/ci.sh SNWFC_BENCH_BINARY      (from the repository root)
# Exports the inputs and our reference outputs of every compared row with the bench tool
# (`snwfc-bench --export DIR`, crate bench/), then runs `run.py --check-only --require-checks`
# in the pinned virtual environment (bench/compare/setup.sh makes it, .ci/run calls setup.sh
# first). Each of the rows below must record its agreement checks and pass them: numpy / pyFFTW
# FFT, the PSF (numpy, pyFFTW, HCIPy), both Shack-Hartmann slope rows, the GPI APLC (numpy,
# HCIPy), the SCC interaction-matrix column, the SCC frame and correction step, the Table 1
# null and the ELT pupil (open area against the analytic value and HCIPy's
# evaluate_supersampled(make_elt_aperture(), grid, 8), 1024 px). The rows
# scc_calibration, scc_run_cold and scc_run_cached are timing estimates built from these pieces
# and have no checks of their own. A disagreement, a crash or a row without checks prints one
# line per failing row, starting with "CI: oracles:", and exits 1; success prints one line with
# the number of checks and the largest relative difference.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
tool="${1:?usage: bench/compare/ci.sh SNWFC_BENCH_BINARY}"
py="$here/.venv/bin/python"
rows=fft_2048_c64,psf_512_in_2048,shwfs_slopes_closed_form,shwfs_slopes_numeric
rows=$rows,aplc_gpi_253_in_1012,scc_calibration_mode,scc_frame,scc_correction_step
rows=$rows,null_table1_airy,elt_pupil_1024_ss8
if [ ! -x "$py" ]; then
    echo "CI: oracles: $py is missing (bash bench/compare/setup.sh makes it)" >&2
    exit 1
fi
ref="$(mktemp -d)"
trap 'rm -rf "$ref"' EXIT
if ! "$tool" --export "$ref/export" >"$ref/export.log" 2>&1; then
    cat "$ref/export.log" >&2
    echo "CI: oracles: the export (snwfc-bench --export) failed" >&2
    exit 1
fi
rc=0
"$py" "$here/run.py" --ref "$ref/export" --rows "$rows" --threads 2 --check-only \
    --require-checks >"$ref/report.json" 2>"$ref/stderr.log" || rc=$?
if [ "$rc" -ne 0 ]; then
    # run.py prints one line per failing row ("bench/compare: ..."); anything else on stderr
    # (a traceback of the driver itself) is shown whole.
    if grep -q '^bench/compare: ' "$ref/stderr.log"; then
        sed -n 's/^bench\/compare: /CI: oracles: /p' "$ref/stderr.log" >&2
    else
        cat "$ref/stderr.log" >&2
        echo "CI: oracles: bench/compare/run.py exited $rc without a row report" >&2
    fi
    exit 1
fi
"$py" - "$ref/report.json" "$rows" <<'PY'
import json, re, sys
report = json.load(open(sys.argv[1]))
rows = sys.argv[2].split(",")
checks = [c for r in rows for c in report["checks"][r]]
worst = max(float(re.match(r".* ([0-9.e+-]+) <= ", c).group(1)) for c in checks)
print(f"CI: oracles: {len(rows)} rows, {len(checks)} agreement checks against numpy/pyFFTW/HCIPy "
      f"passed (largest relative difference {worst:.1e})")
PY
