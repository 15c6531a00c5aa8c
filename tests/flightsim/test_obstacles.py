"""Obstacle warnings that mean something: none over empty ground, a tower reported where it stands, one warning per
obstacle track, and the events an estimator reports reaching the frame.

The urban descent (scenarios/earth_landing_urban.toml, 100 m to the ground at 2.5 m/s) is flown at 2 Hz with
2048 or 4096 rays and the obstacle search on every frame: about 80 frames, each test well under a minute.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest

from flightsim import Simulation, estimators, load_scenario
from flightsim.estimators import Estimator, Measurement, Output
from flightsim.estimators.obstacles import ObstacleTracks
from flightsim.scenario import scenario_from_dict
from tests.flightsim.test_runner import hover_data

ROOT = Path(__file__).resolve().parents[2]
URBAN = ROOT / "scenarios" / "earth_landing_urban.toml"
#: the descent shortened: fewer frames and rays, the same flight to the ground; every frame searched
SHORT = ["radar.frame_rate_hz=2.0", "processing.n_rays=2048", "processing.obstacles_every_n_frames=1",
         "output.rerun=false"]
#: a 30 m tower, 4 m square, its west face 10 m east of the descent line (east = 10..14 m, north = -2..2 m)
TOWER_X_M, TOWER_HALF_WIDTH_M, TOWER_HEIGHT_M = 10.0, 2.0, 30.0
TOWER = (f"terrain.layers.1.boxes=[{{center_m=[{TOWER_X_M + TOWER_HALF_WIDTH_M},0.0],"
         f"size_m=[{2 * TOWER_HALF_WIDTH_M},{2 * TOWER_HALF_WIDTH_M}],height_m={TOWER_HEIGHT_M}}}]")
WARNING = re.compile(r"obstacle at ([\d.]+) m, azimuth (-?\d+) deg, elevation (-?\d+) deg \(body\), (-?[\d.]+) m above")


def _warnings(frame) -> list[str]:
    return [text for level, text in frame.events if level == "WARN"]


def test_empty_ground_gives_no_obstacle_warning():
    """The urban descent without its buildings, searched on every frame: no frame reports an obstacle and no
    warning is logged (at most 1 % may; the full 10 Hz descent has none either), where a fixed 1 m margin
    above the altimeter's level called the ground's clutter an obstacle in 62 % of the frames. The search is
    not idle: every frame has ground returns, and in a third of the frames or more (measured 68 %) one of them
    is placed over 1 m above the (flat) street, up to 10 m and more (measured 26 m) -- a return spread over a
    ring of directions, whose one-source SNR, and so its bound, say it is that uncertain."""
    sim = Simulation(load_scenario(URBAN, SHORT + ["terrain.include_buildings=false"]))
    n = n_obstacle = n_warn = n_ground = n_high = 0
    highest = 0.0
    for f in sim.frames():
        n += 1
        n_obstacle += bool(f.estimates["obstacle_valid"])
        n_warn += len(_warnings(f))
        ground = f.extras["terrain_map"]
        n_ground += ground.shape[0] > 0
        n_high += bool(np.any(ground[:, 2] > 1.0))
        highest = max(highest, float(np.max(ground[:, 2], initial=0.0)))
        assert f.estimates["n_obstacles"] == 0 or f.estimates["obstacle_valid"]
    assert sim.state.end_reason == "touchdown" and n >= 75
    assert n_obstacle <= 0.01 * n and n_warn <= 0.01 * n, (n_obstacle, n_warn, n)
    assert n_ground == n
    assert n_high >= n / 3 and highest > 10.0, (n_high, highest)


def _tower_truth(f, setup):
    """(range m, unit direction (3,) in the array frame, off-nadir angle rad) of the tower's nearest point from
    the array's phase centre, with the true attitude."""
    r_radar = f.extras["r_body"] @ setup.r_mount
    centre = np.asarray(f.state.position_enu_m, float) + r_radar @ setup.array.phase_centre_m
    nearest = np.array([TOWER_X_M, np.clip(centre[1], -TOWER_HALF_WIDTH_M, TOWER_HALF_WIDTH_M),
                        min(TOWER_HEIGHT_M, centre[2])])
    v = nearest - centre
    d = r_radar.T @ v / np.linalg.norm(v)
    return float(np.linalg.norm(v)), d, math.acos(float(d[2]))


def _tower_cell_directions(f, setup, resolution_m: float) -> np.ndarray:
    """(K, 3) unit directions, array frame, from the array's phase centre to the points of the tower's roof and
    west face that lie within ``resolution_m`` of its nearest point: the part of the tower one range cell holds,
    where a return's direction can point (a 4 m roof 70 m away is 0.6 m deep in range, inside one cell)."""
    r_radar = f.extras["r_body"] @ setup.r_mount
    centre = np.asarray(f.state.position_enu_m, float) + r_radar @ setup.array.phase_centre_m
    g = np.linspace(0.0, 1.0, 41)
    across = -TOWER_HALF_WIDTH_M + 2 * TOWER_HALF_WIDTH_M * g
    roof = np.stack(np.meshgrid(TOWER_X_M + 2 * TOWER_HALF_WIDTH_M * g, across), -1).reshape(-1, 2)
    face = np.stack(np.meshgrid(across, TOWER_HEIGHT_M * g), -1).reshape(-1, 2)
    pts = np.r_[np.c_[roof, np.full(len(roof), TOWER_HEIGHT_M)], np.c_[np.full(len(face), TOWER_X_M), face]] - centre
    dist = np.linalg.norm(pts, axis=1)
    near = dist <= dist.min() + resolution_m
    return (pts[near] / dist[near, None]) @ r_radar


def _body_direction(e, setup) -> np.ndarray:
    az, el = math.radians(e["obstacle_azimuth_deg"]), math.radians(e["obstacle_elevation_deg"])
    return setup.r_mount.T @ np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)])


def test_a_tower_beside_the_descent_is_reported_where_it_stands():
    """A 30 m tower, 4 m square, its face 10 m beside the descent line over the flat street (4096 rays). While
    its nearest point (the roof's near edge) is inside the array's field of view (the elements' -3 dB
    half-beamwidth, 45 deg: from 100 m down to 40 m, 48 frames) the nearest obstacle of the frame is the tower
    in 90 % of them or more (measured 100 %), its range within 1 m of the true nearest point's in 90 % or
    more (measured 98 %, median +0.36 m: the leading edge of the roof's return), its direction within 3 deg of
    the tower in 90 % or more (measured 96 %, median 0.06 deg): of the part of the tower the first range cell
    holds, the roof and face within one range resolution (0.75 m) of the nearest point -- the whole 4 m roof
    from 40 m up, which no range cell can split, so the direction lies on the roof, not on its edge: from the
    nearest point itself it is 2.3 deg in the median, 67 % within 3 deg (the roof pulls it outwards, one
    coherent look glints across it) -- and its height 30 m within 3 m. Its warnings are a handful (measured 7
    over the 80 frames: the roof and the face lower down are tracks of their own), the first on the first frame
    with the tower's numbers."""
    sim = Simulation(load_scenario(URBAN, [o for o in SHORT if "n_rays" not in o] + ["processing.n_rays=4096",
                                                                                   TOWER]))
    setup = sim.setup
    half_fov = math.radians(sim.cfg.radar.array.element_beamwidth_deg / 2)
    resolution = setup.modes[0].fmcw.range_resolution_m
    seen, range_err, dir_err, cell_err, height, warnings = [], [], [], [], [], []
    for f in sim.frames():
        warnings += [(f.index, _tower_truth(f, setup), w) for w in _warnings(f)]
        r_true, d_true, off = _tower_truth(f, setup)
        if off > half_fov:
            continue
        e = f.estimates
        seen.append(bool(e["obstacle_valid"]))
        if e["obstacle_valid"]:
            range_err.append(e["obstacle_range_m"] - r_true)
            d = _body_direction(e, setup)
            dir_err.append(math.degrees(math.acos(min(1.0, float(d @ d_true)))))
            cos_cell = float(np.max(_tower_cell_directions(f, setup, resolution) @ d))
            cell_err.append(math.degrees(math.acos(min(1.0, cos_cell))))
            height.append(e["obstacle_height_m"])
    range_err, dir_err, cell_err = np.array(range_err), np.array(dir_err), np.array(cell_err)
    assert len(seen) >= 40
    assert np.mean(seen) >= 0.9
    assert np.mean(np.abs(range_err) < 1.0) >= 0.9 and abs(np.median(range_err)) < 0.75, range_err
    assert np.median(dir_err) < 3.0 and np.percentile(dir_err, 90) < 6.0, dir_err
    assert np.mean(cell_err < 3.0) >= 0.9, cell_err
    assert np.median(height) == pytest.approx(TOWER_HEIGHT_M, abs=3.0)
    assert 1 <= len(warnings) <= 12, warnings
    k, (r_true, d_true, _), text = warnings[0]
    assert k == 0
    r, az, el, h = (float(g) for g in WARNING.fullmatch(text.split(" above")[0] + " above").groups())
    assert r == pytest.approx(r_true, abs=1.0) and h == pytest.approx(TOWER_HEIGHT_M, abs=3.0)
    az_true, el_true = (math.degrees(a) for a in (math.atan2(d_true[1], d_true[0]), math.asin(d_true[2])))
    assert abs((az - az_true + 180.0) % 360.0 - 180.0) < 15.0 and el == pytest.approx(el_true, abs=3.0)


def test_tracks_continue_within_the_uncertainty_and_end_after_three_searches():
    """A still point within three combined deviations of a track's last point continues it; one farther starts
    a track of its own (so does a second point of one search beside it, joining that new track); a track
    unseen for three searches ends, and the same point then starts a new one."""
    tracks = ObstacleTracks()
    t, new = tracks.update([[10.0, 0.0, 30.0]], [1.0])
    assert t.tolist() == [0] and new.tolist() == [True]
    t, new = tracks.update([[11.5, 0.5, 30.5], [30.0, 0.0, 5.0], [31.0, 0.0, 5.0]], [1.0, 1.0, 1.0])
    assert t.tolist() == [0, 1, 1] and new.tolist() == [False, True, True]
    t, new = tracks.update([[10.0, 0.0, 30.0 + 4.5]], [1.0])  # 4.5 m from the last point: beyond 3 sqrt(2) m
    assert new.tolist() == [True] and t[0] == 2
    for _ in range(3):
        tracks.update(np.zeros((0, 3)), np.zeros(0))
    assert tracks.n_tracks == 0
    t, new = tracks.update([[10.0, 0.0, 34.5]], [1.0])
    assert new.tolist() == [True] and t[0] == 3


class Reporter(Estimator):
    """A toy that reports an event on every other frame."""

    name = "reporter"
    outputs = (Output("reporter_frame", "1", "the frame index"),)

    def measure(self, inputs):
        events = (("INFO", f"frame {inputs.index} seen"),) if inputs.index % 2 == 0 else ()
        return Measurement({"reporter_frame": float(inputs.index)}, events=events)


@pytest.fixture
def reporter():
    estimators.register(Reporter)
    yield Reporter
    estimators.unregister(Reporter.name)


def test_an_estimators_events_reach_the_frame(reporter):
    """Any estimator's Measurement.events are appended to its frame's events, in the frame they belong to."""
    sim = Simulation(scenario_from_dict(hover_data(duration_s=0.3)))
    events = {f.index: list(f.events) for f in sim.frames()}
    assert events == {0: [("INFO", "frame 0 seen")], 1: [], 2: [("INFO", "frame 2 seen")], 3: []}
