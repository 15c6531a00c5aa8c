"""radar.excision: chirp-crossing bursts of another FM-CW radar found on the IF's envelope and excised before
the range FFT; the array altimeter's altitude over flat ground (radar.scenes, radar.synthesis) with and without."""

import numpy as np
import pytest

from radar import imaging as im
from radar import scenes
from radar.antenna import CosinePowerPattern
from radar.array import URA
from radar.errors import ConfigError
from radar.excision import burst_mask, excise_bursts, interpolate_masked
from radar.frames import body_to_scene
from radar.synthesis import beat_signal
from radar.waveform import FMCWParams

FAR = FMCWParams(4.3e9, 200e6, 300.0, 400e3, shape="triangle", sampling="iq", max_range_m=200.0)
SLOPE_HZ_PER_S = 2 * 200e6 * 300.0


def crossing_bursts(rng, shape, power_w, direction, array, per_ramp=2):
    """Chirp-crossing bursts of another FM-CW radar, a plane wave from ``direction`` (body frame) on every element:
    per ramp ``per_ramp`` crossings at random times, each the other sweep's beat running through the IF band at
    the difference of the slopes (5-30 % of ours), in the band for f_s / |difference| (4-27 samples at
    400 kS/s), its envelope a raised cosine over that time (the IF filter's edge); peak power ``power_w``."""
    _, r, n = shape
    fs = FAR.sample_rate_hz
    t = np.arange(n) / fs
    a = array.steering(direction, carrier_hz=FAR.carrier_hz, include_pattern=False)
    out = np.zeros(shape, complex)
    for _ in range(per_ramp):
        t0 = rng.uniform(0.1, 0.9, r) * n / fs
        d_slope = SLOPE_HZ_PER_S * rng.uniform(0.05, 0.3, r)
        u = (t[None] - t0[:, None]) * 2 * d_slope[:, None] / fs
        env = np.where(np.abs(u) < 1, np.cos(np.pi * u / 2) ** 2, 0.0)
        b = env * np.exp(1j * np.pi * d_slope[:, None] * (t[None] - t0[:, None]) ** 2 + 2j * np.pi * rng.random((r, 1)))
        out += np.sqrt(power_w) * a[:, None, None] * b[None]
    return out


def ground_frame(seed: int):
    """(array, rotation, altitude, IF (9, 6, N), noise power): flat ground 50-70 m below a 3 x 3 URA rolled and
    pitched by a few degrees, flying North at 3 m/s and descending at 1 m/s; 20 dB per-sample SNR."""
    pat = CosinePowerPattern(4.0)
    ura = URA(3, 3, element_pattern=pat)
    rng = np.random.default_rng(seed)
    h = 50 + 20 * rng.random()
    rot = body_to_scene(np.radians(rng.normal(0, 3)), np.radians(rng.normal(0, 3)), 0.0)
    paths = scenes.plane_scatterer_paths(ura, rot, h, 3000, rng, max_off_nadir_rad=np.radians(35), element_pattern=pat,
                                         velocity_scene=(0.0, 3.0, -1.0))
    x = beat_signal(FAR, paths, n_ramps=6)
    noise = np.sum(np.abs(paths.amplitude[paths.element == 4]) ** 2) / 100
    x = x + (rng.standard_normal(x.shape) + 1j * rng.standard_normal(x.shape)) * np.sqrt(noise / 2)
    return ura, rot, h, x, noise


def test_with_bursts_the_interpolated_if_gives_the_interference_free_rmse():
    # 24 frames; bursts 60 dB above the noise (two per ramp, from 57 deg off nadir): the burst's energy spreads
    # over every range bin and lifts the ramp's floor by about 40 dB
    errs = {"clean": [], "off": [], "interpolate": [], "blank": []}
    masked = []
    for seed in range(24):
        ura, rot, h, x, noise = ground_frame(seed)
        xb = x + crossing_bursts(np.random.default_rng(1000 + seed), x.shape, noise * 1e6,
                                 np.array([np.sin(1.0), 0.0, np.cos(1.0)]), ura)
        y, mask = excise_bursts(xb, "interpolate", 12.0)
        masked.append(mask.mean())
        for name, s in (("clean", x), ("off", xb), ("interpolate", y), ("blank", np.where(mask, 0.0, xb))):
            errs[name].append(im.array_altitude(im.range_cube(s, FAR), ura, rot, edge_fit="step").altitude_m - h)
    rmse = {}
    for name, e in errs.items():
        e = np.array(e)
        # an invalid frame counts as missing the ground by its altitude (no computed data is no altitude)
        rmse[name] = float(np.sqrt(np.mean(np.where(np.isfinite(e), e, 60.0) ** 2)))
        print(name, "valid", int(np.isfinite(e).sum()), "of", e.size, "RMSE", round(rmse[name], 3), "m, mean error",
              round(float(np.nanmean(e)), 3), "m")
    print("excised fraction of the samples", np.round(np.mean(masked), 4))
    assert np.isfinite(errs["clean"]).all() and np.isfinite(errs["interpolate"]).all()
    assert rmse["interpolate"] <= 1.2 * rmse["clean"]
    assert rmse["off"] >= 3.0 * rmse["clean"]
    # blanking leaves the gap's spectral skirt around the strong ground: the leading edge is found early
    assert np.nanmean(errs["blank"]) < -1.0


def test_the_mask_covers_a_burst_and_marks_noise_alone_rarely():
    rng = np.random.default_rng(5)
    n, rows = 1000, 400
    noise = (rng.standard_normal((rows, n)) + 1j * rng.standard_normal((rows, n))) / np.sqrt(2)
    # Gaussian noise alone: the Rayleigh envelope exceeds its median by 10 dB with probability 2^-10
    hits = burst_mask(noise, 10.0, guard=0)
    assert hits.mean() == pytest.approx(2.0**-10, rel=0.25, abs=0)
    x = noise.copy()
    x[:, 400:420] += 100.0 * np.exp(1j * np.linspace(0, 30, 20))
    mask = burst_mask(x, 12.0, guard=3)
    assert mask[:, 397:423].all()  # the burst and its guard
    # and little else: a noise sample past 12 dB (one in 60 000) marks itself and its guard, 7 samples
    assert mask.sum() - 26 * rows <= 7 * 20
    # real samples: sqrt(2) times the RMS over five samples
    xr = np.sqrt(2) * x.real
    assert burst_mask(xr, 12.0, guard=3)[:, 400:420].all()


def test_interpolation_continues_the_beats_across_a_gap():
    rng = np.random.default_rng(3)
    n = 512
    t = np.arange(n)
    f = np.array([0.11, 0.13, 0.17])  # cycles per sample: a gap of 40 samples spans 4-7 cycles
    x = np.sum(np.exp(2j * np.pi * f[:, None] * t + 2j * np.pi * rng.random((3, 1))), axis=0)
    x = np.broadcast_to(x, (4, 2, n)) + 0.01 * (rng.standard_normal((4, 2, n)) + 1j * rng.standard_normal((4, 2, n)))
    mask = np.zeros(x.shape, bool)
    mask[:, :, 200:240] = True
    y = interpolate_masked(x, mask)
    err = np.sum(np.abs(y - x)[mask] ** 2) / np.sum(np.abs(x[mask]) ** 2)
    assert err < 0.02  # 0.7 %; blanking leaves 100 % of the gap in error
    assert np.array_equal(y[~mask], x[~mask])
    blank = excise_bursts(x, "blank")[0]
    assert blank.dtype == x.dtype
    # a ramp marked over more than a quarter of its samples is left blank there, the others filled
    long = mask.copy()
    long[0, 0, 100:400] = True
    y = interpolate_masked(x, long)
    assert np.all(y[0, 0, 100:400] == 0)
    assert np.sum(np.abs(y - x)[1][mask[1]] ** 2) / np.sum(np.abs(x[1][mask[1]]) ** 2) < 0.02
    # real samples stay real, filled alike
    yr = interpolate_masked(x.real, mask)
    assert yr.dtype == np.float64 and np.sum((yr - x.real)[mask] ** 2) / np.sum(x.real[mask] ** 2) < 0.02


def test_off_leaves_the_samples_and_bad_arguments_are_one_line_errors():
    x = np.ones((2, 3, 16))
    y, mask = excise_bursts(x, "off")
    assert y is x and mask is None
    with pytest.raises(ConfigError, match="burst_excision"):
        excise_bursts(x, "clip")
    with pytest.raises(ConfigError, match="threshold_db"):
        burst_mask(x, 0.0)
