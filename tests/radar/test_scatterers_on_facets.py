"""Scatterers enumerated on their facets (PropagationSettings.scatterers_on_facets,
radar.propagation.ground_cells): none at a ray's hit, every one inside its triangle, and the same cell's
scatterer at the same place whatever the aircraft does."""

import numpy as np
import pytest

from radar import presets
from radar.frames import NED_TO_ENU
from radar.propagation.beams import beam_rays
from radar.propagation.ground_cells import ground_scatterers
from radar.propagation.scatterers import select_scatterers
from terrain import generators as g
from terrain.rays import RayCaster
from terrain.scene import Scene


@pytest.fixture(scope="module")
def fractal_1m():
    s = Scene(seed=4)
    hf = g.fractal_heightfield(np.random.default_rng(2), 300.0, 1.0, hurst=0.8, rms_height_m=0.5)
    s.add("ground", hf.to_mesh(), "medium_dry_ground")
    return RayCaster(s)


def _scatterers(caster, tx, on_facets, n_rays=4096):
    tx_pat, rx_pat = presets.get("landing_paper").budget.antenna_patterns()
    beam = beam_rays(tx_pat, rx_pat, n_rays)
    dirs = beam.directions @ NED_TO_ENU.T
    sc, hits = select_scatterers(caster, np.asarray(tx, float), dirs, beam.solid_angle_sr, 1)
    if on_facets:
        psi = np.arccos(np.clip(beam.directions[:, 2], -1.0, 1.0))
        sc = ground_scatterers(caster, np.asarray(tx, float), NED_TO_ENU @ [0.0, 0.0, 1.0], psi,
                               beam.solid_angle_sr, 1)
    return sc, hits


def test_on_facets_never_at_a_hit_and_inside_the_triangle(fractal_1m):
    tx = [0.3, 0.2, 100.0]
    old, hits = _scatterers(fractal_1m, tx, False)
    new, _ = _scatterers(fractal_1m, tx, True)
    hp = np.asarray(hits.point)
    hp = hp[np.isfinite(hp[:, 0])]

    def at_hit(sc):
        d = np.min(np.linalg.norm(sc.position[:, None, :2] - hp[None, ::4, :2], axis=2), axis=1)
        return np.mean(d < 1e-9)

    assert at_hit(old) > 0.2  # the fallback puts many of the 1 m mesh's scatterers at a ray's hit
    assert at_hit(new) == 0.0
    v0 = fractal_1m.triangle_v0[new.triangle]
    e1, e2 = fractal_1m.triangle_e1[new.triangle], fractal_1m.triangle_e2[new.triangle]
    w = new.position - v0
    d00, d01, d11 = (e1 * e1).sum(1), (e1 * e2).sum(1), (e2 * e2).sum(1)
    d20, d21 = (w * e1).sum(1), (w * e2).sum(1)
    den = d00 * d11 - d01**2
    beta, gamma = (d11 * d20 - d01 * d21) / den, (d00 * d21 - d01 * d20) / den
    tol = 1e-9
    assert np.all((beta >= -tol) & (gamma >= -tol) & (beta + gamma <= 1 + tol))
    normal = fractal_1m.triangle_normal[new.triangle]
    assert np.abs(((new.position - v0) * normal).sum(1)).max() < 1e-9  # on the facet's plane


def test_a_cells_scatterer_stays_put_when_the_aircraft_moves(fractal_1m):
    lam = 299792458.0 / 4.3e9
    a, _ = _scatterers(fractal_1m, [0.3, 0.2, 100.0], True)
    b, _ = _scatterers(fractal_1m, [0.3 + lam / 2, 0.2, 100.0], True)

    def table(sc):
        key = (sc.triangle * 64 + np.rint(np.log2(sc.cell_m)).astype(np.int64) + 32)
        return {(int(k), tuple(np.floor(p / c).astype(int))): p for k, p, c in
                zip(key, sc.position, sc.cell_m, strict=True)}

    ta, tb = table(a), table(b)
    common = [k for k in ta if k in tb]
    assert len(common) > 0.5 * len(ta)
    moved = [np.linalg.norm(ta[k] - tb[k]) for k in common]
    # foot points move with the transmitter, every other scatterer is where it was (to the rounding of the
    # facet plane's offset, taken from a hit)
    assert np.mean(np.asarray(moved) < 1e-9) > 0.99
    old_a, _ = _scatterers(fractal_1m, [0.3, 0.2, 100.0], False)
    old_b, _ = _scatterers(fractal_1m, [0.3 + lam / 2, 0.2, 100.0], False)
    ta, tb = table(old_a), table(old_b)
    moved = [np.linalg.norm(ta[k] - tb[k]) for k in ta if k in tb]
    assert np.mean(np.asarray(moved) > 1e-3) > 0.2  # the ray-hit fallback moves with the aircraft
