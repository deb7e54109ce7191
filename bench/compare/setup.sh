#!/usr/bin/env bash
# Creates bench/compare/.venv with the pinned numpy, scipy, HCIPy, pyFFTW and astropy of
# requirements.txt. Idempotent: an existing environment is reused and only brought up to the
# pins. Needs python3 (3.11: the pins are resolved for it) with the venv module and access to
# PyPI. Wheels only (`--only-binary :all:`): every pin has a manylinux wheel for CPython 3.11
# x86_64, so nothing is compiled (25 s on a fresh 2-core machine; 5 s CPU when already there).
#   bash bench/compare/setup.sh            # then: snwfc-bench --compare
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
py="${PYTHON:-python3}"
if [ ! -x "$here/.venv/bin/python" ]; then
    "$py" -m venv "$here/.venv"
fi
"$here/.venv/bin/python" -m pip install --quiet --disable-pip-version-check \
    --only-binary :all: -r "$here/requirements.txt"
"$here/.venv/bin/python" - <<'PY'
import numpy, scipy, hcipy, pyfftw, astropy
print("bench/compare/.venv ready: numpy", numpy.__version__, "scipy", scipy.__version__,
      "hcipy", hcipy.__version__, "pyfftw", pyfftw.__version__, "astropy", astropy.__version__)
PY
