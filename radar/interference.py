"""Interference in the receiver's IF: other transmitters' signals on each receive element, coherent across the
array (docs/conventions.md, "Interference").

Sources (frozen dataclasses, SI units and radians):

- :class:`BaseStation5G`, a C-band (3.7-3.98 GHz) sector antenna at a mast: EIRP per channel, the out-of-band
  emission's EIRP density in the altimeter's band, and the altimeter's RF front-end selectivity (rejection in dB
  against frequency). Two mechanisms reach the IF:
  1. **in-band OOB noise**: the emission inside the altimeter's band is white over the band the dechirp looks at;
     mixed with the altimeter's own chirp it stays white, of the same PSD N_I (W/Hz at the receiver input), so it
     adds to the thermal noise: a real or I/Q sample gets N_I B_n beside k T_sys B_n (the same two sidebands), and
     I/N = N_I / (k T_sys) whatever the sample rate;
  2. **fundamental blocking**: the channels' power P_B at the LNA after the selectivity mask (far outside the IF,
     it never reaches the ADC itself) compresses the LNA of ``[radar.receiver]`` (``lna_input_p1db_dbm``): its
     envelope joins the IF's in the Rapp model (desensitization, :mod:`radar.impairments` item 3, with the
     blocker's cross term on a weak signal, :func:`blocker_gain_factor`), and the same
     AM/AM model's intermodulation of the channels falls into the altimeter's band (IM3 of 3.7 and 3.98 GHz at
     4.26 GHz, IM5 up to 4.54 GHz): :func:`intermod_psd_w_hz` puts Gaussian (OFDM-like) channels through the Rapp
     nonlinearity on a complex baseband grid spanning both bands and reads the output PSD over the altimeter's
     sweep; that PSD is white noise in the IF like the OOB emission. Without an LNA compression point the LNA is
     linear and blocking does nothing.
  The sector pattern is 3GPP TR 36.814's (Table A.2.1.1-2): A_H = -min(12 (phi/phi_3dB)^2, A_m), A_V =
  -min(12 ((theta - tilt)/theta_3dB)^2, SLA_V), A = -min(-(A_H + A_V), A_m), relative to the EIRP's peak.
- :class:`FMCWAltimeter`, another aircraft's FM-CW altimeter (a fixed position or a trajectory), with its own
  sweep (:class:`Sweep`) and start time, antenna looking down from a level aircraft. The IF of the victim is
  ``tx_v(t) conj(rx(t))``, rx = a s_i(t - tau): a signal of instantaneous frequency
  ``df(t) = f_v(t) - f_i(t - tau)``. The IF low-pass passes it only while ``|df| < f_IF``, with f_IF = f_s/2
  (the ADC's band; with the anti-alias filter and the high-pass their response at df, quasi-statically: valid
  while |S_v - S_i| << f_IF^2):

  * **different slopes**: within two ramps df changes at ``S_v - S_i``, so each crossing of df = 0 is a burst of
    duration ``2 f_IF / |S_v - S_i|`` (:func:`burst_duration_s`). For two sawtooths of bandwidths B_v, B_i, the
    point (x, y) of the ramps' fractions (x = frac(t/T_v), y = frac(t'/T_i)) moves on the unit torus with
    velocity (1/T_v, 1/T_i), and df = 0 is the segment f_v0 + B_v x = f_i0 + B_i y over the common band W of
    the two sweeps, of length W sqrt(B_v^2 + B_i^2) / (B_v B_i); a uniform flow crosses it at the rate of its
    flux, length times |v . n|, n = (B_v, -B_i) / sqrt(B_v^2 + B_i^2): crossings at
    ``W |S_v - S_i| / (B_v B_i)`` per second (:func:`crossing_rate_hz`), |1/T_v - 1/T_i| for the same band.
  * **equal slopes S with an offset**: df is constant within overlapping ramps. With
    delta = (t_i0 + tau - t_v0) mod T (the interferer's ramp starts delta into the victim's ramp), df = S delta
    for u in [delta, T) and S (delta - T) before: a tone at S delta lasting T - delta per ramp when
    S delta < f_IF, or at -S (T - delta) lasting delta when S (T - delta) < f_IF (:func:`equal_slope_tone`), a
    ghost target at range c delta / 2 repeating every T.
  An unmodulated carrier at an RF frequency is this source with ``sweep_bandwidth_hz = 0``: a chirp of the
  victim's slope through the IF, a burst of 2 f_IF / S once per ramp.
- :class:`CWSource`, a bench source whose signal the receiver sees as a tone at ``if_frequency_hz`` (a signal
  generator locked to the sweep, a frequency-translating repeater), of the power the link gives.
- :class:`NoiseSource`, white noise of an EIRP density over the altimeter's band: a raised floor,
  10 log10(1 + N_I / (k T_sys)) dB.

One-way paths (:func:`one_way_paths`): from the source to every receive element, from the scene's ray caster:
the line of sight (absent when a surface, a building, crosses it: buildings are opaque, no penetration loss),
and one specular ground reflection by the image method (the plane of the surface a ray straight down meets at
the flat-ground specular point, its Fresnel coefficient and roughness factor at the altimeter's carrier; the
reflection point must be seen from the element and from the source). Each path's power is
EIRP g_src(d) G_rx(d') (lambda / (4 pi L))^2 |Gamma|^2 / loss, L the path's length (free space), g_src the
source pattern relative to its peak; its phase in the IF is +2 pi f tau (``tx conj(rx)``, docs/conventions.md)
times conj(Gamma). Paths of different delays carry independent noise (their delay difference is far above the
inverse of a noise source's bandwidth), and each is a plane wave across the array, so the interference has the
array's steering and nulling can act on it. The Doppler of the paths within a frame is not modelled.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from radar.constants import BOLTZMANN_J_K, SPEED_OF_LIGHT_M_S
from radar.errors import ConfigError, check_number
from radar.numeric import cis

#: The C-band of 5G base stations next to the altimeters' 4.2-4.4 GHz, Hz.
C_BAND_HZ = (3.70e9, 3.98e9)


def dbm_to_w(dbm) -> np.ndarray:
    return 10.0 ** ((np.asarray(dbm, dtype=float) - 30.0) / 10.0)


# ------------------------------------------------------------------------------------------------ patterns
@dataclass(frozen=True)
class SectorPattern:
    """A base station's sector antenna (3GPP TR 36.814, Table A.2.1.1-2), gain relative to its peak.

    azimuth_rad: boresight heading from North towards East; downtilt_rad: below the horizon, positive down.
    """

    azimuth_rad: float = 0.0
    downtilt_rad: float = math.radians(6.0)
    beamwidth_h_rad: float = math.radians(70.0)
    beamwidth_v_rad: float = math.radians(10.0)
    front_to_back_db: float = 25.0
    sidelobe_db: float = 20.0

    def gain(self, v_scene: np.ndarray) -> np.ndarray:
        """(n,) linear gain relative to the peak towards scene (ENU) unit vectors (n, 3)."""
        v = np.asarray(v_scene, dtype=float)
        az = np.arctan2(v[:, 0], v[:, 1])
        phi = (az - self.azimuth_rad + math.pi) % (2.0 * math.pi) - math.pi
        below = -np.arcsin(np.clip(v[:, 2], -1.0, 1.0))  # angle below the horizon
        a_h = -np.minimum(12.0 * (phi / self.beamwidth_h_rad) ** 2, self.front_to_back_db)
        a_v = -np.minimum(12.0 * ((below - self.downtilt_rad) / self.beamwidth_v_rad) ** 2, self.sidelobe_db)
        return 10.0 ** (-np.minimum(-(a_h + a_v), self.front_to_back_db) / 10.0)


@dataclass(frozen=True)
class DownPattern:
    """A level aircraft's altimeter antenna looking down: cos^n with the half-power beamwidth, relative to its
    peak (the EIRP is the peak's)."""

    beamwidth_rad: float = math.radians(60.0)

    def gain(self, v_scene: np.ndarray) -> np.ndarray:
        n = -math.log(2.0) / math.log(math.cos(self.beamwidth_rad / 2.0))
        c = -np.asarray(v_scene, dtype=float)[:, 2]
        return np.where(c > 0, np.clip(c, 0.0, 1.0) ** n, 0.0)


class Isotropic:
    def gain(self, v_scene: np.ndarray) -> np.ndarray:
        return np.ones(len(v_scene))


# ------------------------------------------------------------------------------------------------ sweeps
@dataclass(frozen=True)
class Sweep:
    """A continuous FM-CW sweep: ramps of ``ramp_duration_s`` from ``start_time_s`` on, up from f_c - B/2
    (a triangle's odd ramps down from f_c + B/2), phase continuous (C_j - C_{j-1} = f_c T_r)."""

    carrier_hz: float
    sweep_bandwidth_hz: float
    ramp_duration_s: float
    shape: str = "sawtooth"
    start_time_s: float = 0.0

    def __post_init__(self):
        check_number("carrier_hz", self.carrier_hz, positive=True)
        check_number("sweep_bandwidth_hz", self.sweep_bandwidth_hz, nonneg=True)
        check_number("ramp_duration_s", self.ramp_duration_s, positive=True)
        check_number("start_time_s", self.start_time_s)
        if self.shape not in ("sawtooth", "triangle"):
            raise ConfigError(f"shape: sawtooth or triangle, got {self.shape!r}")

    @property
    def slope_hz_per_s(self) -> float:
        return self.sweep_bandwidth_hz / self.ramp_duration_s

    def at(self, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(phase in cycles mod 1, instantaneous frequency Hz, on) at times ``t_s``; off before the start."""
        t = np.asarray(t_s, dtype=float) - self.start_time_s
        T, s = self.ramp_duration_s, self.slope_hz_per_s
        j = np.floor(t / T)
        u = t - j * T
        down = (j % 2 == 1) if self.shape == "triangle" else np.zeros(t.shape, dtype=bool)
        sign = np.where(down, -1.0, 1.0)
        f0 = self.carrier_hz - sign * self.sweep_bandwidth_hz / 2.0
        per_ramp = math.fmod(self.carrier_hz * T, 1.0)
        phase = np.mod(np.mod(j * per_ramp, 1.0) + np.mod(f0 * u, 1.0) + sign * s * u * u / 2.0, 1.0)
        return phase, f0 + sign * s * u, t >= 0


def burst_duration_s(slope_victim_hz_s: float, slope_other_hz_s: float, f_if_max_hz: float) -> float:
    """2 f_IF / |S_v - S_i|: how long a chirp crossing stays in the IF band (module docstring)."""
    return 2.0 * f_if_max_hz / abs(slope_victim_hz_s - slope_other_hz_s)


def crossing_rate_hz(victim: Sweep, other: Sweep) -> float:
    """Chirp crossings per second of two sawtooths: W |S_v - S_i| / (B_v B_i), W their common band."""
    lo = max(victim.carrier_hz - victim.sweep_bandwidth_hz / 2, other.carrier_hz - other.sweep_bandwidth_hz / 2)
    hi = min(victim.carrier_hz + victim.sweep_bandwidth_hz / 2, other.carrier_hz + other.sweep_bandwidth_hz / 2)
    w = max(hi - lo, 0.0)
    return w * abs(victim.slope_hz_per_s - other.slope_hz_per_s) / (victim.sweep_bandwidth_hz
                                                                      * other.sweep_bandwidth_hz)


def equal_slope_tone(slope_hz_s: float, ramp_s: float, offset_s: float, f_if_max_hz: float):
    """Equal slopes, the interferer's ramps ``offset_s`` (delta) later: ``(beat_hz, duration_s)`` per ramp of the
    tone in the IF band, or None (module docstring)."""
    d = offset_s % ramp_s
    if slope_hz_s * d < f_if_max_hz:
        return slope_hz_s * d, ramp_s - d
    if slope_hz_s * (ramp_s - d) < f_if_max_hz:
        return -slope_hz_s * (ramp_s - d), d
    return None


def crossing_if(victim: Sweep, other: Sweep, t_s: np.ndarray, tau_s: np.ndarray, f_if_max_hz: float,
                if_response: Callable | None = None) -> np.ndarray:
    """The complex IF ``exp(j 2 pi (Xi_v(t) - Xi_i(t - tau)))`` through the IF band, unit amplitude.

    t_s : (...) sample times; tau_s : broadcastable with t_s, the path's delay. Where |df| > f_IF (or before the
    interferer starts) the IF is 0; inside, times ``if_response(df)`` when given (quasi-static)."""
    pv, fv, _ = victim.at(t_s)
    pi_, fi, on = other.at(np.asarray(t_s) - tau_s)
    df = fv - fi
    z = cis(2.0 * math.pi * (pv - pi_)) * ((np.abs(df) <= f_if_max_hz) & on)
    if if_response is not None:
        z = z * if_response(df)
    return z


# ------------------------------------------------------------------------------------------------ sources
def _positions(times_s, positions_m) -> tuple[np.ndarray, np.ndarray]:
    t = np.atleast_1d(np.asarray(times_s, dtype=float))
    p = np.atleast_2d(np.asarray(positions_m, dtype=float))
    if p.shape != (len(t), 3) or not np.all(np.isfinite(p)) or not np.all(np.isfinite(t)):
        raise ConfigError("position_m: one finite (east, north, up) per time")
    if len(t) > 1 and np.any(np.diff(t) <= 0):
        raise ConfigError("times_s: must increase")
    return t, p


@dataclass(frozen=True)
class _Located:
    times_s: tuple = (0.0,)
    positions_m: tuple = ((0.0, 0.0, 0.0),)

    def position_at(self, t_s: float) -> np.ndarray:
        """The source's position at ``t_s`` (linear between the samples, held beyond them)."""
        t, p = _positions(self.times_s, self.positions_m)
        if len(t) == 1:
            return p[0]
        return np.array([np.interp(t_s, t, p[:, i]) for i in range(3)])


@dataclass(frozen=True)
class BaseStation5G(_Located):
    """A 5G base station (module docstring): positions_m is the antenna's position."""

    pattern: SectorPattern = field(default_factory=SectorPattern)
    eirp_dbm_per_channel: float = 70.0
    channels_hz: tuple[float, ...] = (3.84e9,)
    channel_bandwidth_hz: float = 100e6
    oob_dbm_per_mhz: float = -13.0
    selectivity_hz: tuple[float, ...] = ()
    selectivity_db: tuple[float, ...] = ()

    def __post_init__(self):
        _positions(self.times_s, self.positions_m)
        if not self.channels_hz:
            raise ConfigError("channels_hz: at least one channel")
        for f in self.channels_hz:
            if f - self.channel_bandwidth_hz / 2 < C_BAND_HZ[0] - 1.0 or f + self.channel_bandwidth_hz / 2 > \
                    C_BAND_HZ[1] + 1.0:
                raise ConfigError(f"channels_hz: {f:g} Hz +- half the channel bandwidth leaves 3.7-3.98 GHz")
        if len(self.selectivity_hz) != len(self.selectivity_db):
            raise ConfigError("selectivity_db: one rejection per frequency of selectivity_hz")
        if np.any(np.diff(self.selectivity_hz) <= 0):
            raise ConfigError("selectivity_hz: must increase")

    def rejection(self, f_hz) -> np.ndarray:
        """The front end's selectivity at ``f_hz`` as a linear power factor (1: passed), interpolated in dB."""
        if not self.selectivity_hz:
            return np.ones(np.shape(f_hz))
        db = np.interp(f_hz, self.selectivity_hz, self.selectivity_db)
        return 10.0 ** (-db / 10.0)


@dataclass(frozen=True)
class FMCWAltimeter(_Located):
    """Another aircraft's FM-CW altimeter: its sweep, EIRP and downward antenna (module docstring)."""

    sweep: Sweep = field(default_factory=lambda: Sweep(4.3e9, 100e6, 1e-3))
    eirp_dbm: float = 20.0
    pattern: DownPattern = field(default_factory=DownPattern)


@dataclass(frozen=True)
class CWSource(_Located):
    """A bench source seen as a tone at ``if_frequency_hz`` in the IF, isotropic, of ``eirp_dbm``."""

    eirp_dbm: float = 0.0
    if_frequency_hz: float = 100e3


@dataclass(frozen=True)
class NoiseSource(_Located):
    """White noise of EIRP density ``psd_dbm_per_mhz`` over the altimeter's band, isotropic."""

    psd_dbm_per_mhz: float = -60.0


# ------------------------------------------------------------------------------------------------ paths
@dataclass(frozen=True)
class OneWayPaths:
    """One-way paths from a source to every element: K paths (0: the line of sight, 1: the ground reflection).

    power : (K, M) the power gain g_src G_rx (lambda / 4 pi L)^2 |Gamma|^2 at the carrier (0 where the path does
    not exist); delay_s : (K, M); phase : (K, M) complex, unit: conj(Gamma / |Gamma|) exp(j 2 pi f_c tau);
    arrival : (K, M, 3) unit vectors, scene frame, from the element towards where the wave comes from.
    """

    power: np.ndarray
    delay_s: np.ndarray
    phase: np.ndarray
    arrival: np.ndarray
    kinds: tuple[str, ...] = ("los", "ground")


def _unit_rows(v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    n = np.linalg.norm(v, axis=-1)
    return v / np.where(n > 0, n, 1.0)[..., None], n


def one_way_paths(scene, materials: Mapping, source_m: np.ndarray, rx_m: np.ndarray, rx_gain: Callable,
                  source_gain: Callable, carrier_hz: float, polarization: str = "te") -> OneWayPaths:
    """The line of sight and one specular ground reflection from ``source_m`` to each element (module docstring).

    scene : radar.geometry.RayScene; materials : material id -> radar.propagation.RadioMaterial at the carrier;
    rx_m : (M, 3) the elements in the scene frame; rx_gain(vectors (M, 3)) -> (M,) each element's gain towards
    scene vectors; source_gain(vectors (n, 3)) -> (n,) the source's gain relative to its peak.
    """
    from radar.propagation.materials import _coherent

    src = np.asarray(source_m, dtype=float)
    rx = np.atleast_2d(np.asarray(rx_m, dtype=float))
    m = len(rx)
    lam = SPEED_OF_LIGHT_M_S / carrier_hz
    power = np.zeros((2, m))
    length = np.zeros((2, m))
    gamma = np.ones((2, m), dtype=complex)
    arrival = np.zeros((2, m, 3))
    # line of sight
    u, dist = _unit_rows(rx - src)
    clear = ~np.asarray(scene.occluded(np.repeat(src[None], m, axis=0), rx), dtype=bool)
    length[0], arrival[0] = dist, -u
    power[0] = np.where(clear, source_gain(u) * rx_gain(-u) * (lam / (4 * math.pi * dist)) ** 2, 0.0)
    # one ground reflection: the plane a ray straight down meets at the flat-ground specular point
    down = np.array([[0.0, 0.0, -1.0]])
    centre = rx.mean(axis=0)
    below = scene.cast(np.array([src, centre]), np.repeat(down, 2, axis=0))
    hs, hr = np.asarray(below.distance, dtype=float)
    if np.isfinite(hs) and np.isfinite(hr) and hs + hr > 0:
        p = src + (centre - src) * hs / (hs + hr)
        top = max(src[2], centre[2]) + 1.0
        hit = scene.cast(np.array([[p[0], p[1], top]]), down)
        mat = int(np.asarray(hit.material)[0])
        if np.isfinite(hit.distance[0]) and mat in materials:
            q0, n = np.asarray(hit.point)[0], np.asarray(hit.normal)[0]
            n = n if n[2] >= 0 else -n
            s_s = float(np.dot(src - q0, n))
            s_e = (rx - q0) @ n
            ok = (s_e > 0) & (s_s > 0)
            image = src - 2.0 * s_s * n
            q = rx + (s_e / np.where(ok, s_e + s_s, 1.0))[:, None] * (image - rx)
            u_eq, r_eq = _unit_rows(q - rx)
            u_sq, r_sq = _unit_rows(q - src)
            if np.any(ok):
                seen = scene.cast(rx, np.where(ok[:, None], u_eq, -down))
                ok &= np.abs(np.asarray(seen.distance) - r_eq) <= 1e-3 * r_eq + 0.05
                lift = q + 1e-3 * n
                ok &= ~np.asarray(scene.occluded(np.repeat(src[None], m, axis=0), lift), dtype=bool)
            cos_inc = np.abs(u_sq @ n)
            pol = polarization if polarization in ("te", "tm") else "te"
            gam = _coherent(materials, np.full(m, mat), cos_inc, pol, lam)
            total = r_eq + r_sq
            length[1], arrival[1], gamma[1] = total, u_eq, gam
            power[1] = np.where(ok, source_gain(u_sq) * rx_gain(u_eq) * np.abs(gam) ** 2
                                * (lam / (4 * math.pi * np.where(ok, total, 1.0))) ** 2, 0.0)
    delay = length / SPEED_OF_LIGHT_M_S
    mag = np.abs(gamma)
    phase = np.conj(np.where(mag > 0, gamma / np.where(mag > 0, mag, 1.0), 1.0)) * cis(
        2.0 * math.pi * np.mod(carrier_hz * delay, 1.0))
    return OneWayPaths(power, delay, phase, arrival)


# ------------------------------------------------------------------------------------------------ intermodulation
def intermod_psd_w_hz(channels_hz: Sequence[float], channel_bandwidth_hz: float, channel_weights: Sequence[float],
                      band_hz: tuple[float, float], total_power_w: np.ndarray, a_sat: float, smoothness: float,
                      seed: int = 0, n_fft: int = 2**15) -> np.ndarray:
    """The in-band intermodulation of Gaussian channels through the Rapp LNA, W/Hz at the LNA input.

    The channels (flat spectra of ``channel_bandwidth_hz`` at ``channels_hz``, powers in the proportion of
    ``channel_weights``, ``total_power_w`` in all) are drawn as complex Gaussian noise on a baseband grid centred
    between them and the altimeter's band ``band_hz`` (rate twice the span, ``n_fft`` samples, one seeded draw
    for every power), put through A_out = A / (1 + (A/A_sat)^(2p))^(1/(2p)) (:mod:`radar.impairments`), and the
    output's periodogram is averaged over ``band_hz``. Returns (len(total_power_w),) W/Hz.
    """
    ch = np.asarray(channels_hz, dtype=float)
    lo = min(ch.min() - channel_bandwidth_hz / 2, band_hz[0])
    hi = max(ch.max() + channel_bandwidth_hz / 2, band_hz[1])
    centre, fs = (lo + hi) / 2.0, 2.0 * (hi - lo)
    f = np.fft.fftfreq(n_fft, 1.0 / fs) + centre
    w = np.asarray(channel_weights, dtype=float)
    shape = np.zeros(n_fft)
    for c, wc in zip(ch, w / w.sum(), strict=True):  # a few channels
        inside = np.abs(f - c) <= channel_bandwidth_hz / 2
        shape[inside] += wc / inside.sum()
    rng = np.random.default_rng(seed)
    white = (rng.standard_normal(n_fft) + 1j * rng.standard_normal(n_fft)) / math.sqrt(2.0)
    x = np.fft.ifft(np.fft.fft(white) * np.sqrt(shape * n_fft))  # E|x|^2 = 1
    x = x / math.sqrt(np.mean(np.abs(x) ** 2))
    p = np.atleast_1d(np.asarray(total_power_w, dtype=float))
    xs = np.sqrt(p)[:, None] * x[None, :]
    y = xs * (1.0 + (np.abs(xs) / a_sat) ** (2.0 * smoothness)) ** (-1.0 / (2.0 * smoothness))
    spec = np.abs(np.fft.fft(y, axis=-1)) ** 2 / (n_fft * fs)
    inband = (f >= band_hz[0]) & (f <= band_hz[1])
    return spec[:, inband].mean(axis=1)


#: Blocker powers of the intermodulation table, dB relative to the LNA's A_sat^2.
_IM_GRID_DB = np.arange(-60.0, 20.01, 2.0)


# ------------------------------------------------------------------------------------------------ a frame's IF
@dataclass(frozen=True)
class FrameInterference:
    """The interference of one frame at every element, on the scale of the IF (sqrt(W) at the receiver input).

    noise : (M, R, N) complex, white (OOB emission, intermodulation, noise sources), before the high-pass;
    tones : (M, R, N) complex, deterministic (CW, altimeter bursts), the IF's response applied;
    blocker : (M, R, N) complex or None: the fundamental at each LNA after the selectivity (its envelope only);
    noise_cov : (M, M) complex, the expected per-sample covariance of ``noise``, W.
    A real-sampled IF takes sqrt(2) Re of the complex values (:meth:`sampled`).
    """

    noise: np.ndarray
    tones: np.ndarray
    blocker: np.ndarray | None
    noise_cov: np.ndarray

    @staticmethod
    def sampled(z: np.ndarray, sampling: str) -> np.ndarray:
        return z if sampling == "iq" else math.sqrt(2.0) * z.real

    def power_w(self) -> np.ndarray:
        """(M,) each element's interference power per sample, W: the noise's expected and the tones' mean."""
        return np.real(np.diag(self.noise_cov)) + np.mean(np.abs(self.tones) ** 2, axis=(1, 2))

    def covariance(self, elements: np.ndarray) -> np.ndarray:
        """The interference covariance of ``elements``, W: the noise's expected plus the tones' sample one."""
        t = self.tones[elements].reshape(len(elements), -1)
        return self.noise_cov[np.ix_(elements, elements)] + (t @ t.conj().T) / t.shape[1]


class InterferenceModel:
    """The sources of a scenario and the IF they add each frame (seeded per frame: ``(seed, frame)``)."""

    def __init__(self, sources: Sequence, seed: int):
        if not sources:
            raise ConfigError("sources: at least one interference source")
        self.sources = tuple(sources)
        self.seed = int(seed)
        self._im_tables: dict = {}

    def _intermod(self, src: BaseStation5G, fmcw, imp, p_block_w: np.ndarray) -> np.ndarray:
        band = (fmcw.carrier_hz - fmcw.sweep_bandwidth_hz / 2, fmcw.carrier_hz + fmcw.sweep_bandwidth_hz / 2)
        key = (src, band, imp.lna_a_sat, imp.lna_smoothness)
        if key not in self._im_tables:
            ch = np.asarray(src.channels_hz)
            weights = src.rejection(ch) / ch**2  # the channels' shares at the LNA (equal EIRP each)
            levels = imp.lna_a_sat**2 * 10.0 ** (_IM_GRID_DB / 10.0)
            self._im_tables[key] = (levels, intermod_psd_w_hz(ch, src.channel_bandwidth_hz, weights, band, levels,
                                                              imp.lna_a_sat, imp.lna_smoothness, self.seed))
        levels, psd = self._im_tables[key]
        x = np.log10(np.maximum(p_block_w, levels[0] * 1e-6))
        y = np.interp(x, np.log10(levels), np.log10(np.maximum(psd, 1e-300)))
        return np.where(p_block_w >= levels[0], 10.0**y, 0.0)

    def frame_at(self, scene, materials: Mapping, front, pose, fmcw, receiver, n_ramps: int, frame_index: int,
                 if_response: Callable | None = None, polarization: str = "te") -> FrameInterference:
        """:meth:`frame` for a radar front end (radar.propagation.RadarFrontEnd) at ``pose``: its elements'
        positions in the scene and their patterns, the frame starting at the pose's time."""
        from radar.propagation.frontend import _rx_gain, scene_radar

        radar = scene_radar(front, pose)
        elements = np.arange(front.n_elements)
        return self.frame(scene, materials, radar.rx, lambda v: _rx_gain(front, elements, v, radar.rot), fmcw,
                          receiver, pose.time_s, n_ramps, frame_index, if_response, polarization)

    def frame(self, scene, materials: Mapping, rx_m: np.ndarray, rx_gain: Callable, fmcw, receiver,
              time_s: float, n_ramps: int, frame_index: int, if_response: Callable | None = None,
              polarization: str = "te") -> FrameInterference:
        """Every source's IF at the elements ``rx_m`` (M, 3) for the frame starting at ``time_s``.

        rx_gain(vectors (M, 3)) -> (M,) each element's gain; fmcw : radar.waveform.FMCWParams; receiver :
        radar.channel.ReceiverParams (its loss, its LNA's compression point); if_response: the IF's H(f).
        """
        m, n = len(rx_m), fmcw.n_samples
        rng = np.random.default_rng((self.seed, 0x1F7E, int(frame_index)))
        bn = fmcw.effective_noise_bandwidth_hz
        loss = 10.0 ** (-receiver.loss_db / 10.0)
        imp = receiver.impairments
        compress = imp is not None and imp.lna_p1db_w is not None
        t = time_s + np.arange(n_ramps)[:, None] * fmcw.ramp_duration_s + fmcw.sample_times_s[None, :]  # (R, N)
        victim = Sweep(fmcw.carrier_hz, fmcw.sweep_bandwidth_hz, fmcw.ramp_duration_s, fmcw.shape, time_s)
        noise_amp = []  # (K, M) complex amplitudes, sqrt(W/Hz), of white processes
        tones = np.zeros((m, n_ramps, n), dtype=complex)
        blocker_amp = []
        for src in self.sources:
            pos = src.position_at(time_s)
            pattern = getattr(src, "pattern", Isotropic())
            paths = one_way_paths(scene, materials, pos, rx_m, rx_gain, pattern.gain, fmcw.carrier_hz, polarization)
            pw = paths.power * loss
            if isinstance(src, BaseStation5G):
                oob = dbm_to_w(src.oob_dbm_per_mhz) / 1e6 * float(src.rejection(fmcw.carrier_hz))
                noise_amp.append(np.sqrt(oob * pw) * paths.phase)
                ch = np.asarray(src.channels_hz)
                # the fundamental at the LNA: free space at each channel's frequency, after the selectivity
                block = pw * float(np.sum(dbm_to_w(src.eirp_dbm_per_channel) * src.rejection(ch)
                                          * (fmcw.carrier_hz / ch) ** 2))
                if compress:
                    blocker_amp.append(np.sqrt(block) * paths.phase)
                    p_m = block.sum(axis=0)
                    im = self._intermod(src, fmcw, imp, p_m)
                    share = np.divide(block, p_m, out=np.zeros_like(block), where=p_m > 0)
                    noise_amp.append(np.sqrt(im * share) * paths.phase)
            elif isinstance(src, NoiseSource):
                noise_amp.append(np.sqrt(dbm_to_w(src.psd_dbm_per_mhz) / 1e6 * pw) * paths.phase)
            elif isinstance(src, CWSource):
                a = np.sqrt(dbm_to_w(src.eirp_dbm) * pw) * paths.phase  # (K, M)
                h = 1.0 if if_response is None else complex(if_response(np.array([src.if_frequency_hz]))[0])
                tone = cis(2.0 * math.pi * src.if_frequency_hz * (t - time_s)) * h
                tones += a.sum(axis=0)[:, None, None] * tone[None]
            elif isinstance(src, FMCWAltimeter):
                a = np.sqrt(dbm_to_w(src.eirp_dbm) * pw)  # the phase of the delay is in the crossing's
                g = paths.phase * cis(-2.0 * math.pi * np.mod(fmcw.carrier_hz * paths.delay_s, 1.0))
                live = a > 0
                for k in range(a.shape[0]):  # two paths
                    if np.any(live[k]):
                        z = crossing_if(victim, src.sweep, t[None], paths.delay_s[k][:, None, None],
                                        fmcw.nyquist_hz, if_response)
                        tones += (a[k] * g[k])[:, None, None] * z
            else:
                raise ConfigError(f"sources: unknown source {type(src).__name__}")
        if noise_amp:
            amp = np.concatenate(noise_amp, axis=0)  # (K, M)
            draw = (rng.standard_normal((len(amp), n_ramps, n)) + 1j * rng.standard_normal((len(amp), n_ramps, n)))
            noise = math.sqrt(bn / 2.0) * np.einsum("km,krn->mrn", amp, draw)
            cov = bn * (amp.T @ amp.conj())
        else:
            noise, cov = np.zeros((m, n_ramps, n), dtype=complex), np.zeros((m, m), dtype=complex)
        blocker = None
        if blocker_amp:
            amp = np.concatenate(blocker_amp, axis=0)
            draw = (rng.standard_normal((len(amp), n_ramps, n)) + 1j * rng.standard_normal((len(amp), n_ramps, n)))
            blocker = np.einsum("km,krn->mrn", amp, draw) / math.sqrt(2.0)
        return FrameInterference(noise, tones, blocker, cov)


def blocker_gain_factor(blocker_envelope: np.ndarray, a_sat: float, smoothness: float) -> np.ndarray:
    """The extra in-band gain a strong out-of-band blocker of envelope A gives a weak signal in the Rapp LNA:
    1 - r / (2 (1 + r)), r = (A / A_sat)^(2p).

    Through the memoryless AM/AM model the output is (x + b) g(|x + b|) on the RF envelope. For a signal x much
    weaker than the blocker b, |x + b| = A + Re(x b*) / A to first order, and besides x g(A) the blocker's own term
    b g'(A) Re(x b*) / A holds x A g'(A) / 2 at the signal's frequency (its x* b^2 / A^2 half lies at the image of
    the blocker, far out of band): the signal's gain is g + A g' / 2, with A g' = -g r / (1 + r) for Rapp's g, so
    g (1 - r / (2 (1 + r))). The receiver multiplies its Rapp gain by this factor of the blocker's envelope.
    """
    r = (np.asarray(blocker_envelope, dtype=float) / a_sat) ** (2.0 * smoothness)
    return 1.0 - r / (2.0 * (1.0 + r))


def i_over_n_db(power_w: float, noise_w: float) -> float:
    """10 log10(I / N); NaN without interference."""
    return 10.0 * math.log10(power_w / noise_w) if power_w > 0 and noise_w > 0 else math.nan


def thermal_psd_w_hz(system_temperature_k: float) -> float:
    """k T_sys, W/Hz."""
    return BOLTZMANN_J_K * system_temperature_k
