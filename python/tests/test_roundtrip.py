"""Round trips against the `snwfc` binary: the same config run from Python and by the CLI
gives the same bytes (the `summary.json` text, and each image's float64 data equal to the
`.npy` the binary writes, bit for bit), for `psf` (with a sine wave) and `null`.
Regression checks of the binding (no tolerance: the same code path, so the same bits). The
summary's wall times (`runtime_s`, `stage_times_s`) are the one thing two runs do not share:
their values are masked, every other byte of the text is compared."""
import json
import re

import numpy as np
import pytest

import snwfc
from conftest import run_cli

PSF_SET = {
    "image_size": 256,
    "beam_ratio": 4.0,
    "supersampling": 4,
    "sine_waves": [{"amplitude_rad": 0.1, "angle_deg": 10.0, "cpa": 12.0, "phase_rad": 0.3}],
}
NULL_SET = {"image_size": 256, "beam_ratio": 4.0}


def _cli_set(overrides):
    return [a for k, v in overrides.items()
            for a in ("--set", snwfc._snwfc.override_from_json(k, json.dumps(v)))]


def _timeless(text):
    """The summary text with the values of its wall times masked (`"runtime_s": 0.87` and the
    numbers inside `"stage_times_s": {...}`)."""
    text = re.sub(r'("[a-z_]*times?_s": )[0-9.e+-]+', r"\1T", text)
    return re.sub(r'("stage_times_s": \{)[^}]*\}', r"\1T}", text)


def _roundtrip(tmp_path, snwfc_bin, experiment, overrides, stems):
    cfg = tmp_path / f"{experiment}.toml"
    cfg.write_text(snwfc.preset(experiment))
    out = tmp_path / "out"
    code, _, err = run_cli(snwfc_bin, experiment, "--config", cfg, "--out", out, "--quiet",
                           *_cli_set(overrides))
    assert code == 0, err
    r = snwfc.run(experiment, cfg, overrides)
    theirs = (out / "summary.json").read_text()
    assert _timeless(r.summary_json) == _timeless(theirs)
    assert _timeless(theirs) != theirs  # the mask found the wall time
    for stem in stems:
        theirs = np.load(out / f"{stem}.npy")
        ours = r.images[stem]
        assert ours.dtype == theirs.dtype and ours.shape == theirs.shape
        assert ours.tobytes() == theirs.tobytes(), stem
    return r


def test_psf_same_bytes_as_cli(tmp_path, snwfc_bin):
    r = _roundtrip(tmp_path, snwfc_bin, "psf", PSF_SET, ["psf", "contrast"])
    assert r.summary["peak"] == pytest.approx(r.images["psf"].max(), rel=0, abs=0)


def test_null_same_bytes_as_cli(tmp_path, snwfc_bin):
    r = _roundtrip(tmp_path, snwfc_bin, "null", NULL_SET, ["before", "after"])
    assert r.tables["phase_scan.csv"][0] == ["phase_rad", "point", "pixel", "disc"]


def test_dict_config_equals_toml_path(tmp_path):
    """A dict config (the preset's TOML parsed by Python) runs the same as its file."""
    tomllib = pytest.importorskip("tomllib")
    cfg = tmp_path / "psf.toml"
    cfg.write_text(snwfc.preset("psf"))
    as_dict = tomllib.loads(cfg.read_text())
    a = snwfc.psf(as_dict, PSF_SET)
    b = snwfc.psf(cfg, PSF_SET)
    assert _timeless(a.summary_json) == _timeless(b.summary_json)
    assert a.images["psf"].tobytes() == b.images["psf"].tobytes()


def test_progress_is_reported():
    events = []
    snwfc.null(None, NULL_SET, progress=lambda e, w, n: events.append((e, w, n)))
    starts = [e for e in events if e[0] == "start"]
    ticks = [e for e in events if e[0] == "tick"]
    assert starts and ticks
    assert sum(n for _, _, n in starts) >= len(ticks)
