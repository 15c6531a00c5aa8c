"""radar.interference: each source's level in the IF against its link budget, the chirp crossings of two FM-CW
altimeters against their closed forms, the floor a noise source raises, blocking through the LNA's compression,
and the ray paths' blockage by a building (analytic scenes: flat ground and boxes, no mesh library)."""

import dataclasses
import math

import numpy as np
import pytest

from radar import presets
from radar.backscatter import ConstantSigma0
from radar.channel import noise_variance_w, receive
from radar.constants import BOLTZMANN_J_K, SPEED_OF_LIGHT_M_S
from radar.impairments import ReceiverImpairments, rapp_gain
from radar.interference import (
    BaseStation5G,
    CWSource,
    FMCWAltimeter,
    InterferenceModel,
    NoiseSource,
    SectorPattern,
    Sweep,
    burst_duration_s,
    crossing_if,
    crossing_rate_hz,
    equal_slope_tone,
    intermod_psd_w_hz,
)
from radar.paths import PathSet
from radar.propagation.materials import RadioMaterial, fresnel_coefficients

RADAR = presets.get("landing_paper")
FM = RADAR.fmcw
RX = RADAR.receiver()
N_W = noise_variance_w(FM, RX)
LAM = SPEED_OF_LIGHT_M_S / FM.carrier_hz
G_RX = 2.0  # every element's gain towards the source in these tests (3 dBi)
GROUND = RadioMaterial(ConstantSigma0(-10.0), complex(5.0, -0.5))


class _Scene:
    """Flat ground z = 0 (material 0, when ``ground``) and boxes standing on it ((x0, x1, y0, y1, height),
    material 1), through the ray protocol of radar.geometry."""

    def __init__(self, ground=True, boxes=()):
        self.ground, self.boxes = ground, [np.asarray(b, float) for b in boxes]

    def _first(self, o, d):
        n = len(o)
        t = np.full(n, np.inf)
        normal = np.full((n, 3), np.nan)
        mat = np.full(n, -1)
        if self.ground:
            with np.errstate(divide="ignore", invalid="ignore"):
                tg = np.where(d[:, 2] < 0, -o[:, 2] / d[:, 2], np.inf)
            hit = (tg > 1e-9) & (tg < t)
            t[hit], normal[hit], mat[hit] = tg[hit], (0.0, 0.0, 1.0), 0
        for x0, x1, y0, y1, h in self.boxes:
            lo, hi = np.array([x0, y0, 0.0]), np.array([x1, y1, h])
            with np.errstate(divide="ignore", invalid="ignore"):
                a, b = (lo - o) / d, (hi - o) / d
            near, far = np.nanmax(np.minimum(a, b), axis=1), np.nanmin(np.maximum(a, b), axis=1)
            hit = (near <= far) & (near > 1e-9) & (near < t)
            t[hit], normal[hit], mat[hit] = near[hit], (0.0, 0.0, 1.0), 1
        return t, normal, mat

    def cast(self, origins, directions):
        o, d = np.asarray(origins, float), np.asarray(directions, float)
        t, normal, mat = self._first(o, d)
        point = o + np.where(np.isfinite(t), t, np.nan)[:, None] * d
        return type("Hits", (), dict(distance=t, point=point, normal=normal, triangle=mat, material=mat))

    def occluded(self, origins, targets):
        o, q = np.asarray(origins, float), np.asarray(targets, float)
        seg = q - o
        length = np.linalg.norm(seg, axis=1)
        t, _, _ = self._first(o, seg / length[:, None])
        return t < length - 1e-6


def _gain(v):
    return np.full(len(v), G_RX)


def _frame(sources, rx_m, scene=None, receiver=RX, n_ramps=2, time_s=0.0, fm=FM, materials=None):
    model = InterferenceModel(sources, seed=3)
    return model.frame(scene or _Scene(ground=False), materials if materials is not None else {0: GROUND}, rx_m,
                       _gain, fm, receiver, time_s, n_ramps, 0)


def _fspl(d_m):
    return (LAM / (4 * math.pi * d_m)) ** 2


AIRCRAFT = np.array([[0.0, 0.0, 100.0], [0.0, 0.035, 100.0], [0.035, 0.0, 100.0]])
MAST = (1000.0, 0.0, 30.0)
UPTILT = -math.atan2(70.0, 1000.0)  # the sector's boresight straight at the aircraft


def _station(**kw):
    base = dict(positions_m=(MAST,), pattern=SectorPattern(azimuth_rad=-math.pi / 2, downtilt_rad=UPTILT),
                eirp_dbm_per_channel=75.0, channels_hz=(3.75e9, 3.93e9), oob_dbm_per_mhz=-5.0)
    return BaseStation5G(**{**base, **kw})


def test_sector_pattern_3gpp():
    p = SectorPattern(azimuth_rad=0.0, downtilt_rad=0.0)

    def db(az_deg, below_deg):
        az, el = math.radians(az_deg), -math.radians(below_deg)
        v = np.array([[math.cos(el) * math.sin(az), math.cos(el) * math.cos(az), math.sin(el)]])
        return 10 * math.log10(p.gain(v)[0])

    assert db(0, 0) == pytest.approx(0.0, abs=1e-9)
    assert db(35, 0) == pytest.approx(-3.0, abs=1e-6)  # half the 70 deg beamwidth
    assert db(0, 5) == pytest.approx(-3.0, abs=1e-6)  # half the 10 deg vertical beamwidth
    assert db(180, 0) == pytest.approx(-25.0, abs=1e-9)  # the front-to-back floor
    assert db(0, 60) == pytest.approx(-20.0, abs=1e-9)  # the vertical side lobes


def test_5g_oob_in_free_space_is_the_link_budget():
    """I/N of the OOB emission = EIRP density x G_rx x (lambda / 4 pi d)^2 / (k T_sys), and the receiver's
    floor rises by 1 + I/N."""
    fi = _frame([_station()], AIRCRAFT)
    d = math.dist(MAST, AIRCRAFT[0])
    budget = 10 ** ((-5.0 - 30) / 10) / 1e6 * G_RX * _fspl(d) / (BOLTZMANN_J_K * RX.system_temperature_k)
    i_n = fi.power_w() / N_W
    print(f"I/N {10 * np.log10(i_n[0]):.3f} dB, link budget {10 * math.log10(budget):.3f} dB")
    assert 10 * np.log10(i_n) == pytest.approx(np.full(3, 10 * math.log10(budget)), abs=0.05)
    assert fi.blocker is None  # a linear LNA: no blocking
    # the samples hold it: the receiver's output variance rises by 1 + I/N
    quiet = PathSet(n_elements=3, element=np.zeros(0, int), delay_s=np.zeros(0), delay_rate=np.zeros(0),
                    amplitude=np.zeros(0))
    y0 = receive(FM, quiet, RX, np.random.default_rng(1), n_ramps=2)
    y1 = receive(FM, quiet, RX, np.random.default_rng(1), n_ramps=2, interference=fi)
    rise = 10 * np.log10(np.var(y1) / np.var(y0))
    print(f"floor rise {rise:.2f} dB, predicted {10 * math.log10(1 + budget):.2f} dB")
    assert rise == pytest.approx(10 * math.log10(1 + budget), abs=0.5)
    # coherent across the array: the noise is one plane wave from the mast (rank one)
    cov = fi.noise_cov
    assert abs(cov[0, 1]) == pytest.approx(math.sqrt(cov[0, 0].real * cov[1, 1].real), rel=1e-9, abs=0)
    u = (np.asarray(MAST) - AIRCRAFT[0]) / d
    k = 2 * math.pi / LAM
    assert np.angle(cov[1, 0] / cov[0, 0]) == pytest.approx(np.angle(np.exp(-1j * k * (AIRCRAFT[1] - AIRCRAFT[0]) @ u)),
                                                           abs=1e-3)


def _reflection(src, rx):
    """The flat ground's specular path by hand: its length and |Gamma_TE|^2."""
    hs, hr = src[2], rx[2]
    horiz = math.hypot(src[0] - rx[0], src[1] - rx[1])
    length = math.hypot(horiz, hs + hr)
    gam = fresnel_coefficients(np.array([(hs + hr) / length]), GROUND.permittivity)[0][0]
    return length, abs(gam) ** 2


def test_5g_building_cuts_what_the_ray_paths_give():
    """Over flat ground the line of sight and the ground reflection add; a low building at the specular point
    takes the reflection away (the cut is what the paths give), a tall one between both takes everything."""
    station = _station(pattern=SectorPattern(azimuth_rad=-math.pi / 2, downtilt_rad=UPTILT, beamwidth_v_rad=math.pi,
                                             sidelobe_db=100.0))  # nearly flat vertically: the reflection too
    rx = AIRCRAFT[:1]
    d = math.dist(MAST, rx[0])
    length, g2 = _reflection(MAST, rx[0])
    sec = station.pattern
    xq = MAST[0] + (rx[0][0] - MAST[0]) * MAST[2] / (MAST[2] + rx[0][2])  # the specular point, 769 m
    u_sq = np.array([[xq - MAST[0], 0.0, -MAST[2]]]) / math.hypot(xq - MAST[0], MAST[2])
    p_los = _fspl(d) * float(sec.gain(((rx[0] - MAST) / d)[None])[0])
    p_refl = g2 * float(sec.gain(u_sq)[0]) * _fspl(length)
    oob = 10 ** ((-5.0 - 30) / 10) / 1e6 * G_RX * N_W / (BOLTZMANN_J_K * RX.system_temperature_k)
    both = _frame([station], rx, _Scene()).power_w()[0]
    print(f"LOS and ground: {10 * math.log10(both / N_W):.2f} dB I/N, by hand "
          f"{10 * math.log10(oob * (p_los + p_refl) / N_W):.2f} dB")
    assert 10 * math.log10(both / (oob * (p_los + p_refl))) == pytest.approx(0.0, abs=0.1)
    # a 10 m block around the specular point (x = 769 m) blocks the reflection, not the line of sight (45 m up)
    low = _frame([station], rx, _Scene(boxes=[(740.0, 800.0, -20.0, 20.0, 10.0)])).power_w()[0]
    cut = 10 * math.log10(both / low)
    print(f"low building: cut {cut:.2f} dB, the paths give {10 * math.log10((p_los + p_refl) / p_los):.2f} dB")
    assert cut == pytest.approx(10 * math.log10((p_los + p_refl) / p_los), abs=0.1)
    # a 60 m building at x = 900 m blocks both
    tall = _frame([station], rx, _Scene(boxes=[(880.0, 920.0, -20.0, 20.0, 60.0)]))
    assert tall.power_w()[0] == 0.0


def test_5g_blocking_compresses_the_lna_and_intermodulates():
    """With an LNA compression point the channels' fundamental (after the selectivity) compresses the LNA: a
    weak desired tone comes out E[g(A) + A g'(A) / 2] lower over the blocker's envelope A, and the
    intermodulation lands in the altimeter's band."""
    p1db_w = 1e-3 * 10 ** (-35.0 / 10)  # -35 dBm input P1dB
    imp = ReceiverImpairments(lna_p1db_w=p1db_w)
    rcv = dataclasses.replace(RX, impairments=imp)
    station = _station(oob_dbm_per_mhz=-200.0, eirp_dbm_per_channel=78.0,
                       selectivity_hz=(3.6e9, 4.1e9, 4.2e9), selectivity_db=(10.0, 10.0, 0.0))
    fi = _frame([station], AIRCRAFT[:1], receiver=rcv)
    d = math.dist(MAST, AIRCRAFT[0])
    f_ch = np.array(station.channels_hz)
    p_block = float(np.sum(1e-3 * 10 ** (78.0 / 10) * G_RX * (SPEED_OF_LIGHT_M_S / f_ch / (4 * math.pi * d)) ** 2
                           * 0.1))
    measured = np.mean(np.abs(fi.blocker) ** 2)
    print(f"blocker {10 * math.log10(measured / 1e-3):.2f} dBm at the LNA, "
          f"budget {10 * math.log10(p_block / 1e-3):.2f}")
    assert 10 * math.log10(measured / p_block) == pytest.approx(0.0, abs=0.2)
    # a weak tone through the compressed LNA: its amplitude times the mean Rapp gain over the blocker's envelope
    tone = PathSet.single_element(delay_s=2 * 30.0 / SPEED_OF_LIGHT_M_S, amplitude=1e-6)
    y0 = receive(FM, tone, rcv, np.random.default_rng(2), n_ramps=2)
    # the intermodulation's white part (about 21 dB over the thermal noise) left out: the tone's gain alone
    y1 = receive(FM, tone, rcv, np.random.default_rng(2), n_ramps=2,
                 interference=dataclasses.replace(fi, noise=np.zeros_like(fi.noise)))
    x = np.random.default_rng(0).exponential(size=200_000)
    a = np.sqrt(p_block * x)  # the blocker's Rayleigh envelope; a weak signal's gain is g + A g' / 2
    r = (a / imp.lna_a_sat) ** (2 * imp.lna_smoothness)
    mean_gain = float(np.mean(rapp_gain(a, imp.lna_a_sat, imp.lna_smoothness) * (1 - r / (2 * (1 + r)))))
    beat = FM.beat_hz(30.0)
    t = np.arange(FM.n_samples) / FM.sample_rate_hz
    ref = np.exp(-2j * math.pi * beat * t)

    def amp(y):
        return np.mean(np.abs(y[0] @ ref) / FM.n_samples)

    drop = 20 * math.log10(amp(y1) / amp(y0))
    print(f"desensitization {drop:.2f} dB, E[g + A g' / 2] gives {20 * math.log10(mean_gain):.2f} dB")
    a = np.abs(fi.blocker[0])  # the frame's own draws
    r = (a / imp.lna_a_sat) ** (2 * imp.lna_smoothness)
    frame_gain = float(np.mean(rapp_gain(a, imp.lna_a_sat, imp.lna_smoothness) * (1 - r / (2 * (1 + r)))))
    assert drop == pytest.approx(20 * math.log10(frame_gain), abs=0.1)
    assert drop == pytest.approx(20 * math.log10(mean_gain), abs=0.3)
    assert drop < -1.0
    im = 10 * math.log10(fi.power_w()[0] / N_W)
    print(f"intermodulation {im:.1f} dB over the thermal noise")
    assert im > 10.0  # the intermodulation's white part


def test_intermodulation_grows_with_the_nonlinearity_order():
    """Small blockers: the in-band intermodulation grows 3 dB per dB for p = 1 (a cubic term) and 5 for p = 2."""
    for p, order in ((1.0, 3), (2.0, 5)):
        a_sat = 1e-3
        lv = a_sat**2 * 10 ** (np.array([-30.0, -20.0]) / 10)
        if p == 1.0:  # IM3 of 3.75 and 3.93 GHz falls at 4.11 GHz: look there
            psd = intermod_psd_w_hz((3.75e9, 3.93e9), 20e6, (1, 1), (4.10e9, 4.12e9), lv, a_sat, p)
        else:  # IM5 at 4.29 GHz
            psd = intermod_psd_w_hz((3.75e9, 3.93e9), 20e6, (1, 1), (4.28e9, 4.30e9), lv, a_sat, p)
        slope = 10 * math.log10(psd[1] / psd[0]) / 10.0
        print(f"p = {p}: {slope:.2f} dB per dB")
        assert slope == pytest.approx(order, abs=0.3)


def test_chirp_crossing_bursts_have_the_analytic_duration_and_rate():
    """Two sawtooths over the same band with different slopes: bursts of 2 f_IF / |S1 - S2| at |1/T1 - 1/T2|;
    the victim's band against a narrower interferer's: the rate W |S1 - S2| / (B1 B2)."""
    fs, f_if = 2e6, 1e6
    t = np.arange(int(0.2 * fs)) / fs
    for other in (Sweep(4.3e9, 100e6, 1.25e-3, start_time_s=0.37e-3),
                  Sweep(4.32e9, 40e6, 0.8e-3, start_time_s=0.11e-3)):
        victim = Sweep(4.3e9, 100e6, 1e-3)
        z = crossing_if(victim, other, t, 2e-7, f_if)
        on = np.abs(z) > 0
        edges = np.flatnonzero(np.diff(on.astype(int)))
        starts, ends = edges[on[edges + 1]] + 1, edges[~on[edges + 1]] + 1
        if ends[0] < starts[0]:
            ends = ends[1:]
        n = min(len(starts), len(ends))
        durations = (ends[:n] - starts[:n]) / fs
        full = durations[durations > 0.5 * np.median(durations)]  # a crossing cut by a reset is shorter
        expect_d = burst_duration_s(victim.slope_hz_per_s, other.slope_hz_per_s, f_if)
        rate = len(starts) / (t[-1] - t[0])
        expect_r = crossing_rate_hz(victim, other)
        print(f"bursts {np.median(full) * 1e6:.1f} us (analytic {expect_d * 1e6:.1f}), "
              f"{rate:.1f} /s (analytic {expect_r:.1f})")
        assert np.median(full) == pytest.approx(expect_d, rel=0.05, abs=0)
        assert rate == pytest.approx(expect_r, rel=0.05, abs=0)
        # inside a burst the IF sweeps through the band at S1 - S2
        i0 = starts[2]
        ph = np.unwrap(np.angle(z[i0:i0 + int(full[0] * fs) - 1]))
        f = np.diff(ph) * fs / (2 * math.pi)
        slope = np.polyfit(np.arange(len(f)) / fs, f, 1)[0]
        assert slope == pytest.approx(victim.slope_hz_per_s - other.slope_hz_per_s, rel=0.02, abs=0)


def test_equal_slopes_with_an_offset_give_a_ghost_tone():
    """Equal slopes, the interferer's ramps delta later: a tone at S delta lasting T - delta every ramp."""
    fs, f_if = 2e6, 1e6
    victim = Sweep(4.3e9, 100e6, 1e-3)
    delta = 3e-6  # S delta = 300 kHz
    other = Sweep(4.3e9, 100e6, 1e-3, start_time_s=delta - 2e-7)
    t = np.arange(int(0.01 * fs)) / fs + 1e-3
    z = crossing_if(victim, other, t, 2e-7, f_if)
    beat, duration = equal_slope_tone(victim.slope_hz_per_s, 1e-3, delta, f_if)
    on = np.abs(z) > 0
    assert on.mean() == pytest.approx(duration / 1e-3, rel=0.01, abs=0)
    spec = np.abs(np.fft.fft(z[on][:1024]))
    f = np.fft.fftfreq(1024, 1 / fs)[np.argmax(spec)]
    assert f == pytest.approx(beat, abs=fs / 1024)


def test_altimeter_source_in_the_frame_through_the_paths():
    """The fmcw_altimeter source in a frame: its bursts at the power of the one-way link (free space)."""
    other = FMCWAltimeter(positions_m=((30.0, 0.0, 130.0),), sweep=Sweep(4.3e9, 150e6, 1e-3), eirp_dbm=20.0)
    fi = _frame([other], AIRCRAFT[:1], n_ramps=8)
    on = np.abs(fi.tones[0]) > 0
    assert 0 < on.mean() < 1
    g = float(other.pattern.gain(np.array([[-1.0, 0.0, -1.0]]) / math.sqrt(2))[0])  # 45 deg off its nadir
    p = 1e-3 * 10 ** 2.0 * g * G_RX * _fspl(30.0 * math.sqrt(2))
    assert g == pytest.approx(0.5 ** (0.5 * math.log(0.5) / math.log(math.cos(math.radians(30)))), rel=1e-9, abs=0)
    assert np.mean(np.abs(fi.tones[0][on]) ** 2) == pytest.approx(p, rel=1e-6, abs=0)


def test_cw_tone_at_its_if_frequency_and_level():
    f_if = 123e3
    cw = CWSource(positions_m=((200.0, 0.0, 100.0),), eirp_dbm=-20.0, if_frequency_hz=f_if)
    fi = _frame([cw], AIRCRAFT[:1])
    p = 1e-3 * 10 ** -2.0 * G_RX * _fspl(200.0)
    print(f"CW I/N {10 * math.log10(fi.power_w()[0] / N_W):.2f} dB, budget {10 * math.log10(p / N_W):.2f} dB")
    assert 10 * math.log10(fi.power_w()[0] / p) == pytest.approx(0.0, abs=0.01)
    quiet = PathSet.single_element(delay_s=np.zeros(0), amplitude=np.zeros(0))
    y = receive(FM, quiet, RX, np.random.default_rng(4), n_ramps=2, interference=fi)
    spec = np.abs(np.fft.rfft(y[0, 0])) ** 2
    f = np.fft.rfftfreq(FM.n_samples, 1 / FM.sample_rate_hz)
    assert f[np.argmax(spec)] == pytest.approx(f_if, abs=FM.sample_rate_hz / FM.n_samples)
    tone = np.exp(-2j * math.pi * f_if * np.arange(FM.n_samples) / FM.sample_rate_hz)
    # a real tone sqrt(2 P) cos: its correlation with exp(-j 2 pi f t) is N sqrt(P / 2)
    level = 2 * np.abs(y[0] @ tone / FM.n_samples) ** 2
    assert 10 * np.log10(np.mean(level) / p) == pytest.approx(0.0, abs=0.5)


def test_noise_source_raises_the_floor_by_the_prediction():
    src = NoiseSource(positions_m=((300.0, 0.0, 100.0),), psd_dbm_per_mhz=-12.0)
    fi = _frame([src], AIRCRAFT[:1], n_ramps=4)
    i_n = 10 ** ((-12.0 - 30) / 10) / 1e6 * G_RX * _fspl(300.0) / (BOLTZMANN_J_K * RX.system_temperature_k)
    quiet = PathSet.single_element(delay_s=np.zeros(0), amplitude=np.zeros(0))
    y0 = receive(FM, quiet, RX, np.random.default_rng(5), n_ramps=4)
    y1 = receive(FM, quiet, RX, np.random.default_rng(5), n_ramps=4, interference=fi)
    rise = 10 * np.log10(np.var(y1) / np.var(y0))
    print(f"I/N {10 * math.log10(i_n):.2f} dB: floor up {rise:.2f} dB, predicted {10 * math.log10(1 + i_n):.2f} dB")
    assert rise == pytest.approx(10 * math.log10(1 + i_n), abs=0.3)
    assert 10 * math.log10(fi.power_w()[0] / N_W) == pytest.approx(10 * math.log10(i_n), abs=0.01)


def test_no_interference_changes_nothing():
    paths = PathSet.single_element(delay_s=2 * 20.0 / SPEED_OF_LIGHT_M_S, amplitude=1e-6)
    a = receive(FM, paths, RX, np.random.default_rng(6), n_ramps=2)
    b = receive(FM, paths, RX, np.random.default_rng(6), n_ramps=2, interference=None)
    assert np.array_equal(a, b)


def _runs(on: np.ndarray) -> np.ndarray:
    """Lengths of the runs of True in each row of ``on`` (R, N), those touching a row's ends left out."""
    out = []
    for row in on:  # a few ramps
        edges = np.flatnonzero(np.diff(row.astype(int)))
        starts, ends = edges[row[edges + 1]] + 1, edges[~row[edges + 1]] + 1
        out += [e - s for s in starts for e in ends[ends > s][:1]]
    return np.array(out)


def test_altimeter_bursts_in_a_frame_have_the_analytic_duration():
    """In a frame's ramps (the victim's sweep restarting with the frame): a sawtooth victim's bursts last
    2 f_IF / |S1 - S2|; a triangle's up and down ramps give the two slopes' differences."""
    from radar.waveform import FMCWParams

    saw = FMCWParams(carrier_hz=4.3e9, sweep_bandwidth_hz=100e6, modulation_hz=1000.0, sample_rate_hz=2e6,
                     shape="sawtooth")
    other = FMCWAltimeter(positions_m=((30.0, 0.0, 130.0),), sweep=Sweep(4.3e9, 100e6, 1.25e-3), eirp_dbm=20.0)
    fi = _frame([other], AIRCRAFT[:1], n_ramps=40, fm=saw, time_s=0.0123)
    runs = _runs(np.abs(fi.tones[0]) > 0) / saw.sample_rate_hz
    expect = burst_duration_s(saw.slope_hz_per_s, other.sweep.slope_hz_per_s, saw.nyquist_hz)
    print(f"{len(runs)} bursts of {np.median(runs) * 1e6:.1f} us, analytic {expect * 1e6:.1f} us")
    assert len(runs) >= 5
    assert np.median(runs) == pytest.approx(expect, rel=0.05, abs=0)
    # the landing paper's triangle against a 150 MHz sawtooth at 500 Hz (scenarios/two_uav_altimeters.toml)
    other = FMCWAltimeter(positions_m=((30.0, 0.0, 130.0),), sweep=Sweep(4.3e9, 150e6, 2e-3), eirp_dbm=20.0)
    fi = _frame([other], AIRCRAFT[:1], n_ramps=60, fm=FM)
    on = np.abs(fi.tones[0]) > 0
    up, down = _runs(on[0::2]) / FM.sample_rate_hz, _runs(on[1::2]) / FM.sample_rate_hz
    s = FM.slope_hz_per_s
    for got, slope in ((up, s), (down, -s)):
        expect = burst_duration_s(slope, other.sweep.slope_hz_per_s, FM.nyquist_hz)
        print(f"triangle ramp of slope {slope:.3g}: {len(got)} bursts of {np.median(got) * 1e6:.1f} us, "
              f"analytic {expect * 1e6:.1f} us")
        assert len(got) >= 3
        assert abs(np.median(got) - expect) <= 1.0 / FM.sample_rate_hz  # a sample
