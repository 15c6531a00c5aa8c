"""radar.frames, the project's one set of rotations: FRD body -> NED -> ENU scene for aerospace z-y-x
Euler angles (docs/conventions.md)."""

import math

import numpy as np
import pytest

from radar.frames import NED_TO_ENU, body_to_ned, body_to_scene, euler_from_body_to_ned, true_nadir_body


def _rx(a):
    return np.array([[1, 0, 0], [0, math.cos(a), -math.sin(a)], [0, math.sin(a), math.cos(a)]])


def _ry(a):
    return np.array([[math.cos(a), 0, math.sin(a)], [0, 1, 0], [-math.sin(a), 0, math.cos(a)]])


def _rz(a):
    return np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]])


def test_body_to_ned_is_yaw_pitch_roll_and_the_scene_is_its_enu_image():
    rng = np.random.default_rng(7)
    for roll, pitch, yaw in rng.uniform(-np.pi, np.pi, (50, 3)) * [1.0, 0.49, 1.0]:
        r = body_to_ned(roll, pitch, yaw)
        assert np.allclose(r, _rz(yaw) @ _ry(pitch) @ _rx(roll), atol=1e-14)
        assert np.allclose(r @ r.T, np.eye(3), atol=1e-14) and np.linalg.det(r) == pytest.approx(1.0)
        assert np.array_equal(body_to_scene(roll, pitch, yaw), NED_TO_ENU @ r)
        assert np.allclose(euler_from_body_to_ned(r), (roll, pitch, yaw), atol=1e-12)


def test_nose_up_pitch_points_body_x_up_and_heading_east_points_it_east():
    x_fwd = np.array([1.0, 0.0, 0.0])
    assert np.allclose(body_to_scene(0.0, np.radians(30), 0.0) @ x_fwd, [0, np.cos(np.radians(30)), 0.5])
    assert np.allclose(body_to_scene(0.0, 0.0, np.radians(90)) @ x_fwd, [1, 0, 0], atol=1e-15)
    # an antenna along body +z looks down in level flight; right wing down rolls body +y towards -up
    assert np.allclose(body_to_scene(0.0, 0.0, 0.3) @ [0, 0, 1.0], [0, 0, -1])
    assert (body_to_scene(np.radians(20.0), 0.0, 0.0) @ [0, 1.0, 0])[2] == pytest.approx(-math.sin(np.radians(20)))
    assert np.array_equal(NED_TO_ENU @ NED_TO_ENU, np.eye(3))


def test_true_nadir_of_a_pitched_body_leans_back_by_the_pitch():
    nadir = true_nadir_body(body_to_scene(0.0, np.radians(20.0), 0.0))
    assert np.allclose(nadir, [-math.sin(np.radians(20.0)), 0.0, math.cos(np.radians(20.0))])
