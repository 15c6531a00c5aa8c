"""The direct paths' occlusion rays (radar.propagation.occlusion): the array's corners and the elements
inferred from them give every element's own rays where no occluder smaller than the array is near, and
miss one that is (the stated limit)."""


import numpy as np
import pytest

from radar import presets
from radar.array import ULA, URA
from radar.errors import ConfigError
from radar.propagation import Pose, PropagationSettings, RadarFrontEnd, RadioMaterial, propagate
from radar.propagation import direct as direct_module
from radar.propagation.occlusion import hull_elements
from terrain import generators as g
from terrain.rays import RayCaster
from terrain.scene import Scene

CARRIER = 4.3e9


def test_hull_elements_are_the_arrays_corners():
    ura = URA(3, 3, 0.5, CARRIER, centre_m=(0.0, 0.0, 0.1)).positions_m
    # the single antenna at the centre (element 0) and a 3 x 3 URA: its four corners, elements 1, 3, 7, 9
    np.testing.assert_array_equal(hull_elements(np.vstack([[0.0, 0.0, 0.1], ura])), [1, 3, 7, 9])
    np.testing.assert_array_equal(hull_elements(ULA(8, 0.5, CARRIER).positions_m), [0, 7])
    np.testing.assert_array_equal(hull_elements(np.zeros((4, 3))), [0])  # co-located: one ray
    np.testing.assert_array_equal(hull_elements(np.zeros((1, 3))), [0])


def test_occlusion_mode_is_checked():
    with pytest.raises(ConfigError, match="occlusion"):
        PropagationSettings(occlusion="array_centre_of_mass")


def _frame(box_size_m: float, box_below_m: float, n_rays: int = 512):
    """A 3 x 3 URA with the single antenna at its centre, 30 m over flat ground; a box of ``box_size_m``
    ``box_below_m`` under the array's centre (0: none). Returns the visibility of both modes and paths."""
    s = Scene(seed=3)
    s.add("ground", g.flat_ground(200.0), "medium_dry_ground")
    h = 30.0
    if box_size_m:
        top = h - box_below_m
        s.add("box", g.boxes(np.array([[0.0, 0.0]]), np.array([[box_size_m, box_size_m]]), np.array([top - box_size_m]),
                             np.array([box_size_m])), "concrete")
    caster = RayCaster(s)
    pre = presets.get("landing_paper")
    tx, rx = pre.budget.antenna_patterns()
    pos = np.vstack([[0.0, 0.0, 0.0], URA(3, 3, 0.5, CARRIER).positions_m])
    front = RadarFrontEnd(CARRIER, pre.budget.tx_power_w, tx, rx, rx_positions_m=pos)
    materials = {int(i): RadioMaterial.from_spec(spec, CARRIER) for i, spec in s.material_specs().items()}
    seen = {}
    original = direct_module.visible_pairs

    def spy(*args, **kwargs):
        seen[args[4]] = v = original(*args, **kwargs)
        return v

    out = {}
    direct_module.visible_pairs = spy
    try:
        for mode in ("per_element", "array_hull"):
            out[mode] = propagate(caster, materials, front, Pose(np.array([0.0, 0.0, h])), s.seed,
                                  PropagationSettings(n_rays=n_rays, occlusion=mode), return_stats=True)
    finally:
        direct_module.visible_pairs = original
    return seen, out


def test_the_corners_give_every_elements_visibility_bit_for_bit_where_no_small_occluder_is_near():
    # a 10 m building 12 m below the array: its walls and roof edges shadow whole parts of the array's view
    seen, out = _frame(10.0, 12.0, n_rays=256)
    np.testing.assert_array_equal(seen["array_hull"], seen["per_element"])
    (a, sa), (b, sb) = out["per_element"], out["array_hull"]
    assert a.n_paths == b.n_paths
    for name in ("element", "delay_s", "delay_rate", "amplitude", "direction"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    # 4 corner rays instead of 10 for every ground scatterer the whole array sees
    assert sb["occlusion_rays"] < sa["occlusion_rays"] - 0.5 * seen["per_element"].sum()


def test_an_occluder_smaller_than_the_array_between_its_corners_is_missed():
    # a 1 cm cube 0.3 m under the array's centre: from each element it hides a 1 m square of the ground, 3.5 m
    # from nadir for an edge's middle element (3.5 cm off the centre), elsewhere for each corner; the
    # inference, seeing the corners agree, misses the middle elements' shadows
    seen, _ = _frame(0.01, 0.3, n_rays=1024)
    a, b = seen["per_element"], seen["array_hull"]
    differ = a != b
    assert differ.any()
    assert not differ[:, [1, 3, 7, 9]].any()  # the corners' own rays are cast
    assert np.all(b[differ]) and not np.any(a[differ])  # seen through the cube, as the corners see
