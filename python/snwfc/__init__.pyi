"""Type stubs of the snwfc package (python/snwfc/__init__.py)."""
import os
from dataclasses import dataclass
from typing import Any, Callable, Dict, List, Mapping, Optional, Tuple, Union

import numpy as np

from ._snwfc import (
    EXPERIMENTS as EXPERIMENTS, Coronagraph as Coronagraph, Grid as Grid, Operator as Operator,
    SccCamera as SccCamera, SccController as SccController, SineWave as SineWave,
    System as System, Wavefront as Wavefront,
    amplitude_mask as amplitude_mask, circular_pupil as circular_pupil, fraunhofer as fraunhofer,
    gpi_pupil as gpi_pupil, mft as mft, phase_screen as phase_screen, preset as preset,
    presets as presets, sine_dm as sine_dm, sine_phase as sine_phase,
)

__version__: str
Config = Union[None, str, os.PathLike, Mapping[str, Any]]
Overrides = Union[None, Mapping[str, Any], List[str]]
ProgressArg = Union[None, bool, Callable[[str, str, int], None]]

@dataclass
class Result:
    summary: Dict[str, Any]
    summary_json: str
    images: Dict[str, np.ndarray]
    fields: Dict[str, np.ndarray]
    tables: Dict[str, Tuple[List[str], np.ndarray]]
    json: Dict[str, str]
    message: str
    warnings: List[str]
    details: List[str]
    rust_seconds: float

class TextProgress:
    def __init__(self, stream: Any = ..., tqdm: bool = ...) -> None: ...
    def __call__(self, event: str, what: str, steps: int) -> None: ...
    def close(self) -> None: ...

def run(experiment: str, config: Config = ..., overrides: Overrides = ..., *,
        progress: ProgressArg = ..., max_memory: Optional[int] = ...,
        out: Union[None, str, os.PathLike] = ...) -> Result: ...
def psf(config: Config = ..., overrides: Overrides = ..., **kwargs: Any) -> Result: ...
def null(config: Config = ..., overrides: Overrides = ..., **kwargs: Any) -> Result: ...
def lab(config: Config = ..., overrides: Overrides = ..., **kwargs: Any) -> Result: ...
def slopes(config: Config = ..., overrides: Overrides = ..., **kwargs: Any) -> Result: ...
def coronagraph(config: Config = ..., overrides: Overrides = ..., **kwargs: Any) -> Result: ...
def scc(config: Config = ..., overrides: Overrides = ..., **kwargs: Any) -> Result: ...
