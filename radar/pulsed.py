"""Pulsed (interrupted) FM-CW, the landing paper's Sec. IV waveform option.

The sweep of :class:`radar.waveform.FMCWParams` runs on; the transmitter is gated on for the first
``duty_cycle`` of every pulse repetition interval T_p (``pri_s``) and the receiver listens in the rest
(complementary gating, so the transmitter never leaks into an open receiver: the times of departure and
arrival are known, Sec. IV). After the IF low-pass (cut-off far below the PRF) the gating harmonics at
k / T_p are filtered out and an echo of delay tau keeps the DC term of the product of the two gates:

    its amplitude times  o(tau) / T_p,
    o(tau) = |[tau, tau + d T_p] intersect receive-open|  (periodic in tau with period T_p),

a triangle in tau for d = 1/2: zero at tau = 0 (the transmitter-receiver coupling and the nearest returns
are eclipsed), largest, min(d, 1 - d) T_p, over tau in [d T_p, (1 - d) T_p] (d <= 1/2), zero again at
tau = T_p (blind ranges c k T_p / 2). The receiver noise, gated with the receiver, keeps (1 - d) of its
power. Against the continuous sweep at the same peak power the SNR of an echo changes by

    G(tau) = (o(tau) / T_p)^2 / (1 - d)          (peak-power limited transmitter),
    G(tau) / d                                   (average-power limited: peak raised by 1/d),

-3 dB (peak) or 0 dB (average) at best for d = 1/2. The gated IF is therefore the continuous IF of the
same paths with amplitudes scaled by o(tau)/T_p (:meth:`InterruptedFMCW.gate_paths`) and noise power by
(1 - d) (:attr:`InterruptedFMCW.noise_power_factor`); it stays an FM-CW beat at S tau, so the range
processing and the array chain are unchanged.

Which the array scenarios use: the continuous sweep (I/Q). The interrupted option costs at least 3 dB
with a peak-power-limited transmitter and blinds the first c d T_p / 2 metres; it pays where the
transmit-to-receive coupling (or a radome return) would otherwise sit in the first range bins.
Reference for the gating model: the FMICW analyses of Khan and Mitchell, IEE Proc. F 138 (1991).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from radar.constants import SPEED_OF_LIGHT_M_S
from radar.errors import ConfigError
from radar.paths import PathSet
from radar.waveform import FMCWParams


@dataclass(frozen=True)
class InterruptedFMCW:
    """Interrupted FM-CW gating on top of a sweep.

    Parameters
    ----------
    params : FMCWParams
        The sweep (continuous parameters).
    duty_cycle : float
        Transmitter-on fraction d of each repetition interval, 0 < d < 1.
    pri_s : float
        Pulse repetition interval T_p, s; the PRF 1/T_p must exceed twice the ADC's Nyquist frequency so
        that the IF low-pass removes the gating harmonics.
    """

    params: FMCWParams
    duty_cycle: float = 0.5
    pri_s: float = 1e-6

    def __post_init__(self) -> None:
        if not isinstance(self.params, FMCWParams):
            raise ConfigError("params: must be an FMCWParams")
        d = self.duty_cycle
        if not (isinstance(d, int | float) and 0 < d < 1):
            raise ConfigError(f"duty_cycle: must lie strictly between 0 and 1, got {d!r}")
        if not (isinstance(self.pri_s, int | float) and math.isfinite(self.pri_s) and self.pri_s > 0):
            raise ConfigError(f"pri_s: must be a finite positive time, got {self.pri_s!r}")
        prf = 1.0 / self.pri_s
        if prf <= 2 * self.params.nyquist_hz:
            raise ConfigError(
                f"pri_s: a PRF of {prf:g} Hz is not above twice the IF Nyquist frequency "
                f"({2 * self.params.nyquist_hz:g} Hz); the gating harmonics would alias into the beat band"
            )

    @classmethod
    def for_range(cls, params: FMCWParams, range_m: float, duty_cycle: float = 0.5) -> InterruptedFMCW:
        """Gating whose full-visibility plateau starts at ``range_m``: T_p = 2 range / (c d) for
        d <= 1/2 (then the plateau is [d T_p, (1 - d) T_p] in delay)."""
        if not (range_m > 0):
            raise ConfigError(f"range_m: must be positive, got {range_m!r}")
        d = duty_cycle
        lead = d if d <= 0.5 else 1 - d
        return cls(params, duty_cycle, 2 * range_m / (SPEED_OF_LIGHT_M_S * lead))

    # --- gates --------------------------------------------------------------------------------------
    def transmit_on(self, t_s) -> np.ndarray:
        """(...,) bool: transmitter gate at times ``t_s``."""
        return np.mod(np.asarray(t_s, dtype=float), self.pri_s) < self.duty_cycle * self.pri_s

    def receive_on(self, t_s) -> np.ndarray:
        """(...,) bool: receiver gate (the complement of the transmitter's)."""
        return ~self.transmit_on(t_s)

    def overlap_fraction(self, delay_s) -> np.ndarray:
        """o(tau) / T_p: the fraction of each interval in which an echo of delay ``tau`` meets an open
        receiver, (...,) float in [0, min(d, 1 - d)]; the IF amplitude factor after the low-pass."""
        d = self.duty_cycle
        x = np.mod(np.asarray(delay_s, dtype=float), self.pri_s) / self.pri_s  # echo on [x, x + d)
        # receiver open on [d, 1) (mod 1): overlap of [x, x + d) with it, the echo wrapping at 1
        def seg(a, b):  # length of [a, b) within [d, 1)
            return np.clip(np.minimum(b, 1.0) - np.maximum(a, d), 0.0, None)
        first = seg(x, x + d)
        wrapped = seg(np.zeros_like(x), x + d - 1.0)  # the part past 1 lands in [0, x + d - 1) of the next
        return first + wrapped

    def eclipsing_factor(self, delay_s) -> np.ndarray:
        """Overlap relative to its best, min(d, 1 - d): 1 on the plateau, 0 when fully eclipsed."""
        d = self.duty_cycle
        return self.overlap_fraction(delay_s) / min(d, 1 - d)

    @property
    def noise_power_factor(self) -> float:
        """Receiver noise power after gating and low-pass, relative to continuous reception: 1 - d."""
        return 1.0 - self.duty_cycle

    def snr_change_db(self, delay_s, power_limit: str = "peak") -> np.ndarray:
        """SNR against the continuous sweep, dB: 20 log10(o/T_p) - 10 log10(1 - d), plus -10 log10(d)
        for an average-power-limited transmitter (``power_limit="average"``). -inf where eclipsed."""
        if power_limit not in ("peak", "average"):
            raise ConfigError(f"power_limit: must be 'peak' or 'average', got {power_limit!r}")
        o = self.overlap_fraction(delay_s)
        with np.errstate(divide="ignore"):
            g = 20 * np.log10(o) - 10 * np.log10(self.noise_power_factor)
        if power_limit == "average":
            g = g - 10 * np.log10(self.duty_cycle)
        return g

    def min_range_m(self, loss_db: float = 3.0) -> float:
        """Smallest range at which the eclipsing loss (relative to the plateau) is within ``loss_db``:
        on the rising edge o = tau / T_p for tau < d T_p, so R = c d T_p 10^(-loss/20) / 2 (d <= 1/2;
        (1 - d) T_p for d > 1/2)."""
        if not (loss_db >= 0):
            raise ConfigError(f"loss_db: must be >= 0, got {loss_db!r}")
        lead = min(self.duty_cycle, 1 - self.duty_cycle)
        return SPEED_OF_LIGHT_M_S * lead * self.pri_s * 10 ** (-loss_db / 20) / 2

    def plateau_m(self) -> tuple[float, float]:
        """Ranges of full visibility (eclipsing factor 1), metres."""
        d = self.duty_cycle
        lo, hi = min(d, 1 - d), max(d, 1 - d)
        return SPEED_OF_LIGHT_M_S * lo * self.pri_s / 2, SPEED_OF_LIGHT_M_S * hi * self.pri_s / 2

    def blind_ranges_m(self, max_range_m: float) -> np.ndarray:
        """Ranges c k T_p / 2 (k >= 0) up to ``max_range_m`` where echoes are fully eclipsed, metres."""
        step = SPEED_OF_LIGHT_M_S * self.pri_s / 2
        return np.arange(0.0, max_range_m + 1e-12, step)

    # --- simulation hooks ---------------------------------------------------------------------------
    def gate_paths(self, paths: PathSet) -> PathSet:
        """The paths with amplitudes times o(tau)/T_p (the low-passed gated IF equals the continuous IF
        of these paths); the installation delay of ``params`` counts in tau."""
        tau = paths.delay_s + self.params.installation_delay_s
        return PathSet(
            n_elements=paths.n_elements, element=paths.element, delay_s=paths.delay_s,
            delay_rate=paths.delay_rate, amplitude=paths.amplitude * self.overlap_fraction(tau),
            direction=paths.direction, bounces=paths.bounces, target_class=paths.target_class,
            object_id=paths.object_id, point=paths.point, is_los=paths.is_los,
        )

    def summary(self, range_m) -> dict:
        """Design numbers at the ranges ``range_m`` (...,): PRF, duty, SNR change (peak and average
        limited), eclipsing factor, 3 dB minimum range, plateau and first blind range beyond zero."""
        r = np.asarray(range_m, dtype=float)
        tau = 2 * r / SPEED_OF_LIGHT_M_S
        lo, hi = self.plateau_m()
        return {
            "prf_hz": 1.0 / self.pri_s,
            "duty_cycle": self.duty_cycle,
            "snr_change_peak_db": self.snr_change_db(tau, "peak"),
            "snr_change_average_db": self.snr_change_db(tau, "average"),
            "eclipsing_factor": self.eclipsing_factor(tau),
            "min_range_3db_m": self.min_range_m(3.0),
            "plateau_m": (lo, hi),
            "first_blind_range_m": SPEED_OF_LIGHT_M_S * self.pri_s / 2,
        }
