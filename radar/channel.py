"""The receiver: thermal noise, transmitter-to-receiver coupling, IF high-pass filter and ADC.

``receive`` turns a frame's paths into the samples the ADC delivers:

    samples = ADC( HPF( IF(scene paths * loss + coupling path) ) + HPF(noise) )

- **Noise** (docs/conventions.md): T_sys = T_antenna + 290 (F - 1) (:func:`radar.noise.system_temperature_k`), power k
  T_sys B_n over ``params.effective_noise_bandwidth_hz`` (f_s by default, real and I/Q alike: the real IF's f_s/2 band
  holds both sidebands' noise), white at the ADC: a real sample has variance k T_sys B_n; an I/Q sample is circular
  complex Gaussian with E|n|^2 = k T_sys B_n (each of I and Q k T_sys B_n / 2). On the scale of the PathSet
  amplitudes, so ``|a|^2 / (k T_sys B_n)`` is the per-sample SNR (landing paper eq. 25).
- **Coupling**: the leak from the transmitter into the receiver, a path of class ``"coupling"`` with a
  fixed total delay ``2 R_eq / c`` (``R_eq`` its equivalent range; the installation delay is not added to
  it) and a power at the receiver input. The Mars bench's spur sits near 4 kHz with S = 4e11 Hz/s
  (B 200 MHz, f_m 1 kHz): tau = 10 ns, R_eq = 1.5 m (Mars paper, Fig. 16a).
- **High-pass filter**: an analog Butterworth high-pass of ``highpass_order`` at ``highpass_hz`` (the
  Mars bench's 15 kHz), |H(f)|^2 = 1 / (1 + (f_hp/f)^(2n)). Each path is a tone within a ramp, multiplied
  by H at its beat (``beat_signal(..., if_response=H)``): the steady state; the ringing after each ramp's
  turnaround, which lasts a few 1/(2 pi f_hp) (10-20 % of the bench's 0.5 ms ramp), is added from the
  filter's poles (:mod:`radar.transient`), and the processing blanks the ramp's first ``blanking_s``. The
  noise is stationary and is filtered in the frequency domain over each ramp's samples (FFT, multiply by H
  at the bin frequencies, inverse FFT): for white Gaussian noise this circular filtering gives exactly a
  stationary Gaussian process with the PSD |H|^2 N0.
- **ADC**: optional ``params.adc_bits`` uniform mid-rise quantizer over +-full scale (I and Q separately),
  clipping beyond. ``adc_full_scale`` None means an ideal automatic gain control: full scale =
  ``agc_crest_factor`` times the RMS of the element's frame.
- **Loss**: ``loss_db`` attenuates the scene paths (feed and radome loss before the receiver input);
  coupling and noise are referred to the receiver input and are not attenuated.
- **Synthesis accuracy**: the fast synthesis is asked for an RMS error per sample of at most
  ``SYNTHESIS_NOISE_FRACTION`` (1/100) of the thermal noise's RMS per real channel, sqrt(k T_sys B_n / 2):
  an error 40 dB below the noise it is added to, whatever the scene's dynamic range.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy import signal

from radar import impairments
from radar.constants import SPEED_OF_LIGHT_M_S
from radar.errors import ConfigError, check_number
from radar.noise import noise_power_w, system_temperature_k
from radar.paths import PathSet, target_class_index
from radar.synthesis import beat_signal, total_delays_s
from radar.transient import highpass_transient
from radar.waveform import FMCWParams

#: The fast synthesis's RMS error per sample as a fraction of the thermal noise's RMS per real channel.
SYNTHESIS_NOISE_FRACTION = 0.01


@dataclass(frozen=True)
class ReceiverParams:
    """The receive chain of one radar, validated at construction.

    Parameters
    ----------
    noise_figure_db : float
        Receiver noise figure F, dB (Mars paper Table II: 6 dB).
    antenna_temperature_k : float
        Antenna noise temperature, K (210 K on Mars, Table II; 290 K looking at Earth's ground).
    loss_db : float
        Loss between the antenna and the receiver input applied to the scene paths, dB (>= 0).
    highpass_hz : float, optional
        Cut-off (-3 dB) of the IF high-pass filter, Hz; ``None`` for no filter.
    highpass_order : int
        Butterworth order of the high-pass filter (the Mars paper gives only the 15 kHz cut-off; 4 is
        an assumption).
    adc_full_scale : float, optional
        ADC full scale (peak, per real channel) in the IF's sqrt(W) units; ``None`` for automatic gain.
    agc_crest_factor : float
        With automatic gain: full scale over the frame's RMS per element.
    coupling_range_m : float, optional
        Equivalent range c tau / 2 of the transmitter-to-receiver coupling path (total delay), m;
        ``None`` for no coupling.
    coupling_power_w : float
        Power of the coupling path at the receiver input, W.
    coupling_phase_rad : float
        Phase of the coupling path's amplitude, rad.
    impairments : radar.impairments.ReceiverImpairments, optional
        Phase noise, sweep error, compression, IQ imbalance, DC offset, clipping; ``None`` (or all off): none.
    """

    noise_figure_db: float = 6.0
    antenna_temperature_k: float = 290.0
    loss_db: float = 0.0
    highpass_hz: float | None = None
    highpass_order: int = 4
    adc_full_scale: float | None = None
    agc_crest_factor: float = 4.0
    coupling_range_m: float | None = None
    coupling_power_w: float = 0.0
    coupling_phase_rad: float = 0.0
    impairments: impairments.ReceiverImpairments | None = None

    def __post_init__(self) -> None:
        check_number("noise_figure_db", self.noise_figure_db, nonneg=True)
        check_number("antenna_temperature_k", self.antenna_temperature_k, nonneg=True)
        check_number("loss_db", self.loss_db, nonneg=True)
        if self.highpass_hz is not None:
            check_number("highpass_hz", self.highpass_hz, positive=True)
        if not isinstance(self.highpass_order, int) or not 1 <= self.highpass_order <= 12:
            raise ConfigError(f"highpass_order: must be an integer from 1 to 12, got {self.highpass_order!r}")
        if self.adc_full_scale is not None:
            check_number("adc_full_scale", self.adc_full_scale, positive=True)
        check_number("agc_crest_factor", self.agc_crest_factor, positive=True)
        if self.coupling_range_m is not None:
            check_number("coupling_range_m", self.coupling_range_m, nonneg=True)
        check_number("coupling_power_w", self.coupling_power_w, nonneg=True)
        check_number("coupling_phase_rad", self.coupling_phase_rad)
        if self.impairments is not None and not isinstance(self.impairments, impairments.ReceiverImpairments):
            raise ConfigError(f"impairments: expected ReceiverImpairments, got {type(self.impairments).__name__}")

    @property
    def system_temperature_k(self) -> float:
        """T_sys = T_ant + 290 (F - 1), K."""
        return system_temperature_k(self.antenna_temperature_k, self.noise_figure_db)


def noise_variance_w(params: FMCWParams, receiver: ReceiverParams) -> float:
    """Noise power per IF sample before the high-pass, k T_sys B_n, W (B_n = effective noise bandwidth)."""
    return noise_power_w(receiver.system_temperature_k, params.effective_noise_bandwidth_hz)


def thermal_noise(params: FMCWParams, receiver: ReceiverParams, rng: np.random.Generator,
                  shape: tuple[int, ...]) -> np.ndarray:
    """White receiver noise of variance k T_sys B_n per sample.

    Parameters
    ----------
    shape : tuple
        Output shape, e.g. (n_elements, n_ramps, n_samples).

    Returns
    -------
    shape float64 (real sampling) or complex128 (I/Q, circular, E|n|^2 = k T_sys B_n), sqrt(W)
    """
    if not isinstance(rng, np.random.Generator):
        raise ConfigError(f"rng: expected numpy.random.Generator, got {type(rng).__name__}")
    var = noise_variance_w(params, receiver)
    if params.sampling == "real":
        return math.sqrt(var) * rng.standard_normal(shape)
    sd = math.sqrt(var / 2.0)
    return sd * rng.standard_normal(shape) + 1j * sd * rng.standard_normal(shape)


def coupling_paths(receiver: ReceiverParams, n_elements: int) -> PathSet:
    """The transmitter-to-receiver coupling as one path per element (empty without coupling).

    Delay ``2 coupling_range_m / c`` (total: the synthesis adds no installation delay to class
    ``"coupling"``), delay rate 0, amplitude ``sqrt(coupling_power_w) exp(j coupling_phase_rad)``,
    ``bounces`` 0, ``object_id`` -1.
    """
    k = n_elements if receiver.coupling_range_m is not None and receiver.coupling_power_w > 0 else 0
    delay = 2.0 * (receiver.coupling_range_m or 0.0) / SPEED_OF_LIGHT_M_S
    return PathSet(
        n_elements=n_elements,
        element=np.arange(k),
        delay_s=np.full(k, delay),
        delay_rate=np.zeros(k),
        amplitude=np.full(k, math.sqrt(receiver.coupling_power_w) * np.exp(1j * receiver.coupling_phase_rad)),
        bounces=np.zeros(k, dtype=np.int64),
        target_class=np.full(k, target_class_index("coupling")),
    )


def highpass_response(receiver: ReceiverParams) -> Callable[[np.ndarray], np.ndarray] | None:
    """The analog Butterworth high-pass as a function ``H(f_hz) -> complex gain``; None without a filter.

    H(s) = k prod(s - z) / prod(s - p) of ``scipy.signal.butter(order, 2 pi f_hp, "highpass",
    analog=True, output="zpk")`` at s = j 2 pi f; real coefficients, so H(-f) = conj H(f) (signed I/Q beats
    are filtered as I and Q through the same real filter). |H|^2 = 1 / (1 + (f_hp/|f|)^(2n)).
    """
    if receiver.highpass_hz is None:
        return None
    z, p, k = signal.butter(receiver.highpass_order, 2.0 * math.pi * receiver.highpass_hz, "highpass",
                            analog=True, output="zpk")

    def response(f_hz):
        s = 2j * math.pi * np.asarray(f_hz, dtype=float)
        num = np.full_like(s, k)
        den = np.ones_like(s)
        for zero in z:
            num = num * (s - zero)
        for pole in p:
            den = den * (s - pole)
        return num / den

    return response


def filter_stationary_noise(x: np.ndarray, sample_rate_hz: float,
                            response: Callable[[np.ndarray], np.ndarray]) -> np.ndarray:
    """Filter white noise by ``response`` over the last axis, circularly (FFT, multiply, inverse FFT).

    Exact in distribution for stationary Gaussian noise (PSD times |H|^2, no transient); not meant for
    deterministic signals, whose off-bin tones would leak (the synthesis filters those path by path).

    Parameters
    ----------
    x : (..., N) float or complex
    sample_rate_hz : float

    Returns
    -------
    (..., N) same dtype as x
    """
    n = x.shape[-1]
    if np.iscomplexobj(x):
        h = response(np.fft.fftfreq(n, 1.0 / sample_rate_hz))
        return np.fft.ifft(np.fft.fft(x, axis=-1) * h, axis=-1)
    h = response(np.fft.rfftfreq(n, 1.0 / sample_rate_hz))
    return np.fft.irfft(np.fft.rfft(x, axis=-1) * h, n=n, axis=-1)


def quantize(x: np.ndarray, bits: int, full_scale: float | np.ndarray) -> np.ndarray:
    """Uniform mid-rise quantizer with clipping at +-full scale (I and Q separately for complex x).

    Levels ``(i + 1/2) D``, ``D = 2 FS / 2^bits``, i = -2^(bits-1) ... 2^(bits-1) - 1; error variance
    D^2/12 within full scale.

    Parameters
    ----------
    x : array, float or complex
    bits : int
    full_scale : float or array broadcastable with x
    """
    fs = np.asarray(full_scale, dtype=float)
    step = 2.0 * fs / 2**bits
    top = 2 ** (bits - 1)

    def q(v):
        i = np.clip(np.floor(v / step), -top, top - 1)
        return (i + 0.5) * step

    if np.iscomplexobj(x):
        return q(x.real) + 1j * q(x.imag)
    return q(x)


def receive(params: FMCWParams, paths: PathSet, receiver: ReceiverParams, rng: np.random.Generator, *,
            n_ramps: int = 1, first_ramp: int = 0, t0_s: float = 0.0, method: str = "fast",
            antialias: Callable[[np.ndarray], np.ndarray] | None = None, interference=None) -> np.ndarray:
    """ADC samples of every element: scene paths + coupling + thermal noise, high-passed and quantized.

    Parameters
    ----------
    params : FMCWParams
    paths : PathSet
        The scene's paths (amplitudes at the antenna; ``receiver.loss_db`` is applied).
    receiver : ReceiverParams
    rng : numpy.random.Generator
        Source of the noise.
    n_ramps, first_ramp, t0_s, method
        As :func:`radar.synthesis.beat_signal`.
    antialias : callable, optional
        The IF anti-alias low-pass ``H(f_hz)`` (:class:`radar.antialias.AntiAliasFilter`), applied to every
        path at its beat; with it, paths delayed beyond the blanking (echoes from beyond the design range)
        are synthesized exactly, so that they alias as the ADC samples them. Without it such paths are
        refused, as before.
    interference : radar.interference.FrameInterference, optional
        Other transmitters' signals at each element: its white part joins the thermal noise before the
        high-pass, its tones (already through the IF's response) join the IF, and with LNA compression its
        blocker's envelope joins the envelope at the LNA. None (the default) changes nothing.

    Returns
    -------
    (n_elements, n_ramps, n_samples) complex128 (I/Q) or float64 (real), sqrt(W) at the receiver input
    """
    if not isinstance(receiver, ReceiverParams):
        raise ConfigError(f"receiver: expected ReceiverParams, got {type(receiver).__name__}")
    if not isinstance(rng, np.random.Generator):
        raise ConfigError(f"rng: expected numpy.random.Generator, got {type(rng).__name__}")
    if not isinstance(paths, PathSet):
        raise ConfigError(f"paths: expected PathSet, got {type(paths).__name__}")
    scene = paths
    if receiver.loss_db:
        scene = dataclasses.replace(paths, amplitude=paths.amplitude * 10.0 ** (-receiver.loss_db / 20.0))
    coupling = coupling_paths(receiver, paths.n_elements)
    h = highpass_response(receiver)
    h_if = h if antialias is None else (antialias if h is None else (lambda f: h(f) * antialias(f)))
    # the synthesis error only has to stay well below the noise it is added to
    max_error = SYNTHESIS_NOISE_FRACTION * math.sqrt(noise_variance_w(params, receiver) / 2.0)
    imp = receiver.impairments if receiver.impairments is not None and receiver.impairments.active else None
    if imp is not None:  # the one hook of radar.impairments
        kw = dict(n_ramps=n_ramps, first_ramp=first_ramp, t0_s=t0_s, method=method,
                  max_error=max_error if max_error > 0 else None)
        y = _impaired_front_end(params, scene, coupling, receiver, imp, rng, h_if, kw, interference)
        if imp.adc_full_scale is not None:
            if params.adc_bits is None:
                return impairments.clip(y, imp.adc_full_scale)
            return quantize(y, params.adc_bits, imp.adc_full_scale)
    else:
        if coupling.n_paths:
            scene = PathSet.concatenate([scene, coupling])
        far = None
        if antialias is not None and method == "fast":
            beyond = total_delays_s(params, scene) > params.blanking_s
            if np.any(beyond):  # echoes from beyond the design range: the exact synthesis samples them as they are
                far = beat_signal(params, scene.select(beyond), n_ramps=n_ramps, first_ramp=first_ramp, t0_s=t0_s,
                                  method="exact", if_response=h_if)
                scene_fast = scene.select(~beyond)
        x = beat_signal(params, scene if far is None else scene_fast, n_ramps=n_ramps, first_ramp=first_ramp,
                        t0_s=t0_s, method=method, max_error=max_error if max_error > 0 else None, if_response=h_if)
        if far is not None:
            x = x + far
        if h is not None:  # the filter rings after each turnaround (radar.transient)
            x = x + highpass_transient(params, scene, receiver.highpass_order, receiver.highpass_hz,
                                       n_ramps=n_ramps, first_ramp=first_ramp)
        noise = thermal_noise(params, receiver, rng, x.shape)
        if interference is not None:  # radar.interference: white parts with the noise, tones with the IF
            noise = noise + interference.sampled(interference.noise, params.sampling)
            x = x + interference.sampled(interference.tones, params.sampling)
        if h is not None:
            noise = filter_stationary_noise(noise, params.sample_rate_hz, h)
        y = x + noise
    if params.adc_bits is not None:
        if receiver.adc_full_scale is not None:
            full = receiver.adc_full_scale
        else:
            rms = np.sqrt(np.mean(np.abs(y) ** 2, axis=(1, 2), keepdims=True))
            if params.sampling == "iq":
                rms = rms / math.sqrt(2.0)  # per real channel
            full = receiver.agc_crest_factor * np.where(rms > 0, rms, 1.0)
        y = quantize(y, params.adc_bits, full)
    return y


def _impaired_front_end(params: FMCWParams, scene: PathSet, coupling: PathSet, receiver: ReceiverParams,
                        imp: impairments.ReceiverImpairments, rng: np.random.Generator, h, kw: dict,
                        interference=None) -> np.ndarray:
    """The IF plus noise through the impairments before the ADC (radar.impairments, items 1-5); the
    interference (radar.interference.FrameInterference) before the LNA."""
    n_el, n_ramps = scene.n_elements, kw["n_ramps"]
    both = PathSet.concatenate([scene, coupling]) if coupling.n_paths else scene
    # phase noise and sweep error depend on the delay: the coupling path apart from the scene
    parts = [scene, coupling] if imp.delay_dependent and coupling.n_paths else [both]
    noise = thermal_noise(params, receiver, rng, (n_el, n_ramps, params.n_samples))
    spectrum = impairments.phase_noise_spectrum(params, imp, rng, n_ramps) if imp.phase_noise else None
    compress = imp.lna_p1db_w is not None
    z = np.zeros((n_el, n_ramps, params.n_samples), dtype=complex)
    raw = np.zeros_like(z) if compress and h is not None else z
    for part in parts:  # one or two parts
        zp = beat_signal(params, part, if_response=h, complex_if=True, **kw)
        rot = 1.0
        if imp.delay_dependent and part.n_paths:
            tau = impairments.element_delays_s(total_delays_s(params, part), part.amplitude, part.element, n_el)
            rot = impairments.delay_phase(params, imp, tau, spectrum, kw["first_ramp"], n_ramps)
        z += zp * rot
        if raw is not z:  # the LNA sees the IF before the high-pass
            raw += beat_signal(params, part, complex_if=True, **kw) * rot
    if interference is not None:
        noise = noise + interference.sampled(interference.noise, params.sampling)
        z += interference.tones
        if raw is not z:
            raw += interference.tones
    gain = None
    if compress:  # the envelope at the LNA (a real sample's noise stands in for its in-phase part)
        env = raw + (noise if params.sampling == "iq" else noise / math.sqrt(2.0))
        blocked = interference is not None and interference.blocker is not None
        if blocked:
            env = env + interference.blocker  # the out-of-band fundamental's envelope (radar.interference)
        env = np.abs(env)
        gain = impairments.rapp_gain(env, imp.lna_a_sat, imp.lna_smoothness)
        if blocked:
            from radar.interference import blocker_gain_factor

            gain = gain * blocker_gain_factor(np.abs(interference.blocker), imp.lna_a_sat, imp.lna_smoothness)
    x = z if params.sampling == "iq" else math.sqrt(2.0) * z.real
    if h is not None:
        x = x + highpass_transient(params, both, receiver.highpass_order, receiver.highpass_hz, n_ramps=n_ramps,
                                   first_ramp=kw["first_ramp"])
        noise = filter_stationary_noise(noise, params.sample_rate_hz, h)
    y = x + noise
    if gain is not None:
        y = y * gain
    if params.sampling == "iq" and (imp.iq_gain_db or imp.iq_phase_rad):
        y = impairments.iq_imbalance(y, imp.iq_gain_db, imp.iq_phase_rad)
    if imp.dc_offset_w:
        dc = math.sqrt(imp.dc_offset_w)
        y = y + (dc * np.exp(1j * imp.dc_offset_phase_rad) if params.sampling == "iq" else dc)
    return y
