"""The array altimeter's vertical over sloping ground: a descent from 42 m over tilted_ground's plane (shortened as
test_shipped shortens it: 4 frames a second, 2048 rays) at 30, 15 and 0 deg of slope.

Along nadir the array's first return over a plane of slope theta is the foot of the perpendicular, at h cos theta:
before the vertical was made, agl_array_m missed the vertical agl_true_m by -11.8 % (30 deg) and -2.7 % (15 deg)
on these runs (mean relative error over the frames above 5 m), -12.3 % and -3.0 % of the mean height. Over level
ground it read +0.39 % (+0.108 m), the leading-edge fit's own bias, and it must read the same."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from flightsim import Simulation, load_scenario

TILTED = Path(__file__).resolve().parents[2] / "scenarios" / "tilted_ground.toml"
SHORT = ["radar.frame_rate_hz=4.0", "processing.n_rays=2048", "output.rerun=false"]


def _descent(slope_deg: float, extra=()) -> dict:
    """The descent's frames above 5 m: truth, estimate, the steered range, the normal each frame used (None:
    along nadir), and the vertical speeds."""
    sim = Simulation(load_scenario(TILTED, [*SHORT, f"terrain.layers.0.slope_deg={slope_deg}", *extra]))
    rows = []
    for f in sim.frames():
        e, est = f.estimates, f.extras["array_vertical"]
        rows.append((e["agl_true_m"], e["agl_array_m"], est.range_m, est.ground_normal, e["vz_true_mps"],
                     e["vz_array_mps"]))
    keep = [r for r in rows if r[0] > 5.0]
    h, agl, rng = (np.array([r[i] for r in keep], dtype=float) for i in range(3))
    return {"frames": len(rows), "h": h, "agl": agl, "range": rng, "normals": [r[3] for r in keep],
            "vz_true": np.array([r[4] for r in keep]), "vz": np.array([r[5] for r in keep])}


def _relative_bias(d: dict) -> float:
    ok = np.isfinite(d["agl"])
    return float(np.mean((d["agl"][ok] - d["h"][ok]) / d["h"][ok]))


# the 30 deg plane is the bound's case; 15 deg, a minute more, with the slow runs
@pytest.mark.parametrize("slope_deg, measured", [(30.0, 0.0062), pytest.param(15.0, 0.0044, marks=pytest.mark.slow)])
def test_descent_over_a_sloping_plane_reads_the_vertical_within_1_percent(slope_deg, measured):
    """Measured on this run: +0.62 % at 30 deg (+0.67 % before the real IF's noise bandwidth became f_s and
    Muhleman's constants the published ones; then +0.86 % of the mean height), +0.44 % at 15 deg (+0.43 %); over
    five seeds -0.75 to +0.91 % at 30 deg (mean +0.10 %) and -0.58 to +0.44 % at 15 deg (mean +0.03 %): the
    plane fits of one scene err together by up to about 1.5 deg, 1.8 % of the height at 30 deg, and over level
    ground the estimate reads +0.39 %. The range the beam measured is the foot's, h cos
    theta: a correction off by a factor of two (doubled or halved) would miss by 6.7-13.4 % of the height at
    30 deg, 1.7-3.4 % at 15 deg, beyond the 1 % bound."""
    d = _descent(slope_deg)
    cos_t = np.cos(np.radians(slope_deg))
    ok = np.isfinite(d["agl"])
    assert ok.mean() >= 0.95
    bias = _relative_bias(d)
    assert abs(bias) < 0.01
    assert bias == pytest.approx(measured, abs=2e-4)
    assert abs(np.mean(d["agl"][ok] - d["h"][ok]) / np.mean(d["h"][ok])) < 0.01
    # the steered range is the perpendicular distance to the plane, and the frames made it vertical
    used = [n is not None for n in d["normals"]]
    assert np.mean(used) > 0.9
    slopes = np.degrees([np.arccos(n[2]) for n in d["normals"] if n is not None])
    assert np.mean(slopes) == pytest.approx(slope_deg, abs=1.0)
    ratio = d["range"][ok & np.array(used)] / d["h"][ok & np.array(used)]
    assert np.mean(ratio) == pytest.approx(cos_t, abs=0.01)
    assert 0.01 < 0.5 * (1 - cos_t)  # half the correction, relative to the height
    # the vertical speed from the radial velocity along the foot, not cos theta of it (at 30 deg the descent's
    # 2.5 m/s would read 0.33 m/s slow)
    vz_ok = np.isfinite(d["vz"])
    assert abs(np.median(d["vz"][vz_ok] - d["vz_true"][vz_ok])) < 0.1


def test_descent_over_level_ground_is_the_nadir_estimate_as_before():
    """Level ground: no plane is carried (every frame's estimate is the nadir beam's) and the bias is the
    figure the code read before the vertical was made, +0.388 % (the golden test holds it bit for bit)."""
    # without the inclination, the slope's [expect] bound scores the array instead (its column is not written)
    d = _descent(0.0, ["processing.inclination=false", 'expect.bounds.1.estimate="agl_array_m"',
                       'expect.bounds.1.truth="agl_true_m"'])
    assert d["frames"] == 57 and all(n is None for n in d["normals"])
    assert np.all(np.isfinite(d["agl"]))
    np.testing.assert_array_equal(d["agl"], d["range"])
    assert _relative_bias(d) == pytest.approx(0.00388, abs=1e-5)


def _fit(slope_deg: float, aspect_deg: float, distance_m: float):
    from radar.imaging import fit_plane

    t, a = np.radians(slope_deg), np.radians(aspect_deg)
    n = np.array([np.sin(t) * np.sin(a), np.sin(t) * np.cos(a), np.cos(t)])
    e1 = np.cross(n, [1.0, 0.0, 0.0])
    e1 /= np.linalg.norm(e1)
    foot = -distance_m * n
    fit = fit_plane(foot + np.array([[0, 0], [1, 0], [0, 1], [-1, 0]]) @ np.stack([e1, np.cross(n, e1)]))
    return type(fit)(fit.coefficients, fit.normal, fit.slope_rad, fit.aspect_rad, fit.rms_m, distance_m)


def test_ground_plane_fits_when_the_returns_lean_and_carries_only_planes_that_agree():
    from flightsim.estimators.inclination import GroundPlane

    gp = GroundPlane(0.25, every=2)
    assert gp._directions.maxlen == 12  # 3 s of frames
    for _ in range(12):  # level ground: the returns scatter about nadir
        gp.note_direction([np.sin(np.radians(3.0)), 0.0, -1.0])
        gp.note_direction([-np.sin(np.radians(3.0)), 0.0, -1.0])
    assert gp.lean_rad() < np.radians(0.1) and not gp.wants_fit(0, (0.0, 0.0))
    for _ in range(12):  # leaning 10 deg towards the west
        gp.note_direction([-np.sin(np.radians(10.0)), 0.0, -np.cos(np.radians(10.0))])
    assert gp.lean_rad() == pytest.approx(np.radians(10.0)) and gp.wants_fit(0, (0.0, 0.0))
    d = 34.6  # a 30 deg plane 40 m below, sloping down towards the east
    assert not gp.add(0, (0.0, 0.0), _fit(30.0, 90.0, d), 30.0, 2.5)  # nadir return before the foot: not it
    assert not gp.add(0, (0.0, 0.0), _fit(30.0, 90.0, d), 45.0, 2.5)  # beyond the point below: not it
    assert not gp.add(0, (0.0, 0.0), _fit(50.0, 90.0, d), 36.0, 2.5)  # the foot outside the beam's reach
    assert gp.add(0, (0.0, 0.0), _fit(31.0, 90.0, d), 36.0, 2.5)
    assert gp.normal((0.0, 0.0)) is None  # one fit is no plane yet: fit again on the next frame
    assert gp.wants_fit(1, (0.0, 0.0))
    assert gp.add(1, (0.0, 0.0), _fit(29.0, 92.0, d), 36.0, 2.5)
    n = gp.normal((0.0, 0.0))
    assert np.degrees(np.arccos(n[2])) == pytest.approx(30.0, abs=0.1) and n[0] > 0
    assert not gp.wants_fit(2, (0.0, 0.0)) and gp.wants_fit(3, (0.0, 0.0))  # carried: every second frame
    assert gp.normal((0.6 * d, 0.0)) is None  # flown on beyond half the fits' distance
    for k, (slope, aspect) in enumerate([(5.0, 300.0), (45.0, 200.0), (20.0, 10.0)]):  # fits that disagree
        gp.add(4 + k, (0.0, 0.0), _fit(slope, aspect, d), 36.0, 40.0)
    assert gp.normal((0.0, 0.0)) is None
    level = GroundPlane(0.25)
    for k in range(4):
        level.add(k, (0.0, 0.0), _fit(3.0, 90.0 * k, 40.0), 40.0, 2.5)
    assert level.normal((0.0, 0.0)) is None  # under 5 deg: the nadir estimate stands
