"""Parameter sweeps on a Dask cluster.

``run(spec, out, client=...)`` hands the cases of a sweep spec (the TOML that ``snwfc sweep``
reads; README section "Sweeps") to a ``dask.distributed`` client, one task per case. Each task
runs that one case through the ``snwfc`` binary (``snwfc sweep --spec F --out DIR --case
HASH``), so the workers need the binary and a folder they share with the caller (a cluster's
shared file system), not this package's compiled extension. A task whose worker dies is
retried by Dask on another worker (``distributed.scheduler.allowed-failures``), and a case
whose folder is already complete is not run again, so a lost worker loses no case. When every
case is done, ``snwfc sweep merge`` writes the table, the same bytes as the serial
``snwfc sweep --spec F --out DIR`` (``results.csv``, ``results.parquet``).

dask-jobqueue's ``SLURMCluster`` and ``PBSCluster`` give a client the same way::

    from dask.distributed import Client
    from dask_jobqueue import SLURMCluster
    cluster = SLURMCluster(cores=1, memory="4GB", walltime="01:00:00")
    cluster.scale(jobs=20)
    table = snwfc.sweep.run("configs/sweeps/scc-models.toml", "/scratch/scc-models",
                            client=Client(cluster))

The binary is ``binary=``, else ``$SNWFC_BIN``, else ``snwfc`` on ``PATH`` (resolved on each
worker).
"""

from __future__ import annotations

import csv
import json
import os
import shutil
import subprocess
from pathlib import Path

__all__ = ["binary_path", "cases", "run", "run_case", "merge", "read_table"]


def binary_path(binary: str | os.PathLike | None = None) -> str:
    """The ``snwfc`` binary: ``binary``, else ``$SNWFC_BIN``, else ``snwfc`` on ``PATH``."""
    if binary is not None:
        return os.fspath(binary)
    env = os.environ.get("SNWFC_BIN")
    if env:
        return env
    found = shutil.which("snwfc")
    if found is None:
        raise FileNotFoundError(
            "the snwfc binary: pass binary=, set SNWFC_BIN or put snwfc on PATH"
        )
    return found


def _call(args: list[str], env: dict[str, str] | None = None) -> str:
    """Runs ``snwfc`` with ``args``; a failure raises with its one-line message."""
    p = subprocess.run(args, capture_output=True, text=True, env=env)
    if p.returncode == 2:
        raise ValueError(p.stderr.strip().removeprefix("snwfc: error: "))
    if p.returncode != 0:
        raise RuntimeError(
            f"{' '.join(args)} exited with {p.returncode}: {p.stderr.strip()}"
        )
    return p.stdout


def cases(spec, out, binary=None) -> list[dict]:
    """The cases of ``spec`` (``case``, ``hash``, ``done`` in ``out``, ``parameters``)."""
    b = binary_path(binary)
    text = _call([b, "sweep", "--spec", os.fspath(spec), "--out", os.fspath(out), "--list"])
    return [json.loads(line) for line in text.splitlines() if line.strip()]


def run_case(spec, out, case_hash: str, binary=None, threads: int | None = 1) -> str:
    """Runs one case (a Dask task); returns its hash. ``threads`` sets ``RAYON_NUM_THREADS``
    of the run (one core per case by default, so that a worker per core fills a node)."""
    env = dict(os.environ)
    if threads is not None:
        env["RAYON_NUM_THREADS"] = str(threads)
    b = binary_path(binary)
    _call(
        [b, "sweep", "--quiet", "--spec", os.fspath(spec), "--out", os.fspath(out),
         "--case", case_hash],
        env=env,
    )
    return case_hash


def merge(out, binary=None) -> Path:
    """Writes the table of the sweep folder ``out`` (every case must be done); its CSV path."""
    out = Path(out)
    _call([binary_path(binary), "sweep", "merge", "--quiet", os.fspath(out)])
    return out / "results.csv"


def read_table(path) -> list[dict]:
    """The rows of a ``results.csv`` as dicts (numbers as ``float``/``int``, text as ``str``;
    ``pandas.read_csv`` or ``pandas.read_parquet`` read the same table)."""

    def value(s: str):
        if s == "":
            return None
        for t in (int, float):
            try:
                return t(s)
            except ValueError:
                pass
        return s

    with open(path, newline="") as f:
        return [{k: value(v) for k, v in row.items()} for row in csv.DictReader(f)]


def run(spec, out, client=None, binary=None, threads: int | None = 1, retries: int = 2):
    """Runs the sweep ``spec`` into the folder ``out`` and returns its table (list of dicts).

    With a ``dask.distributed`` ``client``, each missing case is one task (``retries`` more
    tries on an error raised by the run; a dead worker's tasks are rescheduled by Dask
    itself); without, the cases run here one after the other. Cases already done in ``out``
    are not rerun. ``spec`` and ``out`` must be paths the workers see.
    """
    spec = os.path.abspath(os.fspath(spec))
    out = os.path.abspath(os.fspath(out))
    todo = [c["hash"] for c in cases(spec, out, binary) if not c["done"]]
    if client is None:
        for h in todo:
            run_case(spec, out, h, binary, threads)
    else:
        futures = client.map(
            run_case,
            [spec] * len(todo),
            [out] * len(todo),
            todo,
            binary=binary,
            threads=threads,
            pure=False,
            retries=retries,
            key=[f"snwfc-case-{h}" for h in todo],
        )
        client.gather(futures)
    return read_table(merge(out, binary))
