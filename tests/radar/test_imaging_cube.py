"""radar.imaging.cube: the range cube's bins and spatial phases on up and down ramps, I/Q and real samples."""

import numpy as np
import pytest

from radar import imaging as im
from radar import scenes
from radar.array import URA, direction_from_azel
from radar.waveform import FMCWParams


@pytest.mark.parametrize("sampling", ["iq", "real"])
def test_up_and_down_ramps_carry_the_same_spatial_phase(sampling):
    params = FMCWParams(4.3e9, 200e6, 300.0, 50e3, shape="triangle", sampling=sampling, max_range_m=20.0)
    ura = URA(3, 3)
    d = direction_from_azel(np.radians(30), np.radians(60))
    rng = np.random.default_rng(1)
    paths = scenes.point_scatterer_paths(ura, [12.0 * d], [1.0])
    cube = im.range_cube(scenes.reference_beat_signal(params, paths, 2, 1e-12, rng), params)
    b = int(np.argmax(cube.element_power()))
    assert cube.range_m[b] == pytest.approx(12.0, abs=cube.bin_m)
    up, down = cube.spectra[:, 0, b], cube.spectra[:, 1, b]
    a = ura.near_field_steering(12.0 * d)
    for v in (up, down):
        assert abs(np.vdot(a, v)) / (np.linalg.norm(a) * np.linalg.norm(v)) > 0.9999
