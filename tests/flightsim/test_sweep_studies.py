"""The built-in sweep studies, in this process (the engine's tests run them on a cluster)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from flightsim.errors import UserError
from flightsim.studies import STUDIES, beat_crb_hz2, beat_snr, noise_free_ramps
from radar.channel import ReceiverParams, noise_variance_w
from radar.paths import PathSet
from radar.synthesis import beat_signal
from radar.waveform import FMCWParams


@pytest.mark.parametrize(("shape", "sampling"), [("triangle", "iq"), ("sawtooth", "real"), ("sawtooth", "iq")])
def test_beat_snr_measures_snr_and_range_for_every_shape_and_sampling(shape, sampling):
    # 16 ramps x 1024 samples: noise power to ~1 % (0.04 dB); I/Q noise is over f_s, real over f_s/2, so a
    # wrong bandwidth is 3 dB off. Triangle I/Q down-ramp beats are negative: the estimate is |f|.
    row = beat_snr({"shape": shape, "sampling": sampling, "snr_db": 0.0, "trials": 16, "altitude_m": 800.0}, 5)
    assert abs(row["snr_db_measured"]) < 0.2
    assert row["p_false"] == 0.0
    assert abs(row["range_error_mean_m"]) < 0.1 * row["range_bin_m"]
    assert row["range_rmse_m"] < 5 * row["range_crb_m"]


def test_beat_snr_takes_an_explicit_received_power():
    radar = FMCWParams(carrier_hz=24.15e9, sweep_bandwidth_hz=72.6e6, modulation_hz=66.7, sample_rate_hz=400e3,
                       samples_per_ramp=1024)
    noise = noise_variance_w(radar, ReceiverParams(noise_figure_db=6.0, antenna_temperature_k=210.0))
    # T_sys = 210 + 290 (10^0.6 - 1) = 1073.4 K over 200 kHz: 2.96e-15 W
    assert noise == pytest.approx(1.380649e-23 * (210 + 290 * (10**0.6 - 1)) * 200e3, rel=1e-12)
    row = beat_snr({"power_w": 20 * noise, "trials": 8}, 2)
    assert row["snr_db_requested"] == pytest.approx(10 * math.log10(20), abs=1e-9)
    assert row["snr_db_measured"] == pytest.approx(row["snr_db_requested"], abs=0.25)


def test_beat_crb_is_the_closed_form():
    # 12 f_s^2 / ((2 pi)^2 SNR N (N^2 - 1)) for a real tone, half of it for a complex one
    assert beat_crb_hz2(400e3, 10.0, 1024, "real") == pytest.approx(4.5296, rel=1e-4)
    assert beat_crb_hz2(400e3, 10.0, 1024, "iq") == pytest.approx(4.5296 / 2, rel=1e-4)


def test_beat_snr_refuses_what_the_radar_cannot_measure():
    with pytest.raises(UserError, match="altitude_m: 5000 m is beyond"):
        beat_snr({"altitude_m": 5000.0, "trials": 2}, 0)
    with pytest.raises(UserError, match="give snr_db or power_w"):
        STUDIES["beat_snr"].validate({"snr_db": 1.0, "power_w": 1e-12}, "here")
    with pytest.raises(UserError, match="here: trials = 0"):
        STUDIES["beat_snr"].validate({"trials": 0}, "here")


def test_beat_snr_is_reproducible_from_its_seed():
    a, b, c = (beat_snr({"trials": 4}, s) for s in (7, 7, 8))
    assert a == b and a["snr_db_measured"] != c["snr_db_measured"]


@pytest.mark.parametrize("shape", ["triangle", "sawtooth"])
def test_noise_free_ramps_of_a_static_target_are_the_full_synthesis(shape):
    radar = FMCWParams(carrier_hz=24.15e9, sweep_bandwidth_hz=72.6e6, modulation_hz=66.7, sample_rate_hz=400e3,
                       samples_per_ramp=256, shape=shape)
    paths = PathSet.single_element(2 * 1234.5 / 299792458.0, 1e-7 * (0.6 + 0.8j))
    full = beat_signal(radar, paths, n_ramps=5)[0]
    assert np.array_equal(noise_free_ramps(radar, paths, 5, "fast"), full)
