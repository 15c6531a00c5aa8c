"""Range and velocity from the ramps' beats: a triangle's up and down ramps, a sawtooth's range-Doppler
coupling, and the slant-range correction of a tilted boresight."""

from __future__ import annotations

import numpy as np

from radar.constants import SPEED_OF_LIGHT_M_S
from radar.errors import ConfigError
from radar.waveform import FMCWParams


def triangle_range_velocity(up_beat_hz, down_beat_hz, params: FMCWParams):
    """Range and radial velocity from a triangle's up- and down-ramp beats (the signs of docs/conventions.md).

    f_b1 = f_b - f_d (up), f_b2 = f_b + f_d (down), so f_b = (f_b1 + f_b2)/2 and f_d = (f_b2 - f_b1)/2
    (Mars paper eqs. 4-5; its eq. 6 prints the opposite sign). R from f_b with the installation delay
    removed; v_r = f_d c / (2 f_c), > 0 closing.

    Parameters
    ----------
    up_beat_hz, down_beat_hz : float or array, Hz
        Beats as measured (real sampling: magnitudes, valid while f_b > |f_d|).
    params : FMCWParams
        A triangle.

    Returns
    -------
    range_m : float or array, m
    radial_velocity_m_s : float or array, m/s
    """
    if params.shape != "triangle":
        raise ConfigError(f"shape: triangle_range_velocity needs a triangle sweep, got {params.shape!r}")
    f1 = np.asarray(up_beat_hz, dtype=float)
    f2 = np.asarray(down_beat_hz, dtype=float)
    fb = 0.5 * (f1 + f2)
    fd = 0.5 * (f2 - f1)
    return params.range_from_beat_m(fb), fd * SPEED_OF_LIGHT_M_S / (2.0 * params.carrier_hz)


def sawtooth_range_m(beat_hz, params: FMCWParams):
    """Range from a sawtooth (up-ramp) beat, m: the range-Doppler coupled estimate.

    The up-ramp beat is f_b - f_d, so R_hat = R + :func:`sawtooth_range_bias_m` (v_r). Works for any
    shape's up ramp (a triangle's up ramp alone has the same coupling).
    """
    return params.range_from_beat_m(np.asarray(beat_hz, dtype=float))


def sawtooth_range_bias_m(radial_velocity_m_s, params: FMCWParams):
    """Range error of an up-ramp-only estimate, m: -f_d / (2S/c) = -v_r f_c / S (closing reads short)."""
    v = np.asarray(radial_velocity_m_s, dtype=float)
    return -v * params.carrier_hz / params.slope_hz_per_s


def boresight_tilt_rad(roll_rad, pitch_rad):
    """Angle between a body-+z (nadir) antenna's boresight and the local vertical, rad.

    cos(theta) = cos(roll) cos(pitch) (the body z axis in a level frame after yaw-pitch-roll).
    """
    return np.arccos(np.clip(np.cos(roll_rad) * np.cos(pitch_rad), -1.0, 1.0))


def vertical_range_m(slant_range_m, tilt_rad):
    """Altitude from a range measured along a tilted boresight: R = R' cos(theta) (Mars paper Sec. IV-E,
    R' = R sec(theta)), m.

    Valid only when nadir is outside the beam: then the range measured is the slant range along the
    boresight. When the beam still covers nadir the nearest return comes from directly below, the range
    measured is already the altitude, and this correction would make it too short.

    Parameters
    ----------
    slant_range_m : float or array, m
    tilt_rad : float or array, rad
        Boresight angle from the vertical (:func:`boresight_tilt_rad`).
    """
    tilt = np.asarray(tilt_rad, dtype=float)
    if np.any(np.abs(tilt) >= np.pi / 2):
        raise ConfigError("tilt_rad: the boresight must point below the horizon (|tilt| < pi/2)")
    return np.asarray(slant_range_m, dtype=float) * np.cos(tilt)
