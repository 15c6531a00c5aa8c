"""The IF high-pass filter's turnaround transient, ramp by ramp.

The synthesis (:func:`radar.synthesis.beat_signal`) multiplies each path's tone by the filter's response H at
its beat: the steady state. A real filter runs through the ramps: at a turnaround (a triangle's peak, a
sawtooth's flyback) each path's beat jumps from the previous ramp's tone A to the new ramp's tone B, and the
filter rings at its poles before it settles (the Mars bench's 15 kHz 4th-order Butterworth: 10-20 % of a
0.5 ms ramp). For a linear filter H(s) = D + sum_i r_i / (s - p_i) (partial fractions, poles p_i) and an IF
that is the tone A e^{s_A t} before the turnaround (t < 0) and B e^{s_B t} after it, the output for t >= 0 is
the steady state H(s_B) B e^{s_B t} plus

    sum_i r_i e^{p_i t} [A / (s_A - p_i) - B / (s_B - p_i)],

exact for the two tones (A, B their complex values at the turnaround, s = j 2 pi f at their beats; the
response of a real filter to a real IF is the real part of this, so real sampling takes sqrt(2) Re of it as of
the IF itself). The IF within the first delay tau after the turnaround, where the echo still comes from the
previous ramp, is neither tone; it lasts tau (nanoseconds to microseconds), so its own response is of the
order tau |p| of the transient's (0.1 % of the tone at 24 m on the bench); the difference between the exact IF
there (the sweep's phase integral across the turnaround) and the tone B is added as sum_i r_i e^{p_i t}
int_0^tau (IF - B) e^{-p_i t'} dt' (Gauss-Legendre, 8 nodes), exact to the quadrature for every kept sample (t
>= blanking >= tau). The first ``blanking_s`` of every ramp is not sampled, as the processing blanks it. The
noise is stationary and is filtered in steady state.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from scipy import signal

from radar.paths import PathSet
from radar.synthesis import ramp_coefficients, sweep_phase_integral_cycles, total_delays_s
from radar.waveform import FMCWParams


def highpass_poles(order: int, cutoff_hz: float) -> tuple[np.ndarray, np.ndarray]:
    """Residues and poles (r_i, p_i) of the analog Butterworth high-pass H(s) = D + sum r_i / (s - p_i)."""
    b, a = signal.butter(order, 2.0 * math.pi * cutoff_hz, "highpass", analog=True)
    r, p, _ = signal.residue(b, a)
    return np.asarray(r, dtype=complex), np.asarray(p, dtype=complex)


def highpass_transient(params: FMCWParams, paths: PathSet, order: int, cutoff_hz: float, *, n_ramps: int = 1,
                       first_ramp: int = 0) -> np.ndarray:
    """The turnaround transient of every element's IF at the kept samples (module docstring), to add to the
    steady-state synthesis: (n_elements, n_ramps, n_samples), complex (I/Q) or real (real sampling).

    ``paths`` as given to :func:`radar.synthesis.beat_signal` (amplitudes after any loss); the previous ramp
    of ramp 0 is the one before it in the sweep (a triangle's down ramp, a sawtooth's up ramp).
    """
    n_el, n = paths.n_elements, params.n_samples
    out = np.zeros((n_el, n_ramps, n), dtype=complex)
    if paths.n_paths:
        res, poles = highpass_poles(order, cutoff_hz)
        tau, tau_dot, amp = total_delays_s(params, paths), paths.delay_rate, paths.amplitude
        t_r = params.ramp_duration_s
        decay = np.exp(poles[:, None] * params.sample_times_s[None, :])  # (poles, N) from the ramp's start
        for r in range(n_ramps):  # a few ramps a frame, each vectorized over paths and poles
            idx = first_ramp + r
            tau_b = tau + tau_dot * (r * t_r)
            c0b, c1b, _ = ramp_coefficients(params, idx, tau_b, tau_dot)
            c0a, c1a, c2a = ramp_coefficients(params, idx - 1, tau_b - tau_dot * t_r, tau_dot)
            z_b = amp * np.exp(2j * math.pi * _frac(c0b))
            z_a = amp * np.exp(2j * math.pi * _frac(_frac(c0a) + _frac(c1a * t_r) + c2a * t_r * t_r))
            s_b, s_a = 2j * math.pi * c1b, 2j * math.pi * (c1a + 2.0 * c2a * t_r)
            weight = res[None, :] * (z_a[:, None] / (s_a[:, None] - poles[None, :])
                                     - z_b[:, None] / (s_b[:, None] - poles[None, :])
                                     + _delay_interval(params, idx, tau_b, tau_dot, amp, poles))  # (K, poles)
            per_element = _sum_by_element(weight, paths.element, n_el)
            out[:, r, :] = per_element @ decay
    if params.sampling == "real":
        return math.sqrt(2.0) * out.real
    return out


_NODES, _WEIGHTS = np.polynomial.legendre.leggauss(8)


def _delay_interval(params, idx, tau_b, tau_dot, amp, poles) -> np.ndarray:
    """int_0^tau (IF - B) e^{-p_i t} dt of every path (K, poles): the IF within the delay after the
    turnaround, where the echo is still of the previous ramp, less the tone B the steady state assumes."""
    half = 0.5 * tau_b[:, None]
    u = half * (_NODES[None, :] + 1.0)  # (K, Q) nodes on [0, tau]
    tau_u = tau_b[:, None] + tau_dot[:, None] * u
    exact = sweep_phase_integral_cycles(params, idx, u, tau_u)
    c0, c1, c2 = ramp_coefficients(params, idx, tau_b, tau_dot)
    tone = c0[:, None] + c1[:, None] * u + c2[:, None] * u * u
    d = amp[:, None] * (np.exp(2j * math.pi * _frac(exact)) - np.exp(2j * math.pi * _frac(tone)))  # (K, Q)
    kernel = np.exp(-poles[None, None, :] * u[:, :, None])  # (K, Q, poles)
    return np.einsum("kq,kqp->kp", d * (half * _WEIGHTS[None, :]), kernel)


def _frac(x: np.ndarray) -> np.ndarray:
    return x - np.floor(x)


def _sum_by_element(weight: np.ndarray, element: Sequence[int], n_elements: int) -> np.ndarray:
    """(n_elements, poles): the weights of each element's paths summed (a bincount per pole, a handful)."""
    out = np.zeros((n_elements, weight.shape[1]), dtype=complex)
    for i in range(weight.shape[1]):
        out[:, i] = (np.bincount(element, weight[:, i].real, n_elements)
                     + 1j * np.bincount(element, weight[:, i].imag, n_elements))
    return out
