"""radar.imaging.obstacles: the Fig. 12 returns' directions and classes, the near-field polish, and the
linear array refused."""

import numpy as np
import pytest

from radar import imaging as im
from radar import scenes
from radar.array import URA, direction_from_azel
from radar.errors import ConfigError
from tests.radar.test_imaging import NEAR, angle_deg, fig12_frame


@pytest.mark.parametrize("method", ["music", "esprit"])
def test_fig12_obstacle_directions_within_1_deg_and_classified(method):
    ura, dirs, cube = fig12_frame()
    ret = im.discrete_returns(cube, ura, method=method)
    assert ret.range_m.size == 3
    order = np.argsort(ret.range_m)
    assert np.allclose(ret.range_m[order], [2.0, 5.0, 10.0], atol=0.05)
    truth = dirs[[1, 2, 0]]  # 2 m, 5 m, 10 m
    for k, i in enumerate(order):
        assert angle_deg(ret.direction_body[i], truth[k]) < 1.0
    assert [ret.class_names[i] for i in order] == ["obstacle", "obstacle", "ground"]
    assert ret.height_above_ground_m[order[0]] == pytest.approx(10 - 2 * np.sin(np.radians(50)), abs=0.15)


def test_near_field_polish_on_a_large_array_inside_its_far_field_distance():
    # an 8 x 8 URA at lambda/2 has 2 D^2 / lambda = 3.4 m: an obstacle at 1.2 m is in its near field
    rng = np.random.default_rng(3)
    ura = URA(8, 8)
    assert ura.far_field_distance_m > 3.0
    d_obs = direction_from_azel(np.radians(40), np.radians(50))
    pts = np.array([[0, 0, 10.0], 1.2 * d_obs])
    paths = scenes.point_scatterer_paths(ura, pts, np.sqrt([10.0, 10**2.5]), rng=rng, random_phase=True)
    cube = im.range_cube(scenes.reference_beat_signal(NEAR, paths, 4, 1.0, rng), NEAR)
    near = im.discrete_returns(cube, ura, near_field=True)
    far = im.discrete_returns(cube, ura, near_field=False)
    i = int(np.argmin(near.range_m))
    err_near = angle_deg(near.direction_body[i], d_obs)
    err_far = angle_deg(far.direction_body[int(np.argmin(far.range_m))], d_obs)
    assert err_near < 0.05 < 0.1 < err_far


def test_linear_array_is_refused_for_3d_returns():
    from radar.array import ULA

    _, _, cube = fig12_frame()
    with pytest.raises(ConfigError, match=r"^array"):
        im.discrete_returns(cube, ULA(9))
