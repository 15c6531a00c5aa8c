"""Direct paths: tx -> scatterer -> element, one diffuse bounce.

Per scatterer and element: an occlusion ray from the scatterer to the element (or, with ``settings.occlusion
= "array_hull"``, to the array's corner elements, :mod:`radar.propagation.occlusion`); the path length R_t +
R_r; delay (R_t + R_r)/c; delay rate from the velocities of the antennas (aircraft velocity plus omega x r);
and the power of the bistatic radar equation for an extended target (e.g. Ulaby, Moore & Fung, Microwave
Remote Sensing, vol. II, eq. 7.41, or the Mars paper's eq. 9 with sigma = sigma0 dA):

    |a|^2 = P_t lambda^2 G_t(tx -> s) G_r(rx -> s) sigma0(theta) dA / ((4 pi)^3 R_t^2 R_r^2 L)

with theta the incidence angle at the transmitter side. The incoherent sum of |a|^2 over scatterers is a
quadrature of the extended-target radar equation; the coherent sum, with the random phases, is speckle.

A direct path is LOS when it comes from the object straight below the transmitter (the landing paper's
LOS, :func:`los_reference`) and is at most ``settings.los_range_m`` longer one way than the vertical
distance to it.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import NamedTuple

import numpy as np

from radar.constants import SPEED_OF_LIGHT_M_S
from radar.numeric import matmul_rows
from radar.propagation._vec import _dot, _rows, _unit
from radar.propagation.frontend import FOUR_PI_CUBED, SceneRadar, _gain, _rx_gain
from radar.propagation.materials import RadioMaterial, _class_of, _sigma0
from radar.propagation.occlusion import hull_elements, visible_pairs
from radar.propagation.scatterers import Scatterers, _hits_object
from radar.propagation.settings import PropagationSettings
from radar.propagation.texture import scatterer_phasors


def los_reference(scene, tx: np.ndarray) -> tuple[int, float]:
    """The object directly below the transmitter (the landing paper's LOS) and its vertical distance, m:
    (object id, distance); (-2, inf) when nothing is below."""
    below = scene.cast(tx[None, :], np.array([[0.0, 0.0, -1.0]]))
    below_obj = int(_hits_object(below, 1)[0]) if np.isfinite(below.distance[0]) else -2
    return below_obj, float(below.distance[0])


class DirectPaths(NamedTuple):
    """The direct paths of a frame and what the later stages reuse of them.

    paths : dict of PathSet fields. Per scatterer (m,): ``sig`` sigma0 at the transmitter's incidence,
    ``g_t`` the transmit gain towards it, ``rt`` its range from the transmitter, m, ``vt_vtx`` the
    transmitter's velocity along tx -> scatterer, m/s, ``phasor`` its e^{j phase}. ``visible`` (m, n_e)
    bool: the element sees the scatterer (its front side, not occluded). ``element_rays``: (vr_c, rr_c,
    g_r_all, vr_vrx), the element -> scatterer unit vectors (3, n_e * m) and ranges (n_e * m,) in column
    layout (column e * m + s), the receive gains (m * n_e,) of the visible pairs (pair s * n_e + e, 0
    elsewhere) and the elements' velocities along the unit vectors (n_e * m,).
    """

    paths: dict
    sig: np.ndarray
    g_t: np.ndarray
    rt: np.ndarray
    vt_vtx: np.ndarray
    visible: np.ndarray
    element_rays: tuple
    phasor: np.ndarray


def direct_paths(scene, materials: Mapping[int, RadioMaterial], radar: SceneRadar, sc: Scatterers,
                 settings: PropagationSettings, below: tuple[int, float], seed: int = 0,
                 time_s: float = 0.0) -> DirectPaths:
    """Every scatterer against every element: the visible pairs' paths (module docstring). ``scene``: the
    ray protocol (occlusion rays); ``below``: :func:`los_reference`; ``seed`` and ``time_s``: the scene seed
    and the frame's time, for the materials' texture and decorrelation (:mod:`radar.propagation.texture`)."""
    front, tx, rx, v_tx, v_rx, rot, lam, loss = radar
    below_obj, below_h = below
    c = SPEED_OF_LIGHT_M_S
    n_e = front.n_elements
    m = len(sc.area_m2)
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
    hull = hull_elements(front.rx_positions_m) if settings.occlusion != "per_element" else None
    vis = visible_pairs(scene, sc.position, rx, (facing < 0).T, settings.occlusion, hull).reshape(-1)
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
    vr_vrx = (v3[0] * v_rx[:, 0, None] + v3[1] * v_rx[:, 1, None] + v3[2] * v_rx[:, 2, None]).reshape(-1)
    rate = (-vt_vtx[s_idx] - vr_vrx[e_idx * m + s_idx]) / c
    cls = _class_of(materials, sc.material)
    obj_k = sc.object[s_idx]
    phasor = scatterer_phasors(materials, sc, seed, time_s)  # each scatterer's, shared by all its paths
    paths = dict(element=e_idx, delay_s=(rt_k + rr) / c, delay_rate=rate,
                 amplitude=np.sqrt(power) * phasor[s_idx], direction=matmul_rows(vr, rot),
                 bounces=np.ones(len(s_idx), np.int64), target_class=cls[s_idx], object_id=obj_k,
                 point=_rows(sc.position, s_idx),
                 is_los=(obj_k == below_obj) & (rt_k - below_h <= settings.los_range_m))
    vis_se = vis.reshape(m, n_e) if m else np.zeros((0, n_e), dtype=bool)
    return DirectPaths(paths, sig, g_t, rt, vt_vtx, vis_se, (vr_c, rr_c, g_r_all, vr_vrx), phasor)
