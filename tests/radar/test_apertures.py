"""Patterns with sidelobes (radar.apertures): the aperture's lobes, the flat-plane echo against the closed
form, the nadir echo through a sidelobe of a tilted beam, and the tabulated pattern file."""

import math

import numpy as np
import pytest

from radar.antenna import GaussianBeam
from radar.apertures import CircularAperture, TabulatedPattern, read_pattern_file
from radar.backscatter import ConstantSigma0
from radar.budget import LinkBudget, footprint_integral
from radar.constants import SPEED_OF_LIGHT_M_S as C
from radar.errors import ConfigError
from radar.frames import body_to_scene
from radar.propagation import Pose, PropagationSettings, RadarFrontEnd, RadioMaterial, complex_permittivity, propagate
from terrain import generators as g
from terrain.rays import RayCaster
from terrain.scene import Scene

GROUND = RadioMaterial(ConstantSigma0(-10.0), complex_permittivity(15.0, 0.035, 4.3e9))


def _lobes(pattern, n=400_001):
    psi = np.linspace(0.0, math.pi / 2, n)
    gg = pattern.gain(psi) / pattern.peak_gain
    d = np.diff(gg)
    peaks = np.flatnonzero((d[:-1] > 0) & (d[1:] <= 0)) + 1
    return psi[peaks], 10 * np.log10(gg[peaks])


@pytest.mark.parametrize(("taper", "first_sidelobe_db"), [("uniform", -17.57), ("tapered", -24.64)])
def test_aperture_beamwidth_peak_sidelobes_and_back_lobe(taper, first_sidelobe_db):
    a = CircularAperture(25.0, math.radians(10.0), taper, back_lobe_db=-25.0)
    assert 10 * math.log10(float(a.gain(0.0))) == pytest.approx(25.0, abs=1e-9)
    assert float(a.gain(math.radians(5.0))) / a.peak_gain == pytest.approx(0.5, abs=1e-9)
    assert a.two_way_half_angle_rad < math.radians(5.0)  # the main lobe found, not a null further out
    _, levels = _lobes(a)
    # Silver / Balanis: the first sidelobe of a uniform circular aperture at -17.6 dB, parabolic at -24.6 dB
    assert levels[0] == pytest.approx(first_sidelobe_db, abs=0.05)
    assert np.all(np.diff(levels) < 0)  # falling sidelobes
    assert 10 * math.log10(float(a.gain(math.radians(150.0))) / a.peak_gain) == pytest.approx(-25.0, abs=1e-9)
    # without a back lobe the aperture's own directivity is (k a)^2 (uniform) times the taper efficiency
    # (0.75 for 1 - r^2); a back lobe at -25 dB over the rear hemisphere takes a good part of it
    eff = 1.0 if taper == "uniform" else 0.75
    front_only = CircularAperture(25.0, math.radians(10.0), taper, back_lobe_db=-90.0)
    assert front_only.directivity == pytest.approx(eff * a.ka**2, rel=0.05, abs=0)
    assert a.directivity < 0.9 * front_only.directivity


@pytest.mark.parametrize("taper", ["uniform", "tapered"])
@pytest.mark.parametrize("beam_deg", [5.1, 10.0, 20.0])
def test_flat_plane_footprint_integral_against_the_closed_form(taper, beam_deg):
    """Constant sigma0 over a flat plane: J = int G^2 cos(theta) dOmega against the Gaussian beam's closed
    form G0^2 pi Phi^2 / (8 ln 2) of the same gain and beamwidth (the Mars paper's eq. 10)."""
    phi = math.radians(beam_deg)
    a = CircularAperture(28.0, phi, taper)
    closed = a.peak_gain**2 * math.pi * phi**2 / (8.0 * math.log(2.0))
    err_db = 10 * math.log10(footprint_integral(a, a, 1.0) / closed)
    assert abs(err_db) < 0.3
    # and the main lobe alone is not all of it: the sidelobes hold a part the Gaussian beam does not have
    gauss = GaussianBeam(28.0, phi)
    assert footprint_integral(gauss, gauss, 1.0) / closed == pytest.approx(1.0, rel=0.02, abs=0)


def _flat(h):
    s = Scene(seed=5)
    s.add("ground", g.flat_ground(max(200.0 * h, 2000.0)), "medium_dry_ground")
    return RayCaster(s)


def test_rays_over_a_flat_plane_match_the_closed_form():
    """The simulated incoherent power (the ray footprint) of an aperture at 100 m within 0.3 dB."""
    phi, h = math.radians(10.0), 100.0
    a = CircularAperture(24.0, phi, "uniform")
    front = RadarFrontEnd(4.3e9, 0.1, a, a)
    paths = propagate(_flat(h), {0: GROUND}, front, Pose([0.0, 0.0, h]), 1, PropagationSettings(n_rays=16384))
    lam = front.wavelength_m
    closed = 0.1 * lam**2 * 0.1 * a.peak_gain**2 * math.pi * phi**2 / (8 * math.log(2)) / ((4 * math.pi) ** 3 * h**2)
    power = float(np.sum(np.abs(paths.amplitude[paths.element == 0]) ** 2))
    assert abs(10 * math.log10(power / closed)) < 0.3


def _cone_power(paths, h, half_angle):
    near = (paths.element == 0) & (paths.delay_s < 2 * h / (C * math.cos(half_angle)))
    return float(np.sum(np.abs(paths.amplitude[near]) ** 2))


def test_nadir_echo_through_a_sidelobe_at_the_patterns_level():
    """Boresight pitched forward onto the second sidelobe's angle at 30 m: the echo from a 2 deg cone
    around nadir has the power the sidelobe's two-way gain predicts; a Gaussian beam gives none."""
    h, beam = 30.0, math.radians(10.0)
    a = CircularAperture(24.0, beam, "uniform", back_lobe_db=-40.0)
    angles, levels = _lobes(a)
    tilt = float(angles[1])  # second sidelobe, about 23 deg
    rot = body_to_scene(0.0, tilt, 0.0)  # pitch up: body +z leans back from nadir by the tilt
    cone = math.radians(2.0)
    # prediction: P_t lam^2 sigma0 / ((4 pi)^3 h^2) * int over the nadir cone of G(psi)^2 cos(theta) dOmega
    th = np.linspace(0.0, cone, 401)
    ph = np.linspace(0.0, 2 * math.pi, 721)
    st, ctt = np.sin(th)[:, None], np.cos(th)[:, None]
    cos_psi = st * np.cos(ph)[None, :] * math.sin(tilt) + ctt * math.cos(tilt)
    gg = a.gain(np.arccos(np.clip(cos_psi, -1, 1))) ** 2 * (st * ctt)
    integral = np.trapezoid(np.trapezoid(gg, ph, axis=1), th)
    front = RadarFrontEnd(4.3e9, 0.1, a, a)
    settings = PropagationSettings(n_rays=16384, uniform_fraction=0.5)
    paths = propagate(_flat(h), {0: GROUND}, front, Pose([0.0, 0.0, h], body_to_scene=rot), 1, settings)
    expected = 0.1 * front.wavelength_m**2 * 0.1 * integral / ((4 * math.pi) ** 3 * h**2)
    got = _cone_power(paths, h, cone)
    rel_db = 10 * math.log10(integral / (a.peak_gain**2 * 2 * math.pi * (1 - math.cos(cone))))
    print(f"nadir cone through the sidelobe at {math.degrees(tilt):.1f} deg: {10 * math.log10(got / expected):+.2f} dB "
          f"from the pattern's prediction, {rel_db:.1f} dB two-way vs the peak")
    assert abs(10 * math.log10(got / expected)) < 1.0
    # at the pattern's level: the sidelobe is levels[1] below the peak one way, twice that two way
    peak_cone = a.peak_gain**2 * 2 * math.pi * (1 - math.cos(cone))
    assert 10 * math.log10(integral / peak_cone) == pytest.approx(2 * levels[1], abs=2.0)
    gauss = GaussianBeam(24.0, beam)
    paths_g = propagate(_flat(h), {0: GROUND}, RadarFrontEnd(4.3e9, 0.1, gauss, gauss),
                        Pose([0.0, 0.0, h], body_to_scene=rot), 1, settings)
    assert _cone_power(paths_g, h, cone) < 1e-3 * got


def test_budget_patterns_and_bad_input():
    b = LinkBudget(tx_power_dbm=20.0, tx_gain_dbi=20.0, rx_gain_dbi=18.0, beamwidth_rad=math.radians(12.0),
                   pattern="tapered_aperture")
    tx, rx = b.antenna_patterns()
    assert isinstance(tx, CircularAperture) and tx.taper == "tapered"
    assert 10 * math.log10(rx.peak_gain) == pytest.approx(18.0, abs=1e-12)
    with pytest.raises(ConfigError, match="beamwidth_rad"):
        LinkBudget(tx_power_dbm=20.0, tx_gain_dbi=5.0, rx_gain_dbi=5.0, beamwidth_rad=math.radians(100.0),
                   pattern="uniform_aperture")
    with pytest.raises(ConfigError, match="taper"):
        CircularAperture(20.0, 0.2, "cosine")
    with pytest.raises(ConfigError, match="back_lobe_db"):
        CircularAperture(20.0, 0.2, back_lobe_db=3.0)


def test_pattern_file(tmp_path):
    f = tmp_path / "horn.csv"
    f.write_text("off_boresight_deg,gain_db\n# a horn\n0,15\n10,12\n20,-5\n30,2\n90,-10\n180,-20\n")
    p = read_pattern_file(f, 22.0)
    assert 10 * math.log10(float(p.gain(0.0))) == pytest.approx(22.0, abs=1e-12)
    assert 10 * math.log10(float(p.gain(math.radians(30.0)))) == pytest.approx(22.0 - 13.0, abs=1e-12)
    assert 10 * math.log10(float(p.gain(math.radians(5.0)))) == pytest.approx(22.0 - 1.5, abs=1e-12)
    assert p.half_power_beamwidth_rad == pytest.approx(2 * math.radians(10.0 + 10 * 0.0103 / 17), abs=1e-6)
    tx = TabulatedPattern(p.angles_rad, p.gains_db, 22.0)
    assert footprint_integral(tx, tx, 1.0) > 0
    bad = tmp_path / "bad.csv"
    bad.write_text("off_boresight_deg,gain_db\n0,1\n10,abc\n")
    with pytest.raises(ConfigError, match=r"bad.csv line 3"):
        read_pattern_file(bad, 20.0)
    bad.write_text("5,1\n10,0\n")
    with pytest.raises(ConfigError, match="must start at 0"):
        read_pattern_file(bad, 20.0)
    with pytest.raises(ConfigError, match="cannot read"):
        read_pattern_file(tmp_path / "missing.csv", 20.0)
