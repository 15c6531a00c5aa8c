"""Ground-fixed speckle (PropagationSettings.scatterers_on_facets, radar.propagation.ground_cells).

On fractal terrain 100 m below the landing paper's altimeter (a single antenna), the complex echo of the first
range bins is correlated between a frame and frames displaced horizontally by lambda/4, lambda/2 and lambda.
The reference is built here independently of the propagation stage: a uniform random set of points on the
facets (a Poisson field of RHO points per m^2 of facet, each standing for 1 / RHO m^2), fixed on the ground by
construction, each echo summed exactly (sigma0 at its incidence, the two-way gain towards it, 1 / R^4, the phase
of its two-way path). Both are range-binned alike: bin k of the first four takes every echo with the Hann
window's range response W(d) = sinc(d) / (1 - d^2) at its range offset d in resolution cells c / 2B.

The correlation is the one expected over the speckle's phases: a scatterer carries its own phase, the same in
both frames when it is fixed on the ground, so the product of two frames' bins keeps, in expectation, the sum
over the scatterers present in both of each one's echo in the first times the conjugate of its echo in the
second (the terms between two scatterers average to zero over their independent phases). The model's echoes
are paired by their scattering point (a scatterer that moved or vanished pairs with nothing and decorrelates),
with their complex amplitudes as the model gives them (its hashed phases included: phases drawn anew in the
second frame would cancel the sum). rho = |sum pairs| / sqrt(sum |X0|^2 sum |Xd|^2) over bins and positions;
without the speckle's own noise, a few positions give it to within the spread of the terrain under them.
"""

import math

import numpy as np
import pytest

from radar import presets
from radar.backscatter import ConstantSigma0
from radar.constants import SPEED_OF_LIGHT_M_S as C
from radar.frames import NED_TO_ENU
from radar.propagation import Pose, PropagationSettings, RadarFrontEnd, RadioMaterial, complex_permittivity, propagate
from terrain import generators as g
from terrain.rays import RayCaster
from terrain.scene import Scene

PRESET = presets.get("landing_paper")
F_C = PRESET.fmcw.carrier_hz
LAM = C / F_C
DR = C / (2.0 * PRESET.fmcw.sweep_bandwidth_hz)  # range resolution, m
H = 100.0
BINS = 99.5 + DR * np.arange(4)  # the first range bins' centres, m
SHIFTS = (LAM / 4, LAM / 2, LAM)
RHO = 2.0  # reference points per m^2
MAT = RadioMaterial(ConstantSigma0(-10.0), complex_permittivity(15.0, 0.035, F_C))
TX_PAT, RX_PAT = PRESET.budget.antenna_patterns()
FRONT = RadarFrontEnd(F_C, PRESET.budget.tx_power_w, TX_PAT, RX_PAT)


def fractal(pixel_m, size_m):
    s = Scene(seed=4)
    hf = g.fractal_heightfield(np.random.default_rng(7), size_m, pixel_m, hurst=0.8, rms_height_m=0.5)
    s.add("ground", hf.to_mesh(), "medium_dry_ground")
    return RayCaster(s)


def _kernel(d):
    d = np.asarray(d, dtype=float)
    den = 1.0 - d * d
    ok = np.abs(den) > 1e-9
    w = np.where(ok, np.sinc(d) / np.where(ok, den, 1.0), 0.5)
    return np.where(np.abs(d) < 4.0, w, 0.0)


def model_echoes(caster, tx, seed, n_rays):
    """(points (m, 3), one-way ranges (m,), complex echoes (m,)) of element 0's paths."""
    st = PropagationSettings(n_rays=n_rays, max_bounces=1, max_reflectors=0, scatterers_on_facets=True)
    p = propagate(caster, {0: MAT}, FRONT, Pose(tx), seed, st)
    e0 = p.element == 0
    tau = p.delay_s[e0]
    return p.point[e0], 0.5 * C * tau, p.amplitude[e0] * np.exp(2j * math.pi * F_C * tau)


class Reference:
    """Random points on the facets within the first bins' footprint, fixed on the ground: which of them the
    transmitter sees is taken at the base position (a fraction of a wavelength changes no shadow here)."""

    def __init__(self, caster, tx, rng, radius_m=40.0):
        v0, e1, e2 = caster.triangle_v0, caster.triangle_e1, caster.triangle_e2
        cen = v0 + (e1 + e2) / 3.0
        near = np.flatnonzero(np.hypot(cen[:, 0] - tx[0], cen[:, 1] - tx[1]) < radius_m)
        area = 0.5 * np.linalg.norm(np.cross(e1[near], e2[near]), axis=1)
        m = rng.poisson(RHO * area.sum())
        f = near[rng.choice(len(near), size=m, p=area / area.sum())]
        s, v = np.sqrt(rng.random(m)), rng.random(m)
        point = v0[f] + (s * (1 - v))[:, None] * e1[f] + (s * v)[:, None] * e2[f]
        d = point - tx[None, :]
        r = np.linalg.norm(d, axis=1)
        hit = caster.cast(np.broadcast_to(tx, d.shape).copy(), d / r[:, None])
        seen = np.abs(hit.distance - r) < 1e-6 * r
        self.point, self.normal = point[seen], caster.triangle_normal[f][seen]
        self.phase = rng.uniform(0.0, 2.0 * math.pi, len(self.point))

    def echoes(self, tx):
        d = self.point - tx[None, :]
        r = np.linalg.norm(d, axis=1)
        u = d / r[:, None]
        body = u @ NED_TO_ENU  # scene -> radar frame (level flight, no mount rotation)
        cos_i = np.abs(np.sum(u * self.normal, axis=1))
        amp = np.sqrt(MAT.sigma0_of_cos(cos_i) / RHO * TX_PAT.gain_direction(body) * RX_PAT.gain_direction(body))
        return self.point, r, amp / r**2 * np.exp(1j * (self.phase + 4 * math.pi * r / LAM))


def _keys(points):
    """One key per point, to the micrometre."""
    q = np.ascontiguousarray(np.rint(np.asarray(points) * 1e6).astype(np.int64))
    return q.view(np.dtype((np.void, 24))).ravel()


def pair_terms(e0, ed):
    """(sum over the scatterers in both frames and the bins of X0 conj(Xd), sum |X0|^2, sum |Xd|^2, the share
    of the first frame's scatterers found in the second)."""
    (p0, r0, a0), (pd, rd, ad) = e0, ed
    y0 = _kernel((r0[None, :] - BINS[:, None]) / DR) * a0[None, :]
    yd = _kernel((rd[None, :] - BINS[:, None]) / DR) * ad[None, :]
    _, i0, jd = np.intersect1d(_keys(p0), _keys(pd), return_indices=True)
    cross = np.sum(y0[:, i0] * np.conj(yd[:, jd]))
    return cross, np.sum(np.abs(y0) ** 2), np.sum(np.abs(yd) ** 2), len(i0) / max(len(p0), 1)


def expected_correlation(caster, n_pos, n_rays=None, half_m=20.0, seed=0):
    """(rho at each shift, its spread over the positions (standard deviation of the per-position values over
    sqrt(n_pos)), the share of scatterers found again) over ``n_pos`` positions 100 m up within ``half_m`` of the
    mesh's centre, the same for every call: the model with ``n_rays`` beam rays (a scene seed a position), the
    reference with None."""
    where = np.random.default_rng(seed)
    acc = np.zeros((len(SHIFTS), 3), dtype=complex)
    per, found = [[] for _ in SHIFTS], []
    for i in range(n_pos):
        tx = np.array([*where.uniform(-half_m, half_m, 2), H])
        if n_rays is None:
            f = Reference(caster, tx, np.random.default_rng([seed, i])).echoes
        else:
            def f(p, i=i):
                return model_echoes(caster, p, 1000 + i, n_rays)
        e0 = f(tx)
        for k, s in enumerate(SHIFTS):
            cross, p0, pd, share = pair_terms(e0, f(tx + np.array([s, 0.0, 0.0])))
            acc[k] += (cross, p0, pd)
            per[k].append(abs(cross) / math.sqrt(p0 * pd))
            found.append(share)
    rho = np.abs(acc[:, 0]) / np.sqrt(acc[:, 1].real * acc[:, 2].real)
    spread = np.array([np.std(x) / math.sqrt(n_pos) for x in per])
    return rho, spread, float(np.mean(found))


def _check(caster, half_m, n_pos):
    ref, ref_spread, _ = expected_correlation(caster, n_pos, None, half_m)
    print(f"reference: rho(lambda/4, lambda/2, lambda) = {np.round(ref, 3)} +- {np.round(ref_spread, 3)}")
    assert np.all(ref_spread < 0.02)
    assert ref[0] > ref[1] > ref[2] and ref[0] - ref[2] > 0.4  # the shifts decorrelate it
    out = {}
    for n_rays in (4096, 16384):
        rho, spread, found = expected_correlation(caster, n_pos, n_rays, half_m)
        print(f"{n_rays} rays: rho = {np.round(rho, 3)} +- {np.round(spread, 3)}, scatterers found again {found:.4f}")
        assert found > 0.99  # the same scatterers a fraction of a wavelength on
        np.testing.assert_allclose(rho, ref, atol=0.05, rtol=0)
        out[n_rays] = rho
    np.testing.assert_allclose(out[4096], out[16384], atol=0.05, rtol=0)


def test_ground_fixed_speckle_on_the_4m_mesh():
    """4 m fractal mesh, 100 m up, 16 positions over 300 m (measured: reference .954 .824 .424, spread
    .002 .006 .015 over the positions; the model at 4 096 and 16 384 rays within .002 of it)."""
    _check(fractal(4.0, 400.0), 150.0, 16)


@pytest.mark.slow
def test_ground_fixed_speckle_on_the_1m_mesh():
    """1 m fractal mesh, 100 m up, 16 positions over 40 m (measured: reference .940 .776 .302, spread
    .002 .006 .016; the model at 4 096 and 16 384 rays within .001 of it)."""
    _check(fractal(1.0, 160.0), 20.0, 16)
