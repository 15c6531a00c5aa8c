"""The array altimeter: the leading edge of the first strong return along true nadir, the beam steered by
the attitude estimate (radar.imaging.array_altitude), and its vertical speed from the nadir return's
Doppler; optionally carried by a track of its own recent estimates (``processing.array_track``). Over sloping
ground the range is made vertical with the plane the estimator carries (flightsim.estimators.inclination
.GroundPlane): the beam steered at the plane's foot, the range divided by the cosine of its slope."""

from __future__ import annotations

import collections
import dataclasses
import math

import numpy as np

from flightsim.estimators.base import Estimator, Measurement, Output, flag
from flightsim.estimators.inclination import GroundPlane, fit_ground_plane
from flightsim.estimators.single import vertical_speed
from radar.frames import true_nadir_body
from radar.imaging import array_altitude, beam_profiles, noise_floor
from radar.imaging.adaptive import interference_covariance

_NADIR_SCENE = np.array([0.0, 0.0, -1.0])


class ArrayTrack:
    """The array altitude predicted for a time from the last valid estimates.

    Each valid estimate of the last second is carried forward with the median of their vertical speeds
    (the array's Doppler) and the median of those predictions is the track; a track whose newest
    estimate is more than three frames old is lost."""

    def __init__(self, frame_dt_s: float):
        self.frame_dt_s = frame_dt_s
        self._history: collections.deque = collections.deque(maxlen=64)  # (t, agl_array_m, vz_array_mps)

    def add(self, t_s: float, agl_m: float, vz_mps: float) -> None:
        self._history.append((t_s, agl_m, vz_mps))

    def predict_m(self, t_s: float) -> float | None:
        h = self._history
        if not h or t_s - h[-1][0] > 3.0 * self.frame_dt_s + 1e-9:
            return None
        recent = [e for e in h if e[0] >= h[-1][0] - 1.0]
        vz = np.array([e[2] for e in recent])
        vz = vz[np.isfinite(vz)]
        slope = float(np.median(vz)) if vz.size else 0.0
        # the median of the recent estimates carried forward: one wrong frame does not move the track
        return float(np.median([e[1] + slope * (t_s - e[0]) for e in recent]))


class ArrayAltimeter(Estimator):
    """``agl_array_m`` (against agl_true_m), its ``agl_array_valid`` flag and ``vz_array_mps``; NaN without a
    receive array. Its products feed the obstacle and inclination estimators and the recording's range-time and
    DOA views: the array's cube, ``array_estimate`` the nadir beam's estimate (its altitude the nadir range,
    the level ground the obstacle classes are measured from, and its range-time row), ``array_vertical`` the
    estimate the row reports, and ``ground_plane_fit`` on the frames that fit the plane.

    Sloping ground: the nadir beam's first return over a plane of slope theta is the foot of the
    perpendicular, at h cos theta (13 % short at 30 deg). When the carried :class:`GroundPlane` has a normal
    here, the estimate is re-measured along the foot and made vertical (radar.imaging.array_altitude with
    ``ground_normal``), and taken when it agrees with the nadir beam's (whose first return lies between the
    foot's range D and the vertical D / cos theta, within two range kernels: a closer return along the foot is
    something else than the plane); its vertical speed then comes from the radial velocity along the foot.
    Over level ground no plane is carried and the estimate is the nadir beam's, bit for bit.

    Interference (``processing.array_beamformer`` "mvdr" or "lcmv"): the nadir beam, and the foot's, are the
    adaptive beams of radar.imaging.adaptive, from the frame's interference-plus-noise covariance (the range
    bins of the array's cube whose power does not come from nadir), loaded ``array_diagonal_loading_db`` above
    the noise: the conventional beam's response toward the beam's axis, nulls toward an interferer off it. The
    products (the cube, the range-time row of the nadir beam) and the ground-plane fit stay conventional;
    "conventional", the default, is the steered Hann-tapered beam, bit for bit."""

    name = "array"
    outputs = (
        Output("agl_array_m", "m", "array altimeter: vertical distance to the ground below (null when invalid)",
               truth="agl_true_m", quantity="agl", plot="plots/agl/array"),
        flag("agl_array_valid", description="array estimate valid"),
        Output("vz_array_mps", "m/s", "array vertical speed from the return's Doppler, up positive (null when "
               "invalid)", truth="vz_true_mps", quantity="vz", plot="plots/vz/array"),
        flag("vz_array_valid", description="array vertical speed valid"),
    )

    def __init__(self, setup):
        super().__init__(setup)
        self.track = ArrayTrack(setup.frame_dt_s)
        # a fit every frame when the inclination estimator makes one anyway (it takes this one)
        self.plane = GroundPlane(setup.frame_dt_s, 1 if setup.processing.inclination else GroundPlane.EVERY)

    def measure(self, inputs):
        s, p = self.setup, self.setup.processing
        if s.array is None:
            return {"agl_array_m": math.nan, "agl_array_valid": False, "vz_array_mps": math.nan,
                    "vz_array_valid": False}
        r_est = inputs.r_radar_est
        cube = dataclasses.replace(inputs.cube, spectra=inputs.cube.spectra[1:])
        nadir = true_nadir_body(r_est)
        bf = None
        if p.array_beamformer != "conventional":
            bf = interference_covariance(cube, s.array, nadir, p.array_beamformer, p.array_diagonal_loading_db)
        pw, _ = beam_profiles(cube, s.array, nadir[None], beamformer=bf)
        threshold = p.threshold_db
        if p.array_dynamic_range_db is not None:
            # a return far below the nadir beam's strongest is a sidelobe/off-nadir echo, not the ground
            peak_db = 10 * math.log10(max(float(pw.max()), 1e-300) / max(float(noise_floor(pw)[0, 0]), 1e-300))
            threshold = max(threshold, peak_db - p.array_dynamic_range_db)
        if p.nadir_tolerance_deg is not None:
            tol = math.radians(p.nadir_tolerance_deg)
        else:
            # the leading-edge bin of a surface R below holds a disc of angular radius sqrt(2 w / R): the
            # one-source direction of its return scatters within it; anything further off is not nadir
            r_peak = float(cube.range_m[int(np.argmax(pw[0]))])
            tol = float(np.clip(math.sqrt(2 * cube.kernel_width_m / max(r_peak, 1e-3)), math.radians(4.0),
                                s.half_beam_rad))
        t = float(inputs.state.time_s)
        track = self.track.predict_m(t) if p.array_track else None
        xy = inputs.antenna_m[:2]
        kw = dict(rotation=r_est, threshold_db=threshold, min_rho=p.min_rho, nadir_tolerance_rad=tol,
                  max_candidates=p.max_candidates, edge_fit=p.array_edge_fit, track_m=track, beamformer=bf)
        est = array_altitude(cube, s.array, **kw)
        self.plane.note_direction(r_est @ est.direction_body)
        products = {}
        gate = 2.0 * cube.kernel_width_m
        if self.plane.wants_fit(inputs.index, xy):
            fit = products["ground_plane_fit"] = fit_ground_plane(cube, s.array, inputs)
            self.plane.add(inputs.index, xy, fit, est.range_m, gate)
        vertical = est
        carried = self.plane.normal(xy)
        if carried is not None:
            foot = array_altitude(cube, s.array, **kw, ground_normal=carried)
            if np.isfinite(foot.altitude_m) and (not np.isfinite(est.range_m)
                                                 or foot.range_m - gate <= est.range_m <= foot.altitude_m + gate):
                vertical = foot
        ok = bool(np.isfinite(vertical.altitude_m))
        agl = float(vertical.altitude_m) if ok else math.nan
        v_r = vertical.radial_velocity_m_s
        v_r = v_r if abs(v_r) <= p.max_radial_speed_m_s else math.nan
        look = _NADIR_SCENE if vertical.ground_normal is None else -vertical.ground_normal
        vz = vertical_speed(v_r, look, inputs.velocity_m_s) if ok else math.nan
        if ok:
            self.track.add(t, agl, vz)
        power, _ = beam_profiles(cube, s.array, est.nadir_body[None])
        return Measurement({"agl_array_m": agl, "agl_array_valid": ok, "vz_array_mps": vz,
                            "vz_array_valid": bool(math.isfinite(vz))},
                           {"array_cube": cube, "array_estimate": est, "array_vertical": vertical,
                            "range_time_row": 10 * np.log10(np.maximum(power[0], 1e-30)),
                            "range_axis_m": cube.range_m, **products})
