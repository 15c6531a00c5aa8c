"""The IF anti-alias filter, and where an echo from beyond the design range lands after sampling.

A radar is designed for delays up to ``blanking_s`` (its ``max_range_m``), but the ground does not stop
there: a far mountain, or the ground itself above the design altitude, still echoes. A real receiver passes
such an echo through its anti-alias low-pass before the ADC; what the filter leaves of it is sampled and
folds into the band like any tone above Nyquist. This module gives that filter and the folding:

- :class:`AntiAliasFilter`: an analog Butterworth low-pass of ``order`` with its -3 dB point at
  ``cutoff_hz``, |H(f)|^2 = 1 / (1 + (f / f_c)^(2 n)); real coefficients, so H(-f) = conj H(f) and signed
  I/Q beats go through the same filter as I and Q (the receiver applies it path by path, at each path's
  beat, like the high-pass of :mod:`radar.channel`);
- :func:`aliased_beat_hz`: the frequency a sampled tone appears at, f folded into [0, f_s/2] for a real
  IF, wrapped into [-f_s/2, f_s/2) for I/Q.

The model of the echo itself (:func:`radar.channel.receive` with ``antialias``): its beat S tau over the
whole sampled window (the exact synthesis, which samples the tone where it is, above Nyquist or not). The
start of the window before tau, where the echo still belongs to the previous ramp, is taken as the current
ramp's tone too: an approximation that keeps the echo's frequency and level, which is what shows in the
spectrum.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import signal

from radar.errors import ConfigError, check_number


@dataclass(frozen=True)
class AntiAliasFilter:
    """Analog Butterworth low-pass before the ADC.

    Parameters
    ----------
    cutoff_hz : float
        -3 dB frequency, Hz.
    order : int
        Butterworth order, 1 to 12.
    """

    cutoff_hz: float
    order: int = 6

    def __post_init__(self) -> None:
        check_number("antialias_hz", self.cutoff_hz, positive=True)
        if not isinstance(self.order, int) or not 1 <= self.order <= 12:
            raise ConfigError(f"antialias_order: must be an integer from 1 to 12, got {self.order!r}")

    @classmethod
    def for_waveform(cls, params, cutoff_hz: float | None = None, order: int = 6) -> AntiAliasFilter:
        """The filter of a radar of sweep ``params`` (FMCWParams): cut-off ``cutoff_hz``, default Nyquist."""
        return cls(params.nyquist_hz if cutoff_hz is None else cutoff_hz, order)

    def __call__(self, f_hz) -> np.ndarray:
        """Complex gain H(f) at ``f_hz`` (any shape, Hz); the same shape."""
        z, p, k = signal.butter(self.order, 2.0 * math.pi * self.cutoff_hz, "lowpass", analog=True, output="zpk")
        s = 2j * math.pi * np.asarray(f_hz, dtype=float)
        h = np.full_like(s, k)
        for zero in z:
            h = h * (s - zero)
        for pole in p:
            h = h / (s - pole)
        return h

    def power_gain(self, f_hz) -> np.ndarray:
        """|H(f)|^2 = 1 / (1 + (f / f_c)^(2 n)), linear."""
        f = np.abs(np.asarray(f_hz, dtype=float))
        return 1.0 / (1.0 + (f / self.cutoff_hz) ** (2 * self.order))


def aliased_beat_hz(beat_hz, sample_rate_hz: float, sampling: str):
    """Where a tone at ``beat_hz`` appears after sampling at ``sample_rate_hz``: folded into [0, f_s/2]
    (``"real"``) or wrapped into [-f_s/2, f_s/2) (``"iq"``), Hz; any shape."""
    f = np.asarray(beat_hz, dtype=float)
    fs = float(sample_rate_hz)
    if sampling == "iq":
        return np.mod(f + fs / 2, fs) - fs / 2
    if sampling == "real":
        r = np.mod(np.abs(f), fs)
        return np.where(r > fs / 2, fs - r, r)
    raise ConfigError(f"sampling: must be 'real' or 'iq', got {sampling!r}")
