"""The body-to-scene rotation exists once per package (radar and terrain may not import each other or
flightsim): the copies must agree, FRD body -> ENU scene for aerospace z-y-x Euler angles."""

import numpy as np

from flightsim.fdm.jsbsim_fdm import euler_to_matrix
from radar.imaging import body_to_scene as radar_body_to_scene
from terrain.collision import body_to_scene as terrain_body_to_scene

NED_TO_ENU = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])


def test_rotation_copies_agree():
    rng = np.random.default_rng(7)
    for roll, pitch, yaw in rng.uniform(-np.pi, np.pi, (50, 3)) * [1.0, 0.49, 1.0]:
        a = radar_body_to_scene(roll, pitch, yaw)
        b = terrain_body_to_scene(roll, pitch, yaw)
        c = NED_TO_ENU @ euler_to_matrix(roll, pitch, yaw)
        assert np.allclose(a, b, atol=1e-14) and np.allclose(a, c, atol=1e-14)


def test_nose_up_pitch_points_body_x_up_and_heading_east_points_it_east():
    x_fwd = np.array([1.0, 0.0, 0.0])
    assert np.allclose(radar_body_to_scene(0.0, np.radians(30), 0.0) @ x_fwd, [0, np.cos(np.radians(30)), 0.5])
    assert np.allclose(radar_body_to_scene(0.0, 0.0, np.radians(90)) @ x_fwd, [1, 0, 0], atol=1e-15)
    # an antenna along body +z looks down in level flight
    assert np.allclose(radar_body_to_scene(0.0, 0.0, 0.3) @ [0, 0, 1.0], [0, 0, -1])
