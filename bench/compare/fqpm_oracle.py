"""The HCIPy oracle of the four-quadrant phase mask coronagraph (coronagraph/tests/fqpm.rs).

    python fqpm_oracle.py DIR P NAME [NAME ...]

For each NAME, reads the entrance field DIR/NAME.in (complex128, little endian, P x P, rows
along y, x fastest: the Rust arrays' order, which is HCIPy's ravel order) on HCIPy's
`make_pupil_grid(P, 1)` (centred, pixel 1/P D: the same samples as
`optics_core::Grid::pupil_across(P)`), propagates it through HCIPy 0.7.1's
`FQPMCoronagraph(grid)` with its defaults (q = 1024, scaling_factor = 4, window_size = 32) and
no Lyot stop, and writes the Lyot-plane field before the stop to DIR/NAME.out (same layout).
The mask `sign(x) sign(y)` is even in (x, y), so the sign of the Fourier kernel does not
matter. Exit code 0 on success.
"""

import sys

import numpy as np
import hcipy


def main(argv):
    folder, p, names = argv[1], int(argv[2]), argv[3:]
    assert hcipy.__version__ == "0.7.1", f"HCIPy {hcipy.__version__}, pinned 0.7.1"
    grid = hcipy.make_pupil_grid(p, 1)
    coronagraph = hcipy.FQPMCoronagraph(grid)
    for name in names:
        e = np.fromfile(f"{folder}/{name}.in", dtype="<c16")
        assert e.size == p * p, f"{name}.in: {e.size} samples, expected {p * p}"
        lyot = coronagraph.forward(hcipy.Wavefront(hcipy.Field(e, grid), 1.0))
        np.asarray(lyot.electric_field, dtype="<c16").tofile(f"{folder}/{name}.out")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
