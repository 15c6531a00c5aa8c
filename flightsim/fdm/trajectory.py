"""Kinematic mode: fly a recorded trajectory (a flight-test log) over the scene instead of JSBSim.

A trajectory file is a CSV with a header row and the columns
``time_s, east_m, north_m, up_m, roll_deg, pitch_deg, yaw_deg`` (scene frame) or
``time_s, lat_deg, lon_deg, alt_m, roll_deg, pitch_deg, yaw_deg`` (geodetic, height above the ellipsoid),
attitude as z-y-x Euler angles of the body (x forward, y right, z down) against the scene's NED axes
(geodetic files: against the local NED axes at each point). It is resampled to the simulation rate with
a cubic spline through the positions (velocity is the spline's derivative) and spherical linear
interpolation (slerp) of the attitude, as MATLAB's radar altimeter example flies a recorded path.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.interpolate import CubicSpline
from scipy.spatial.transform import Rotation, Slerp

from flightsim.errors import UserError
from flightsim.fdm.jsbsim_fdm import FlightState, TerrainFn, flat_terrain
from flightsim.fdm.planet import EARTH, ENU_TO_NED, SceneFrame, mars_glenn_atmosphere, speed_of_sound_m_s
from radar.frames import euler_from_body_to_ned

ENU_COLUMNS = ("time_s", "east_m", "north_m", "up_m", "roll_deg", "pitch_deg", "yaw_deg")
GEODETIC_COLUMNS = ("time_s", "lat_deg", "lon_deg", "alt_m", "roll_deg", "pitch_deg", "yaw_deg")


@dataclass(frozen=True)
class Trajectory:
    """A recorded trajectory in the scene frame.

    Attributes
    ----------
    time_s : (n,) float, seconds, strictly increasing
    position_enu_m : (n, 3) float, metres
    euler_rad : (n, 3) float, radians
        roll, pitch, yaw of the body against the scene's NED axes.
    """

    time_s: np.ndarray
    position_enu_m: np.ndarray
    euler_rad: np.ndarray

    def __post_init__(self):
        t = np.asarray(self.time_s, float)
        if t.ndim != 1 or len(t) < 4:
            raise UserError("trajectory.time_s: need at least 4 samples")
        if not np.all(np.diff(t) > 0.0):
            raise UserError("trajectory.time_s: times must be strictly increasing")
        if np.shape(self.position_enu_m) != (len(t), 3) or np.shape(self.euler_rad) != (len(t), 3):
            raise UserError("trajectory: position and attitude need one row of 3 values per time")
        if not (np.all(np.isfinite(self.position_enu_m)) and np.all(np.isfinite(self.euler_rad))):
            raise UserError("trajectory: positions and attitudes must be finite")


def write_trajectory_csv(path: str | Path, traj: Trajectory) -> None:
    """Write a trajectory as an ENU CSV (``ENU_COLUMNS``), metres to 1e-6 and degrees to 1e-9."""
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(ENU_COLUMNS)
        deg = np.degrees(traj.euler_rad)
        for t, p, a in zip(traj.time_s, traj.position_enu_m, deg):
            w.writerow([f"{t:.9f}", f"{p[0]:.6f}", f"{p[1]:.6f}", f"{p[2]:.6f}", f"{a[0]:.9f}", f"{a[1]:.9f}",
                        f"{a[2]:.9f}"])


def read_trajectory_csv(path: str | Path, frame: SceneFrame) -> Trajectory:
    """Read an ENU or geodetic trajectory CSV into the scene frame (``UserError`` naming the file)."""
    path = Path(path)
    try:
        with open(path, newline="") as fh:
            rows = list(csv.reader(fh))
    except OSError as e:
        raise UserError(f"{path}: cannot read trajectory ({e.strerror})") from None
    except UnicodeDecodeError:
        raise UserError(f"{path}: not a text (CSV) file") from None
    if not rows:
        raise UserError(f"{path}: empty trajectory file")
    header = tuple(c.strip() for c in rows[0])
    if header not in (ENU_COLUMNS, GEODETIC_COLUMNS):
        raise UserError(f"{path}: header must be {','.join(ENU_COLUMNS)} or {','.join(GEODETIC_COLUMNS)}")
    try:
        data = np.array([[float(x) for x in r] for r in rows[1:] if r], dtype=float)
    except ValueError as e:
        raise UserError(f"{path}: not a number ({e})") from None
    if data.ndim != 2 or data.shape[1] != 7:
        raise UserError(f"{path}: every row needs 7 values")
    euler = np.radians(data[:, 4:7])
    if header == GEODETIC_COLUMNS:
        lat, lon = np.radians(data[:, 1]), np.radians(data[:, 2])
        pos = frame.geodetic_to_enu(lat, lon, data[:, 3])
        # attitude given against the local NED axes at each point: rotate into the scene's
        sl, cl, so, co = np.sin(lat), np.cos(lat), np.sin(lon), np.cos(lon)
        z = np.zeros_like(lat)
        # columns: local north, east, down unit vectors in ECEF, (n, 3, 3)
        r_local = np.stack([np.stack([-sl * co, -sl * so, cl], -1), np.stack([-so, co, z], -1),
                            np.stack([-cl * co, -cl * so, -sl], -1)], axis=-1)
        m = ENU_TO_NED @ frame.r_enu_to_ecef.T @ r_local
        euler = _matrices_to_euler(m @ _euler_to_matrices(euler))
    else:
        pos = data[:, 1:4]
    return Trajectory(data[:, 0], pos, euler)


def _euler_to_matrices(euler: np.ndarray) -> np.ndarray:
    """(n, 3) roll, pitch, yaw (rad) to (n, 3, 3) body-to-NED rotations Rz(yaw) Ry(pitch) Rx(roll)."""
    return Rotation.from_euler("ZYX", np.asarray(euler, float)[:, ::-1]).as_matrix()


def _matrices_to_euler(r: np.ndarray) -> np.ndarray:
    """(n, 3, 3) rotations to (n, 3) roll, pitch, yaw (rad); inverse of :func:`_euler_to_matrices`."""
    pitch = -np.arcsin(np.clip(r[:, 2, 0], -1.0, 1.0))
    return np.column_stack([np.arctan2(r[:, 2, 1], r[:, 2, 2]), pitch, np.arctan2(r[:, 1, 0], r[:, 0, 0])])


class KinematicFlight:
    """Fly a :class:`Trajectory` at a fixed step, with the FDM's ``step()``/``state()`` interface.

    Parameters
    ----------
    traj : Trajectory
    frame : SceneFrame
    terrain : callable (east_m, north_m) -> up_m, optional
    dt_s : float
        Simulation step; the flight starts at ``traj.time_s[0]`` and ends at its last time.
    """

    def __init__(self, traj: Trajectory, frame: SceneFrame, terrain: TerrainFn | None = None,
                 dt_s: float = 1.0 / 120.0):
        self.traj = traj
        self.frame = frame
        self.terrain = terrain or flat_terrain
        self.dt_s = float(dt_s)
        t = np.asarray(traj.time_s, float)
        self._t0, self._t1 = float(t[0]), float(t[-1])
        self._spline = CubicSpline(t, np.asarray(traj.position_enu_m, float), axis=0, bc_type="not-a-knot")
        self._slerp = Slerp(t, Rotation.from_matrix(_euler_to_matrices(np.asarray(traj.euler_rad, float))))
        self._k = 0

    @property
    def time_s(self) -> float:
        return self._t0 + self._k * self.dt_s

    @property
    def done(self) -> bool:
        return self.time_s > self._t1 + 1e-9

    def step(self, n: int = 1) -> None:
        self._k += n

    def state(self) -> FlightState:
        """The interpolated state at the current time (body rates from the attitude's rate of change)."""
        t = min(self.time_s, self._t1)
        pos = self._spline(t)
        vel = self._spline(t, 1)
        r_now = self._slerp([t])[0]
        roll, pitch, yaw = euler_from_body_to_ned(r_now.as_matrix())
        h = 1e-3
        ta, tb = max(self._t0, t - h), min(self._t1, t + h)
        ra, rb = self._slerp([ta, tb])
        # body rates: rotation vector of R(t-h)^T R(t+h) over 2h, in the body frame
        rates = (ra.inv() * rb).as_rotvec() / (tb - ta)
        lat, lon, hgeo = self.frame.enu_to_geodetic(pos)
        if self.frame.planet is EARTH or self.frame.planet.name == "earth":
            tk = 288.15 - 0.0065 * float(pos[2])
            p_pa = 101325.0 * (tk / 288.15) ** 5.2559
            rho = p_pa / (287.05 * tk)
        else:
            tk, p_pa, rho = (float(x) for x in mars_glenn_atmosphere(float(pos[2])))
        v = float(np.linalg.norm(vel))
        ground = float(self.terrain(float(pos[0]), float(pos[1])))
        return FlightState(
            time_s=self.time_s,
            position_enu_m=pos,
            velocity_enu_m_s=vel,
            roll_rad=roll,
            pitch_rad=pitch,
            yaw_rad=yaw,
            body_rates_rad_s=rates,
            airspeed_m_s=v,
            mach=v / float(speed_of_sound_m_s(self.frame.planet, tk)),
            alpha_rad=math.nan,
            beta_rad=math.nan,
            height_agl_m=float(pos[2]) - ground,
            altitude_geodetic_m=float(hgeo),
            terrain_elevation_m=float(hgeo) - (float(pos[2]) - ground),
            lat_rad=float(lat),
            lon_rad=float(lon),
            density_kg_m3=float(rho),
            pressure_pa=float(p_pa),
            temperature_k=float(tk),
            qbar_pa=0.5 * float(rho) * v * v,
            wow=float(pos[2]) - ground <= 0.0,
            throttle=math.nan,
        )


def trajectory_from_log(log) -> Trajectory:
    """The trajectory of a :class:`flightsim.fdm.flight.FlightLog` (positions and attitudes)."""
    pos = np.column_stack([log["east_m"], log["north_m"], log["up_m"]])
    eul = np.column_stack([log["roll_rad"], log["pitch_rad"], log["yaw_rad"]])
    return Trajectory(np.asarray(log["time_s"], float), pos, eul)
