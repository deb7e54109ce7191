"""Physics checks of the bound library: each operator's `backward` is the adjoint of its
`forward` (the dot-product identity <A x, y> = <x, A* y> for random fields, to 1e-10 of
|A x| |y|: double-precision FFT/MFT round-off), for a System (phase screen, then a Fraunhofer
MFT), the APLC and the SCC camera; and a System equals its operators applied in turn."""
import pathlib

import numpy as np
import pytest

import snwfc

ROOT = pathlib.Path(__file__).resolve().parents[2]
RNG = np.random.default_rng(17)


def rand_field(grid):
    n = grid.n
    return RNG.standard_normal((n, n)) + 1j * RNG.standard_normal((n, n))


def adjoint_error(op, wavelength):
    x = snwfc.Wavefront(rand_field(op.input_grid), op.input_grid, wavelength)
    y = snwfc.Wavefront(rand_field(op.output_grid), op.output_grid, wavelength)
    ax, aty = op.forward(x).field, op.backward(y).field
    lhs, rhs = np.vdot(y.field, ax), np.vdot(aty, x.field)
    return abs(lhs - rhs) / (np.linalg.norm(ax) * np.linalg.norm(y.field))


def test_system_is_its_operators_in_turn_and_has_the_adjoint():
    wl = 1.65e-6
    grid = snwfc.Grid.pupil_across(48)
    focal = snwfc.Grid.focal(64, 0.3)
    dm = snwfc.sine_dm([snwfc.SineWave(0.2, 30.0, 5.0, 0.1)], grid)
    prop = snwfc.fraunhofer(grid, focal, wl)
    system = snwfc.System(grid)
    system.push(dm)
    system.push(prop)
    assert len(system) == 2
    wf = snwfc.Wavefront(snwfc.circular_pupil(grid, 4).astype(complex), grid, wl)
    np.testing.assert_array_equal(system.forward(wf).field, prop.forward(dm.forward(wf)).field)
    x = snwfc.Wavefront(rand_field(grid), grid, wl)
    y = snwfc.Wavefront(rand_field(focal), focal, wl)
    lhs = np.vdot(y.field, system.forward(x).field)
    rhs = np.vdot(system.backward(y).field, x.field)
    assert abs(lhs - rhs) / abs(lhs) < 1e-10


def test_aplc_and_scc_operators_have_their_adjoints():
    aplc = snwfc.Coronagraph.from_config(None, {"pupil_pixels": 64, "image_size": 256,
                                                "supersampling": 2})
    assert adjoint_error(aplc.operator(), aplc.wavelength) < 1e-10
    cam = snwfc.SccCamera.from_config(ROOT / "configs" / "scc-small.toml")
    assert adjoint_error(cam.operator(), cam.wavelength) < 1e-10
    img = cam.image(snwfc.Wavefront(cam.pupil.astype(complex), cam.grid, cam.wavelength))
    assert img.shape == (256, 256) and np.all(np.isfinite(img))


@pytest.mark.parametrize("kind", ["aplc", "vortex", "fqpm"])
def test_every_registry_kind_builds_with_its_adjoint_and_its_normalisation(kind):
    """Each kind of the coronagraph registry comes from one constructor: its name, its adjoint
    (dot test), and its reference peak the peak of its own image without the mask."""
    over = {"pupil_pixels": 64, "image_size": 256, "supersampling": 2, "kind": kind}
    c = snwfc.Coronagraph.from_config(None, over)
    assert c.kind == kind
    assert adjoint_error(c.operator(), c.wavelength) < 1e-10
    star = c.entrance()
    # The same propagation: equal to rounding.
    assert abs(c.image_without_mask(star).max() / c.reference_peak() - 1.0) < 1e-12
    assert "lyot_stop" in c.maps() and (("apodizer" in c.maps()) == (kind == "aplc"))
    assert (c.focal_mask_grid is None) == (kind != "aplc")


def test_scc_controller_steps_are_the_runs_loop_bit_for_bit(tmp_path):
    """Round trip: the section 3 loop driven from Python one correction step at a time (the
    simulated frame of each iteration, `step` updating the numpy DM in place) ends on the
    `scc` run's DM command and corrected contrast exactly, and reuses the run's cached
    calibration (same cache key)."""
    cfg = ROOT / "configs" / "scc-small.toml"
    over = {"control.iterations": 2, "control.recalibrate": False}
    r = snwfc.scc(cfg, over, out=tmp_path)
    ctrl = snwfc.SccController.from_config(cfg, over, cache_dir=tmp_path / "cache")
    assert ctrl.cache == "reused"
    assert ctrl.modes == r.summary["modes"]
    dm = ctrl.flat_dm()
    for it in (1, 2):
        ctrl.step(ctrl.frame(dm, it), dm)
    np.testing.assert_array_equal(dm, r.images["dm_phase"])
    assert ctrl.contrast(ctrl.science(dm)) == r.summary["iterations"][-1]["contrast"]
    assert len(ctrl.coefficients()) == ctrl.modes


def test_scc_controller_refuses_a_dm_of_the_wrong_shape():
    ctrl = snwfc.SccController.from_config(ROOT / "configs" / "scc-small.toml")
    frame = ctrl.frame(ctrl.flat_dm())
    with pytest.raises(ValueError, match=r"^dm = 3x3 .*allowed 64x64 \(the entrance grid\)$"):
        ctrl.step(frame, np.zeros((3, 3)))
    with pytest.raises(ValueError, match=r"^frame = 255x255 .*allowed 256x256 \(the image size\)$"):
        ctrl.step(frame[:-1, :-1], ctrl.flat_dm())
