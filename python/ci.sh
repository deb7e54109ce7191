#!/usr/bin/env bash
# CI of the Python package: the pinned environment (python/.venv from requirements-ci.txt,
# reused when there), the wheel built and installed with the README's one command
# (`pip install ./python`, here without build isolation so the pinned maturin builds it, in
# the workspace's target/ so only pyo3 and this crate compile on top of the test step's
# build), the pytest suite (round trips against target/release/snwfc, HCIPy oracles, bad
# input) and the notebook's script at small sizes. Each part prints its wall time.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
py="${PYTHON:-python3}"
venv="$root/python/.venv"
part() {
    local name="$1" start=$SECONDS
    shift
    "$@"
    echo "CI: python $name took $((SECONDS - start)) s"
}
[ -x "$venv/bin/python" ] || "$py" -m venv "$venv"
# The pinned maturin (the PEP 517 backend calls `maturin` from PATH).
export PATH="$venv/bin:$PATH"
part venv "$venv/bin/python" -m pip install --quiet --disable-pip-version-check \
    --only-binary :all: -r python/requirements-ci.txt
part wheel "$venv/bin/python" -m pip install --quiet --disable-pip-version-check \
    --no-build-isolation --no-deps --force-reinstall ./python
# test_sweep.py runs the cases with the binary the test step built.
part pytest env SNWFC_BIN="$(cd "${CARGO_TARGET_DIR:-target}" && pwd)/release/snwfc" \
    "$venv/bin/python" -m pytest -q python/tests
part notebook-script "$venv/bin/python" examples/notebooks/paper_figures.py --small \
    --out "${CARGO_TARGET_DIR:-target}/notebooks"
