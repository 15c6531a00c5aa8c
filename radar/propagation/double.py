"""Double bounces through a diffuse scatterer and a reflector plane (the landing paper's Fig. 12).

Reflector planes are the facet planes the beam hit (:mod:`radar.propagation.reflectors`). For each
scatterer s and reflector P (image method, one Fresnel reflection on P):

- ground -> wall -> receiver: tx -> s (diffuse) -> P (specular) -> element; length R_t + |s - E'|, E' the
  element mirrored in P;
- wall -> ground -> receiver: tx -> P (specular) -> s (diffuse) -> element; length |T' - s| + R_r, T' the
  transmitter mirrored in P.

The reflection point is checked by casting a ray to it (it must land on P) and both legs by occlusion.
Power: the bistatic equation with the unfolded leg length, the scatterer's bistatic sigma0
(:mod:`radar.propagation.bistatic`, ``settings.corner_law``: by default the geometric mean of sigma0 at the
incoming and at the outgoing incidence angle; ``bisector``: the monostatic law at the bisector, with the
ground's forward-specular lobe towards a wall), and |Gamma|^2 (Fresnel, ITU-R P.2040 eqs. 31-32) of P's
material times its Ament roughness factor exp(-(2 k sigma_h cos theta)^2); Gamma is the antenna polarization's
(:func:`radar.propagation.polarization.copolar_coefficient`: TE and TM weighted by the field's share in each).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from radar.constants import SPEED_OF_LIGHT_M_S
from radar.numeric import matmul_rows
from radar.propagation._vec import _dot, _rows, _unit
from radar.propagation.bistatic import bistatic_sigma0
from radar.propagation.direct import DirectPaths
from radar.propagation.frontend import FOUR_PI_CUBED, SceneRadar, _gain, _rx_gain
from radar.propagation.materials import RadioMaterial, _class_of, _copolar, _sigma0
from radar.propagation.polarization import antenna_field
from radar.propagation.reflectors import _on_plane, _Reflectors
from radar.propagation.scatterers import Scatterers
from radar.propagation.settings import PropagationSettings


def _unit_phase(gam: np.ndarray, abs_gam: np.ndarray) -> np.ndarray:
    """Gamma / |Gamma| (0 where Gamma is): e^{j arg Gamma} without the arctangent."""
    return gam / np.where(abs_gam > 0, abs_gam, 1.0)


def _plane_screen(sc: Scatterers, refl: _Reflectors, s_sp: np.ndarray, s_xp: np.ndarray, img: np.ndarray,
                  cond: np.ndarray, margin: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(scatterer, plane) pairs whose specular point towards an image lies on the plane's beam-lit box.

    The point is q = s + f (X' - s), f = s_s / (s_s + s_x), on the segment from scatterer s to the image
    X' of a point X in plane P (X' = img[P], s_s and s_x the signed distances of s and X to P). Kept: the
    pairs with ``cond`` (m, p), q inside P's box grown by ``margin`` and q in front of the scatterer's facet.
    Evaluated on (coordinate, plane, scatterer) columns. Returns si, j (scatterer-major order) and q (K, 3).
    """
    pos_c = np.ascontiguousarray(sc.position.T)[:, None, :]  # (3, 1, m)
    lo, hi = (refl.lo - margin).T[:, :, None], (refl.hi + margin).T[:, :, None]  # (3, p, 1)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        s_ps = s_sp.T
        frac = s_ps / (s_ps + s_xp[:, None])  # (p, m)
        q = img.T[:, :, None] - pos_c
        q *= frac
        q += pos_c  # (3, p, m)
        # inside the box, coordinate by coordinate in place (an all() over the leading axis of a (3, p, m)
        # array is a slow strided reduction)
        keep = cond.T.copy()
        for k in range(3):
            keep &= q[k] >= lo[k]
            keep &= q[k] <= hi[k]
        nrm = np.ascontiguousarray(sc.normal.T)[:, None, :]
        facing = (q[0] - pos_c[0]) * nrm[0]
        facing += (q[1] - pos_c[1]) * nrm[1]
        facing += (q[2] - pos_c[2]) * nrm[2]
        keep &= facing > 0
    si, j = np.nonzero(keep.T)
    # the kept points by a flat gather (q[:, j, si], two index arrays after a slice, is several times slower)
    return si, j, np.take(q.reshape(3, -1), j * q.shape[2] + si, axis=1).T


def double_bounces(scene, materials: Mapping[int, RadioMaterial], radar: SceneRadar, sc: Scatterers,
                   refl: _Reflectors, settings: PropagationSettings, direct: DirectPaths) -> list[dict]:
    """Diffuse + specular double bounces (the module docstring): a list of path-array dicts. ``direct``: the
    direct paths' per-scatterer quantities and element legs, which both kinds reuse.

    Candidates are screened on the (scatterer, reflector) matrix first (sides of the plane, reflection point
    inside the reflector's beam-hit box, facing the scatterer's normal); only survivors get rays.

    A path's phasor is the scatterer's e^{j phase} (``phasor``) times Gamma / |Gamma|: the phase
    phase + arg Gamma without an arctangent, a cosine and a sine per path.
    """
    front, tx, rx, v_tx, v_rx, rot, lam, loss = radar
    h = antenna_field(settings.polarization, settings.polarization_angle_rad)  # (h_x, h_y), None: scalar
    sig, g_t, rt, vt_vtx, phasor = direct.sig, direct.g_t, direct.rt, direct.vt_vtx, direct.phasor
    vis_se = direct.visible
    c = SPEED_OF_LIGHT_M_S
    n_e = front.n_elements
    big_n, big_d = refl.normal, refl.offset
    # (m, p) signed distance of scatterers to the planes; a BLAS product kept, as the beam's directions are
    # (radar.propagation.pipeline)
    s_sp = sc.position @ big_n.T - big_d[None, :]
    off_plane = np.abs(s_sp) > 1e-6 * (1.0 + rt[:, None])  # not on the reflector plane itself
    s_tp = big_n @ tx - big_d  # (p,)
    centre = rx.mean(axis=0)
    s_cp = big_n @ centre - big_d
    spread = float(np.max(np.linalg.norm(rx - centre, axis=1), initial=0.0))
    out = []

    # ---- wall -> ground -> receiver: tx -> Q on P -> s -> element ---------------------------------
    t_img_p = tx[None, :] - 2.0 * s_tp[:, None] * big_n  # (p, 3) transmitter mirrored in each plane
    si, j, q = _plane_screen(sc, refl, s_sp, s_tp, t_img_p,
                             off_plane & (s_sp * s_tp[None, :] > 0) & (np.abs(s_tp) > 1e-9)[None, :], 0.0)
    if len(si):
        n, pos, t_img = _rows(big_n, j), _rows(sc.position, si), _rows(t_img_p, j)
        u_sq, r_sq = _unit(q - pos)
        step = 1e-9 * r_sq + 1e-9
        hits = scene.cast(pos + u_sq * step[:, None], u_sq)
        good = _on_plane(hits, refl, j, r_sq - step, r_sq)
        if np.any(good):
            good[good] = ~np.asarray(scene.occluded(np.broadcast_to(tx, (int(good.sum()), 3)).copy(), _rows(q, good)))
        g_idx = np.flatnonzero(good)
        # per reflection (tx -> Q -> s) first, then per visible element: the element -> scatterer legs and
        # receive gains are the direct paths' own
        gs = np.take(si, g_idx)
        seen = np.take(vis_se, gs, axis=0)  # (G, n_e): rows by np.take, not fancy indexing
        flat = np.flatnonzero(seen)
        gk, ee = np.divmod(flat, n_e)
        if len(flat):
            gj = j[g_idx]
            gn, gu_sq = _rows(n, g_idx), _rows(u_sq, g_idx)
            u_tq, _ = _unit(_rows(q, g_idx) - tx[None, :])
            u_img, r_img = _unit(_rows(t_img, g_idx) - _rows(sc.position, gs))
            gam = _copolar(materials, refl.material[gj], np.abs(_dot(gn, gu_sq)), settings, lam, h, rot, u_tq, gn)
            sig_in = _sigma0(materials, sc.material[gs], np.clip(_dot(_rows(sc.normal, gs), gu_sq), 0.0, 1.0))
            g_tq = _gain(front.tx_pattern, u_tq, rot)
            # u . (v mirrored in the plane), v - 2 (v . n) n, without the mirrored (G, 3) rows
            rate_in = _dot(u_img, v_tx) - 2.0 * _dot(gn, v_tx) * _dot(u_img, gn)
            ss = gs[gk]
            se = ss * n_e + ee
            vr_c, rr_c, g_r_all, vr_vrx = direct.element_rays
            col = ee * len(sc.area_m2) + ss
            u_er, r_er = np.take(vr_c, col, axis=1).T, rr_c[col]  # element -> scatterer
            cos_out = np.clip(-_dot(_rows(sc.normal, ss), u_er), 0.0, 1.0)
            if settings.corner_law == "geometric_mean":
                sig_b = np.sqrt(sig_in[gk] * _sigma0(materials, sc.material[ss], cos_out))
            else:  # lit from Q, seen from the element
                sig_b = bistatic_sigma0(materials, sc.material[ss], _rows(sc.normal, ss), _rows(gu_sq, gk), -u_er,
                                        settings.corner_law)
            abs_gam = np.abs(gam)  # per reflection
            unit_gam = _unit_phase(gam, abs_gam)
            r_img = r_img[gk]
            power = (front.tx_power_w * lam**2 * g_tq[gk] * g_r_all[se]
                     * sig_b * sc.area_m2[ss] * abs_gam[gk] ** 2 / (FOUR_PI_CUBED * r_img**2 * r_er**2 * loss))
            live = np.flatnonzero(power > 0)
            rate = (rate_in[gk] - vr_vrx[col]) / c
            out.append(dict(element=ee[live], delay_s=((r_img + r_er) / c)[live], delay_rate=rate[live],
                            amplitude=np.sqrt(power[live]) * (unit_gam[gk[live]] * phasor[ss[live]]),
                            direction=matmul_rows(_rows(u_er, live), rot), bounces=np.full(len(live), 2, np.int64),
                            target_class=_class_of(materials, sc.material[ss][live]),
                            object_id=sc.object[ss][live], point=_rows(sc.position, ss[live]),
                            is_los=np.zeros(len(live), bool)))

    # ---- ground -> wall -> receiver: tx -> s -> Q on P -> element ---------------------------------
    # screened with the array centre, then exact per element
    si, j, _ = _plane_screen(sc, refl, s_sp, s_cp, centre[None, :] - 2.0 * s_cp[:, None] * big_n,
                             off_plane & (s_sp * s_cp[None, :] > 0), spread)
    if len(si):
        # per (scatterer, plane) pair k and element e; the element images in every plane are fixed for the
        # frame, so nothing is repeated per element but the reflection point itself. Column layout
        # (coordinate, element, pair): every broadcast runs along the pairs, not three at a time.
        s_ep = rx @ big_n.T - big_d[None, :]  # (n_e, p) signed distance of the elements to the planes
        e_img_p = rx[None, :, :] - 2.0 * s_ep.T[:, :, None] * big_n[:, None, :]  # (p, n_e, 3)
        n_k = len(si)
        pos_c = np.ascontiguousarray(_rows(sc.position, si).T)  # (3, K)
        nrm_c = np.ascontiguousarray(_rows(sc.normal, si).T)
        s_s = np.take(s_sp.reshape(-1), si * s_sp.shape[1] + j)  # (K,): s_sp[si, j], as a flat gather
        s_e = np.take(s_ep, j, axis=1)  # (n_e, K)
        with np.errstate(divide="ignore", invalid="ignore"):
            frac = s_s / (s_s + s_e)  # in (0, 1) where s and the element are on the same side
        w = np.take(np.ascontiguousarray(e_img_p.transpose(2, 1, 0)), j, axis=2)  # (3, n_e, K)
        w -= pos_c[:, None, :]  # scatterer -> element image
        # same side, Q in front of the scatterer's facet (n . (Q - s) has the sign of n . w as frac > 0), Q
        # inside the plane's beam-lit box
        ok = (s_e * s_s > 0) & (nrm_c[0] * w[0] + nrm_c[1] * w[1] + nrm_c[2] * w[2] > 0)
        q_c = w
        q_c *= frac
        q_c += pos_c[:, None, :]  # (3, n_e, K) reflection points
        lo_c, hi_c = _rows(refl.lo, j).T, _rows(refl.hi, j).T
        ok &= np.all((q_c >= lo_c[:, None, :]) & (q_c <= hi_c[:, None, :]), axis=0)
        flat = np.flatnonzero(ok.T)  # candidates in (pair, element) order
        k_idx, ee = np.divmod(flat, n_e)
        col = ee * n_k + k_idx  # the candidates in the flattened (element, pair) axis
        jj = j[k_idx]
        q_c = q_c.reshape(3, -1)
        rx_e = _rows(rx, ee)
        v_c = np.take((q_c.reshape(3, n_e, n_k) - rx.T[:, :, None]).reshape(3, -1), col, axis=1)  # (3, N)
        r_eq = np.sqrt(v_c[0] * v_c[0] + v_c[1] * v_c[1] + v_c[2] * v_c[2])
        v_c /= np.where(r_eq > 0, r_eq, 1.0)
        u_eq = np.ascontiguousarray(v_c.T)
        good = np.zeros(len(jj), dtype=bool)
        if len(jj):
            hits = scene.cast(rx_e, u_eq)
            good = _on_plane(hits, refl, jj, r_eq, r_eq)
        g = np.flatnonzero(good)
        if len(g):
            g = g[~np.asarray(scene.occluded(np.take(pos_c, k_idx[g], axis=1).T, np.take(q_c, col[g], axis=1).T))]
        if len(g):
            # the rest of the path only for the candidates that passed both checks
            ss, jj, ee, u_eq = si[k_idx[g]], jj[g], ee[g], _rows(u_eq, g)
            q, pos = np.take(q_c, col[g], axis=1).T, np.take(pos_c, k_idx[g], axis=1).T
            # e_img_p[jj, ee] as a flat gather of rows (indexing with two arrays is several times slower)
            nn, e_img = _rows(big_n, jj), np.take(e_img_p.reshape(-1, 3), jj * n_e + ee, axis=0)
            u_sq, _ = _unit(q - pos)
            u_img, r_img = _unit(e_img - pos)
            cos_q = np.abs(_dot(nn, u_sq))
            gam = _copolar(materials, refl.material[jj], cos_q, settings, lam, h, rot, u_eq, nn)
            cos_out = np.clip(_dot(_rows(sc.normal, ss), u_sq), 0.0, 1.0)
            if settings.corner_law == "geometric_mean":
                sig_b = np.sqrt(sig[ss] * _sigma0(materials, sc.material[ss], cos_out))
            else:  # lit from the transmitter, seen from Q
                u_tx, _ = _unit(tx[None, :] - pos)
                sig_b = bistatic_sigma0(materials, sc.material[ss], _rows(sc.normal, ss), u_tx, u_sq,
                                        settings.corner_law)
            abs_gam = np.abs(gam)
            power = (front.tx_power_w * lam**2 * g_t[ss] * _rx_gain(front, ee, u_eq, rot) * sig_b
                     * sc.area_m2[ss] * abs_gam**2 / (FOUR_PI_CUBED * rt[ss] ** 2 * r_img**2 * loss))
            live = np.flatnonzero(power > 0)
            v_e = _rows(v_rx, ee)
            # u . (v mirrored in the plane), v - 2 (v . n) n, without the mirrored (N, 3) rows
            rate = (-vt_vtx[ss] + _dot(u_img, v_e) - 2.0 * _dot(v_e, nn) * _dot(u_img, nn)) / c
            unit_gam = _unit_phase(gam[live], abs_gam[live])
            out.append(dict(element=ee[live], delay_s=((rt[ss] + r_img) / c)[live], delay_rate=rate[live],
                            amplitude=np.sqrt(power[live]) * (unit_gam * phasor[ss[live]]),
                            direction=matmul_rows(_rows(u_eq, live), rot), bounces=np.full(len(live), 2, np.int64),
                            target_class=_class_of(materials, refl.material[jj][live]),
                            object_id=refl.object[jj][live], point=_rows(q, live),
                            is_los=np.zeros(len(live), bool)))
    return out
