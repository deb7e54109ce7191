"""The Python call's overhead over the Rust time (a bench, not a test): for a PSF and for
an SCC run (configs/scc-small.toml with its calibration cached in the run's folder: setup,
the correction loop's steps and the final images), the same in-memory run timed in Rust alone (`_snwfc.bench_rust`: the CLI's path, no
Python object made) and through `snwfc.run` (config text, GIL release, the summary parsed,
the images moved into numpy), interleaved, `--rounds` rounds of `--repeat` calls each; prints
the medians and the overhead in percent. Then one SCC correction step (`SccController.step`:
`I-` from a frame, least squares, DM command, the numpy frame and DM borrowed without a copy)
at the paper's size (the `scc` preset; its calibration is computed once, about a minute),
timed from Python against the same steps timed in Rust alone (`SccController.bench_step`).

    python python/bench/overhead.py --rounds 7
"""
import argparse
import pathlib
import statistics
import tempfile
import time

import snwfc
from snwfc import _snwfc

ROOT = pathlib.Path(__file__).resolve().parents[2]


def case_psf():
    text = snwfc.preset("psf")
    overrides = {"image_size": 1024, "beam_ratio": 4.0, "supersampling": 4,
                 "sine_waves": [{"amplitude_rad": 0.1, "angle_deg": 10.0, "cpa": 12.0,
                                 "phase_rad": 0.3}]}
    return "psf", text, overrides


def case_scc():
    text = (ROOT / "configs" / "scc-small.toml").read_text()
    return "scc", text, None


def measure(name, text, overrides, rounds, repeat, out):
    merged = _merged_text(text, snwfc._set_strings(overrides))
    cfg = pathlib.Path(out) / f"{name}.toml"
    cfg.write_text(merged)
    snwfc.run(name, cfg, out=out)  # warm-up (and the SCC calibration cache in `out`)
    rust, python = [], []

    inside = []  # per call: (Python wall time, the Rust run's wall time inside that call)

    def py_time():
        start = time.perf_counter()
        for _ in range(repeat):
            t0 = time.perf_counter()
            r = snwfc.run(name, cfg, out=out)
            inside.append((time.perf_counter() - t0, r.rust_seconds))
        return (time.perf_counter() - start) / repeat

    for i in range(rounds):  # interleaved, the order alternating (ABBA): no drift bias
        if i % 2:
            python.append(py_time())
            rust.append(_snwfc.bench_rust(name, merged, repeat, out))
        else:
            rust.append(_snwfc.bench_rust(name, merged, repeat, out))
            python.append(py_time())
    # The same call's split: immune to the machine's load drifting between calls.
    same_call = statistics.median((p - r) / r for p, r in inside)
    print(f"{name}: binding's share of each call (Python wall - Rust wall inside it) / Rust: "
          f"median {100 * same_call:+.3f} % over {len(inside)} calls; max "
          f"{1e3 * max(p - r for p, r in inside):.3f} ms")
    return statistics.median(rust), statistics.median(python)


def measure_step(config, rounds, repeat, out):
    """Medians (Rust alone, through Python) of one correction step's seconds."""
    ctrl = snwfc.SccController.from_config(config, cache_dir=pathlib.Path(out) / "cache")
    dm = ctrl.flat_dm()
    frame = ctrl.frame(dm, 1)
    ctrl.step(frame, dm.copy())  # warm-up

    inside = []  # per call: (Python wall time, the step's Rust wall time inside that call)

    def py_time():
        d = dm.copy()
        start = time.perf_counter()
        for _ in range(repeat):
            t0 = time.perf_counter()
            ctrl.step(frame, d)
            inside.append((time.perf_counter() - t0, ctrl.last_step_seconds))
        return (time.perf_counter() - start) / repeat

    rust, python = [], []
    for i in range(rounds):  # interleaved, ABBA
        if i % 2:
            python.append(py_time())
            rust.append(ctrl.bench_step(frame, dm, repeat))
        else:
            rust.append(ctrl.bench_step(frame, dm, repeat))
            python.append(py_time())
    same_call = statistics.median((p - r) / r for p, r in inside)
    print(f"scc step: binding's share of each call (Python wall - Rust wall inside it) / Rust: "
          f"median {100 * same_call:+.3f} % over {len(inside)} calls; max "
          f"{1e3 * max(p - r for p, r in inside):.3f} ms")
    return statistics.median(rust), statistics.median(python)


def _merged_text(text, sets):
    """`text` with the `key=value` overrides appended as TOML (top-level or dotted keys)."""
    import json
    import tomllib

    table = tomllib.loads(text)
    for s in sets:
        key, value = s.split("=", 1)
        v = tomllib.loads(f"v = {value}")["v"]
        t = table
        parts = key.split(".")
        for p in parts[:-1]:
            t = t.setdefault(p, {})
        t[parts[-1]] = v
    return _snwfc.toml_from_json(json.dumps(table))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--rounds", type=int, default=7)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--step-config", default=None,
                    help="the scc config of the correction-step case (default: the preset)")
    ap.add_argument("--step-repeat", type=int, default=20)
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as out:
        for case in (case_psf, case_scc):
            name, text, overrides = case()
            rust, py = measure(name, text, overrides, a.rounds, a.repeat, out)
            print(f"{name}: Rust {rust * 1e3:.2f} ms, Python {py * 1e3:.2f} ms, "
                  f"overhead {100 * (py / rust - 1):+.2f} % (median of {a.rounds} rounds "
                  f"of {a.repeat})")
        rust, py = measure_step(a.step_config, a.rounds, a.step_repeat, out)
        print(f"scc step: Rust {rust * 1e3:.3f} ms, Python {py * 1e3:.3f} ms, "
              f"overhead {100 * (py / rust - 1):+.2f} % (median of {a.rounds} rounds "
              f"of {a.step_repeat})")


if __name__ == "__main__":
    main()
