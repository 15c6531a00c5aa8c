"""FM-CW design numbers against the papers' closed forms."""

import pytest

from radar import ConfigError, FMCWParams
from radar.constants import SPEED_OF_LIGHT_M_S as C


def landing(**kw):
    base = dict(carrier_hz=4.3e9, sweep_bandwidth_hz=200e6, modulation_hz=300.0, sample_rate_hz=1e6)
    base.update(kw)
    return FMCWParams(**base)


def test_landing_paper_800_hz_per_metre():
    # eq. (14): 8 Δf f_m / c with Δf = 100 MHz, f_m = 300 Hz (the paper rounds c to 3e8)
    p = landing()
    assert p.beat_hz_per_m == pytest.approx(8 * 100e6 * 300 / C, rel=1e-12, abs=0)
    assert p.beat_hz_per_m == pytest.approx(800.0, rel=0.002, abs=0)


def test_mars_eq8_bin_range():
    table2 = FMCWParams(carrier_hz=24.15e9, sweep_bandwidth_hz=72.6e6, modulation_hz=66.7,
                        sample_rate_hz=400e3, samples_per_ramp=1024)
    assert table2.fft_bin_range_m == pytest.approx(6.05, abs=0.01)
    bench = FMCWParams(carrier_hz=24.15e9, sweep_bandwidth_hz=200e6, modulation_hz=1e3,
                       sample_rate_hz=400e3, samples_per_ramp=128)
    # eq. (8) with N = 1024 as in Fig. 6: 0.146 m
    assert bench.fft_bin_hz / 1024 * 128 / bench.beat_hz_per_m == pytest.approx(0.146, abs=0.001)


def test_mars_table2_maximum_range_is_nyquist_limited():
    p = FMCWParams(carrier_hz=24.15e9, sweep_bandwidth_hz=72.6e6, modulation_hz=66.7, sample_rate_hz=400e3)
    assert p.max_unambiguous_range_m == pytest.approx(3.1e3, rel=0.01, abs=0)
    # Fig. 5: 3 km needs f_m below 68.8 Hz at a 200 kHz beat
    assert 200e3 * C / (4 * 72.6e6 * 3000) == pytest.approx(68.8, abs=0.05)


def test_triangle_and_sawtooth_slopes():
    tri = landing()
    saw = landing(shape="sawtooth")
    assert tri.slope_hz_per_s == pytest.approx(2 * 200e6 * 300)
    assert saw.slope_hz_per_s == pytest.approx(200e6 * 300)
    assert tri.ramp_slope_hz_per_s(1) == -tri.slope_hz_per_s
    assert tri.ramp_start_hz(1) == pytest.approx(4.3e9 + 100e6)
    assert tri.delay_limit_s == pytest.approx(tri.period_s / 4, rel=1e-12, abs=0)


def test_installation_delay_shifts_beat_and_is_removed_by_range_from_beat():
    p = landing(installation_delay_s=20e-9)
    assert p.range_from_beat_m(p.beat_hz(12.0)) == pytest.approx(12.0, rel=1e-12, abs=0)
    assert p.beat_hz(0.0) == pytest.approx(p.slope_hz_per_s * 20e-9, rel=1e-9, abs=0)


@pytest.mark.parametrize(
    "kw, field",
    [
        (dict(max_range_m=700.0), "max_range_m"),  # beat above Nyquist (625 m at 1 MS/s)
        (dict(sample_rate_hz=-1.0), "sample_rate_hz"),
        (dict(shape="sine"), "shape"),
        (dict(samples_per_ramp=10_000), "samples_per_ramp"),
        (dict(samples_per_ramp=100, time_window=0.25), "samples_per_ramp, time_window"),
        (dict(time_window=0.75), "time_window"),
        (dict(adc_bits=0), "adc_bits"),
    ],
)
def test_bad_parameters_name_the_field(kw, field):
    with pytest.raises(ConfigError) as err:
        landing(**kw)
    assert str(err.value).startswith(field + ":")


def test_delay_limit_refuses_range_beyond_c_t_over_8():
    # a huge sample rate moves Nyquist away, so the T/4 delay limit (c T / 8) is the binding one
    p = landing(sample_rate_hz=1e9, samples_per_ramp=1024)
    assert p.max_unambiguous_range_m == pytest.approx(C / 300 / 8, rel=1e-9, abs=0)
    with pytest.raises(ConfigError, match="T/4"):
        landing(sample_rate_hz=1e9, samples_per_ramp=1024, max_range_m=C / 300 / 8 * 1.01)


def test_n_samples_is_worked_out_at_construction_and_read_only():
    assert landing(samples_per_ramp=512).n_samples == 512
    assert landing(time_window=0.25).n_samples == round(0.25 / 300.0 * 1e6)
    p = landing()
    assert p.n_samples == int((p.ramp_duration_s - p.blanking_s) * p.sample_rate_hz + 1e-9)  # all that fit
    assert p.sample_times_s.shape == (p.n_samples,)
    assert "n_samples" not in repr(p)
    with pytest.raises(AttributeError):
        p.n_samples = 3
    with pytest.raises(TypeError):
        landing(n_samples=512)
