"""Bad input raises ValueError with the CLI's one-line message (the binary's stderr line
without its `snwfc: error: ` prefix; exit code 2 there), for a value out of range, an
unknown field, and an override; nothing is re-validated in Python."""
import pytest

import snwfc
from conftest import run_cli

CASES = [
    ("psf", "image_size = 0\n", []),
    ("psf", "beam_ratio = -2.0\n", []),
    ("psf", "no_such_field = 1\n", []),
    ("null", "", ["--set", "image_size=7"]),
]


@pytest.mark.parametrize("experiment,extra,cli_set", CASES)
def test_value_error_has_the_cli_message(tmp_path, snwfc_bin, experiment, extra, cli_set):
    text = snwfc.preset(experiment)
    cfg = tmp_path / "bad.toml"
    # The extra keys go on top, before the first table, replacing the preset's own line.
    keys = {line.split("=")[0].strip() for line in extra.splitlines()}
    lines = [l for l in text.splitlines() if l.split("=")[0].strip() not in keys]
    cfg.write_text(extra + "\n".join(lines) + "\n")
    code, _, err = run_cli(snwfc_bin, experiment, "--config", cfg, "--out", tmp_path / "o",
                           *cli_set)
    assert code == 2
    line = err.strip().splitlines()[-1]
    assert line.startswith("snwfc: error: ")
    overrides = [cli_set[1]] if cli_set else None
    with pytest.raises(ValueError) as e:
        snwfc.run(experiment, cfg, overrides)
    assert str(e.value) == line[len("snwfc: error: "):]
    assert not (tmp_path / "o").exists()


def test_library_errors_are_value_errors():
    with pytest.raises(ValueError, match="pupil_pixels"):
        snwfc.Grid.pupil_across(0)
    with pytest.raises(ValueError):
        snwfc.SineWave(0.1, 0.0, -3.0)
    with pytest.raises(ValueError, match="unknown experiment"):
        snwfc.run("nope")
