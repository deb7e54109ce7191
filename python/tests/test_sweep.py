"""``snwfc.sweep`` on a real ``dask.distributed.LocalCluster`` (two worker processes).

The module is loaded on its own (a temporary package ``snwfc`` holding only ``sweep.py``, put
first on ``sys.path`` and on the workers' ``PYTHONPATH``), so these tests need the ``snwfc``
binary (``$SNWFC_BIN``, else ``target/release/snwfc``) and the packages of
``python/requirements-sweep.txt``, not the compiled extension of ``python/snwfc/__init__.py``.

Checks: the table of the Dask run is the serial run's, byte for byte (CSV and Parquet); a
worker killed while it runs a case loses no case (Dask reschedules its task); the Parquet
file reads back as the CSV's table.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
BIN = os.environ.get("SNWFC_BIN") or str(ROOT / "target" / "release" / "snwfc")

# A spec of cases of a second or so each (the 64-px GPI APLC of the CLI tests with its
# aberrations): long enough that a worker can be killed in the middle of one.
SPEC = """
experiment = "coronagraph"
config = "{config}"
metrics = ["mean_contrast_5_15_aberrated"]

[[parameter]]
key = "aberrations.phase_rms_nm"
values = [10.0, 20.0]

[seeds]
key = "aberrations.seed"
range = {{ start = 1, stop = 3, step = 1 }}
"""


@pytest.fixture(scope="module")
def sweep(tmp_path_factory):
    """``snwfc.sweep`` imported from a package that holds nothing else."""
    if not Path(BIN).is_file():
        pytest.skip(f"no snwfc binary at {BIN} (cargo build --release -p apps)")
    pkg = tmp_path_factory.mktemp("pkg")
    (pkg / "snwfc").mkdir()
    (pkg / "snwfc" / "__init__.py").write_text("")
    shutil.copy(ROOT / "python" / "snwfc" / "sweep.py", pkg / "snwfc" / "sweep.py")
    saved = sys.modules.pop("snwfc", None)
    sys.path.insert(0, str(pkg))
    old = os.environ.get("PYTHONPATH")
    os.environ["PYTHONPATH"] = os.pathsep.join(filter(None, [str(pkg), old]))
    os.environ["SNWFC_BIN"] = BIN
    import snwfc.sweep as module

    yield module
    sys.path.remove(str(pkg))
    sys.modules.pop("snwfc.sweep", None)
    sys.modules.pop("snwfc", None)
    if saved is not None:
        sys.modules["snwfc"] = saved
    if old is None:
        os.environ.pop("PYTHONPATH", None)
    else:
        os.environ["PYTHONPATH"] = old


@pytest.fixture(scope="module")
def spec(tmp_path_factory):
    d = tmp_path_factory.mktemp("spec")
    config = ROOT / "apps" / "tests" / "common" / "coronagraph-small.toml"
    p = d / "spec.toml"
    p.write_text(SPEC.format(config=config))
    return p


@pytest.fixture(scope="module")
def serial(spec, tmp_path_factory):
    """The serial CLI run's folder."""
    out = tmp_path_factory.mktemp("serial")
    subprocess.run([BIN, "sweep", "--quiet", "--spec", str(spec), "--out", str(out)], check=True)
    return out


def cluster():
    from dask.distributed import Client, LocalCluster

    c = LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                     dashboard_address=None)
    return c, Client(c)


def test_the_dask_table_is_the_serial_table(sweep, spec, serial, tmp_path):
    c, client = cluster()
    try:
        rows = sweep.run(spec, tmp_path / "dask", client=client)
    finally:
        client.close()
        c.close()
    assert len(rows) == 6
    for name in ["results.csv", "results.parquet", "groups.csv"]:
        assert (tmp_path / "dask" / name).read_bytes() == (serial / name).read_bytes(), name
    assert rows == sweep.read_table(serial / "results.csv")


def test_a_worker_killed_mid_sweep_loses_no_case(sweep, spec, serial, tmp_path):
    """The worker busy with a case is killed (SIGKILL) after the first case finished; its
    task is rescheduled and every case lands in the table."""
    from dask.distributed import as_completed

    out = tmp_path / "killed"
    todo = [c["hash"] for c in sweep.cases(spec, out)]
    c, client = cluster()
    try:
        futures = client.map(sweep.run_case, [str(spec)] * len(todo), [str(out)] * len(todo),
                             todo, pure=False)
        done = as_completed(futures)
        next(done)
        pids = client.run(os.getpid)
        killed = None
        # No wall-clock deadline (a loaded machine can take any time): the wait ends when a
        # worker is busy or when every case is done (then the assert below fails).
        while killed is None and not all(f.done() for f in futures):
            busy = [w for w, keys in client.processing().items() if keys]
            if busy:
                killed = pids[busy[0]]
                os.kill(killed, signal.SIGKILL)
            else:
                time.sleep(0.05)
        assert killed is not None, "no worker was busy"
        assert sorted(client.gather(futures)) == sorted(todo)
    finally:
        client.close()
        c.close()
    sweep.merge(out)
    assert (out / "results.csv").read_bytes() == (serial / "results.csv").read_bytes()


def test_the_parquet_table_reads_as_the_csv(sweep, serial):
    pq = pytest.importorskip("pyarrow.parquet")
    t = pq.read_table(serial / "results.parquet").to_pylist()
    rows = sweep.read_table(serial / "results.csv")
    assert [list(r) for r in t] == [list(r) for r in rows]
    for a, b in zip(t, rows):
        assert a == b


def test_bad_spec_raises_value_error_with_the_cli_line(sweep, tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text('experiment = "psf"\n[[parameter]]\nkey = "beam_ratio"\nvalues = []\n')
    with pytest.raises(ValueError, match=r"parameter\[0\] \(beam_ratio\): values is empty"):
        sweep.run(p, tmp_path / "out")
