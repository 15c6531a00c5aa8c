"""radar.imaging.adaptive: MVDR and LCMV nulling of a far-field interferer on the array altimeter's beam, on
the IF of flat ground that radar.scenes and radar.synthesis simulate, a plane wave added on the elements."""

import functools

import numpy as np
import pytest

from radar import imaging as im
from radar import scenes
from radar.antenna import CosinePowerPattern
from radar.array import URA
from radar.errors import ConfigError
from radar.frames import body_to_scene, true_nadir_body
from radar.imaging.adaptive import interference_covariance
from radar.imaging.beams import _taper
from radar.synthesis import beat_signal
from radar.waveform import FMCWParams

FAR = FMCWParams(4.3e9, 200e6, 300.0, 400e3, shape="triangle", sampling="iq", max_range_m=200.0)
ALTITUDE_M = 60.0


@functools.lru_cache(maxsize=4)
def ground_frame(seed: int = 1):
    """(array, radar-to-scene rotation, ground-and-noise IF (9, 8, N), noise power per sample): flat ground
    60 m below a 3 x 3 URA of 10 dBi elements pitched 5 deg, flying North at 3 m/s and descending at 1 m/s,
    20 dB per-sample SNR on the centre element."""
    pat = CosinePowerPattern(4.0)
    ura = URA(3, 3, element_pattern=pat)
    rot = body_to_scene(0.0, np.radians(5.0), 0.0)
    rng = np.random.default_rng(seed)
    paths = scenes.plane_scatterer_paths(ura, rot, ALTITUDE_M, 8000, rng, max_off_nadir_rad=np.radians(45),
                                         element_pattern=pat, velocity_scene=(0.0, 3.0, -1.0))
    x = beat_signal(FAR, paths, n_ramps=8)
    noise = np.sum(np.abs(paths.amplitude[paths.element == 4]) ** 2) / 100
    x = x + (rng.standard_normal(x.shape) + 1j * rng.standard_normal(x.shape)) * np.sqrt(noise / 2)
    x.setflags(write=False)
    return ura, rot, x, noise


def interferer_if(ura, direction, inr_db, noise, shape, seed=7):
    """A plane wave from ``direction`` (body frame) on every element: another radar's sweep dechirped to a chirp
    across the IF band (0 to f_s over a ramp, a random phase per ramp), ``inr_db`` above the noise per sample."""
    n = shape[-1]
    t = np.arange(n) / FAR.sample_rate_hz
    kappa = FAR.sample_rate_hz / (n / FAR.sample_rate_hz)
    rng = np.random.default_rng(seed)
    chirp = np.exp(1j * np.pi * kappa * t**2)[None, :] * np.exp(2j * np.pi * rng.random((shape[1], 1)))
    a = ura.steering(direction, carrier_hz=FAR.carrier_hz, include_pattern=False)
    return np.sqrt(noise * 10 ** (inr_db / 10)) * a[:, None, None] * chirp[None]


def off_nadir(nadir, angle_rad, azimuth_rad):
    """The direction ``angle_rad`` off ``nadir`` (body frame) at ``azimuth_rad`` about it."""
    e1 = np.cross(nadir, [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(nadir, e1)
    return np.cos(angle_rad) * nadir + np.sin(angle_rad) * (np.cos(azimuth_rad) * e1 + np.sin(azimuth_rad) * e2)


def conventional_weights(ura, nadir, carrier_hz):
    a0 = ura.steering(nadir, carrier_hz=carrier_hz, include_pattern=False)
    w = a0 * _taper(ura, "hann")
    return w / np.linalg.norm(w)


@pytest.mark.parametrize("method", ["mvdr", "lcmv"])
@pytest.mark.parametrize(("beamwidths", "azimuth_deg"), [(2.0, 30.0), (2.0, 120.0), (2.4, 250.0)])
def test_an_interferer_two_beamwidths_off_nadir_loses_20_db_and_the_nadir_gain_is_kept(method, beamwidths,
                                                                                      azimuth_deg):
    ura, rot, x, noise = ground_frame()
    nadir = true_nadir_body(rot)
    bw = ura.beamwidth_cut_rad(-3.0, steer_direction=nadir)  # 36 deg: the untapered 3 x 3 URA's
    d_i = off_nadir(nadir, beamwidths * bw, np.radians(azimuth_deg))
    xi = interferer_if(ura, d_i, 30.0, noise, x.shape)
    cube = im.range_cube(x + xi, FAR)
    bf = interference_covariance(cube, ura, nadir, method, loading_db=10.0)
    # the array's output power from the interference alone, and from the ground alone, through each beam
    cube_i, cube_g = im.range_cube(xi, FAR), im.range_cube(x, FAR)
    p_conv_i = im.beam_profiles(cube_i, ura, nadir[None])[0].mean()
    p_adapt_i = im.beam_profiles(cube_i, ura, nadir[None], beamformer=bf)[0].mean()
    p_conv_g = im.beam_profiles(cube_g, ura, nadir[None])[0].mean()
    p_adapt_g = im.beam_profiles(cube_g, ura, nadir[None], beamformer=bf)[0].mean()
    loss_db = 10 * np.log10(p_conv_i / p_adapt_i)
    ground_db = 10 * np.log10(p_adapt_g / p_conv_g)
    print(f"{method} {beamwidths} bw az {azimuth_deg}: interferer -{loss_db:.1f} dB against the conventional beam,"
          f" ground {ground_db:+.2f} dB")
    assert loss_db >= 20.0
    assert abs(ground_db) <= 1.5  # the ground's spread over the beam: its nadir part keeps its power exactly
    # the response toward nadir is the conventional beam's: exactly unity against it
    w = bf.weights(ura, nadir[None], cube.carrier_hz)[0]
    a0 = ura.steering(nadir, carrier_hz=cube.carrier_hz, include_pattern=False)
    ratio = (w.conj() @ a0) / (conventional_weights(ura, nadir, cube.carrier_hz).conj() @ a0)
    assert ratio.real == pytest.approx(1.0, rel=1e-12, abs=0)
    assert abs(ratio.imag) < 1e-12


def test_lcmv_keeps_the_main_lobe_flat_at_nadir():
    # the slope constraints: a return 2 deg off the steered nadir (the attitude error) keeps the conventional
    # beam's response within 0.1 dB, where the MVDR beam's may tilt
    ura, rot, x, noise = ground_frame()
    nadir = true_nadir_body(rot)
    d_i = off_nadir(nadir, 2 * ura.beamwidth_cut_rad(-3.0, steer_direction=nadir), 0.5)
    cube = im.range_cube(x + interferer_if(ura, d_i, 30.0, noise, x.shape), FAR)
    bf = interference_covariance(cube, ura, nadir, "lcmv", loading_db=10.0)
    w = bf.weights(ura, nadir[None], cube.carrier_hz)[0]
    wc = conventional_weights(ura, nadir, cube.carrier_hz)
    for az in np.radians([0.0, 90.0, 180.0, 270.0]):
        a = ura.steering(off_nadir(nadir, np.radians(2.0), az), carrier_hz=cube.carrier_hz, include_pattern=False)
        assert 10 * np.log10(abs(w.conj() @ a) ** 2 / abs(wc.conj() @ a) ** 2) == pytest.approx(0.0, abs=0.1)


def test_the_altimeter_under_a_strong_interferer_with_and_without_nulling():
    # a 60 dB interferer 72 deg off nadir: through the conventional beam's -41 dB it still lifts the noise floor
    # by about 20 dB; the nulled beam finds the ground as without interference
    ura, rot, x, noise = ground_frame()
    nadir = true_nadir_body(rot)
    d_i = off_nadir(nadir, 2 * ura.beamwidth_cut_rad(-3.0, steer_direction=nadir), 0.5)
    cube = im.range_cube(x + interferer_if(ura, d_i, 60.0, noise, x.shape), FAR)
    kw = dict(edge_fit="flat")
    clean = im.array_altitude(im.range_cube(x, FAR), ura, rot, **kw).altitude_m
    conv = im.array_altitude(cube, ura, rot, **kw).altitude_m
    got = {m: im.array_altitude(cube, ura, rot, beamformer=interference_covariance(cube, ura, nadir, m),
                                **kw).altitude_m for m in ("mvdr", "lcmv")}
    print("clean", clean, "conventional", conv, "adaptive", got)
    assert clean == pytest.approx(ALTITUDE_M, abs=0.3)
    assert not abs(conv - clean) < 1.0  # the conventional beam finds nothing (NaN) or something else
    for alt in got.values():
        assert alt == pytest.approx(clean, abs=0.2)


def test_bad_arguments_are_one_line_errors():
    ura, rot, x, _ = ground_frame()
    cube = im.range_cube(x, FAR)
    with pytest.raises(ConfigError, match="method"):
        interference_covariance(cube, ura, true_nadir_body(rot), "capon")
    with pytest.raises(ConfigError, match="training bins"):
        interference_covariance(cube, ura, true_nadir_body(rot), bins=np.zeros(cube.range_m.size, bool))
