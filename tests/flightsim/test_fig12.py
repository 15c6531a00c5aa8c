"""The landing paper's Fig. 12 as a scene (``scenarios/fig12_geometry.toml``), producing its Fig. 14 spectrum
end to end (mesh -> rays -> paths -> beat -> FFT): each peak of the beat spectrum against the bistatic radar
equation for the scene's geometry, and the array separating the returns by direction.

The closed form
---------------
Every surface of the scene is a distributed target (:mod:`radar.propagation`): a patch dA seen at incidence
theta is a point target of cross section sigma0(theta) dA, and receive element e gets

    P = P_t lambda^2 G_t(tx -> s) G_e(e -> s) sigma0(theta) dA / ((4 pi)^3 R_t^2 R_e^2 L)

(:func:`radar.budget.received_power_point_w` with R = sqrt(R_t R_e)) from every patch both antennas see.
The ground-block corner adds the dihedral double bounces: a ground patch scatters diffusely and the block's
wall reflects specularly (or the other way round), image method (the element, or the transmitter, mirrored
in the wall's plane), with the wall's Fresnel |Gamma|^2 and the bistatic sigma0 of the model,
sqrt(sigma0(theta_in) sigma0(theta_out)). The closed form integrates this over plates built from the
scenario's ``[terrain]`` layers by quadrature, with the shadows of the block and the wall worked out
analytically: no ray, no scatterer lattice.

The spectrum
------------
:func:`radar.imaging.range_cube` windows each ramp with a unit-sum Chebyshev window: a tone of power |a|^2
on a bin centre keeps its power (a real IF, sqrt(2) Re, puts half of it on the positive frequency), and a
tone off the bin is weighted by the window's power response K(r - r_k) (``RangeCube.kernel``, which holds
the scalloping). The scatterers' phases are random, so a hovering frame's spectrum is one speckle look (the
power in a bin is exponential about its mean: a frame's peaks fall several dB either side of it). Its
expected power is

    E|X(r)|^2 = g sum_k |a_k|^2 K(r - r_k),      g = 1/2 for a real IF, 1 for I/Q,

except for paths that share a scatterer's phase. The two reciprocal dihedral paths tx -> s -> wall -> e and
tx -> wall -> s -> e of a ground patch s are one path twice when e is the transmit antenna (element 0), so
they add coherently, |2a|^2 instead of 2|a|^2 (backscatter enhancement); for an array element a few
centimetres away their carrier phases differ by 2 pi f_c (tau_A - tau_B) and the pair adds
|a_A|^2 + |a_B|^2 + 2 |a_A a_B| cos(2 pi f_c (tau_A - tau_B) + arg Gamma_A - arg Gamma_B). (The direct and
the double-bounce path of one patch interfere too, but their phase difference turns by a full cycle within
about a wavelength of the corner line: integrated over the ground that term is nearly nil, and left out.)

So a frame's FFT peak can only be compared with the radar equation on average over speckle looks: the fast
tests compare the frame's paths through the window's response with the closed form (what the FFT gives on
average); the slow test averages the FFT spectra of independent scene seeds (the seed fixes the scatterers,
so a seed is a look) and compares their peaks with the closed form, coherent pairs included.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from flightsim import Simulation, load_scenario
from radar.budget import received_power_footprint_w, received_power_point_w
from radar.constants import SPEED_OF_LIGHT_M_S
from radar.imaging import body_to_scene, discrete_returns, range_cube
from radar.propagation import fresnel_coefficients

SCENARIO = Path(__file__).resolve().parents[2] / "scenarios" / "fig12_geometry.toml"
FRAMES_S = 0.2  # frames at t = 0, 0.1, 0.2 s
MAX_RANGE_M = 16.0  # bins kept around the two returns (the window's response is below -80 dB 2.5 m off)
KERNEL_WIDTH_M = 1.25  # -3 dB width of the range response (RangeCube.kernel_width_m: 1.245 m here)
LOOKS = 400  # speckle looks of the slow test: a mean of exponential powers to 5 % (0.2 dB)


# ------------------------------------------------------------------------------------ the scene as plates
@dataclass(frozen=True)
class Plate:
    """A rectangle origin + a u + b v (a in [0, |u|], b in [0, |v|]) with the normal of its lit side."""

    name: str
    origin: np.ndarray
    u: np.ndarray
    v: np.ndarray
    normal: np.ndarray
    material: int

    def side(self, p: np.ndarray) -> np.ndarray:
        """Signed distance of points (..., 3) to the plate's plane, metres."""
        return (p - self.origin) @ self.normal

    def contains(self, q: np.ndarray, tol: float = 1e-9) -> np.ndarray:
        d = q - self.origin
        a = d @ self.u / (self.u @ self.u)
        b = d @ self.v / (self.v @ self.v)
        return (a >= -tol) & (a <= 1 + tol) & (b >= -tol) & (b <= 1 + tol)

    def mirror(self, p: np.ndarray) -> np.ndarray:
        return p - 2.0 * self.side(p)[..., None] * self.normal

    def grid(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        """About n midpoint samples (n, 3) on a square grid and their areas (n,), m^2."""
        lu, lv = np.linalg.norm(self.u), np.linalg.norm(self.v)
        step_m = math.sqrt(lu * lv / n)
        na, nb = max(2, math.ceil(lu / step_m)), max(2, math.ceil(lv / step_m))
        a, b = np.meshgrid((np.arange(na) + 0.5) / na, (np.arange(nb) + 0.5) / nb, indexing="ij")
        pts = self.origin + a.reshape(-1, 1) * self.u + b.reshape(-1, 1) * self.v
        return pts, np.full(len(pts), lu * lv / (na * nb))


def scene_plates(sim: Simulation) -> tuple[Plate, list[Plate]]:
    """The ground and every other plate (box faces, walls) of the scenario's layers, from their fields."""
    ground, plates = None, []
    for layer in sim.cfg.terrain.layers:
        mat = sim.scene.material_id(layer.material)
        if layer.type == "flat":
            sx, sy = (layer.size_m, layer.size_m) if np.isscalar(layer.size_m) else layer.size_m
            cx, cy = layer.center_m
            ground = Plate(layer.name, np.array([cx - sx / 2, cy - sy / 2, layer.height_m]), np.array([sx, 0.0, 0.0]),
                           np.array([0.0, sy, 0.0]), np.array([0.0, 0.0, 1.0]), mat)
        elif layer.type == "boxes":
            for k, b in enumerate(layer.boxes):
                (cx, cy), (sx, sy), z0, z1 = b.center_m, b.size_m, b.base_m, b.height_m
                lo = np.array([cx - sx / 2, cy - sy / 2, z0])
                ex, ey, ez = np.array([sx, 0.0, 0.0]), np.array([0.0, sy, 0.0]), np.array([0.0, 0.0, z1 - z0])
                name = f"{layer.name}{k}"
                plates += [Plate(f"{name}:roof", lo + ez, ex, ey, np.array([0.0, 0.0, 1.0]), mat),
                           Plate(f"{name}:west", lo, ey, ez, np.array([-1.0, 0.0, 0.0]), mat),
                           Plate(f"{name}:east", lo + ex, ey, ez, np.array([1.0, 0.0, 0.0]), mat),
                           Plate(f"{name}:south", lo, ex, ez, np.array([0.0, -1.0, 0.0]), mat),
                           Plate(f"{name}:north", lo + ey, ex, ez, np.array([0.0, 1.0, 0.0]), mat)]
        elif layer.type == "wall":
            assert layer.thickness_m == 0.0, "a wall of one quad"
            a, b = np.array([*layer.start_m, layer.base_m]), np.array([*layer.end_m, layer.base_m])
            along = b - a
            n = np.cross(along, [0.0, 0.0, 1.0])
            plates.append(Plate(layer.name, a, along, np.array([0.0, 0.0, layer.height_m]), n / np.linalg.norm(n), mat))
        else:  # pragma: no cover - the scenario's layer types
            raise AssertionError(f"layer type {layer.type!r} has no plate model here")
    return ground, plates


def occluded(a: np.ndarray, b: np.ndarray, plates: list[Plate]) -> np.ndarray:
    """(n,) bool: the open segment a -> b crosses one of the plates (a handful: looped); a is (3,) or (n, 3),
    b (n, 3)."""
    out = np.zeros(len(b), dtype=bool)
    for p in plates:
        sa, sb = np.broadcast_to(p.side(a), (len(b),)), p.side(b)
        idx = np.flatnonzero(sa * sb < 0)
        if idx.size:
            a_i = a if a.ndim == 1 else a[idx]
            t = sa[idx] / (sa[idx] - sb[idx])
            q = a_i + t[:, None] * (b[idx] - a_i)
            out[idx] |= (t > 1e-9) & (t < 1 - 1e-9) & p.contains(q, 0.0)
    return out


def ground_samples(ground: Plate, tx: np.ndarray, r_max: float, n_theta: int = 300, n_phi: int = 180):
    """Ground patches around the transmitter's foot out to range r_max: a (theta, phi) grid with theta
    spaced as a square (fine at nadir, where a quasi-specular sigma0 peaks). Returns points (n, 3), area (n,)."""
    h = float(ground.side(tx))
    th_max = math.acos(min(1.0, h / r_max))
    x = (np.arange(n_theta) + 0.5) / n_theta
    th, dth = th_max * x**2, 2 * th_max * x / n_theta
    rho, drho = h * np.tan(th), h / np.cos(th) ** 2 * dth
    ph = (np.arange(n_phi) + 0.5) * 2 * math.pi / n_phi
    foot = tx - h * ground.normal
    ring = np.stack([np.cos(ph), np.sin(ph), np.zeros(n_phi)], axis=-1)  # (n_phi, 3)
    pts = foot + (rho[:, None, None] * ring[None]).reshape(-1, 3)
    area = np.repeat(rho * drho * 2 * math.pi / n_phi, n_phi)
    keep = ground.contains(pts)
    return pts[keep], area[keep]


def _unit(v):
    n = np.linalg.norm(v, axis=-1)
    return v / n[..., None], n


# ------------------------------------------------------------------------------------------- closed form
@dataclass
class Terms:
    """Closed-form returns of one element: each a (range_m, power_w) pair of (n,) arrays, one-way range
    (R_t + R_e) / 2. ``dihedral`` counts the two reciprocal paths of a patch apart (their powers summed),
    ``dihedral_coherent`` adds them coherently (what the random-phase average of the FFT holds)."""

    direct: tuple
    dihedral: tuple
    dihedral_coherent: tuple


def closed_form_terms(sim: Simulation, tx: np.ndarray, elements_m: np.ndarray, rot: np.ndarray,
                      elements: list[int], n_plate: int = 8000, r_max_m: float = 13.0) -> list[Terms]:
    """The bistatic radar equation over the scene's plates (module docstring), one Terms per receive element.

    tx : (3,) and elements_m : (k, 3) float, metres, scene frame; elements : their indices in the radar's
    front end (0 the single antenna, 1... the array), for their patterns. Patches out to ``r_max_m``.
    """
    front = sim.mode.front
    lam, loss_db, f_c = front.wavelength_m, sim.mode.receiver.loss_db, front.carrier_hz
    mats = sim.mode.materials
    ground, plates = scene_plates(sim)
    occluders = [ground, *plates]

    def gain(pattern, vec):
        return np.asarray(pattern.gain_direction(vec @ rot), dtype=float)

    def sigma0(mat, cos):
        return mats[mat].sigma0_of(np.arccos(np.clip(cos, 0.0, 1.0)))

    def power(g_t, g_r, rcs, r_t, r_r):
        return received_power_point_w(front.tx_power_w, g_t, g_r, lam, rcs, np.sqrt(r_t * r_r), loss_db)

    def gamma(refl, cos):
        te, tm = fresnel_coefficients(np.abs(cos), mats[refl.material].permittivity)
        return te if sim.setup.settings.polarization == "te" else tm

    def reflection(refl, pts, n, src, cand):
        """Indices (of cand) whose reflection point Q on refl towards src is on it, seen from both ends;
        Q, the unit vector s -> Q and the image of src."""
        img = refl.mirror(src)
        p = pts[cand]
        s_s = refl.side(p)
        q = p + (s_s / (s_s + refl.side(src)))[:, None] * (img - p)
        uq, _ = _unit(q - p)
        ok = refl.contains(q) & (uq @ n > 0)
        ok[ok] = ~occluded(p[ok], q[ok], occluders) & ~occluded(src, q[ok], occluders)
        return cand[ok], q[ok], uq[ok], img

    gp, ga = ground_samples(ground, tx, r_max_m)
    surfaces = [(ground, gp, ga)]
    lit = [p for p in plates if p.side(tx) > 0 and np.all(p.side(elements_m) > 0)]  # sides facing the antennas
    for p in lit:  # out to the ground's r_max: beyond it the window's response at the returns is nil
        pts, area = p.grid(n_plate)
        near = np.linalg.norm(pts - tx, axis=1) <= r_max_m
        surfaces.append((p, pts[near], area[near]))
    out = {e: {"direct": [], "pair": [], "inc": [], "coh": []} for e in elements}
    for plate, pts, area in surfaces:
        n, mat = plate.normal, plate.material
        ut, rt = _unit(pts - tx)
        cos_t = -(ut @ n)
        g_t, sig_t = gain(front.tx_pattern, ut), sigma0(mat, cos_t)
        # a scatterer is a patch the transmitter sees; its direct path and the dihedral path that leaves it
        # towards the element (B) need the element to see it too
        vis_t = ~occluded(tx, pts, occluders)
        # B: tx -> Q -> s -> element (the transmitter mirrored): the reflection does not depend on the element
        refl_b = {}
        for refl in [ground, *lit]:
            if refl is plate:
                continue
            cand = np.flatnonzero(vis_t & (refl.side(pts) > 1e-9))
            idx, q, uq, img = reflection(refl, pts, n, tx, cand)
            u_tq, _ = _unit(q - tx)
            refl_b[refl.name] = (idx, uq, gain(front.tx_pattern, u_tq), np.linalg.norm(img - pts[idx], axis=1),
                                 gamma(refl, uq @ refl.normal))
        for e, el in zip(elements, elements_m, strict=True):
            pat = front.rx_patterns[e]
            ue, re = _unit(pts - el)
            vis_e = vis_t & ~occluded(el, pts, occluders)
            cos_e = -(ue @ n)
            g_e = gain(pat, ue)
            p_d = power(g_t, g_e, sig_t * area, rt, re)
            out[e]["direct"].append(((rt + re)[vis_e] / 2, p_d[vis_e]))
            for refl in [ground, *lit]:
                if refl is plate:
                    continue
                pa, pb = np.zeros(len(pts)), np.zeros(len(pts))
                la, lb = np.zeros(len(pts)), np.zeros(len(pts))
                arg_a, arg_b = np.zeros(len(pts)), np.zeros(len(pts))
                # A: tx -> s -> Q -> element (the element mirrored)
                idx, q, uq, img = reflection(refl, pts, n, el, np.flatnonzero(vis_t & (refl.side(pts) > 1e-9)))
                gam = gamma(refl, uq @ refl.normal)
                r_img = np.linalg.norm(img - pts[idx], axis=1)
                u_eq, _ = _unit(q - el)
                sig = np.sqrt(sig_t[idx] * sigma0(mat, uq @ n))
                pa[idx] = power(g_t[idx], gain(pat, u_eq), sig * area[idx] * np.abs(gam) ** 2, rt[idx], r_img)
                la[idx], arg_a[idx] = rt[idx] + r_img, np.angle(gam)
                # B, the element's leg
                idx, uq, g_tq, r_img, gam = refl_b[refl.name]
                idx_ok = vis_e[idx]
                idx, uq, g_tq, r_img, gam = idx[idx_ok], uq[idx_ok], g_tq[idx_ok], r_img[idx_ok], gam[idx_ok]
                sig = np.sqrt(sigma0(mat, uq @ n) * sigma0(mat, cos_e[idx]))
                pb[idx] = power(g_tq, g_e[idx], sig * area[idx] * np.abs(gam) ** 2, r_img, re[idx])
                lb[idx], arg_b[idx] = r_img + re[idx], np.angle(gam)
                live = (pa > 0) | (pb > 0)
                dphi = 2 * math.pi * f_c * (la - lb) / SPEED_OF_LIGHT_M_S + arg_a - arg_b
                out[e]["pair"].append(np.where(pa >= pb, la, lb)[live] / 2)
                out[e]["inc"].append((pa + pb)[live])
                out[e]["coh"].append((pa + pb + 2 * np.sqrt(pa * pb) * np.cos(dphi))[live])
    cat = np.concatenate
    terms = []
    for e in elements:
        o = out[e]
        direct = (cat([t[0] for t in o["direct"]]), cat([t[1] for t in o["direct"]]))
        r = cat(o["pair"])
        terms.append(Terms(direct, (r, cat(o["inc"])), (r, cat(o["coh"]))))
    return terms


def expected_spectrum(range_axis: np.ndarray, terms, kernel, real_if: bool, step_m: float = 1e-3) -> np.ndarray:
    """g sum_k P_k K(r - r_k) on ``range_axis`` for (range_m, power_w) terms, g = 1/2 (real IF) or 1, W.

    The powers are binned in range (``step_m``) first: the window's response is smooth on that scale."""
    ko, kp = kernel
    r = np.concatenate([t[0] for t in terms])
    p = np.concatenate([t[1] for t in terms])
    lo = range_axis[0] + ko[0]
    nb = math.ceil((range_axis[-1] + ko[-1] - lo) / step_m)
    i = np.floor((r - lo) / step_m).astype(int)
    inside = (i >= 0) & (i < nb)
    hist = np.bincount(i[inside], weights=p[inside], minlength=nb)
    nz = np.flatnonzero(hist)
    centres = lo + (nz + 0.5) * step_m
    k = np.interp(range_axis[:, None] - centres[None, :], ko, kp, left=0.0, right=0.0)
    return (0.5 if real_if else 1.0) * (k @ hist[nz])


def path_spectrum(range_axis: np.ndarray, paths, element: int, kernel, real_if: bool, bounces=None) -> np.ndarray:
    """The frame's paths of one element through the window's power response, each path on its own
    (random phases), W: the FFT's speckle-averaged spectrum but for paths that share a phase."""
    sel = paths.element == element
    if bounces is not None:
        sel &= paths.bounces == bounces
    r = paths.delay_s[sel] * SPEED_OF_LIGHT_M_S / 2
    return expected_spectrum(range_axis, [(r, np.abs(paths.amplitude[sel]) ** 2)], kernel, real_if)


def peak_db(range_axis: np.ndarray, profile: np.ndarray, lo: float, hi: float) -> tuple[float, float]:
    """Range and power (dB) of the largest value in [lo, hi], interpolated (parabola in dB)."""
    idx = np.flatnonzero((range_axis >= lo) & (range_axis <= hi))
    i = idx[np.argmax(profile[idx])]
    l0, l1, l2 = 10 * np.log10(profile[i - 1:i + 2])
    den = l0 - 2 * l1 + l2
    off = float(np.clip(0.5 * (l0 - l2) / den, -0.5, 0.5)) if den < 0 else 0.0
    return float(range_axis[i] + off * (range_axis[1] - range_axis[0])), float(l1 - 0.25 * (l0 - l2) * off)


# ------------------------------------------------------------------------------------------------ frames
@dataclass
class Fig12Frame:
    frame: object
    rot: np.ndarray  # radar frame to scene (true attitude)
    tx: np.ndarray  # transmit antenna, scene frame
    elements: np.ndarray  # (1 + M, 3) receive elements, scene frame
    cube: object  # every element's range cube over the kept bins
    windows: list  # [(name, lo, hi)] range windows of the returns


def _geometry(sim: Simulation, frame) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    s = frame.state
    rot = body_to_scene(s.roll_rad, s.pitch_rad, s.yaw_rad) @ sim.setup.r_mount
    cg = np.asarray(s.position_enu_m, float)
    return rot, cg + rot @ sim.mode.front.tx_position_m, cg + sim.mode.front.rx_positions_m @ rot.T


def return_windows(sim: Simulation, tx: np.ndarray) -> list[tuple[str, float, float]]:
    """Range windows of the two returns from the geometry: the block from half a kernel width short of its
    nearest lit point to its farthest, but 1.6 kernel widths (2 m) short of the ground at most, where the
    ground's response is 40 dB down; the ground from half a kernel width short of its nadir range to one
    kernel width past it."""
    ground, plates = scene_plates(sim)
    h = float(ground.side(tx))
    ranges = np.concatenate([np.linalg.norm(p.grid(20_000)[0] - tx, axis=1)
                             for p in plates if p.name.startswith("block") and p.side(tx) > 0])
    half = 0.5 * KERNEL_WIDTH_M
    return [("block", float(ranges.min()) - half, min(float(ranges.max()), h - 3.2 * half)),
            ("ground", h - half, h + 2 * half)]


@pytest.fixture(scope="module")
def sim():
    # the quadrature takes one Fresnel coefficient per reflection: the scalar TE model (the shipped linear
    # antenna's field through each reflection is checked against closed forms in tests/radar/test_coherent.py)
    return Simulation(load_scenario(SCENARIO, ["radar.polarization=te"]))


@pytest.fixture(scope="module")
def frames(sim):
    out = []
    p = sim.cfg.processing
    for f in sim.frames(duration_s=FRAMES_S):
        rot, tx, el = _geometry(sim, f)
        cube = range_cube(f.beat, sim.mode.fmcw, p.window, p.sidelobe_db, p.oversample, max_range_m=MAX_RANGE_M)
        assert cube.kernel_width_m == pytest.approx(KERNEL_WIDTH_M, abs=0.01)
        out.append(Fig12Frame(f, rot, tx, el, cube, return_windows(sim, tx)))
    return out


@pytest.fixture(scope="module")
def closed_forms(sim, frames):
    """Closed-form terms per frame, {element: Terms}: every element (0 the single antenna, 1... the URA) on
    the first frame, the single antenna on the others (the hover moves the antennas by centimetres)."""
    out = []
    for k, fr in enumerate(frames):
        els = list(range(len(fr.elements))) if k == 0 else [0]
        out.append(dict(zip(els, closed_form_terms(sim, fr.tx, fr.elements[els], fr.rot, els), strict=True)))
    return out


def test_the_ground_quadrature_is_the_footprint_integral(sim, frames):
    """The closed form's ground samples, unshadowed and out to 80 deg, against the extended-target radar
    equation of radar.budget (the same patterns and sigma0 over a level plane): the quadrature holds."""
    fr = frames[0]
    ground, _ = scene_plates(sim)
    h = float(ground.side(fr.tx))
    pts, area = ground_samples(ground, fr.tx, h / math.cos(math.radians(80.0)))
    u, r = _unit(pts - fr.tx)
    front = sim.mode.front
    g = front.tx_pattern.gain_direction(u @ fr.rot) * front.rx_patterns[0].gain_direction(u @ fr.rot)
    sig = sim.mode.materials[ground.material].sigma0_of(np.arccos(np.clip(-u @ ground.normal, 0.0, 1.0)))
    quad = float(np.sum(received_power_point_w(front.tx_power_w, g, 1.0, front.wavelength_m, sig * area, r)))
    ref = float(received_power_footprint_w(front.tx_power_w, front.tx_pattern, front.rx_patterns[0],
                                           front.wavelength_m, sim.mode.materials[ground.material].sigma0, h))
    assert 10 * math.log10(quad / ref) == pytest.approx(0.0, abs=0.01)


def test_the_beat_spectrum_has_the_block_and_the_ground(sim, frames):
    """Element 0's FFT: the block's return in front of the ground's (Fig. 14's NLOS_1 before the LOS)."""
    for fr in frames:
        prof = np.mean(np.abs(fr.cube.spectra[0]) ** 2, axis=0)
        (_, b_lo, b_hi), (_, g_lo, g_hi) = fr.windows
        r_b, p_b = peak_db(fr.cube.range_m, prof, b_lo, b_hi)
        r_g, p_g = peak_db(fr.cube.range_m, prof, g_lo, g_hi)
        floor = 10 * np.log10(np.quantile(prof, 0.2))
        assert p_b - floor > 40 and p_g - floor > 40
        edge = 2 * fr.cube.bin_m  # maxima inside the windows, not on their edges
        assert b_lo + edge < r_b < b_hi - edge and g_lo + edge < r_g < g_hi - edge
        assert p_g > p_b


def test_paths_of_every_element_follow_the_bistatic_radar_equation(sim, frames, closed_forms):
    """The frame's paths through the window's power response against the closed form, per element and
    return: the direct and the dihedral terms each (where they carry 2 % of the peak), and their sum (the
    spectrum the FFT averages to over speckle, but for the coherent pairs)."""
    real_if = sim.mode.fmcw.sampling == "real"
    for fr, cfs in zip(frames, closed_forms, strict=True):
        kern = fr.cube.kernel
        rax = fr.cube.range_m
        rax = rax[(rax > fr.windows[0][1] - 0.2) & (rax < fr.windows[-1][2] + 0.2)]
        for e, cf in cfs.items():
            ours = {b: path_spectrum(rax, fr.frame.paths, e, kern, real_if, b) for b in (1, 2)}
            theirs = {1: expected_spectrum(rax, [cf.direct], kern, real_if),
                      2: expected_spectrum(rax, [cf.dihedral], kern, real_if)}
            for name, lo, hi in fr.windows:
                r_pk, cf_db = peak_db(rax, theirs[1] + theirs[2], lo, hi)
                sim_db = peak_db(rax, ours[1] + ours[2], lo, hi)[1]
                assert sim_db - cf_db == pytest.approx(0.0, abs=0.3), (fr.frame.index, e, name)
                i = int(np.argmin(np.abs(rax - r_pk)))
                for b in (1, 2):
                    if theirs[b][i] > 0.02 * 10 ** (cf_db / 10):
                        assert 10 * np.log10(ours[b][i] / theirs[b][i]) == pytest.approx(0.0, abs=0.3), (name, e, b)


@pytest.mark.slow
def test_speckle_averaged_fft_peaks_within_1_db_of_the_radar_equation(sim, frames, closed_forms):
    """End to end: element 0's FFT spectrum (propagation -> receiver -> range FFT, as the runner does it) at
    the first frame's pose, averaged over independent speckle looks (scene seeds: the seed fixes the
    scatterers; the first look is the shipped frame itself), peaks within 1 dB of the closed form with
    the coherent reciprocal dihedral pairs. One look is fully developed speckle (its power at a fixed bin
    exponential, coefficient of variation 1), which is why a single frame is not held to 1 dB."""
    from radar.channel import receive
    from radar.propagation import Pose, propagate
    from radar.synthesis import total_delays_s

    fr, cf = frames[0], closed_forms[0][0]
    s = fr.frame.state
    pose = Pose(np.asarray(s.position_enu_m, float), fr.rot, np.asarray(s.velocity_enu_m_s, float),
                sim.setup.r_mount.T @ np.asarray(s.body_rates_rad_s, float))
    front = dataclasses.replace(sim.mode.front, rx_patterns=sim.mode.front.rx_patterns[:1],
                                rx_positions_m=sim.mode.front.rx_positions_m[:1])
    fm, p = sim.mode.fmcw, sim.cfg.processing
    rng = np.random.default_rng(2024)
    looks = [np.mean(np.abs(fr.cube.spectra[0]) ** 2, axis=0)]
    for seed in range(1, LOOKS):
        paths = propagate(sim.caster, sim.mode.materials, front, pose, sim.scene.seed + 1000 * seed, sim.setup.settings)
        paths = paths.select(total_delays_s(fm, paths) <= fm.blanking_s)
        x = receive(fm, paths, sim.mode.receiver, rng, n_ramps=sim.setup.ramps)
        cube = range_cube(x, fm, p.window, p.sidelobe_db, p.oversample, max_range_m=MAX_RANGE_M)
        looks.append(np.mean(np.abs(cube.spectra[0]) ** 2, axis=0))
    looks = np.array(looks)
    rax = fr.cube.range_m
    mean = looks.mean(axis=0)
    closed = expected_spectrum(rax, [cf.direct, cf.dihedral_coherent], fr.cube.kernel, fm.sampling == "real")
    for name, lo, hi in fr.windows:
        r_pk, cf_db = peak_db(rax, closed, lo, hi)
        r_sim, sim_db = peak_db(rax, mean, lo, hi)
        assert sim_db - cf_db == pytest.approx(0.0, abs=1.0), name
        assert r_sim == pytest.approx(r_pk, abs=0.25), name
        at = looks[:, int(np.argmin(np.abs(rax - r_pk)))]
        assert at.std() / at.mean() == pytest.approx(1.0, abs=0.25), name


def _angle_deg(a, b) -> float:
    return math.degrees(math.acos(float(np.clip(np.dot(a, b) / np.linalg.norm(a) / np.linalg.norm(b), -1.0, 1.0))))


@pytest.mark.parametrize("method", ["music", "esprit"])
def test_the_array_separates_the_ground_from_the_block(sim, frames, method):
    """The URA's discrete returns (a one-source 2-D DOA on each peak's bin, as the runner reports obstacles):
    the ground's return inside the array altimeter's nadir tolerance, its point on the ground, classified
    ground; the block's outside it, to the east, its point on the block, classified an obstacle."""
    p = sim.cfg.processing
    ground, plates = scene_plates(sim)
    corners = np.concatenate([np.stack([q.origin, q.origin + q.u, q.origin + q.v, q.origin + q.u + q.v])
                              for q in plates if q.name.startswith("block")])
    lo, hi = corners.min(axis=0), corners.max(axis=0)
    down = np.array([0.0, 0.0, -1.0])
    for fr in frames:
        f = fr.frame
        rot_est = body_to_scene(*f.attitude_estimate_rad) @ sim.setup.r_mount
        array_cube = dataclasses.replace(fr.cube, spectra=fr.cube.spectra[1:])
        ret = discrete_returns(array_cube, sim.setup.array, rotation=rot_est, altitude_m=f.estimates["agl_array_m"],
                               position_m=f.extras["antenna"], method=method, max_returns=p.max_obstacles,
                               near_field=p.obstacles_near_field)
        (_, b_lo, b_hi), (_, g_lo, g_hi) = fr.windows
        g = np.flatnonzero((ret.range_m > g_lo) & (ret.range_m < g_hi))
        b = np.flatnonzero((ret.range_m > b_lo) & (ret.range_m < b_hi))
        assert g.size == 1 and b.size == 1, (f.index, ret.range_m)
        pt_g, pt_b = ret.point_scene[g[0]], ret.point_scene[b[0]]
        assert _angle_deg(pt_g - fr.tx, down) < p.nadir_tolerance_deg < _angle_deg(pt_b - fr.tx, down)
        assert abs(float(ground.side(pt_g))) < 0.5 and ret.class_names[g[0]] == "ground"
        assert np.all(pt_b > lo - 0.5) and np.all(pt_b < hi + 0.5), (f.index, pt_b)
        assert ret.class_names[b[0]] == "obstacle"
        assert _angle_deg((pt_b - fr.tx)[:2], [1.0, 0.0]) < 30.0  # the block lies east of the antenna
