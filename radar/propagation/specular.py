"""Specular paths between reflector planes (:mod:`radar.propagation.reflectors`), by the image method.

- **Near-nadir specular return.** For a material whose sigma0 model does not carry the near-nadir return
  (``near_nadir == "specular"``), the coherent Fresnel reflection from each reflector plane is one more
  single-bounce path: |a|^2 = P_t G_t G_r lambda^2 |Gamma|^2 A / ((4 pi)^2 (R_1 + R_2)^2 L), A the Ament
  roughness factor exp(-(2 k sigma_h cos theta)^2) of the material's RMS height. A quasi-specular
  sigma0 (``near_nadir == "sigma0"``) already holds it: never both.
- **Two reflections** tx -> A -> B -> element between two such planes (a dihedral: ground and wall), each
  with its Fresnel coefficient and its roughness factor.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from radar.constants import SPEED_OF_LIGHT_M_S
from radar.numeric import cis, matmul_rows
from radar.propagation._parts import _empty_parts
from radar.propagation._vec import _dot, _unit
from radar.propagation.frontend import FOUR_PI_SQUARED, SceneRadar, _gain, _rx_gain
from radar.propagation.materials import RadioMaterial, _class_of, _coherent, _coherent_pair
from radar.propagation.polarization import antenna_field, field_towards, reflect_field
from radar.propagation.reflectors import _on_plane, _Reflectors
from radar.propagation.settings import PropagationSettings


def specular_planes(materials: Mapping[int, RadioMaterial], refl: _Reflectors) -> np.ndarray:
    """(p,) bool: the reflector planes whose material carries its near-nadir return as a specular reflection."""
    return np.array([materials[int(k)].near_nadir == "specular" for k in refl.material], dtype=bool)


def specular_paths(scene, materials: Mapping[int, RadioMaterial], radar: SceneRadar, refl: _Reflectors,
                   spec: np.ndarray, settings: PropagationSettings, below: tuple[int, float]) -> dict:
    """Coherent Fresnel reflection tx -> plane -> element from the ``spec`` planes (image method); ``below``:
    :func:`radar.propagation.direct.los_reference`."""
    front, tx, rx, v_tx, v_rx, rot, lam, loss = radar
    below_obj, below_h = below
    j_all = np.flatnonzero(spec)
    n_e = front.n_elements
    jj = np.repeat(j_all, n_e)
    ee = np.tile(np.arange(n_e), len(j_all))
    n, d = refl.normal[jj], refl.offset[jj]
    s_t = _dot(n, tx[None, :]) - d
    s_e = _dot(n, rx[ee]) - d
    ok = s_t * s_e > 0
    t_img = tx[None, :] - 2.0 * s_t[:, None] * n
    frac = s_e / (s_e + s_t)
    q = rx[ee] + frac[:, None] * (t_img - rx[ee])
    ok &= np.all((q >= refl.lo[jj]) & (q <= refl.hi[jj]), axis=1)
    u_eq, r_eq = _unit(q - rx[ee])
    res = _empty_parts()
    if not np.any(ok):
        return res
    hits = scene.cast(rx[ee][ok], u_eq[ok])
    good = np.zeros(len(jj), dtype=bool)
    good[ok] = _on_plane(hits, refl, jj[ok], r_eq[ok], r_eq[ok])
    if np.any(good):
        good[good] = ~np.asarray(scene.occluded(np.broadcast_to(tx, (good.sum(), 3)).copy(), q[good]))
    u_tq, r_tq = _unit(q - tx[None, :])
    cos_inc = np.abs(_dot(n, u_tq))
    h = antenna_field(settings.polarization, settings.polarization_angle_rad)
    if h is None:
        gam = _coherent(materials, refl.material[jj], cos_inc, settings.polarization, lam)
    else:  # the antenna's field through the reflection, received by the element's own: h_rx . E
        te, tm = _coherent_pair(materials, refl.material[jj], cos_inc, lam)
        with np.errstate(invalid="ignore", divide="ignore"):
            e_r, _ = reflect_field(field_towards(h, u_tq, rot), u_tq, n, te, tm)
            gam = np.where(good, np.sum(field_towards(h, u_eq, rot) * e_r, axis=1), 0.0)
    length = r_tq + r_eq
    power = (front.tx_power_w * _gain(front.tx_pattern, u_tq, rot) * _rx_gain(front, ee, u_eq, rot) * lam**2
             * np.abs(gam) ** 2 / (FOUR_PI_SQUARED * length**2 * loss))
    good &= power > 0
    t_img_v = v_tx[None, :] - 2.0 * _dot(v_tx[None, :], n)[:, None] * n
    u_img, _ = _unit(t_img - rx[ee])
    rate = (_dot(u_img, t_img_v) - _dot(u_img, v_rx[ee])) / SPEED_OF_LIGHT_M_S
    los = (refl.object[jj] == below_obj) & (r_tq - below_h <= settings.los_range_m)
    return dict(element=ee[good], delay_s=length[good] / SPEED_OF_LIGHT_M_S, delay_rate=rate[good],
                amplitude=np.sqrt(power[good]) * cis(np.angle(gam[good])), direction=matmul_rows(u_eq[good], rot),
                bounces=np.ones(good.sum(), np.int64), target_class=_class_of(materials, refl.material[jj][good]),
                object_id=refl.object[jj][good], point=q[good], is_los=los[good])


def _mirror(points: np.ndarray, normal: np.ndarray, offset: np.ndarray) -> np.ndarray:
    """Points (n, 3) mirrored in planes n . x = offset (n, 3), (n,)."""
    return points - 2.0 * (_dot(normal, points) - offset)[:, None] * normal


def _mirror_vec(vectors: np.ndarray, normal: np.ndarray) -> np.ndarray:
    return vectors - 2.0 * _dot(normal, vectors)[:, None] * normal


def double_specular(scene, materials: Mapping[int, RadioMaterial], radar: SceneRadar, refl: _Reflectors,
                    spec: np.ndarray, settings: PropagationSettings) -> dict:
    """Two Fresnel reflections tx -> A -> B -> element between the ``spec`` reflector planes (image method).

    E_B is the element mirrored in B, E_BA that image mirrored in A; the path is the straight line
    tx -> E_BA unfolded: Q1 where it crosses A, Q2 where Q1 -> E_B crosses B, length |tx - E_BA|, power
    P_t G_t G_r lambda^2 |Gamma_A Gamma_B|^2 / ((4 pi)^2 L^2 L_s). For a dihedral (ground and wall) seen by a
    monostatic radar, Q1 = Q2 = the corner and L = twice the distance to the corner line.
    """
    front, tx, rx, v_tx, v_rx, rot, lam, loss = radar
    c = SPEED_OF_LIGHT_M_S
    ids = np.flatnonzero(spec)
    a_idx, b_idx = np.meshgrid(ids, ids, indexing="ij")
    a_idx, b_idx = a_idx.ravel(), b_idx.ravel()
    distinct = np.abs(_dot(refl.normal[a_idx], refl.normal[b_idx])) < 1.0 - 1e-9
    a_idx, b_idx = a_idx[distinct], b_idx[distinct]
    n_e = front.n_elements
    ja, jb = np.repeat(a_idx, n_e), np.repeat(b_idx, n_e)
    ee = np.tile(np.arange(n_e), len(a_idx))
    na, da, nb, db = refl.normal[ja], refl.offset[ja], refl.normal[jb], refl.offset[jb]
    e = rx[ee]
    e_b = _mirror(e, nb, db)
    e_ba = _mirror(e_b, na, da)
    t = np.broadcast_to(tx, e.shape)
    s_t, s_img = _dot(na, t) - da, _dot(na, e_ba) - da
    ok = (s_t * s_img < 0) & (np.abs(s_t) > 1e-9)
    with np.errstate(divide="ignore", invalid="ignore"):
        q1 = t + (s_t / (s_t - s_img))[:, None] * (e_ba - t)
        s_q1, s_eb = _dot(nb, q1) - db, _dot(nb, e_b) - db
        frac = np.where(np.abs(s_q1 - s_eb) > 0, s_q1 / (s_q1 - s_eb), 0.0)
    ok &= (s_q1 * s_eb <= 0) & np.isfinite(frac)
    q2 = q1 + np.clip(frac, 0.0, 1.0)[:, None] * (e_b - q1)
    ok &= np.all((q1 >= refl.lo[ja]) & (q1 <= refl.hi[ja]) & (q2 >= refl.lo[jb]) & (q2 <= refl.hi[jb]), axis=1)
    res = _empty_parts()
    if not np.any(ok):
        return res
    idx = np.flatnonzero(ok)
    u1, r1 = _unit(q1[idx] - tx[None, :])
    h1 = scene.cast(np.broadcast_to(tx, (len(idx), 3)).copy(), u1)
    good = np.abs(np.asarray(h1.distance, dtype=float) - r1) <= 1e-7 * r1 + 1e-7
    u12, r12 = _unit(q2[idx] - q1[idx])
    leg = good & (r12 > 1e-6 * (1.0 + r1))
    if np.any(leg):
        step = 1e-9 * r12[leg] + 1e-9
        h2 = scene.cast(q1[idx][leg] + u12[leg] * step[:, None], u12[leg])
        good[leg] = np.abs(np.asarray(h2.distance, dtype=float) - (r12[leg] - step)) <= 1e-7 * r12[leg] + 1e-7
    if np.any(good):
        good[good] = ~np.asarray(scene.occluded(q2[idx][good], e[idx][good]))
    idx = idx[good]
    if len(idx) == 0:
        return res
    u_t1, _ = _unit(q1[idx] - tx[None, :])
    u_e2, _ = _unit(q2[idx] - e[idx])
    length = np.linalg.norm(e_ba[idx] - tx[None, :], axis=1)
    cos_a, cos_b = np.abs(_dot(na[idx], u_t1)), np.abs(_dot(nb[idx], u_e2))
    h = antenna_field(settings.polarization, settings.polarization_angle_rad)
    if h is None:
        coef = (_coherent(materials, refl.material[ja[idx]], cos_a, settings.polarization, lam)
                * _coherent(materials, refl.material[jb[idx]], cos_b, settings.polarization, lam))
    else:  # the antenna's field through both reflections, received by the element's own: h_rx . E
        e1, u_r = reflect_field(field_towards(h, u_t1, rot), u_t1, na[idx], *_coherent_pair(
            materials, refl.material[ja[idx]], cos_a, lam))
        e2, _ = reflect_field(e1, u_r, nb[idx], *_coherent_pair(materials, refl.material[jb[idx]], cos_b, lam))
        coef = np.sum(field_towards(h, u_e2, rot) * e2, axis=1)
    power = (front.tx_power_w * _gain(front.tx_pattern, u_t1, rot) * _rx_gain(front, ee[idx], u_e2, rot) * lam**2
             * np.abs(coef) ** 2 / (FOUR_PI_SQUARED * length**2 * loss))
    v_img = _mirror_vec(_mirror_vec(v_rx[ee[idx]], nb[idx]), na[idx])
    u_l, _ = _unit(e_ba[idx] - tx[None, :])
    rate = (-_dot(u_l, v_tx[None, :]) + _dot(u_l, v_img)) / c
    live = power > 0
    return dict(element=ee[idx][live], delay_s=(length / c)[live], delay_rate=rate[live],
                amplitude=(np.sqrt(power) * cis(np.angle(coef)))[live], direction=matmul_rows(u_e2, rot)[live],
                bounces=np.full(int(live.sum()), 2, np.int64),
                target_class=_class_of(materials, refl.material[jb[idx]][live]),
                object_id=refl.object[jb[idx]][live], point=q2[idx][live], is_los=np.zeros(int(live.sum()), bool))
