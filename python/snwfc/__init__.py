"""snwfc: super-Nyquist wavefront control (Gerard & Marois 2016) from Python.

The Rust crates of snwfc-rs bound with pyo3: the optics (``Grid``, ``Wavefront``, the
pupils, ``SineWave`` and the sine-wave DM, the ``fraunhofer`` / ``mft`` propagators,
``System``), the coronagraphs (``Coronagraph``: APLC or vortex) and the SCC camera
(``SccCamera``), and the paper's experiments (``psf``, ``null``, ``lab``, ``coronagraph``,
``scc``, ``slopes``). An experiment takes a config (a dict, a TOML path, or ``None`` for the
preset) and overrides (``{"key.path": value}``), runs with the GIL released, and returns a
``Result``: its ``summary`` (the dict of the ``summary.json`` the ``snwfc`` binary writes, whose
text is ``summary_json``) and its ``images`` (numpy arrays, the FITS images). Bad input raises
``ValueError`` with the CLI's one-line message.

>>> import snwfc
>>> r = snwfc.psf({"image_size": 128})
>>> r.summary["peak"], r.images["contrast"].shape

``snwfc.sweep`` (parameter sweeps on Dask) is imported on demand: ``import snwfc.sweep``.
"""

from __future__ import annotations

import json
import os
import sys
from dataclasses import dataclass, field
from typing import Any, Callable, Dict, List, Mapping, Optional, Tuple, Union

import numpy as np

from . import _snwfc
from ._snwfc import (  # noqa: F401  (re-exported)
    EXPERIMENTS,
    Coronagraph,
    Grid,
    Operator,
    SccCamera,
    SccController,
    SineWave,
    System,
    Wavefront,
    amplitude_mask,
    circular_pupil,
    fraunhofer,
    gpi_pupil,
    mft,
    phase_screen,
    preset,
    presets,
    sine_dm,
    sine_phase,
)

__version__ = _snwfc.__version__

Config = Union[None, str, "os.PathLike[str]", Mapping[str, Any]]
Overrides = Union[None, Mapping[str, Any], List[str]]
ProgressArg = Union[None, bool, Callable[[str, str, int], None]]

__all__ = [
    "EXPERIMENTS", "Coronagraph", "Grid", "Operator", "Result", "SccCamera", "SccController", "SineWave",
    "System", "Wavefront", "amplitude_mask", "circular_pupil", "coronagraph", "fraunhofer",
    "gpi_pupil", "lab", "mft", "null", "phase_screen", "preset", "presets", "psf", "run", "scc",
    "sine_dm", "sine_phase", "slopes", "TextProgress",
]


@dataclass
class Result:
    """What an experiment returns.

    ``summary``: the run's summary (``summary.json`` parsed); ``summary_json``: its text, byte
    for byte the file the binary writes; ``images``: the FITS images by stem (float64 arrays,
    row 0 at the bottom as in the FITS files); ``fields``: complex fields by stem; ``tables``:
    CSV tables by file name as ``(columns, array)``; ``json``: every JSON document by file name;
    ``message``: the one-line summary the CLI prints; ``warnings`` and ``details``: its other
    lines; ``rust_seconds``: the wall time of the Rust run inside the call (the rest of the
    call's time is the binding's).
    """

    summary: Dict[str, Any]
    summary_json: str
    images: Dict[str, np.ndarray]
    fields: Dict[str, np.ndarray] = field(default_factory=dict)
    tables: Dict[str, Tuple[List[str], np.ndarray]] = field(default_factory=dict)
    json: Dict[str, str] = field(default_factory=dict)
    message: str = ""
    warnings: List[str] = field(default_factory=list)
    details: List[str] = field(default_factory=list)
    rust_seconds: float = 0.0


class TextProgress:
    """A progress callback that prints each phase and its completion on ``stream`` (stderr).

    Uses ``tqdm`` bars when tqdm is installed and ``tqdm=True``."""

    def __init__(self, stream=None, tqdm: bool = True):
        self.stream = stream or sys.stderr
        self._bar = None
        self._tqdm = None
        if tqdm:
            try:
                from tqdm.auto import tqdm as _t  # type: ignore

                self._tqdm = _t
            except ImportError:
                pass
        self._what, self._done, self._steps = "", 0, 0

    def __call__(self, event: str, what: str, steps: int) -> None:
        if event == "start":
            self.close()
            self._what, self._done, self._steps = what, 0, steps
            if self._tqdm is not None:
                self._bar = self._tqdm(total=steps, desc=what, file=self.stream, leave=False)
            else:
                print(f"snwfc: {what} ({steps} steps)", file=self.stream)
        elif event == "tick":
            self._done += 1
            if self._bar is not None:
                self._bar.update(1)
            elif self._steps and self._done == self._steps:
                print(f"snwfc: {self._what} done", file=self.stream)
        elif event == "step" and self._bar is not None:
            self._bar.set_postfix_str(what)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None


def _config_text(experiment: str, config: Config) -> Tuple[str, str]:
    """The TOML text of ``config`` and the name error messages give it."""
    if config is None:
        return preset(experiment), f"<preset {experiment}>"
    if isinstance(config, Mapping):
        return _snwfc.toml_from_json(json.dumps(config)), "<dict>"
    if isinstance(config, (str, os.PathLike)):
        path = os.fspath(config)
        try:
            with open(path, encoding="utf-8") as f:
                return f.read(), path
        except OSError as e:
            raise ValueError(f"cannot read config {path}: {e}") from None
    raise TypeError("config: expected None, a dict, or a TOML path")


def _set_strings(overrides: Overrides) -> List[str]:
    """``{"a.b": 3}`` (or ``["a.b=3"]``) as the CLI's ``--set`` strings."""
    if overrides is None:
        return []
    if isinstance(overrides, Mapping):
        return [_snwfc.override_from_json(k, json.dumps(v)) for k, v in overrides.items()]
    return [str(s) for s in overrides]


def run(
    experiment: str,
    config: Config = None,
    overrides: Overrides = None,
    *,
    progress: ProgressArg = None,
    max_memory: Optional[int] = None,
    out: Union[None, str, "os.PathLike[str]"] = None,
) -> Result:
    """Runs ``experiment`` (one of ``EXPERIMENTS``) on ``config`` with ``overrides``.

    ``config``: a dict (the TOML tables as nested dicts), a TOML path, or ``None`` for the
    experiment's preset (``snwfc config print EXPERIMENT``). ``overrides``: ``{"key.path":
    value}``, applied after the config as the CLI's ``--set``. ``progress``: a callable
    ``(event, what, steps)`` (``event`` in ``"start"``, ``"tick"``, ``"step"``), or ``True`` for
    :class:`TextProgress`. ``max_memory``: refuse runs whose estimated peak, times the CLI's
    margin of 1.5 (measured peaks reach 1.5x the estimate), exceeds this many bytes. ``out``: a folder for the run's caches (the SCC calibration; nothing else is
    written). Raises ``ValueError`` for bad input (the CLI's message), ``RuntimeError`` for a
    failure while running.
    """
    text, origin = _config_text(experiment, config)
    callback = TextProgress() if progress is True else (progress or None)
    try:
        d = _snwfc.run_experiment(
            experiment, text, origin, _set_strings(overrides), max_memory,
            None if out is None else os.fspath(out), callback,
        )
    finally:
        if isinstance(callback, TextProgress):
            callback.close()
    summary_json = d["json"].get("summary.json", "{}")
    return Result(
        summary=json.loads(summary_json),
        summary_json=summary_json,
        images=d["images"],
        fields=d["fields"],
        tables=d["tables"],
        json=d["json"],
        message=d["message"],
        warnings=list(d["warnings"]),
        details=list(d["details"]),
        rust_seconds=d["rust_seconds"],
    )


def _experiment(name: str, doc: str):
    def f(config: Config = None, overrides: Overrides = None, **kwargs) -> Result:
        return run(name, config, overrides, **kwargs)

    f.__name__ = f.__qualname__ = name
    f.__doc__ = f"{doc}\n\nSame arguments as :func:`run` (without ``experiment``)."
    return f


psf = _experiment("psf", "The image of a pupil with any set of sine waves (eq. 5); images "
                  "``psf`` (intensity) and ``contrast``.")
null = _experiment("null", "Deterministic three-sine-wave speckle nulling (section 2.1-2.2, "
                   "Table 1); images ``before`` and ``after`` (contrast).")
lab = _experiment("lab", "The laboratory bench in simulation (section 2.3).")
slopes = _experiment("slopes", "Expected Shack-Hartmann slopes of sine waves (eq. 4-5).")
coronagraph = _experiment("coronagraph", "GPI pupil and APLC (or vortex) images and contrast "
                          "curves (section 3).")
scc = _experiment("scc", "Super-Nyquist wavefront control with the self-coherent camera "
                  "(section 3).")
