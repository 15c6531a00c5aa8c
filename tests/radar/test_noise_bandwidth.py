"""The IF noise bandwidth from first principles: a bandpass echo and bandpass thermal noise at a carrier, mixed
down with a real LO (one mixer, real samples) or a quadrature LO (I/Q), low-passed to the ADC's Nyquist band and
sampled; the per-sample SNR at the ADC against the simulator's for the same link.

A single real mixer folds the image sideband onto the same IF: the noise from f_c - f and from f_c + f both land
at f, while the echo sits on one side only. The real samples' noise over their f_s/2 band is therefore
k T_sys f_s, as for I/Q over f_s, and the per-sample SNR of the two is the same, P_r / (k T_sys f_s). After the
FFT the I/Q tone keeps all its power in one bin where the real tone splits between +f and -f: I/Q is 3 dB
better there. A noise bandwidth of f_s/2 for real samples would read 3 dB optimistic (the test allows 0.3 dB).

The carrier and bandwidths are small so the RF signal can be sampled here: f_c 1 MHz at 8 MS/s, the receiver's
RF band f_c +- 150 kHz, an ADC at 100 kS/s, a 12.3 kHz beat.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from radar import FMCWParams
from radar.channel import ReceiverParams, noise_variance_w, receive
from radar.constants import BOLTZMANN_J_K
from radar.paths import PathSet

RF_RATE_HZ = 8e6
CARRIER_HZ = 1e6
RF_HALF_BAND_HZ = 150e3
ADC_RATE_HZ = 100e3
BEAT_HZ = 12.3e3
N_RF = 2**21  # 0.26 s: 26 214 ADC samples, the noise variance to 0.9 % (0.04 dB)


def _mask_band(x, keep):
    """Ideal filter: keep the FFT bins where ``keep(f)`` (real x through rfft, complex through fft)."""
    if np.iscomplexobj(x):
        f = np.fft.fftfreq(x.size, 1.0 / RF_RATE_HZ)
        return np.fft.ifft(np.fft.fft(x) * keep(f))
    f = np.fft.rfftfreq(x.size, 1.0 / RF_RATE_HZ)
    return np.fft.irfft(np.fft.rfft(x) * keep(f), n=x.size)


def _front_end(power_w, n0_w_hz, sampling, rng):
    """The ADC's signal and noise samples, kept apart (the chain is linear): a tone of ``power_w`` at
    f_c + f_b and thermal noise of one-sided PSD ``n0_w_hz`` through the RF band, mixed down and low-passed."""
    t = np.arange(N_RF) / RF_RATE_HZ
    echo = math.sqrt(2 * power_w) * np.cos(2 * np.pi * (CARRIER_HZ + BEAT_HZ) * t + 0.7)
    white = math.sqrt(n0_w_hz * RF_RATE_HZ / 2) * rng.standard_normal(N_RF)  # one-sided PSD n0 up to RF_RATE/2
    noise = _mask_band(white, lambda f: np.abs(f - CARRIER_HZ) < RF_HALF_BAND_HZ)
    if sampling == "real":
        lo = np.cos(2 * np.pi * CARRIER_HZ * t)  # one mixer
    else:
        lo = np.exp(-2j * np.pi * CARRIER_HZ * t)  # I = cos, Q = -sin: two mixers
    decimate = int(RF_RATE_HZ / ADC_RATE_HZ)

    def adc(x):
        return _mask_band(x * lo, lambda f: np.abs(f) < ADC_RATE_HZ / 2)[::decimate]

    return adc(echo), adc(noise)


def _simulator(sampling):
    params = FMCWParams(carrier_hz=4.3e9, sweep_bandwidth_hz=200e6, modulation_hz=300.0, sample_rate_hz=ADC_RATE_HZ,
                        sampling=sampling)
    rx = ReceiverParams(noise_figure_db=6.0, antenna_temperature_k=290.0)
    return params, rx


@pytest.mark.parametrize("sampling", ["real", "iq"])
def test_per_sample_snr_of_a_mixed_down_echo_is_the_simulators(sampling):
    params, rx = _simulator(sampling)
    n0 = BOLTZMANN_J_K * rx.system_temperature_k
    p_r = 3e-15  # W at the receiver input
    s, n = _front_end(p_r, n0, sampling, np.random.default_rng(17))
    measured_db = 10 * math.log10(np.mean(np.abs(s) ** 2) / np.mean(np.abs(n) ** 2))
    # first principles: the noise at the ADC is n0 f_s for both (the real mixer adds the image sideband's)
    assert measured_db == pytest.approx(10 * math.log10(p_r / (n0 * ADC_RATE_HZ)), abs=0.1)
    # the simulator: its noise bandwidth, and the noise its receiver draws
    simulated_db = 10 * math.log10(p_r / noise_variance_w(params, rx))
    assert measured_db == pytest.approx(simulated_db, abs=0.3)
    y = receive(params, PathSet(n_elements=1, element=np.zeros(0, int), delay_s=np.zeros(0),
                                delay_rate=np.zeros(0), amplitude=np.zeros(0)), rx, np.random.default_rng(3),
                n_ramps=8)
    drawn_db = 10 * math.log10(p_r / np.mean(np.abs(y) ** 2))
    assert measured_db == pytest.approx(drawn_db, abs=0.3)


def test_the_real_if_is_3_db_worse_than_iq_after_the_fft():
    """The same link: equal per-sample SNR, and the FFT bin of the tone 3 dB better for I/Q."""
    n0, p_r = BOLTZMANN_J_K * 1000.0, 1e-16
    out = {}
    for sampling in ("real", "iq"):
        s, n = _front_end(p_r, n0, sampling, np.random.default_rng(5))
        blocks = s.size // 1024
        spec_s = np.abs(np.fft.fft(s[: blocks * 1024].reshape(blocks, 1024), axis=-1)) ** 2
        spec_n = np.abs(np.fft.fft(n[: blocks * 1024].reshape(blocks, 1024), axis=-1)) ** 2
        k = np.argmax(spec_s.mean(axis=0)[:512])
        out[sampling] = 10 * math.log10(spec_s.mean(axis=0)[k - 1: k + 2].sum() / spec_n.mean())
    assert out["iq"] - out["real"] == pytest.approx(10 * math.log10(2), abs=0.3)
