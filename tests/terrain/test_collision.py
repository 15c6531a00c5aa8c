"""Collision and clearance with FCL."""

import numpy as np
import pytest

from radar.frames import body_to_scene
from terrain import generators as g
from terrain.collision import Airframe, CollisionWorld
from terrain.scene import Scene

SLOPE = np.radians(10.0)
# gear: nose, left main, right main (body FRD: x forward, y right, z down)
GEAR = np.array([[0.6, 0.0, 0.5], [-0.3, -0.5, 0.5], [-0.3, 0.5, 0.5]])


@pytest.fixture(scope="module")
def slope_world():
    s = Scene()
    # downhill towards east (+x)
    s.add("slope", g.tilted_plane(100.0, SLOPE, np.radians(90.0)), "mars_regolith")
    return CollisionWorld(s)


def _first_touch(world, airframe, rotation):
    """Lower the aircraft in 1 mm steps until something touches; return the contact and height."""
    for h in np.arange(2.0, -1.0, -0.001):
        c = world.contact(airframe, [0.0, 0.0, h], rotation)
        if c.kind != "none":
            return c, h
    raise AssertionError("never touched")


def test_downhill_gear_touches_first_when_banked_into_the_slope(slope_world):
    af = Airframe(box_m=(1.2, 1.0, 0.3), gear_points_m=GEAR, gear_radius_m=0.01)
    # heading north, right wing towards east (downhill); rolled 15 deg right, more than the 10 deg slope
    c, h = _first_touch(slope_world, af, body_to_scene(np.radians(15.0), 0.0, 0.0))
    assert c.kind == "touchdown" and c.objects == ("slope",)
    assert c.gear.tolist() == [False, False, True]  # the right (downhill) main gear
    clear = slope_world.clearance(af, [0.0, 0.0, h], body_to_scene(np.radians(15.0), 0.0, 0.0))
    assert np.argmin(clear.gear_m) == 2


def test_level_aircraft_on_slope_touches_uphill_and_clearance_is_exact(slope_world):
    af = Airframe(box_m=(1.2, 1.0, 0.3), gear_points_m=GEAR, gear_radius_m=0.01)
    r = body_to_scene(0.0, 0.0, 0.0)
    h = 1.0
    clear = slope_world.clearance(af, [0.0, 0.0, h], r)
    # right gear at east x = +0.5 over ground z = -tan(10) x; perpendicular distance minus the sphere radius
    x_east = GEAR[:, 1]
    vertical = (h - 0.5) + np.tan(SLOPE) * x_east
    assert clear.gear_m == pytest.approx(vertical * np.cos(SLOPE) - 0.01, abs=1e-9)
    c, _ = _first_touch(slope_world, af, r)
    assert c.gear.tolist() == [False, True, False]  # left (uphill) gear first when level


def test_crash_when_the_airframe_hits_a_building():
    s = Scene()
    s.add("ground", g.flat_ground(100.0), "medium_dry_ground")
    s.add("tower", g.boxes(np.array([[5.0, 0.0]]), np.array([[2.0, 2.0]]), np.array([0.0]), np.array([30.0])),
          "concrete")
    w = CollisionWorld(s)
    af = Airframe(box_m=(1.2, 1.0, 0.3), gear_points_m=GEAR)
    # scene x = east; heading east (pi/2) flies into the tower
    r = body_to_scene(0.0, 0.0, np.pi / 2)
    free = w.contact(af, [0.0, 0.0, 10.0], r)
    assert free.kind == "none"
    clear = w.clearance(af, [0.0, 0.0, 10.0], r)
    assert clear.airframe_m == pytest.approx(4.0 - 0.6, abs=1e-6)
    assert clear.airframe_object == "tower"
    assert clear.airframe_nearest[0] == pytest.approx(4.0, abs=1e-6)
    hit = w.contact(af, [3.6, 0.0, 10.0], r)
    assert hit.kind == "crash" and hit.objects == ("tower",)
