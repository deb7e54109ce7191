"""Bench (not a test): cases per second of ``snwfc.sweep.run`` on a ``LocalCluster`` with two
worker processes against one (at least 1.7x). Each case is the 64-px GPI APLC of the
CLI tests (``apps/tests/common/coronagraph-small.toml``) with its aberration seed swept, run with
``RAYON_NUM_THREADS=1`` (one core per worker); the two cluster sizes alternate, each on a fresh
sweep folder, so that a load change on a shared machine falls on both.

    SNWFC_BIN=target/release/snwfc python/.venv-sweep/bin/python \
        python/benchmarks/sweep_dask.py [--cases 12] [--repeats 2]

Loads ``python/snwfc/sweep.py`` on its own (the compiled extension is not needed).
"""

import argparse
import shutil
import os
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def load_sweep(tmp):
    """``snwfc.sweep`` from a package that holds only it (on the workers' path too)."""
    pkg = tmp / "pkg" / "snwfc"
    pkg.mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    shutil.copy(ROOT / "python/snwfc/sweep.py", pkg / "sweep.py")
    sys.path.insert(0, str(pkg.parent))
    os.environ["PYTHONPATH"] = os.pathsep.join(
        filter(None, [str(pkg.parent), os.environ.get("PYTHONPATH")]))
    import snwfc.sweep

    return snwfc.sweep


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--cases", type=int, default=12)
    ap.add_argument("--repeats", type=int, default=2)
    a = ap.parse_args()
    os.environ.setdefault("SNWFC_BIN", str(ROOT / "target/release/snwfc"))
    tmp = Path(tempfile.mkdtemp(prefix="snwfc-bench-"))
    sweep = load_sweep(tmp)
    from dask.distributed import Client, LocalCluster

    config = ROOT / "apps/tests/common/coronagraph-small.toml"
    spec = tmp / "spec.toml"
    spec.write_text(
        f'experiment = "coronagraph"\nconfig = "{config}"\n'
        f"[seeds]\nkey = \"aberrations.seed\"\n"
        f"range = {{ start = 1, stop = {a.cases}, step = 1 }}\n"
    )
    rates = {1: [], 2: []}
    for r in range(a.repeats):
        for workers in (1, 2):
            with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                              dashboard_address=None) as c, Client(c) as client:
                client.wait_for_workers(workers)
                out = tmp / f"out-{workers}-{r}"
                t0 = time.perf_counter()
                rows = sweep.run(spec, out, client=client)
                dt = time.perf_counter() - t0
            assert len(rows) == a.cases
            rates[workers].append(a.cases / dt)
            print(f"repeat {r}: {workers} worker(s): {a.cases} cases in {dt:.2f} s, "
                  f"{a.cases / dt:.3f} cases/s", flush=True)
    best = {w: max(v) for w, v in rates.items()}
    print(f"best: 1 worker {best[1]:.3f} cases/s, 2 workers {best[2]:.3f} cases/s, "
          f"ratio {best[2] / best[1]:.2f} (cpu count {os.cpu_count()}, load "
          f"{os.getloadavg()[0]:.1f})")


if __name__ == "__main__":
    main()
