"""One frame of the propagation stage: :func:`propagate`.

**Per scatterer and element** (the direct paths). An occlusion ray from the scatterer to each element; the
path length R_t + R_r; delay (R_t + R_r)/c; delay rate from the velocities of the antennas (aircraft
velocity plus omega x r); and the power of the bistatic radar equation for an extended target (e.g. Ulaby,
Moore & Fung, Microwave Remote Sensing, vol. II, eq. 7.41, or the Mars paper's eq. 9 with sigma =
sigma0 dA):

    |a|^2 = P_t lambda^2 G_t(tx -> s) G_r(rx -> s) sigma0(theta) dA / ((4 pi)^3 R_t^2 R_r^2 L)

with theta the incidence angle at the transmitter side. The incoherent sum of |a|^2 over scatterers is a
quadrature of the extended-target radar equation; the coherent sum, with the random phases, is speckle.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from radar.constants import SPEED_OF_LIGHT_M_S
from radar.errors import ConfigError
from radar.numeric import cis
from radar.paths import PathSet
from radar.propagation._vec import _dot, _rows, _unit
from radar.propagation.beams import beam_rays
from radar.propagation.double import _double_bounces
from radar.propagation.frontend import FOUR_PI_CUBED, Pose, RadarFrontEnd, _gain, _rx_gain
from radar.propagation.materials import RadioMaterial, _class_of, _material_table, _sigma0
from radar.propagation.reflectors import _reflectors
from radar.propagation.scatterers import _hits_object, select_scatterers
from radar.propagation.settings import PropagationSettings
from radar.propagation.specular import _double_specular, _specular_single


@dataclass
class _Counter:
    """Wraps a ray scene and counts the rays handed to it."""

    scene: object
    cast_rays: int = 0
    occlusion_rays: int = 0

    def cast(self, origins, directions):
        self.cast_rays += len(origins)
        return self.scene.cast(origins, directions)

    def occluded(self, origins, targets):
        self.occlusion_rays += len(origins)
        return self.scene.occluded(origins, targets)


def propagate(scene, materials: Mapping[int, RadioMaterial], front: RadarFrontEnd, pose: Pose, seed: int,
              settings: PropagationSettings | None = None, return_stats: bool = False):
    """Paths of one radar frame.

    Parameters
    ----------
    scene : object with ``cast`` and ``occluded`` (:mod:`radar.geometry`)
        Hits may carry ``object`` (scene object ids); otherwise object ids are -1.
    materials : mapping int -> RadioMaterial
        Material of every material id the beam can hit.
    front : RadarFrontEnd
    pose : Pose
    seed : int
        The scene's seed: fixes the scatterers (positions and phases per facet).
    settings : PropagationSettings
    return_stats : bool
        Also return a dict of ray counts (beam, check, occlusion) and scatterer/path counts.

    Returns
    -------
    PathSet (and the stats dict when asked).
    """
    settings = settings or PropagationSettings()
    if not isinstance(seed, int | np.integer) or seed < 0:
        raise ConfigError(f"seed: must be a non-negative integer, got {seed!r}")
    counter = _Counter(scene)
    rot = pose.body_to_scene
    tx = pose.position_m + rot @ front.tx_position_m
    rx = pose.position_m + front.rx_positions_m @ rot.T
    omega = rot @ pose.angular_rate_rad_s
    v_tx = pose.velocity_m_s + np.cross(omega, tx - pose.position_m)
    v_rx = pose.velocity_m_s + np.cross(omega, rx - pose.position_m)
    lam = front.wavelength_m
    loss = 10.0 ** (front.loss_db / 10.0)
    c = SPEED_OF_LIGHT_M_S
    n_e = front.n_elements

    beam = beam_rays(front.tx_pattern, front.rx_patterns[0], int(settings.n_rays), settings.uniform_fraction,
                     settings.support_level)
    dirs = beam.directions @ rot.T
    sc, _ = select_scatterers(counter, tx, dirs, beam.solid_angle_sr, int(seed), settings.base_cell_m)
    _material_table(materials, sc.material)
    m = len(sc.area_m2)

    # the object directly below the transmitter (the landing paper's LOS) and its vertical distance
    below = counter.cast(tx[None, :], np.array([[0.0, 0.0, -1.0]]))
    below_obj = int(_hits_object(below, 1)[0]) if np.isfinite(below.distance[0]) else -2
    below_h = float(below.distance[0])

    parts = []
    # ---------------------------------------------------------------------- direct backscatter
    vt, rt = _unit(sc.position - tx[None, :])  # tx -> scatterer
    cos_t = np.clip(-_dot(sc.normal, vt), 0.0, 1.0)
    sig = _sigma0(materials, sc.material, cos_t) if m else np.zeros(0)
    g_t = _gain(front.tx_pattern, vt, rot) if m else np.zeros(0)
    # every scatterer against every element, flat in (scatterer, element) order; occlusion rays for the pairs
    # on the scatterer's front side, the rest of the path only for the visible ones
    # element -> scatterer unit vectors in column layout (coordinate, element, scatterer), so the broadcasts
    # run along the scatterers: pair s * n_e + e is column e * m + s
    vr_c = (np.ascontiguousarray(sc.position.T)[:, None, :] - rx.T[:, :, None]).reshape(3, -1)
    rr_c = np.sqrt(vr_c[0] * vr_c[0] + vr_c[1] * vr_c[1] + vr_c[2] * vr_c[2])
    vr_c /= np.where(rr_c > 0, rr_c, 1.0)
    nrm_c = np.ascontiguousarray(sc.normal.T)[:, None, :]
    v3 = vr_c.reshape(3, n_e, m)
    facing = nrm_c[0] * v3[0] + nrm_c[1] * v3[1] + nrm_c[2] * v3[2]  # (n_e, m)
    front_side = np.flatnonzero((facing < 0).T)
    vis = np.zeros(m * n_e, dtype=bool)
    if len(front_side):
        s_f, e_f = np.divmod(front_side, n_e)
        vis[front_side] = ~np.asarray(counter.occluded(_rows(sc.position, s_f), _rows(rx, e_f)))
    pair = np.flatnonzero(vis)
    s_idx, e_idx = np.divmod(pair, n_e)
    col = e_idx * m + s_idx
    vr, rr = np.take(vr_c, col, axis=1).T, rr_c[col]
    g_r = _rx_gain(front, e_idx, vr, rot)
    g_r_all = np.zeros(m * n_e)  # receive gain towards each visible scatterer (the double bounces reuse it)
    g_r_all[pair] = g_r
    power = (front.tx_power_w * lam**2 * g_t[s_idx] * g_r * sig[s_idx] * sc.area_m2[s_idx]
             / (FOUR_PI_CUBED * rt[s_idx] ** 2 * rr**2 * loss))
    keep = np.flatnonzero(power > 0)
    s_idx, e_idx, vr, rr, power = s_idx[keep], e_idx[keep], _rows(vr, keep), rr[keep], power[keep]
    rt_k = rt[s_idx]
    vt_vtx = _dot(vt, v_tx[None, :])  # per scatterer, shared by its elements
    v3 = vr_c.reshape(3, n_e, m)
    vr_vrx = (v3[0] * v_rx[:, 0, None] + v3[1] * v_rx[:, 1, None] + v3[2] * v_rx[:, 2, None]).reshape(-1)
    rate = (-vt_vtx[s_idx] - vr_vrx[e_idx * m + s_idx]) / c
    cls = _class_of(materials, sc.material)
    obj_k = sc.object[s_idx]
    phasor = cis(sc.phase_rad)  # each scatterer's e^{j phase}, shared by all its paths
    parts.append(dict(element=e_idx, delay_s=(rt_k + rr) / c, delay_rate=rate,
                      amplitude=np.sqrt(power) * phasor[s_idx], direction=vr @ rot,
                      bounces=np.ones(len(s_idx), np.int64), target_class=cls[s_idx], object_id=obj_k,
                      point=_rows(sc.position, s_idx),
                      is_los=(obj_k == below_obj) & (rt_k - below_h <= settings.los_range_m)))
    vis_se = vis.reshape(m, n_e) if m else np.zeros((0, n_e), dtype=bool)

    refl = _reflectors(sc, settings.max_reflectors, float(np.max(rt, initial=1.0)), g_t * sig * sc.area_m2 / rt**4)
    if len(refl.offset):
        _material_table(materials, refl.material)
    # ------------------------------------------------------------------ near-nadir specular paths
    spec = np.array([materials[int(k)].near_nadir == "specular" for k in refl.material], dtype=bool)
    if np.any(spec):
        parts.append(_specular_single(counter, materials, front, refl, spec, tx, rx, v_tx, v_rx, rot, lam, loss,
                                      settings, below_obj, below_h))
    # ---------------------------------------------------------------------- double bounces
    if settings.max_bounces >= 2 and len(refl.offset) and m:
        parts.extend(_double_bounces(counter, materials, front, sc, refl, tx, rx, v_tx, v_rx, rot, lam, loss,
                                     settings, sig, g_t, rt, vt_vtx, vis_se, (vr_c, rr_c, g_r_all, vr_vrx),
                                     phasor))
    if settings.max_bounces >= 2 and int(spec.sum()) >= 2:
        parts.append(_double_specular(counter, materials, front, refl, spec, tx, rx, v_tx, v_rx, rot, lam, loss,
                                      settings))

    cat = {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
    paths = PathSet(n_elements=n_e, **cat)
    if not return_stats:
        return paths
    stats = {"beam_rays": int(settings.n_rays), "cast_rays": counter.cast_rays,
             "occlusion_rays": counter.occlusion_rays, "rays": counter.cast_rays + counter.occlusion_rays,
             "scatterers": m, "reflectors": len(refl.offset), "paths": paths.n_paths}
    return paths, stats
