"""Link budget: the radar equation for point and extended targets, SNR, attenuation vs altitude.

Extended target (a flat surface of normalized cross section sigma0 under the beam):

- Closed form, Mars paper eqs. (9)-(10): SNR = P_t G^2 sigma lambda^2 / ((4 pi)^3 R^4 L_s k T B F_n) with
  sigma = sigma0 pi R^2 tan^2(Phi/2) / 1.33^2, Phi the half-power beamwidth
  (:func:`received_power_eq10_w`, :func:`noise_power_for`).
- Numerical: P_r = P_t lambda^2 / ((4 pi)^3 L_s) * integral of G_t(psi) G_r(psi) sigma0(theta) / R^4 dA over
  the plane (:func:`received_power_footprint_w`). Over a flat plane at height h, with theta the incidence
  angle (= the angle of the ray from the vertical) and phi its azimuth, dA / R^4 = sin(theta) cos(theta)
  d theta d phi / h^2: the integrand is smooth and the quadrature runs in (theta, phi) around nadir, with
  Gauss-Legendre nodes restricted to where the two-way pattern is above 1e-9 of its peak. The antenna
  may be slanted by ``tilt_rad`` (the Mars paper's Fig. 13); psi is then the angle from the tilted
  boresight.

For a Gaussian beam G0 exp(-4 ln 2 psi^2 / Phi^2) and constant sigma0 the integral has the small-angle
closed form pi G0^2 sigma0 Phi^2 / (8 ln 2 h^2) (:func:`received_power_gaussian_beam_w`), 1.06 dB above
eq. (10): eq. (10)'s 1.33 would have to be sqrt(2 ln 2) = 1.177 to match a Gaussian beam.

Noise. The Mars paper's eq. (9) prints k T B F_n; the simulation uses T_sys = T_ant + 290 (F - 1) over
the noise bandwidth (docs/conventions.md, :mod:`radar.noise`). Both are given: ``snr_db`` (eq. 9 as printed) and
``snr_tsys_db``.

Point target: P_r = P_t G_t G_r lambda^2 sigma / ((4 pi)^3 R^4 L_s) (:func:`received_power_point_w`).

Attenuation vs altitude (landing paper Fig. 10): the radar equation's relative attenuation
40 log10(h / h_ref) for a point target and 20 log10(h / h_ref) for a beam-filling surface, against the
round-trip delay tau = 2 h / c (landing paper eq. 8).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from radar.antenna import CosinePowerPattern, GaussianBeam, level_angle_rad
from radar.apertures import CircularAperture
from radar.constants import SPEED_OF_LIGHT_M_S
from radar.errors import ConfigError
from radar.noise import db_to_linear, linear_to_db, noise_power_eq9_w, noise_power_w, system_temperature_k

FOUR_PI_CUBED = (4.0 * math.pi) ** 3
PATTERNS = ("gaussian", "cos_n", "uniform_aperture", "tapered_aperture")
EQ10_FACTOR = 1.33  # Mars paper eq. (10)


# --- closed forms -----------------------------------------------------------------------------------------
def illuminated_area_eq10_m2(range_m, beamwidth_rad: float):
    """Illuminated area pi R^2 tan^2(Phi/2) / 1.33^2 of Mars paper eq. (10); ``range_m`` any shape, m^2."""
    r = np.asarray(range_m, dtype=float)
    return math.pi * r**2 * math.tan(beamwidth_rad / 2.0) ** 2 / EQ10_FACTOR**2


def received_power_point_w(tx_power_w, tx_gain, rx_gain, wavelength_m, rcs_m2, range_m, loss_db=0.0):
    """Point-target radar equation P_t G_t G_r lambda^2 sigma / ((4 pi)^3 R^4 L), W (arrays broadcast).

    Gains linear, ``rcs_m2`` m^2, ``range_m`` m, ``loss_db`` the feeder loss L_s in dB (Mars eq. 9). A surface
    facet of area A seen at incidence theta is a point target of sigma = sigma0(theta) A: summed incoherently
    over facets this converges to :func:`received_power_footprint_w`.
    """
    r = np.asarray(range_m, dtype=float)
    return (tx_power_w * tx_gain * rx_gain * wavelength_m**2 * np.asarray(rcs_m2, dtype=float)
            / (FOUR_PI_CUBED * r**4 * db_to_linear(loss_db)))


def received_power_eq10_w(tx_power_w, tx_gain, rx_gain, wavelength_m, sigma0, range_m, beamwidth_rad,
                          loss_db=0.0):
    """Extended-target power, Mars paper eqs. (9)-(10): the point equation with sigma = sigma0 * eq. (10) area.

    ``sigma0`` linear (any shape, broadcast with ``range_m``), W.
    """
    rcs = np.asarray(sigma0, dtype=float) * illuminated_area_eq10_m2(range_m, beamwidth_rad)
    return received_power_point_w(tx_power_w, tx_gain, rx_gain, wavelength_m, rcs, range_m, loss_db)


def received_power_gaussian_beam_w(tx_power_w, peak_gain, wavelength_m, sigma0, altitude_m, beamwidth_rad,
                                   loss_db=0.0):
    """Small-angle closed form of the footprint integral for two equal Gaussian beams at nadir, W.

    P_r = P_t lambda^2 G0^2 sigma0 pi Phi^2 / ((4 pi)^3 8 ln 2 h^2 L): from dA/R^4 = 2 pi psi d psi / h^2
    and the integral of exp(-8 ln 2 psi^2 / Phi^2) 2 pi psi d psi = pi Phi^2 / (8 ln 2).
    """
    h = np.asarray(altitude_m, dtype=float)
    return (tx_power_w * wavelength_m**2 * peak_gain**2 * np.asarray(sigma0, dtype=float) * math.pi
            * beamwidth_rad**2 / (FOUR_PI_CUBED * 8.0 * math.log(2.0) * h**2 * db_to_linear(loss_db)))


# --- numerical footprint integral -------------------------------------------------------------------------
def _support_half_angle(tx_pattern, rx_pattern, level: float = 1e-9) -> float:
    stated = [getattr(p, "support_half_angle_rad", None) for p in (tx_pattern, rx_pattern)]
    if all(s is not None for s in stated):  # patterns with nulls and sidelobes state their support
        return float(min(stated))
    class _Two:
        def gain(self, psi):
            return tx_pattern.gain(psi) * rx_pattern.gain(psi)

    return level_angle_rad(_Two(), level)


@functools.lru_cache(maxsize=16)
def _gauss_legendre(n: int) -> tuple[np.ndarray, np.ndarray]:
    x, w = np.polynomial.legendre.leggauss(n)
    x.setflags(write=False)
    w.setflags(write=False)
    return x, w


def _sigma0_of(sigma0_model):
    if hasattr(sigma0_model, "sigma0"):
        return sigma0_model.sigma0
    if callable(sigma0_model):
        return sigma0_model
    value = float(sigma0_model)
    return lambda theta: np.full(np.shape(theta), value)


def footprint_integral(tx_pattern, rx_pattern, sigma0_model, tilt_rad: float = 0.0, *, n_theta: int = 400,
                       n_phi: int = 400) -> float:
    """J = integral of G_t(psi) G_r(psi) sigma0(theta) sin(theta) cos(theta) d theta d phi over a flat plane.

    The received power is P_t lambda^2 J / ((4 pi)^3 h^2 L_s) (flat plane at height h: J is independent
    of h).

    Parameters
    ----------
    tx_pattern, rx_pattern : patterns of :mod:`radar.antenna` (rotationally symmetric about boresight)
        Only their ``gain(psi)`` is used: psi is measured from a boresight ``tilt_rad`` from the vertical,
        whatever the patterns' own ``boresight`` says.
    sigma0_model : a model of :mod:`radar.backscatter`, a callable sigma0(theta_rad), or a linear number
    tilt_rad : float
        Angle of the boresight from the vertical (the slant angle of the Mars paper's Fig. 13), radians.
    n_theta, n_phi : int
        Gauss-Legendre nodes in incidence angle and azimuth over the pattern's support.

    Returns
    -------
    float, steradians-weighted gain (dimensionless)
    """
    tilt = abs(float(tilt_rad))
    if not tilt < math.pi / 2:
        raise ConfigError(f"tilt_rad: must be below pi/2 in magnitude, got {tilt_rad!r}")
    sig = _sigma0_of(sigma0_model)
    psi_max = _support_half_angle(tx_pattern, rx_pattern)
    th_lo, th_hi = max(0.0, tilt - psi_max), min(math.pi / 2, tilt + psi_max)
    if tilt - psi_max > 0:  # nadir outside the support: only a wedge of azimuths sees the beam
        phi_hi = math.asin(min(1.0, math.sin(psi_max) / math.sin(tilt)))
    else:
        phi_hi = math.pi
    xt, wt = _gauss_legendre(int(n_theta))
    xp, wp = _gauss_legendre(int(n_phi))
    theta = 0.5 * (th_hi - th_lo) * (xt + 1.0) + th_lo
    w_theta = 0.5 * (th_hi - th_lo) * wt
    phi = 0.5 * phi_hi * (xp + 1.0)  # [0, phi_hi]; the pattern is symmetric in phi: double it
    w_phi = 0.5 * phi_hi * wp
    st, ct = np.sin(theta)[:, None], np.cos(theta)[:, None]
    cos_psi = st * np.cos(phi)[None, :] * math.sin(tilt) + ct * math.cos(tilt)
    psi = np.arccos(np.clip(cos_psi, -1.0, 1.0))
    integrand = tx_pattern.gain(psi) * rx_pattern.gain(psi) * (sig(theta) * np.sin(theta) * np.cos(theta))[:, None]
    return float(2.0 * (w_theta @ integrand @ w_phi))


def received_power_footprint_w(tx_power_w, tx_pattern, rx_pattern, wavelength_m, sigma0_model, altitude_m,
                               tilt_rad: float = 0.0, loss_db: float = 0.0, **quadrature):
    """Numerical extended-target radar equation over a flat plane, W.

    P_r = P_t lambda^2 / ((4 pi)^3 L) * integral of G_t G_r sigma0(theta) / R^4 dA (see
    :func:`footprint_integral`). ``altitude_m`` any shape (m); returns the same shape.
    """
    j = footprint_integral(tx_pattern, rx_pattern, sigma0_model, tilt_rad, **quadrature)
    h = np.asarray(altitude_m, dtype=float)
    return tx_power_w * wavelength_m**2 * j / (FOUR_PI_CUBED * h**2 * db_to_linear(loss_db))


# --- attenuation vs altitude (landing paper Fig. 10) ------------------------------------------------------
def round_trip_delay_s(altitude_m):
    """tau = 2 h / c (landing paper eq. 8), s; any shape."""
    return 2.0 * np.asarray(altitude_m, dtype=float) / SPEED_OF_LIGHT_M_S


def relative_attenuation_db(altitude_m, reference_m: float = 1.0, target: Literal["point", "extended"] = "point"):
    """Attenuation relative to ``reference_m`` from the radar equation, dB (positive = weaker).

    Point target: P_r ~ R^-4, 40 log10(h / h_ref). Beam-filling surface: P_r ~ R^-2, 20 log10(h / h_ref).
    """
    n = {"point": 40.0, "extended": 20.0}.get(target)
    if n is None:
        raise ConfigError(f"target: must be 'point' or 'extended', got {target!r}")
    return n * np.log10(np.asarray(altitude_m, dtype=float) / reference_m)


# --- a radar's link budget ------------------------------------------------------------------------------
@dataclass(frozen=True)
class LinkBudget:
    """The link-budget side of a radar (the FM-CW side is :class:`radar.waveform.FMCWParams`).

    Parameters
    ----------
    tx_power_dbm : float
        Transmitted power P_t, dBm.
    tx_gain_dbi, rx_gain_dbi : float
        Peak antenna gains, dBi.
    beamwidth_rad : float
        Full half-power beamwidth Phi of each antenna, radians.
    feeder_loss_db : float
        L_s of eq. (9), dB (total, as printed).
    noise_figure_db : float
        Receiver noise figure F_n, dB.
    temperature_k : float
        T of eq. (9) as printed, K.
    antenna_temperature_k : float
        T_ant for T_sys = T_ant + 290 (F - 1), K.
    eq9_bandwidth_hz : float or None
        B of eq. (9) as printed; None: the FM-CW noise bandwidth.
    highpass_hz : float or None
        Cut-off of the IF high-pass filter (the Mars bench's 15 kHz), Hz.
    fft_points : int or None
        N of eq. (8) (FFT length, with zero padding or consecutive ramps); None: samples per ramp.
    pattern : {"gaussian", "cos_n", "uniform_aperture", "tapered_aperture"}
        Shape given to the beamwidth by :meth:`antenna_patterns`; the apertures have sidelobes and a back
        lobe (:mod:`radar.apertures`).
    """

    tx_power_dbm: float
    tx_gain_dbi: float
    rx_gain_dbi: float
    beamwidth_rad: float
    feeder_loss_db: float = 0.0
    noise_figure_db: float = 6.0
    temperature_k: float = 290.0
    antenna_temperature_k: float = 290.0
    eq9_bandwidth_hz: float | None = None
    highpass_hz: float | None = None
    fft_points: int | None = None
    pattern: Literal["gaussian", "cos_n", "uniform_aperture", "tapered_aperture"] = "gaussian"

    def __post_init__(self) -> None:
        for name in ("tx_power_dbm", "tx_gain_dbi", "rx_gain_dbi", "feeder_loss_db", "noise_figure_db"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v)):
                raise ConfigError(f"{name}: must be a finite number, got {v!r}")
        if self.feeder_loss_db < 0:
            raise ConfigError(f"feeder_loss_db: must be >= 0 dB, got {self.feeder_loss_db!r}")
        if self.noise_figure_db < 0:
            raise ConfigError(f"noise_figure_db: must be >= 0 dB, got {self.noise_figure_db!r}")
        if not (isinstance(self.beamwidth_rad, int | float) and 0 < self.beamwidth_rad < math.pi):
            raise ConfigError(f"beamwidth_rad: must be in (0, pi), got {self.beamwidth_rad!r}")
        for name in ("temperature_k", "antenna_temperature_k"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v >= 0):
                raise ConfigError(f"{name}: must be a finite temperature >= 0 K, got {v!r}")
        for name in ("eq9_bandwidth_hz", "highpass_hz"):
            v = getattr(self, name)
            if v is not None and not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                raise ConfigError(f"{name}: must be a finite positive number, got {v!r}")
        if self.fft_points is not None and not (isinstance(self.fft_points, int) and self.fft_points >= 2):
            raise ConfigError(f"fft_points: must be an integer >= 2, got {self.fft_points!r}")
        if self.pattern not in PATTERNS:
            raise ConfigError(f"pattern: must be one of {', '.join(PATTERNS)}, got {self.pattern!r}")
        if self.pattern.endswith("_aperture") and not self.beamwidth_rad < math.pi / 2:
            raise ConfigError(f"beamwidth_rad: an aperture pattern needs a beam below 90 deg, got "
                              f"{math.degrees(self.beamwidth_rad):.4g} deg")

    @property
    def tx_power_w(self) -> float:
        return 1e-3 * 10.0 ** (self.tx_power_dbm / 10.0)

    @property
    def tx_gain(self) -> float:
        return 10.0 ** (self.tx_gain_dbi / 10.0)

    @property
    def rx_gain(self) -> float:
        return 10.0 ** (self.rx_gain_dbi / 10.0)

    @property
    def system_temperature_k(self) -> float:
        return system_temperature_k(self.antenna_temperature_k, self.noise_figure_db)

    def antenna_patterns(self):
        """(tx, rx) patterns with the printed peak gains and beamwidth, boresight body +z."""
        if self.pattern == "gaussian":
            return (GaussianBeam(self.tx_gain_dbi, self.beamwidth_rad),
                    GaussianBeam(self.rx_gain_dbi, self.beamwidth_rad))
        if self.pattern.endswith("_aperture"):
            taper = self.pattern.removesuffix("_aperture")
            return (CircularAperture(self.tx_gain_dbi, self.beamwidth_rad, taper),
                    CircularAperture(self.rx_gain_dbi, self.beamwidth_rad, taper))
        return (CosinePowerPattern.from_beamwidth(self.beamwidth_rad, self.tx_gain_dbi),
                CosinePowerPattern.from_beamwidth(self.beamwidth_rad, self.rx_gain_dbi))


def noise_power_for(budget: LinkBudget, noise_bandwidth_hz: float, form: Literal["eq9", "tsys"]) -> float:
    """Noise power, W: ``"eq9"`` k T B F_n as printed (B = ``eq9_bandwidth_hz`` or the noise bandwidth),
    ``"tsys"`` k T_sys B_noise (the simulation's)."""
    if form == "eq9":
        b = budget.eq9_bandwidth_hz if budget.eq9_bandwidth_hz is not None else noise_bandwidth_hz
        return noise_power_eq9_w(budget.temperature_k, b, budget.noise_figure_db)
    if form == "tsys":
        return noise_power_w(budget.system_temperature_k, noise_bandwidth_hz)
    raise ConfigError(f"form: must be 'eq9' or 'tsys', got {form!r}")


def snr_eq10_db(budget: LinkBudget, wavelength_m: float, noise_bandwidth_hz: float, altitude_m, sigma0_db,
                form: Literal["eq9", "tsys"] = "eq9"):
    """Per-sample IF SNR from the closed form, Mars paper eqs. (9)-(10), dB; arrays broadcast.

    ``form="eq9"``: noise k T B F_n as printed; ``"tsys"``: k T_sys B_noise.
    """
    pr = received_power_eq10_w(budget.tx_power_w, budget.tx_gain, budget.rx_gain, wavelength_m,
                               db_to_linear(sigma0_db), altitude_m, budget.beamwidth_rad, budget.feeder_loss_db)
    return linear_to_db(pr / noise_power_for(budget, noise_bandwidth_hz, form))


def snr_footprint_db(budget: LinkBudget, wavelength_m: float, noise_bandwidth_hz: float, altitude_m,
                     sigma0_model, tilt_rad: float = 0.0, form: Literal["eq9", "tsys"] = "tsys", **quadrature):
    """Per-sample IF SNR from the numerical footprint integral with the budget's patterns, dB."""
    tx, rx = budget.antenna_patterns()
    pr = received_power_footprint_w(budget.tx_power_w, tx, rx, wavelength_m, sigma0_model, altitude_m,
                                    tilt_rad, budget.feeder_loss_db, **quadrature)
    return linear_to_db(pr / noise_power_for(budget, noise_bandwidth_hz, form))


def fft_bin_range_eq8_m(modulation_hz: float, sweep_bandwidth_hz: float, sample_rate_hz: float,
                        fft_points: int) -> float:
    """Altitude per FFT bin, Mars paper eq. (8): Delta R = c / (4 f_m Delta f) * f_s / N (triangle), m."""
    return SPEED_OF_LIGHT_M_S / (4.0 * modulation_hz * sweep_bandwidth_hz) * sample_rate_hz / fft_points


# --- design numbers of one radar -----------------------------------------------------------------------
def default_altitudes_m(max_range_m: float, start_m: float = 200.0) -> np.ndarray:
    """Altitudes for a budget table: 1-2-5 steps from ``start_m`` (200 m; 1 m when the radar's maximum
    range is below it) up to ``max_range_m``, which is always included; (n,) float, m."""
    if max_range_m <= start_m:
        start_m = 1.0
    decades = np.arange(math.floor(math.log10(start_m)), math.ceil(math.log10(max_range_m)) + 1)
    steps = (10.0 ** decades[:, None] * np.array([1.0, 2.0, 5.0])[None, :]).ravel()
    steps = steps[(steps >= start_m * (1 - 1e-12)) & (steps < max_range_m * (1 - 1e-9))]
    if start_m not in steps:
        steps = np.concatenate([[start_m], steps])
    return np.unique(np.concatenate([steps, [max_range_m]]))


def design_numbers(fmcw, budget: LinkBudget) -> dict:
    """The FM-CW design numbers and the link budget of one radar as a flat dict (SI units, dB where named).

    ``fmcw`` is a :class:`radar.waveform.FMCWParams`. ``fft_bin_range_m`` is eq. (8) with the budget's
    ``fft_points`` (N; default the samples per ramp); ``ramp_bin_range_m`` is one ramp's f_s / n bin.
    """
    n_fft = budget.fft_points if budget.fft_points is not None else fmcw.n_samples
    bn = fmcw.effective_noise_bandwidth_hz
    max_range = fmcw.max_range_m if fmcw.max_range_m is not None else fmcw.max_unambiguous_range_m
    return {
        "carrier_hz": fmcw.carrier_hz,
        "wavelength_m": fmcw.wavelength_m,
        "sweep_bandwidth_hz": fmcw.sweep_bandwidth_hz,
        "modulation_hz": fmcw.modulation_hz,
        "shape": fmcw.shape,
        "sampling": fmcw.sampling,
        "sample_rate_hz": fmcw.sample_rate_hz,
        "samples_per_ramp": fmcw.n_samples,
        "fft_points": n_fft,
        "slope_hz_per_s": fmcw.slope_hz_per_s,
        "beat_hz_per_m": fmcw.beat_hz_per_m,
        "range_resolution_m": fmcw.range_resolution_m,
        "fft_bin_range_m": fmcw.fft_bin_hz * fmcw.n_samples / n_fft / fmcw.beat_hz_per_m,
        "ramp_bin_range_m": fmcw.fft_bin_range_m,
        "max_unambiguous_range_m": fmcw.max_unambiguous_range_m,
        "max_range_m": max_range,
        "max_beat_hz": float(fmcw.beat_hz(max_range)),
        "nyquist_hz": fmcw.nyquist_hz,
        "installation_delay_s": fmcw.installation_delay_s,
        "installation_delay_equivalent_m": fmcw.installation_delay_s * SPEED_OF_LIGHT_M_S / 2,
        "highpass_hz": budget.highpass_hz,
        "tx_power_dbm": budget.tx_power_dbm,
        "tx_gain_dbi": budget.tx_gain_dbi,
        "rx_gain_dbi": budget.rx_gain_dbi,
        "beamwidth_deg": math.degrees(budget.beamwidth_rad),
        "two_way_half_angle_deg": math.degrees(budget.antenna_patterns()[0].two_way_half_angle_rad),
        "feeder_loss_db": budget.feeder_loss_db,
        "noise_figure_db": budget.noise_figure_db,
        "temperature_k": budget.temperature_k,
        "antenna_temperature_k": budget.antenna_temperature_k,
        "system_temperature_k": budget.system_temperature_k,
        "noise_bandwidth_hz": bn,
        "eq9_bandwidth_hz": budget.eq9_bandwidth_hz if budget.eq9_bandwidth_hz is not None else bn,
        "noise_power_eq9_dbm": float(linear_to_db(noise_power_for(budget, bn, "eq9")) + 30.0),
        "noise_power_tsys_dbm": float(linear_to_db(noise_power_for(budget, bn, "tsys")) + 30.0),
    }


def snr_rows(fmcw, budget: LinkBudget, altitudes_m=None, sigma0_db=(-20.0, -10.0, 0.0)) -> list[dict]:
    """SNR table over altitude and constant sigma0 (dB), one dict per (altitude, sigma0).

    Keys: ``altitude_m``, ``sigma0_db``, ``snr_db`` (eqs. 9-10 as printed, k T B F_n), ``snr_tsys_db``
    (eqs. 9-10 with k T_sys B_noise) and ``snr_footprint_tsys_db`` (the numerical footprint integral with
    the budget's patterns and T_sys: what the simulation's incoherent power gives over flat ground).
    """
    if altitudes_m is None:
        max_range = fmcw.max_range_m if fmcw.max_range_m is not None else fmcw.max_unambiguous_range_m
        altitudes_m = default_altitudes_m(max_range)
    h = np.asarray(altitudes_m, dtype=float)[:, None]
    s = np.asarray(sigma0_db, dtype=float)[None, :]
    lam, bn = fmcw.wavelength_m, fmcw.effective_noise_bandwidth_hz
    eq9 = snr_eq10_db(budget, lam, bn, h, s, "eq9")
    tsys = snr_eq10_db(budget, lam, bn, h, s, "tsys")
    unit = snr_footprint_db(budget, lam, bn, h, 1.0, 0.0, "tsys")  # constant sigma0 = 1: scale by sigma0
    foot = unit + s
    rows = []
    for i in range(h.shape[0]):
        for j in range(s.shape[1]):
            rows.append({"altitude_m": float(h[i, 0]), "sigma0_db": float(s[0, j]), "snr_db": float(eq9[i, j]),
                         "snr_tsys_db": float(tsys[i, j]), "snr_footprint_tsys_db": float(foot[i, j])})
    return rows
