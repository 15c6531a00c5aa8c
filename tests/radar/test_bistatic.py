"""The double bounces' bistatic sigma0 (radar.propagation.bistatic) against the smooth ground-wall corner.

A ground -> wall -> receiver path is, by the image method, the ground's bistatic scattering from the
transmitter T towards the wall's image E of the receiver. Over a quasi-specular ground (Hagfors, C = 1000:
an rms slope of 1.8 deg, normal reflectivity 1) that scattering is the specular reflection as the slopes
vanish, so the bistatic radar equation integrated over the ground, sum sigma0 dA / (4 pi R1^2 R2^2), must
approach the dihedral's image-method closed form 1 / (R1 + R2)^2 of the specular path (both with the common
P_t G_t G_r lambda^2 / (4 pi)^2 left out). The grid reaches 40 lobe widths (Hagfors's tails beyond hold
2.5 % of the lobe).
"""

import math

import numpy as np
import pytest

from radar.backscatter import Hagfors
from radar.propagation.bistatic import bistatic_sigma0
from radar.propagation.materials import RadioMaterial, complex_permittivity

MATS = {0: RadioMaterial(Hagfors(1.0, 1000.0), complex_permittivity(5.0, 0.0, 4.3e9))}


def _corner_integral(law, h_t, h_e, x_e, c_param=1000.0, n=1601):
    t, e = np.array([0.0, 0.0, h_t]), np.array([x_e, 0.0, h_e])
    x_s = x_e * h_t / (h_t + h_e)  # the specular point
    length = math.hypot(x_e, h_t + h_e)
    w = 40.0 * length / math.sqrt(c_param)
    xs, ys = np.linspace(x_s - w, x_s + w, n), np.linspace(-w, w, n)
    p = np.stack(np.meshgrid(xs, ys, indexing="ij"), axis=-1).reshape(-1, 2)
    p = np.column_stack([p, np.zeros(len(p))])
    u_in, u_out = t - p, e - p
    r1, r2 = np.linalg.norm(u_in, axis=1), np.linalg.norm(u_out, axis=1)
    u_in, u_out = u_in / r1[:, None], u_out / r2[:, None]
    normal = np.broadcast_to([0.0, 0.0, 1.0], p.shape)
    sig = bistatic_sigma0(MATS, np.zeros(len(p), dtype=np.int64), normal, u_in, u_out, law)
    da = (xs[1] - xs[0]) * (ys[1] - ys[0])
    return float(np.sum(sig / (4 * math.pi * r1**2 * r2**2)) * da) * length**2


@pytest.mark.parametrize("h_t, h_e, x_e", [(10.0, 10.0, 20.0), (10.0, 30.0, 40.0), (50.0, 50.0, 10.0),
                                           (10.0, 10.0, 60.0)])
def test_the_bisector_law_holds_the_corners_specular_return(h_t, h_e, x_e):
    bisector = _corner_integral("bisector", h_t, h_e, x_e)
    mean = _corner_integral("geometric_mean", h_t, h_e, x_e)
    print(f"T {h_t:g} m, image {h_e:g} m up {x_e:g} m away: bisector {bisector:.3f}, geometric mean {mean:.3g} "
          "of the closed form")
    # measured .964 to .985: the tails beyond the grid
    assert bisector == pytest.approx(1.0, rel=0.05, abs=0)
    assert mean < 0.5  # the geometric mean misses the forward lobe (measured .055 to .41)


def test_the_bisector_law_is_the_monostatic_law_back_along_the_ray():
    u = np.array([[0.0, 0.0, 1.0], [0.6, 0.0, 0.8], [0.0, -0.96, 0.28]])
    normal = np.broadcast_to([0.0, 0.0, 1.0], u.shape)
    ids = np.zeros(3, dtype=np.int64)
    mono = MATS[0].sigma0_of_cos(u[:, 2])
    for law in ("bisector", "geometric_mean"):
        np.testing.assert_allclose(bistatic_sigma0(MATS, ids, normal, u, u, law), mono, rtol=1e-12, atol=0)
    # a pair behind the facet scatters nothing
    assert bistatic_sigma0(MATS, ids[:1], normal[:1], u[:1], -u[:1], "bisector")[0] == 0.0


def test_the_corner_law_reaches_the_double_bounces():
    """A radar 30 m up, 20 m from a building over quasi-specular ground: the bisector law adds the corner's
    forward lobe to the double bounces (measured 10.5 dB more), and leaves the direct paths alone."""
    from radar import presets
    from radar.backscatter import ConstantSigma0
    from radar.propagation import Pose, PropagationSettings, RadarFrontEnd, propagate
    from terrain import generators as g
    from terrain.rays import RayCaster
    from terrain.scene import Scene

    s = Scene(seed=3)
    s.add("ground", g.flat_ground(400.0), "medium_dry_ground")
    s.add("block", g.boxes(np.array([[40.0, 0.0]]), np.array([[40.0, 40.0]]), np.array([0.0]), np.array([60.0])),
          "concrete")
    caster = RayCaster(s)
    ground = RadioMaterial(Hagfors(0.3, 1000.0), complex_permittivity(15.0, 0.035, 4.3e9))
    wall = RadioMaterial(ConstantSigma0(-10.0), complex_permittivity(5.24, 0.14, 4.3e9), "building")
    mats = {s.material_id("medium_dry_ground"): ground, s.material_id("concrete"): wall}
    pre = presets.get("landing_paper")
    tx, rx = pre.budget.antenna_patterns()
    front = RadarFrontEnd(pre.fmcw.carrier_hz, pre.budget.tx_power_w, tx, rx)
    out = {}
    for law in ("geometric_mean", "bisector"):
        p = propagate(caster, mats, front, Pose([0.0, 0.0, 30.0]), 1, PropagationSettings(corner_law=law))
        out[law] = (float(np.sum(np.abs(p.amplitude[p.bounces == 2]) ** 2)),
                    np.sort(np.abs(p.amplitude[p.bounces == 1])))
    gain_db = 10 * math.log10(out["bisector"][0] / out["geometric_mean"][0])
    print(f"double bounces: bisector {gain_db:+.1f} dB over the geometric mean")
    assert gain_db > 6.0
    np.testing.assert_array_equal(out["bisector"][1], out["geometric_mean"][1])
