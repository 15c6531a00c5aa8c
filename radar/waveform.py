"""FM-CW waveform parameters and the numbers derived from them.

Conventions (docs/conventions.md): ``sweep_bandwidth_hz`` is the peak-to-peak sweep B, ``modulation_hz`` is f_m and
the period is T = 1/f_m.

- Triangle: an up ramp and a down ramp, each T/2 long, slope S = 2 B f_m, beat f_b = S tau = 4 B f_m R / c
  (landing paper eq. 13-14, Mars paper eq. 1-3).
- Sawtooth: one up ramp of length T, slope S = B f_m, beat f_b = 2 B f_m R / c.

A time window is a fraction of T (the landing paper's "wavelength of the modulating signal").

The first tau of each ramp holds echoes of the previous ramp: the synthesis blanks the first
``blanking_s`` of every ramp (the largest delay the radar is designed for), so every kept sample sees the
current ramp only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

from radar.constants import SPEED_OF_LIGHT_M_S
from radar.errors import ConfigError, check_number

Shape = Literal["triangle", "sawtooth"]
Sampling = Literal["real", "iq"]


@dataclass(frozen=True)
class FMCWParams:
    """Parameters of one FM-CW radar's sweep and sampling, validated at construction.

    Parameters
    ----------
    carrier_hz : float
        Centre frequency f_c of the sweep, Hz.
    sweep_bandwidth_hz : float
        Peak-to-peak frequency excursion B, Hz (the landing paper's +/-100 MHz is 200e6).
    modulation_hz : float
        Modulation frequency f_m, Hz; period T = 1/f_m.
    sample_rate_hz : float
        ADC sample rate f_s, Hz (complex samples per second for I/Q).
    shape : {"triangle", "sawtooth"}
    sampling : {"real", "iq"}
        Real samples (beat frequencies folded to >= 0) or complex I/Q samples (signed beats).
    samples_per_ramp : int, optional
        Samples taken from each ramp, starting after the blanking interval. Default: all that fit.
    time_window : float, optional
        Alternative to ``samples_per_ramp``: the observation window as a fraction of T within one ramp
        (at most 1/2 for a triangle, 1 for a sawtooth). Windows that span several ramps are built by the
        caller from consecutive ramps.
    max_range_m : float, optional
        The largest range the radar is designed for. Checked against the Nyquist frequency and the T/4
        delay limit; it also sets the blanking interval. Default: ``max_unambiguous_range_m``.
    noise_bandwidth_hz : float, optional
        Receiver noise bandwidth; default f_s for real and I/Q sampling alike: a real IF of band f_s/2
        from one mixer carries the image sideband's noise too (docs/conventions.md).
    adc_bits : int, optional
        ADC resolution; ``None`` for an ideal ADC.
    installation_delay_s : float
        Fixed delay of cables and circuits added to every path (the Mars bench's internal delay).

    Attributes
    ----------
    n_samples : int
        Samples kept per ramp (after blanking), worked out at construction from ``samples_per_ramp`` or
        ``time_window`` (neither: all that fit).
    """

    carrier_hz: float
    sweep_bandwidth_hz: float
    modulation_hz: float
    sample_rate_hz: float
    shape: Shape = "triangle"
    sampling: Sampling = "real"
    samples_per_ramp: int | None = None
    time_window: float | None = None
    max_range_m: float | None = None
    noise_bandwidth_hz: float | None = None
    adc_bits: int | None = None
    installation_delay_s: float = 0.0
    n_samples: int = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        for name in ("carrier_hz", "sweep_bandwidth_hz", "modulation_hz", "sample_rate_hz"):
            check_number(name, getattr(self, name), positive=True)
        if self.shape not in ("triangle", "sawtooth"):
            raise ConfigError(f"shape: must be 'triangle' or 'sawtooth', got {self.shape!r}")
        if self.sampling not in ("real", "iq"):
            raise ConfigError(f"sampling: must be 'real' or 'iq', got {self.sampling!r}")
        if self.sweep_bandwidth_hz >= 2 * self.carrier_hz:
            raise ConfigError(
                f"sweep_bandwidth_hz: {self.sweep_bandwidth_hz:g} Hz sweeps below 0 Hz around a "
                f"{self.carrier_hz:g} Hz carrier"
            )
        if not (math.isfinite(self.installation_delay_s) and self.installation_delay_s >= 0):
            raise ConfigError(
                f"installation_delay_s: must be finite and >= 0, got {self.installation_delay_s!r}"
            )
        if self.noise_bandwidth_hz is not None:
            check_number("noise_bandwidth_hz", self.noise_bandwidth_hz, positive=True)
        if self.adc_bits is not None and not (isinstance(self.adc_bits, int) and 1 <= self.adc_bits <= 32):
            raise ConfigError(f"adc_bits: must be an integer from 1 to 32, got {self.adc_bits!r}")
        if self.samples_per_ramp is not None and self.time_window is not None:
            raise ConfigError("samples_per_ramp, time_window: give one of the two, not both")

        limit_m = self.max_unambiguous_range_m
        if limit_m <= 0:
            raise ConfigError(
                f"installation_delay_s: {self.installation_delay_s:g} s alone puts the beat above "
                f"Nyquist ({self.nyquist_hz:g} Hz) or the delay beyond the T/4 limit"
            )
        if self.max_range_m is not None:
            check_number("max_range_m", self.max_range_m, positive=True)
            if self.max_range_m > limit_m * (1 + 1e-12):
                raise ConfigError(
                    f"max_range_m: {self.max_range_m:g} m is beyond what this sweep can measure "
                    f"({limit_m:.6g} m: {self._range_limit_reason()})"
                )

        available = int(math.floor((self.ramp_duration_s - self.blanking_s) * self.sample_rate_hz + 1e-9))
        if self.samples_per_ramp is not None:
            if not isinstance(self.samples_per_ramp, int) or self.samples_per_ramp < 2:
                raise ConfigError(f"samples_per_ramp: must be an integer >= 2, got {self.samples_per_ramp!r}")
            n = self.samples_per_ramp
        elif self.time_window is not None:
            check_number("time_window", self.time_window, positive=True)
            ramp_fraction = self.ramp_duration_s * self.modulation_hz
            if self.time_window > ramp_fraction + 1e-12:
                raise ConfigError(
                    f"time_window: {self.time_window:g} T is longer than one {self.shape} ramp "
                    f"({ramp_fraction:g} T); synthesize consecutive ramps for longer windows"
                )
            n = int(round(self.time_window * self.period_s * self.sample_rate_hz))
            n = min(n, available)
        else:
            n = available
        if n > available:
            raise ConfigError(
                f"samples_per_ramp: {n} samples do not fit in a {self.ramp_duration_s:g} s ramp after "
                f"{self.blanking_s:g} s of blanking at {self.sample_rate_hz:g} Hz (at most {available})"
            )
        if n < 2:
            raise ConfigError(
                f"sample_rate_hz: {self.sample_rate_hz:g} Hz gives fewer than 2 samples per ramp"
            )
        object.__setattr__(self, "n_samples", n)

    # --- timing -------------------------------------------------------------------------------------
    @property
    def period_s(self) -> float:
        """Modulation period T = 1/f_m, s."""
        return 1.0 / self.modulation_hz

    @property
    def ramp_duration_s(self) -> float:
        """Length of one ramp: T/2 for a triangle, T for a sawtooth, s."""
        return self.period_s / 2 if self.shape == "triangle" else self.period_s

    @property
    def ramps_per_period(self) -> int:
        return 2 if self.shape == "triangle" else 1

    @property
    def slope_hz_per_s(self) -> float:
        """Magnitude of the sweep slope S: 2 B f_m (triangle) or B f_m (sawtooth), Hz/s."""
        return self.sweep_bandwidth_hz / self.ramp_duration_s

    def ramp_slope_hz_per_s(self, ramp_index: int) -> float:
        """Signed slope of ramp ``ramp_index`` (0-based): +S, then -S for a triangle's down ramps."""
        if self.shape == "triangle" and ramp_index % 2 == 1:
            return -self.slope_hz_per_s
        return self.slope_hz_per_s

    def ramp_start_hz(self, ramp_index: int) -> float:
        """Transmitted frequency at the start of ramp ``ramp_index``: f_c - B/2 going up, f_c + B/2 down."""
        half = self.sweep_bandwidth_hz / 2
        if self.shape == "triangle" and ramp_index % 2 == 1:
            return self.carrier_hz + half
        return self.carrier_hz - half

    def ramp_start_time_s(self, ramp_index: int) -> float:
        return ramp_index * self.ramp_duration_s

    @property
    def max_delay_s(self) -> float:
        """The designed-for largest delay: 2 max_range/c plus the installation delay, s."""
        rng = self.max_range_m if self.max_range_m is not None else self.max_unambiguous_range_m
        return 2.0 * rng / SPEED_OF_LIGHT_M_S + self.installation_delay_s

    @property
    def blanking_s(self) -> float:
        """Start of every ramp that is discarded because it holds echoes of the previous ramp, s."""
        return self.max_delay_s

    @property
    def sample_times_s(self):
        """(n_samples,) float: sample instants within a ramp, measured from the ramp's start, s."""
        import numpy as np

        return self.blanking_s + np.arange(self.n_samples) / self.sample_rate_hz

    # --- frequencies --------------------------------------------------------------------------------
    @property
    def wavelength_m(self) -> float:
        return SPEED_OF_LIGHT_M_S / self.carrier_hz

    @property
    def nyquist_hz(self) -> float:
        """Largest beat the ADC represents: f_s/2 (real) or f_s/2 in magnitude (I/Q, signed beats)."""
        return self.sample_rate_hz / 2

    @property
    def effective_noise_bandwidth_hz(self) -> float:
        """The noise bandwidth B_n of k T_sys B_n per sample, Hz: ``noise_bandwidth_hz``, or f_s.

        I/Q: the complex samples span f_s. Real samples span f_s/2, but a single real mixer folds the image
        sideband (f_c - f beside f_c + f) onto the same IF with its own k T_sys of noise while the echo sits
        on one side only, so the per-sample noise is k T_sys f_s there too (docs/conventions.md).
        """
        if self.noise_bandwidth_hz is not None:
            return self.noise_bandwidth_hz
        return self.sample_rate_hz

    @property
    def beat_hz_per_m(self) -> float:
        """Beat frequency per metre of range: 2 S / c (800 Hz/m for the landing paper), Hz/m."""
        return 2.0 * self.slope_hz_per_s / SPEED_OF_LIGHT_M_S

    def beat_hz(self, range_m):
        """Beat of a static target at ``range_m`` including the installation delay, Hz."""
        return self.slope_hz_per_s * (2.0 * range_m / SPEED_OF_LIGHT_M_S + self.installation_delay_s)

    def range_from_beat_m(self, beat_hz):
        """Inverse of :meth:`beat_hz`: range with the installation delay removed, m."""
        return (beat_hz / self.slope_hz_per_s - self.installation_delay_s) * SPEED_OF_LIGHT_M_S / 2.0

    def doppler_hz(self, radial_velocity_m_s):
        """f_d = 2 v_r f_c / c, v_r > 0 closing (docs/conventions.md)."""
        return 2.0 * radial_velocity_m_s * self.carrier_hz / SPEED_OF_LIGHT_M_S

    @property
    def range_resolution_m(self) -> float:
        """c / 2B, m."""
        return SPEED_OF_LIGHT_M_S / (2.0 * self.sweep_bandwidth_hz)

    @property
    def fft_bin_hz(self) -> float:
        return self.sample_rate_hz / self.n_samples

    @property
    def fft_bin_range_m(self) -> float:
        """Range per FFT bin, Mars paper eq. (8): c/(4 f_m B) * f_s/N for a triangle, m."""
        return self.fft_bin_hz / self.beat_hz_per_m

    # --- limits -------------------------------------------------------------------------------------
    @property
    def delay_limit_s(self) -> float:
        """Largest usable round-trip delay: T/4 (triangle, landing paper after eq. 14), T/2 (sawtooth)."""
        return self.ramp_duration_s / 2

    @property
    def max_unambiguous_range_m(self) -> float:
        """Smaller of the Nyquist range and the delay-limit range, with the installation delay removed, m."""
        nyquist_range = self.range_from_beat_m(self.nyquist_hz)
        delay_range = (self.delay_limit_s - self.installation_delay_s) * SPEED_OF_LIGHT_M_S / 2
        return min(nyquist_range, delay_range)

    def _range_limit_reason(self) -> str:
        nyquist_range = self.range_from_beat_m(self.nyquist_hz)
        delay_range = (self.delay_limit_s - self.installation_delay_s) * SPEED_OF_LIGHT_M_S / 2
        if nyquist_range <= delay_range:
            return f"its beat would pass Nyquist, {self.nyquist_hz:g} Hz"
        return f"its delay would pass the T/4 limit, {self.delay_limit_s:g} s"
