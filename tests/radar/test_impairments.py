"""Receiver impairments (radar.impairments) through radar.channel.receive, against their closed forms."""

import math

import numpy as np
import pytest
from scipy import special

from radar import ConfigError, FMCWParams
from radar.channel import ReceiverParams, receive
from radar.impairments import ReceiverImpairments, image_rejection_db, phase_noise_psd
from radar.paths import PathSet

# 20 MHz sawtooth at 1 kHz (S = 2e10 Hz/s), 1 MS/s I/Q, 500 samples (2 kHz bins) after a 2 us blanking
WAVE = dict(carrier_hz=4.3e9, sweep_bandwidth_hz=20e6, modulation_hz=1e3, sample_rate_hz=1e6, shape="sawtooth",
            sampling="iq", samples_per_ramp=500, max_range_m=300.0)
SILENT = dict(noise_figure_db=0.0, antenna_temperature_k=0.0)  # no thermal noise: the impairment alone


def tone(tau_s, power_w=1.0):
    return PathSet(n_elements=1, element=np.zeros(1, int), delay_s=np.array([tau_s]), delay_rate=np.zeros(1),
                   amplitude=np.array([math.sqrt(power_w) + 0j]))


def run(imp, tau_s, power_w=1.0, n_ramps=1, seed=0, **wave):
    params = FMCWParams(**{**WAVE, **wave})
    rx = ReceiverParams(**SILENT, impairments=imp)
    return params, receive(params, tone(tau_s, power_w), rx, np.random.default_rng(seed), n_ramps=n_ramps)[0]


def test_all_off_is_the_unimpaired_receiver():
    params = FMCWParams(**WAVE)
    paths = tone(2e-6)
    a = receive(params, paths, ReceiverParams(), np.random.default_rng(3), n_ramps=2)
    b = receive(params, paths, ReceiverParams(impairments=ReceiverImpairments()), np.random.default_rng(3), n_ramps=2)
    assert np.array_equal(a, b)


@pytest.mark.parametrize("gain_db,phase_deg", [(1.0, 5.0), (0.3, 2.0), (-0.5, -8.0)])
def test_iq_imbalance_image_rejection(gain_db, phase_deg):
    imp = ReceiverImpairments(iq_gain_db=gain_db, iq_phase_rad=math.radians(phase_deg))
    _, y = run(imp, 2e-6)  # beat 40 kHz, bin 20
    spec = np.abs(np.fft.fft(y[0])) ** 2
    measured = 10 * math.log10(spec[20] / spec[-20])
    g, phi = 10 ** (gain_db / 20), math.radians(phase_deg)
    expected = 10 * math.log10((1 + 2 * g * math.cos(phi) + g * g) / (1 - 2 * g * math.cos(phi) + g * g))
    assert image_rejection_db(gain_db, math.radians(phase_deg)) == pytest.approx(expected, rel=1e-12, abs=0)
    assert measured == pytest.approx(expected, abs=0.2)


def test_dc_offset_power_and_phase():
    imp = ReceiverImpairments(dc_offset_w=1e-4, dc_offset_phase_rad=0.7)
    _, y = run(imp, 2e-6)  # the tone sits on bin 20: the mean is the DC alone
    dc = np.mean(y[0])
    assert abs(dc) ** 2 == pytest.approx(1e-4, rel=1e-6, abs=0)
    assert np.angle(dc) == pytest.approx(0.7, abs=1e-6)
    _, yr = run(imp, 2e-6, sampling="real")
    assert np.mean(yr[0]) == pytest.approx(1e-2, rel=1e-3, abs=0)


def test_lna_compression_point():
    p1db_dbm = -10.0
    imp = ReceiverImpairments(lna_p1db_w=10 ** (p1db_dbm / 10) * 1e-3)
    p_in_dbm = np.linspace(-40.0, 0.0, 81)
    gain_db = []
    for p in p_in_dbm:
        _, y = run(imp, 2e-6, power_w=10 ** (p / 10) * 1e-3)
        ref = np.exp(2j * math.pi * 20 * np.arange(500) / 500)
        out = abs(np.vdot(ref, y[0]) / 500) ** 2  # the tone's output power
        gain_db.append(10 * math.log10(out) - (p - 30))
    gain_db = np.array(gain_db)
    assert gain_db[0] == pytest.approx(0.0, abs=0.01)  # small-signal gain 1
    i = np.argmax(gain_db < -1.0)
    measured = np.interp(-1.0, gain_db[i:i - 2:-1], p_in_dbm[i:i - 2:-1])
    assert measured == pytest.approx(p1db_dbm, abs=0.2)


def test_adc_clipping_at_full_scale():
    fs = 0.5
    _, y = run(ReceiverImpairments(adc_full_scale=fs), 2e-6)  # unit tone: peaks of 1 per channel
    assert np.max(np.abs(y[0].real)) == pytest.approx(fs, rel=1e-12, abs=0)
    assert np.max(np.abs(y[0].imag)) == pytest.approx(fs, rel=1e-12, abs=0)
    _, small = run(ReceiverImpairments(adc_full_scale=fs), 2e-6, power_w=0.1)  # peaks 0.32: untouched
    _, ref = run(None, 2e-6, power_w=0.1)
    assert np.array_equal(small, ref)


MASK = ReceiverImpairments(phase_noise_offsets_hz=(1e4, 3e4, 1e5, 3e5),
                           phase_noise_dbc_hz=(-70.0, -80.0, -95.0, -105.0))


def _skirt_psd(tau_s, n_ramps=400):
    params, y = run(MASK, tau_s, n_ramps=n_ramps, seed=7)
    w = 0.5 - 0.5 * np.cos(2 * np.pi * np.arange(params.n_samples) / params.n_samples)  # periodic Hann
    spec = np.abs(np.fft.fft(y * w, axis=-1)) ** 2 / (np.sum(w**2) * params.sample_rate_hz)
    return params, np.mean(spec, axis=0)  # PSD relative to the unit carrier, 1/Hz


def test_phase_noise_range_correlation():
    tau = 2e-6  # the leakage path: beat 40 kHz, bin 20
    params, psd = _skirt_psd(tau)
    df = params.sample_rate_hz / params.n_samples
    for f in MASK.phase_noise_offsets_hz:
        for side in (1, -1):
            m = int(round(f / df)) + np.arange(-1, 2)  # 3 bins about the offset, the estimate's variance down
            band = psd[(20 + side * m) % params.n_samples].mean()
            expected = np.mean(4 * phase_noise_psd(MASK, m * df) * np.sin(np.pi * m * df * tau) ** 2)
            assert 10 * math.log10(band / expected) == pytest.approx(0.0, abs=1.0), (f, side)


def test_phase_noise_vanishes_at_zero_delay():
    params, psd = _skirt_psd(0.0, n_ramps=20)
    df = params.sample_rate_hz / params.n_samples
    for f in MASK.phase_noise_offsets_hz:
        uncorrelated = 2 * phase_noise_psd(MASK, f)
        assert psd[int(round(f / df))] < uncorrelated * 1e-6


def _fresnel_spectrum(beta, xa, xb, nu):
    """|int_xa^xb exp(j (beta x^2 - 2 pi nu x)) dx| / (xb - xa), by completing the square (Fresnel integrals)."""
    x0 = math.pi * nu / beta
    k = math.sqrt(2 * beta / math.pi)
    sb, ca = special.fresnel(k * (xb - x0)), special.fresnel(k * (xa - x0))
    val = ((sb[1] - ca[1]) + 1j * (sb[0] - ca[0])) * math.sqrt(math.pi / (2 * beta))
    return np.abs(val) / (xb - xa)


def _peak_and_width(freq, power):
    i = int(np.argmax(power))
    above = power >= power[i] / 2
    lo, hi = i, i
    while lo > 0 and above[lo - 1]:
        lo -= 1
    while hi < len(power) - 1 and above[hi + 1]:
        hi += 1
    return power[i], freq[hi] - freq[lo]


def test_sweep_nonlinearity_spreads_the_beat_as_the_quadratic_phase_predicts():
    tau = 2e-6
    beta = 6 * math.pi  # the phase 2 pi tau c2 x^2 at the ramp's ends
    c2 = beta / (2 * math.pi * tau)
    params, y = run(ReceiverImpairments(sweep_error_hz=(0.0, 0.0, c2)), tau)
    _, y0 = run(None, tau)
    pad = 64 * params.n_samples
    freq = np.fft.fftfreq(pad, 1 / params.sample_rate_hz)
    ideal = np.abs(np.fft.fft(y0[0], pad)) ** 2
    spread = np.abs(np.fft.fft(y[0], pad)) ** 2 / ideal.max()
    loss, width = _peak_and_width(freq, spread)
    _, width0 = _peak_and_width(freq, ideal / ideal.max())
    # closed form: the samples span x in [xa, xb] of the ramp; nu cycles per unit x is nu * 2 / T_r in Hz
    u = params.sample_times_s
    xa, xb = 2 * u[0] / params.ramp_duration_s - 1, 2 * (u[-1] + 1 / params.sample_rate_hz) / params.ramp_duration_s - 1
    nu = np.linspace(-8, 8, 16001)
    pred = _fresnel_spectrum(beta, xa, xb, nu) ** 2
    pred_loss, pred_width = _peak_and_width(nu * 2 / params.ramp_duration_s, pred)
    assert pred_loss < 0.5 and pred_width > 1.5 * width0  # a spread worth checking
    assert loss == pytest.approx(pred_loss, rel=0.1, abs=0)
    assert width == pytest.approx(pred_width, rel=0.1, abs=0)


def test_stepped_sweep_spurs_at_the_step_rate_harmonics():
    # the Mars paper's 10-bit DAC and 22 MHz/V VCO; beat 10 kHz (bin 5), steps every 10 us
    tau, rate = 0.5e-6, 100e3
    imp = ReceiverImpairments(dac_bits=10, dac_step_rate_hz=rate, vco_tuning_hz_per_v=22e6, dac_full_scale_v=1.0)
    params, y = run(imp, tau)
    spec = np.abs(np.fft.fft(y[0]) / params.n_samples) ** 2
    db = 10 * np.log10(spec / spec.max() + 1e-30)
    f_b, df = 10e3, params.sample_rate_hz / params.n_samples
    assert np.argmax(spec) == 5
    spur_bins = []
    for n in (1, 2, 3):  # the third within 2.5 dB: the first's second-order terms add to it
        for side in (1, -1):
            k = int(round((f_b + side * n * rate) / df)) % params.n_samples
            spur_bins.append(k)
            # sawtooth frequency error of peak-to-peak S / r, averaged over tau: beta_n / 2 = f_b sinc(n r tau)/(n r)
            expected = 20 * math.log10(f_b / (n * rate) * abs(np.sinc(n * rate * tau)))
            assert db[k] == pytest.approx(expected, abs=1.5 if n < 3 else 2.5), (n, side)
    freq = np.fft.fftfreq(params.n_samples, 1 / params.sample_rate_hz)
    harmonic = np.isclose(np.mod(freq - f_b + rate / 2, rate), rate / 2)  # f_b + n r, every n
    assert set(spur_bins) <= set(np.flatnonzero(harmonic))
    assert db[~harmonic].max() < -35.0  # between the harmonics: the DAC's level rounding alone


def test_bad_impairments_are_refused():
    with pytest.raises(ConfigError, match="phase_noise_dbc_hz"):
        ReceiverImpairments(phase_noise_offsets_hz=(1e3, 1e4), phase_noise_dbc_hz=(-80.0,))
    with pytest.raises(ConfigError, match="phase_noise_offsets_hz"):
        ReceiverImpairments(phase_noise_offsets_hz=(1e4, 1e3), phase_noise_dbc_hz=(-80.0, -90.0))
    with pytest.raises(ConfigError, match="dac_bits"):
        ReceiverImpairments(dac_bits=10)
    with pytest.raises(ConfigError, match="impairments"):
        ReceiverParams(impairments="on")


# ---------------------------------------------------------------------------- [radar.receiver] in a scenario
def _scenario(*overrides):
    from pathlib import Path

    from flightsim.scenario import load_scenario

    root = Path(__file__).resolve().parents[2]
    return load_scenario(root / "scenarios" / "tilted_ground.toml",
                         ["output.rerun=false", "simulation.duration_s=0.5", *overrides])


def test_scenario_receiver_table_reaches_the_receiver():
    from flightsim.runner import Simulation

    sim = Simulation(_scenario('radar.sampling="iq"', "radar.receiver.iq_gain_error_db=1.0",
                               "radar.receiver.iq_phase_error_deg=5.0",
                               "radar.receiver.lna_input_p1db_dbm=-20.0", "radar.receiver.adc_full_scale_dbm=-10.0",
                               "radar.receiver.phase_noise_offsets_hz=[1e4, 1e5]",
                               "radar.receiver.phase_noise_dbc_hz=[-80.0, -100.0]",
                               "radar.receiver.sweep_error_hz=[0.0, 0.0, 1e4]"))
    imp = sim.setup.modes[0].receiver.impairments
    assert imp.iq_phase_rad == pytest.approx(math.radians(5.0), rel=1e-12, abs=0)
    assert imp.lna_p1db_w == pytest.approx(1e-5, rel=1e-12, abs=0)
    assert imp.adc_full_scale == pytest.approx(math.sqrt(2e-4), rel=1e-12, abs=0)
    frame = next(iter(sim.frames()))  # a frame runs through every impairment
    assert frame is not None
    assert Simulation(_scenario()).setup.modes[0].receiver.impairments is None  # the table left out: none


def test_iq_imbalance_with_real_sampling_is_refused():
    from flightsim.errors import UserError
    from flightsim.runner import Simulation

    with pytest.raises(UserError, match=r"radar\.receiver\.iq_gain_error_db: IQ imbalance needs I/Q sampling"):
        Simulation(_scenario("radar.receiver.iq_gain_error_db=1.0"))  # the scenario samples real


@pytest.mark.parametrize(("override", "match"), [
    ("radar.receiver.phase_noise_dbc_hz=[-80.0]", r"radar\.receiver.*1 levels for 0 phase_noise_offsets_hz"),
    ("radar.receiver.dac_bits=10", r"radar\.receiver.*stepped sweep needs"),
    ("radar.receiver.iq_gain_db=1.0", r"radar\.receiver\.iq_gain_db"),
])
def test_bad_receiver_table_is_a_one_line_error(override, match):
    from flightsim.errors import UserError

    with pytest.raises(UserError, match=match) as err:
        _scenario(override)
    assert "\n" not in str(err.value)


def test_real_sampling_takes_the_impaired_complex_if():
    imp = ReceiverImpairments(lna_p1db_w=1e-3, phase_noise_offsets_hz=(1e4,), phase_noise_dbc_hz=(-90.0,),
                              sweep_error_hz=(0.0, 1e3), dc_offset_w=1e-6, iq_gain_db=1.0)
    _, y = run(imp, 2e-6, power_w=1e-6, sampling="real")
    _, y0 = run(None, 2e-6, power_w=1e-6, sampling="real")
    assert y.dtype == np.float64 and y.shape == y0.shape
    # small impairments at -30 dBm: the tone's power is kept within 1 %, plus the DC
    assert np.mean((y - np.mean(y)) ** 2) == pytest.approx(np.mean(y0**2), rel=0.01, abs=0)
