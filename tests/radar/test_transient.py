"""The IF high-pass filter's turnaround transient against the filter itself.

The Mars bench (24.15 GHz, B 200 MHz, f_m 1 kHz triangle, 400 kS/s, 2.25 m of cables, 15 kHz 4th-order
Butterworth high-pass): a target at 24 m beats near 70 kHz. The reference is the exact IF (the sweep's
phase integral, the echo of the previous ramp included during the delay after the turnaround) on a grid 64
times finer than the ADC over the up ramp and the down ramp after it, through scipy's lfilter of the same
Butterworth (bilinear at 25.6 MS/s) started at rest a whole ramp earlier. The simulated IF of the down ramp
must follow it within 1 % of the tone's amplitude at the ramp's start, where the steady state alone is
off by the ringing: 101 % of the tone's amplitude at the first kept sample, below 10 % after 6.5 % of the
0.5 ms ramp (33 us), below 3 % after 13.6 %, below 1 % after 20.6 % (measured here; the simulation follows
lfilter within 2e-5 of the amplitude).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import signal

from radar import FMCWParams
from radar.channel import ReceiverParams, receive
from radar.constants import SPEED_OF_LIGHT_M_S as C
from radar.paths import PathSet
from radar.synthesis import sweep_phase_integral_cycles
from radar.transient import highpass_transient

DENSE = 64
RANGE_M = 24.0


def _bench(sampling):
    return FMCWParams(carrier_hz=24.15e9, sweep_bandwidth_hz=200e6, modulation_hz=1e3, sample_rate_hz=400e3,
                      installation_delay_s=2 * 2.25 / C, sampling=sampling)


def _reference(params, amp, tau):
    """lfilter's output at the down ramp's kept samples: the exact IF on a fine grid from the up ramp's start."""
    f_dense = DENSE * params.sample_rate_hz
    t_r = params.ramp_duration_s
    t_first = t_r + params.sample_times_s[0]  # the down ramp's first kept sample
    back = int(math.floor(t_first * f_dense))
    t = t_first + (np.arange(-back, DENSE * params.n_samples) / f_dense)
    ramp = (t >= t_r).astype(int)
    u = t - ramp * t_r
    phi = np.where(ramp == 1, sweep_phase_integral_cycles(params, 1, u, np.full_like(u, tau)),
                   sweep_phase_integral_cycles(params, 0, u, np.full_like(u, tau)))
    z = amp * np.exp(2j * np.pi * (phi - np.floor(phi)))
    b, a = signal.butter(4, 15e3, "highpass", fs=f_dense)
    if params.sampling == "real":
        y = signal.lfilter(b, a, math.sqrt(2) * z.real)
    else:
        y = signal.lfilter(b, a, z.real) + 1j * signal.lfilter(b, a, z.imag)
    return y[back::DENSE][: params.n_samples]


@pytest.mark.parametrize("sampling", ["real", "iq"])
def test_ramp_start_follows_the_filters_response(sampling):
    params = _bench(sampling)
    amp = 1e-6
    path = PathSet.single_element(2 * RANGE_M / C, amp)
    tau = 2 * RANGE_M / C + params.installation_delay_s
    rx = ReceiverParams(noise_figure_db=0.0, antenna_temperature_k=0.0, highpass_hz=15e3, highpass_order=4)
    sim = receive(params, path, rx, np.random.default_rng(0), n_ramps=1, first_ramp=1, method="exact")[0, 0]
    ref = _reference(params, amp, tau)
    scale = math.sqrt(2) * amp if sampling == "real" else amp
    start = slice(0, params.n_samples // 5)  # the first 20 % of the ramp
    err = np.max(np.abs(sim[start] - ref[start])) / scale
    assert err < 0.01
    assert np.max(np.abs(sim - ref)) / scale < 0.01
    assert err < 1e-4  # measured 2e-5: the bilinear reference's own discretization
    # the steady state alone misses the ringing by far at the ramp's start; it has died down by a quarter
    steady = sim - highpass_transient(params, path, 4, 15e3, n_ramps=1, first_ramp=1)[0, 0]
    assert np.max(np.abs(steady[:8] - ref[:8])) / scale > 0.5  # 0.94 (real), 1.01 (I/Q)
    assert np.max(np.abs(steady[params.n_samples // 4:] - ref[params.n_samples // 4:])) / scale < 0.01
