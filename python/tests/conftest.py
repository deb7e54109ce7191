"""Shared fixtures: the `snwfc` binary the round trips compare against (built by
`cargo build --release -p apps`, or `cargo test --release --workspace`; SNWFC_BIN overrides)."""
import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def snwfc_bin():
    target = os.environ.get("CARGO_TARGET_DIR", str(ROOT / "target"))
    path = pathlib.Path(os.environ.get("SNWFC_BIN", pathlib.Path(target) / "release" / "snwfc"))
    if not path.exists():
        pytest.fail(f"the snwfc binary is missing at {path}: cargo build --release -p apps")
    return path


def run_cli(binary, *args):
    """Runs the binary; returns (exit code, stdout, stderr)."""
    p = subprocess.run([str(binary), *map(str, args)], capture_output=True, text=True)
    return p.returncode, p.stdout, p.stderr
