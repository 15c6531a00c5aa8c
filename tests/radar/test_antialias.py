"""Echoes beyond the design range through the IF anti-alias filter (radar.antialias, radar.channel.receive):
their aliased beat at the frequency and level the filter's response predicts."""

import dataclasses
import math

import numpy as np
import pytest

from radar import presets
from radar.antialias import AntiAliasFilter, aliased_beat_hz
from radar.channel import ReceiverParams, receive
from radar.errors import ConfigError
from radar.paths import PathSet

QUIET = ReceiverParams(noise_figure_db=0.0, antenna_temperature_k=0.0)  # no noise: the tone alone


def _paths(delays_s, amplitudes):
    k = len(delays_s)
    return PathSet(n_elements=1, element=np.zeros(k, int), delay_s=np.asarray(delays_s, float),
                   delay_rate=np.zeros(k), amplitude=np.asarray(amplitudes, complex))


def _tone(x, fm, f_hz):
    """Amplitude of the tone at f_hz in one ramp's samples (the projection; the real IF is sqrt(2) Re)."""
    t = fm.sample_times_s
    p = np.abs(np.sum(x * np.exp(-2j * np.pi * f_hz * t))) / t.size
    return 2 * p / math.sqrt(2) if fm.sampling == "real" else p


def test_butterworth_lowpass_response():
    aa = AntiAliasFilter(100e3, 4)
    assert np.abs(aa(100e3)) ** 2 == pytest.approx(0.5, abs=1e-12)
    f = np.array([0.0, 30e3, 200e3, -250e3])
    assert np.abs(aa(f)) ** 2 == pytest.approx(aa.power_gain(f), rel=1e-10, abs=0)
    assert aa(-70e3) == pytest.approx(np.conj(aa(70e3)), rel=1e-12, abs=0)  # a real filter
    assert aa.power_gain(200e3) == pytest.approx(1 / (1 + 2.0**8), rel=1e-12, abs=0)
    with pytest.raises(ConfigError, match="antialias_order"):
        AntiAliasFilter(1e3, 0)
    with pytest.raises(ConfigError, match="antialias_hz"):
        AntiAliasFilter(-1.0)


def test_folding():
    fs = 1e6
    assert aliased_beat_hz(1.3e6, fs, "real") == pytest.approx(0.3e6, abs=1e-6)
    assert aliased_beat_hz(0.7e6, fs, "real") == pytest.approx(0.3e6, abs=1e-6)
    assert aliased_beat_hz(0.7e6, fs, "iq") == pytest.approx(-0.3e6, abs=1e-6)
    assert aliased_beat_hz(-1.2e6, fs, "iq") == pytest.approx(-0.2e6, abs=1e-6)


@pytest.mark.parametrize("sampling", ["real", "iq"])
@pytest.mark.parametrize("beyond", [1.28, 1.71])  # beat over Nyquist
def test_beyond_range_echo_aliases_at_the_filters_level(sampling, beyond):
    fm = dataclasses.replace(presets.get("landing_paper").fmcw, sampling=sampling)
    fm = dataclasses.replace(fm)  # validated again
    aa = AntiAliasFilter.for_waveform(fm, order=4)
    s = fm.slope_hz_per_s
    beat = beyond * fm.nyquist_hz
    tau = beat / s
    assert tau > fm.blanking_s  # beyond the design range
    near_tau = 0.6 * fm.blanking_s
    paths = _paths([near_tau, tau], [1e-6, 1e-6])
    with pytest.raises(ConfigError, match="blanking"):  # without the filter such an echo is refused
        receive(fm, paths, QUIET, np.random.default_rng(0))
    x = receive(fm, paths, QUIET, np.random.default_rng(0), antialias=aa)[0, 0]
    f_alias = float(aliased_beat_hz(beat, fm.sample_rate_hz, sampling))
    assert abs(f_alias) < fm.nyquist_hz
    level = 1e-6 * math.sqrt(float(aa.power_gain(beat)))
    got = _tone(x, fm, f_alias)
    print(f"{sampling} beat {beyond:.2f} x Nyquist -> {f_alias / 1e3:.1f} kHz: {20 * math.log10(got / level):+.3f} dB "
          f"from the filter's {10 * math.log10(float(aa.power_gain(beat))):.2f} dB")
    assert 20 * math.log10(got / level) == pytest.approx(0.0, abs=0.3)
    # the level is the filter's, far below the echo without it (4th order at Nyquist: -9.1 dB at 1.28 x)
    assert level / 1e-6 < 0.6
    # the spectrum's peak sits at the aliased beat (within a bin), the near echo at its own beat
    n = 16 * x.size
    spec = np.abs(np.fft.fft(x, n))
    freqs = np.fft.fftfreq(n, 1 / fm.sample_rate_hz)
    if sampling == "real":
        spec, freqs = spec[: n // 2], freqs[: n // 2]
    near = s * near_tau
    far_band = np.abs(freqs - near) > 10 * fm.sample_rate_hz / x.size
    f_peak = freqs[far_band][np.argmax(spec[far_band])]
    assert f_peak == pytest.approx(f_alias, abs=fm.sample_rate_hz / x.size)
    # and the near echo went through the filter at its own beat
    assert _tone(x, fm, near) == pytest.approx(1e-6 * math.sqrt(float(aa.power_gain(near))), rel=0.05, abs=0)
