"""Receiver impairments: phase noise, sweep nonlinearity, LNA compression, IQ imbalance, DC offset, ADC clipping.

Each is off by default (:class:`ReceiverImpairments` with every field at its default changes nothing, and
:func:`radar.channel.receive` then takes exactly the unimpaired path). They act on the complex IF of
:func:`radar.synthesis.beat_signal` (``tx conj(rx)``, |IF|^2 in W at the receiver input), vectorized over
elements, ramps and samples, in the order of the hardware (docs/conventions.md, "Receiver impairments"):

1. **Phase noise** of the oscillator, common to the transmitter and the LO: the transmitted phase carries
   phi(t) (a stationary Gaussian process whose two-sided PSD is the single-sideband mask L(f), rad^2/Hz, the
   small-angle reading of dBc/Hz), so a path of delay tau beats with ``exp(j (phi(t) - phi(t - tau)))``: the
   range-correlation effect, a skirt S(f) = 4 L(f) sin^2(pi f tau) around its beat that vanishes for tau = 0
   and averages 2 L(f) (the two uncorrelated copies) for a far target. phi is drawn per ramp on a circular grid
   of ``2 N`` samples at f_s (white Gaussian noise shaped by sqrt(L(f) f_s) in the frequency domain, exact in
   distribution for the circular process) and delayed by tau with ``exp(-j 2 pi f tau)``; offsets above f_s/2
   alias and are not modelled, ramps are independent.
2. **Sweep nonlinearity**: a frequency error e(u) of the transmitted sweep within each ramp (local time u),
   either a polynomial ``sum_n c_n x^n`` in ``x = 2 u / T_r - 1`` (Hz) or the staircase of a DAC-driven VCO
   (``dac_bits`` over ``dac_full_scale_v``, updated at ``dac_step_rate_hz``, ``vco_tuning_hz_per_v``: a
   frequency quantum q = K_v V_fs / 2^bits, the DAC's held and quantized frequency minus the ideal ramp). A
   path of delay tau gets the phase ``2 pi (E(u) - E(u - tau))``, E the integral of e (exact for the
   staircase, cumulative sums of the steps). To first order ``2 pi tau e(u)``: a quadratic e spreads the beat
   as a quadratic phase, the staircase adds spurs at the beat plus and minus the step rate's harmonics.
   Phase noise and sweep error depend on each path's delay; they are applied with one delay per element
   for the scene (the power-weighted mean of its paths' total delays, which holds while the paths' delay
   spread is small against 1/offset) and the coupling path's own delay (synthesized apart when either is on).
3. **LNA compression**: a memoryless AM/AM (Rapp) model on the RF envelope, which is |IF| (the transmit copy
   has unit modulus): ``A_out = A / (1 + (A / A_sat)^(2 p))^(1 / (2 p))``, small-signal gain 1, smoothness p,
   A_sat set so that a tone of input power ``lna_p1db_w`` comes out 1 dB low. The envelope is that of the
   unfiltered IF plus the thermal noise (the LNA sits before the IF high-pass, so the leakage and strong near
   returns compress it); the resulting gain, sample by sample, multiplies the filtered IF and noise.
4. **IQ imbalance** (I/Q sampling only): the Q branch has gain g = 10^(gain_db/20) and phase error phi,
   ``y = mu z + nu conj(z)``, mu = (1 + g e^(-j phi)) / 2, nu = (1 - g e^(j phi)) / 2: an image at -f_b with
   image rejection |mu|^2 / |nu|^2 = (1 + 2 g cos phi + g^2) / (1 - 2 g cos phi + g^2).
5. **DC offset**: a constant of power ``dc_offset_w`` (phase ``dc_offset_phase_rad`` in I/Q; real sampling
   adds sqrt(dc_offset_w)).
6. **ADC clipping** at ``adc_full_scale`` (peak per real channel, sqrt(W)); with ``params.adc_bits`` the
   quantizer uses that full scale.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from radar.errors import ConfigError, check_number
from radar.waveform import FMCWParams


@dataclass(frozen=True)
class ReceiverImpairments:
    """The receiver's impairments (module docstring); every default is off.

    Parameters
    ----------
    iq_gain_db, iq_phase_rad : float
        Q branch's gain error (dB) and phase error (rad) against I.
    dc_offset_w, dc_offset_phase_rad : float
        Power (W, at the receiver input) and phase of the DC offset.
    lna_p1db_w : float, optional
        LNA input 1 dB compression point, W; ``None`` for a linear LNA.
    lna_smoothness : float
        Rapp smoothness p (large: a hard limiter).
    adc_full_scale : float, optional
        ADC full scale, peak per real channel, sqrt(W); ``None``: no clipping (the quantizer's automatic gain).
    phase_noise_offsets_hz, phase_noise_dbc_hz : tuple of float
        The phase-noise mask L(f): offsets (increasing, Hz) and levels (dBc/Hz), interpolated linearly in dB
        against log f and held beyond its ends; empty for none.
    sweep_error_hz : tuple of float
        Polynomial coefficients c_0, c_1, ... (Hz) of the frequency error over x = 2 u / T_r - 1 in [-1, 1].
    dac_bits, dac_step_rate_hz, vco_tuning_hz_per_v, dac_full_scale_v
        The stepped sweep of a DAC-driven VCO (all four or none).
    """

    iq_gain_db: float = 0.0
    iq_phase_rad: float = 0.0
    dc_offset_w: float = 0.0
    dc_offset_phase_rad: float = 0.0
    lna_p1db_w: float | None = None
    lna_smoothness: float = 2.0
    adc_full_scale: float | None = None
    phase_noise_offsets_hz: tuple[float, ...] = ()
    phase_noise_dbc_hz: tuple[float, ...] = ()
    sweep_error_hz: tuple[float, ...] = ()
    dac_bits: int | None = None
    dac_step_rate_hz: float | None = None
    vco_tuning_hz_per_v: float | None = None
    dac_full_scale_v: float | None = None

    def __post_init__(self) -> None:
        for name in ("iq_gain_db", "iq_phase_rad", "dc_offset_phase_rad"):
            check_number(name, getattr(self, name))
        check_number("dc_offset_w", self.dc_offset_w, nonneg=True)
        check_number("lna_smoothness", self.lna_smoothness, positive=True)
        for name in ("lna_p1db_w", "adc_full_scale"):
            if getattr(self, name) is not None:
                check_number(name, getattr(self, name), positive=True)
        off, lev = self.phase_noise_offsets_hz, self.phase_noise_dbc_hz
        if len(off) != len(lev):
            raise ConfigError(f"phase_noise_dbc_hz: {len(lev)} levels for {len(off)} offsets")
        if off and (min(off) <= 0 or np.any(np.diff(off) <= 0)):
            raise ConfigError("phase_noise_offsets_hz: must be positive and increasing")
        for v in (*off, *lev, *self.sweep_error_hz):
            check_number("phase_noise/sweep_error", v)
        dac = (self.dac_bits, self.dac_step_rate_hz, self.vco_tuning_hz_per_v, self.dac_full_scale_v)
        if any(v is not None for v in dac) and any(v is None for v in dac):
            raise ConfigError("dac_bits: the stepped sweep needs dac_bits, dac_step_rate_hz, vco_tuning_hz_per_v "
                              "and dac_full_scale_v together")
        if self.dac_bits is not None:
            if not isinstance(self.dac_bits, int) or not 1 <= self.dac_bits <= 32:
                raise ConfigError(f"dac_bits: must be an integer from 1 to 32, got {self.dac_bits!r}")
            for name in ("dac_step_rate_hz", "vco_tuning_hz_per_v", "dac_full_scale_v"):
                check_number(name, getattr(self, name), positive=True)

    @property
    def phase_noise(self) -> bool:
        return bool(self.phase_noise_offsets_hz)

    @property
    def sweep_error(self) -> bool:
        return any(c != 0 for c in self.sweep_error_hz) or self.dac_bits is not None

    @property
    def delay_dependent(self) -> bool:
        """Phase noise or sweep error: the IF's impairment depends on each path's delay."""
        return self.phase_noise or self.sweep_error

    @property
    def active(self) -> bool:
        return self != ReceiverImpairments()

    @property
    def lna_a_sat(self) -> float:
        """Rapp A_sat of the 1 dB compression point: A_1dB / (10^(p/10) - 1)^(1/(2p)), sqrt(W)."""
        p = self.lna_smoothness
        return math.sqrt(self.lna_p1db_w) / (10.0 ** (p / 10.0) - 1.0) ** (1.0 / (2.0 * p))


def rapp_gain(envelope: np.ndarray, a_sat: float, p: float) -> np.ndarray:
    """A_out / A of the Rapp AM/AM model (1 at small envelopes)."""
    return (1.0 + (np.asarray(envelope) / a_sat) ** (2.0 * p)) ** (-1.0 / (2.0 * p))


def iq_imbalance(z: np.ndarray, gain_db: float, phase_rad: float) -> np.ndarray:
    """``mu z + nu conj(z)`` (module docstring, item 4)."""
    g = 10.0 ** (gain_db / 20.0)
    mu = (1.0 + g * np.exp(-1j * phase_rad)) / 2.0
    nu = (1.0 - g * np.exp(1j * phase_rad)) / 2.0
    return mu * z + nu * np.conj(z)


def image_rejection_db(gain_db: float, phase_rad: float) -> float:
    """10 log10((1 + 2 g cos phi + g^2) / (1 - 2 g cos phi + g^2)), dB (infinite without imbalance)."""
    g = 10.0 ** (gain_db / 20.0)
    den = 1.0 - 2.0 * g * math.cos(phase_rad) + g * g
    return math.inf if den <= 0 else 10.0 * math.log10((1.0 + 2.0 * g * math.cos(phase_rad) + g * g) / den)


def phase_noise_psd(imp: ReceiverImpairments, f_hz: np.ndarray) -> np.ndarray:
    """L(|f|) of the mask, linear (rad^2/Hz two-sided), interpolated in dB against log10 f, held at the ends."""
    f = np.maximum(np.abs(np.asarray(f_hz, dtype=float)), imp.phase_noise_offsets_hz[0])
    db = np.interp(np.log10(f), np.log10(imp.phase_noise_offsets_hz), imp.phase_noise_dbc_hz)
    return 10.0 ** (db / 10.0)


def phase_noise_spectrum(params: FMCWParams, imp: ReceiverImpairments, rng: np.random.Generator,
                         n_ramps: int) -> np.ndarray:
    """(n_ramps, M/2 + 1) complex: the rfft of phi on a circular grid of M = 2 N samples, one draw per ramp."""
    m = 2 * params.n_samples
    f = np.fft.rfftfreq(m, 1.0 / params.sample_rate_hz)
    shape = np.sqrt(phase_noise_psd(imp, f) * params.sample_rate_hz)
    return np.fft.rfft(rng.standard_normal((n_ramps, m)), axis=-1) * shape


def phase_noise_phase(params: FMCWParams, spectrum: np.ndarray, tau_s: np.ndarray) -> np.ndarray:
    """(len(tau), n_ramps, N) float, rad: phi(t) - phi(t - tau) over each ramp's samples."""
    m = 2 * params.n_samples
    f = np.fft.rfftfreq(m, 1.0 / params.sample_rate_hz)
    delay = 1.0 - np.exp(-2j * math.pi * f[None, None, :] * np.asarray(tau_s, float)[:, None, None])
    return np.fft.irfft(spectrum[None] * delay, n=m, axis=-1)[..., :params.n_samples]


def _poly_integral(params: FMCWParams, coeffs: tuple[float, ...], u: np.ndarray) -> np.ndarray:
    """E(u) = int_0^u e, cycles, e the polynomial in x = 2 u / T_r - 1."""
    half = params.ramp_duration_s / 2.0
    anti = np.polynomial.polynomial.polyint(np.asarray(coeffs, float))
    x = u / half - 1.0
    return half * (np.polynomial.polynomial.polyval(x, anti) - np.polynomial.polynomial.polyval(-1.0, anti))


def _staircase_integral(params: FMCWParams, imp: ReceiverImpairments, u: np.ndarray, down: bool) -> np.ndarray:
    """E(u) of the DAC staircase, cycles: int_0^u (held, quantized frequency - ideal ramp) du'. The frequency
    is counted from the ramp's start; a down ramp mirrors it."""
    r = imp.dac_step_rate_hz
    q = imp.vco_tuning_hz_per_v * imp.dac_full_scale_v / 2 ** imp.dac_bits
    s = params.slope_hz_per_s
    n_steps = int(math.ceil(params.ramp_duration_s * r)) + 2
    t_step = np.arange(n_steps) / r
    level = q * np.round(s * t_step / q)  # the frequency the DAC holds from each update on (from the start)
    cum = np.concatenate([[0.0], np.cumsum(level / r)])
    uc = np.clip(u, 0.0, None)
    k = np.minimum(np.floor(uc * r).astype(np.int64), n_steps - 1)
    held = cum[k] + level[k] * (uc - t_step[k])
    err = held - s * uc * uc / 2.0
    return -err if down else err


def sweep_phase(params: FMCWParams, imp: ReceiverImpairments, tau_s: np.ndarray, first_ramp: int,
                n_ramps: int) -> np.ndarray:
    """(len(tau), n_ramps, N) float, rad: 2 pi (E(u) - E(u - tau)) of the sweep's frequency error."""
    u = params.sample_times_s
    tau = np.asarray(tau_s, float)[:, None]
    out = np.zeros((tau.shape[0], n_ramps, params.n_samples))
    for down in (False, True):  # the two ramp directions of a triangle
        ramps = [r for r in range(n_ramps) if (params.shape == "triangle" and (first_ramp + r) % 2 == 1) == down]
        if not ramps:
            continue
        e = np.zeros((tau.shape[0], params.n_samples))
        if any(c != 0 for c in imp.sweep_error_hz):
            sign = -1.0 if down else 1.0
            e += sign * (_poly_integral(params, imp.sweep_error_hz, u)[None] -
                         _poly_integral(params, imp.sweep_error_hz, u[None] - tau))
        if imp.dac_bits is not None:
            e += (_staircase_integral(params, imp, u, down)[None] -
                  _staircase_integral(params, imp, u[None] - tau, down))
        out[:, ramps, :] = 2.0 * math.pi * e[:, None, :]
    return out


def element_delays_s(tau: np.ndarray, amplitude: np.ndarray, element: np.ndarray, n_elements: int) -> np.ndarray:
    """(n_elements,) s: each element's power-weighted mean path delay (0 for an element without paths)."""
    w = np.abs(amplitude) ** 2
    num = np.bincount(element, w * tau, n_elements)
    den = np.bincount(element, w, n_elements)
    return np.divide(num, den, out=np.zeros(n_elements), where=den > 0)


def delay_phase(params: FMCWParams, imp: ReceiverImpairments, tau_s: np.ndarray, spectrum: np.ndarray | None,
                first_ramp: int, n_ramps: int) -> np.ndarray:
    """(len(tau), n_ramps, N) complex: exp(j (phase noise + sweep error phase)) for each delay."""
    ph = np.zeros((len(tau_s), n_ramps, params.n_samples))
    if spectrum is not None:
        ph += phase_noise_phase(params, spectrum, tau_s)
    if imp.sweep_error:
        ph += sweep_phase(params, imp, tau_s, first_ramp, n_ramps)
    return np.exp(1j * ph)


def clip(x: np.ndarray, full_scale: float) -> np.ndarray:
    """Clip at +-full scale, I and Q separately."""
    if np.iscomplexobj(x):
        return np.clip(x.real, -full_scale, full_scale) + 1j * np.clip(x.imag, -full_scale, full_scale)
    return np.clip(x, -full_scale, full_scale)
