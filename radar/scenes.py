"""Analytic scenes for tests and figures, and a reference beat signal: they stand in for the ray-traced
propagation.

- :func:`point_scatterer_paths`: direct-backscatter paths from point scatterers to every element, exact
  geometry, a delay rate per path from the array's velocity;
- :func:`plane_scatterer_paths`: random scatterers on a plane below the aircraft (constant sigma0, bistatic
  radar equation), through :func:`point_scatterer_paths`;
- :func:`specular_plane_path`: the specular return of a smooth plane, one path per element from the
  transmitter's mirror image;
- :func:`fig12_paths` (``FIG12_RANGES_M``, ``FIG12_AZEL_DEG``, ``FIG12_SNR_DB``): the landing paper's
  Fig. 12/14 geometry;
- :func:`reference_beat_signal`, a direct sum that agrees with :func:`radar.synthesis.beat_signal` to 1e-9
  and adds multi-look speckle (:func:`speckle_looks`): the beat samples (elements, ramps, samples)
  = (M, R, N), or (M, L R, N) for L looks, look major.

Every scene is a :class:`radar.paths.PathSet` (delays in seconds, amplitudes sqrt(W) at the receiver input,
unit arrival directions). Frames: body FRD (points and directions, the array's positions); scene
East-North-Up (planes, normals, the aircraft's velocity), ``rotation`` the (3, 3) body-to-scene matrix
(:func:`radar.frames.body_to_scene`). Units and signs: docs/conventions.md.
"""

from __future__ import annotations

import numpy as np

from radar.array import ArrayGeometry, direction_from_azel
from radar.constants import SPEED_OF_LIGHT_M_S
from radar.errors import ConfigError
from radar.paths import TARGET_CLASSES, PathSet
from radar.waveform import FMCWParams


def point_scatterer_paths(array: ArrayGeometry, points_body, amplitudes, tx_position_m=None,
                          target_class=None, rng: np.random.Generator | None = None,
                          random_phase: bool = False, velocity_body=None) -> PathSet:
    """Direct-backscatter paths from point scatterers to every element, exact geometry.

    Parameters
    ----------
    array : ArrayGeometry
    points_body : (K, 3) float, metres, body frame
    amplitudes : (K,) complex or (K, M) complex, sqrt(W): amplitude at the receiver input per path
    tx_position_m : (3,) float, transmit antenna position (default the array's phase centre)
    target_class : (K,) int, optional
    rng, random_phase : draw a uniform random phase per scatterer (the same for every element)
    velocity_body : (3,) float, m/s, optional
        The array's velocity over the (fixed) scatterers, body frame: each path then has
        delay_rate = -(u_tx + u_rx) . v / c (u the unit vectors from the antennas to the scatterer), so
        :func:`radar.synthesis.beat_signal` moves the geometry linearly over a frame (a frame of
        T seconds is exact to the second order (v T)^2 / R, e.g. 1 mm for 0.33 m of travel at 100 m).

    Returns
    -------
    PathSet with K * M paths, delay (|x - tx| + |x - p_m|) / c.
    """
    x = np.atleast_2d(np.asarray(points_body, dtype=float))
    k, m = x.shape[0], array.n_elements
    tx = array.phase_centre_m if tx_position_m is None else np.asarray(tx_position_m, dtype=float)
    r_tx = np.linalg.norm(x - tx, axis=1)
    r_rx = np.linalg.norm(x[:, None, :] - array.positions_m[None], axis=-1)  # (K, M)
    amp = np.broadcast_to(np.asarray(amplitudes, dtype=complex).reshape(k, -1), (k, m))
    if random_phase:
        if rng is None:
            raise ConfigError("rng: random_phase needs a numpy.random.Generator")
        amp = amp * np.exp(2j * np.pi * rng.random(k))[:, None]
    dirs = (x[:, None, :] - array.positions_m[None]) / r_rx[..., None]
    tc = np.zeros(k, dtype=np.int64) if target_class is None else np.asarray(target_class, dtype=np.int64)
    rate = np.zeros((k, m))
    if velocity_body is not None:
        v = np.asarray(velocity_body, dtype=float).reshape(3)
        u_tx = (x - tx) / r_tx[:, None]
        rate = -((u_tx @ v)[:, None] + dirs @ v) / SPEED_OF_LIGHT_M_S
    return PathSet(
        n_elements=m,
        element=np.tile(np.arange(m), k),
        delay_s=((r_tx[:, None] + r_rx) / SPEED_OF_LIGHT_M_S).ravel(),
        delay_rate=rate.ravel(),
        amplitude=amp.ravel(),
        direction=dirs.reshape(-1, 3),
        target_class=np.repeat(tc, m),
        point=np.repeat(x, m, axis=0),
    )


def plane_scatterer_paths(array: ArrayGeometry, rotation, altitude_m: float, n_scatterers: int,
                          rng: np.random.Generator, max_off_nadir_rad: float = np.radians(60.0),
                          normal_scene=(0.0, 0.0, 1.0), sigma0: float = 0.1, transmit_power_w: float = 1.0,
                          element_pattern=None, velocity_scene=None) -> PathSet:
    """Random scatterers on a plane below the aircraft with the bistatic radar equation.

    The plane passes through the point ``altitude_m`` straight below the array with upward normal
    ``normal_scene``; scatterers are spread uniformly in area over the part of the plane within
    ``max_off_nadir_rad`` of nadir (seen from the array), each standing for an area dA = area / K with
    radar cross-section sigma0 dA (sigma0 constant, independent of incidence) and a uniform random
    phase. Received power per path P = P_t G_tx G_rx lambda^2 sigma0 dA / ((4 pi)^3 R_tx^2 R_rx^2) with
    both gains from ``element_pattern`` (the transmit antenna, at the phase centre, has the elements'
    pattern) and R_tx = R_rx = R from the phase centre. ``velocity_scene`` (3,) m/s, optional: the
    aircraft's velocity (ENU), which gives every path its delay rate (:func:`point_scatterer_paths`), so
    that a frame synthesized by :func:`radar.synthesis.beat_signal` sees the speckle evolve as it should.
    """
    rot = np.asarray(rotation, dtype=float)
    n = np.asarray(normal_scene, dtype=float)
    n = n / np.linalg.norm(n)
    foot = np.array([0.0, 0.0, -altitude_m])
    # parametrize the plane by its own in-plane axes around the point below
    e1 = np.cross(n, [0.0, 1.0, 0.0])
    e1 = e1 / np.linalg.norm(e1) if np.linalg.norm(e1) > 1e-9 else np.array([1.0, 0.0, 0.0])
    e2 = np.cross(n, e1)
    radius = altitude_m * np.tan(max_off_nadir_rad) * 1.25
    rr = radius * np.sqrt(rng.random(n_scatterers))
    ph = 2 * np.pi * rng.random(n_scatterers)
    pts = foot + (rr * np.cos(ph))[:, None] * e1 + (rr * np.sin(ph))[:, None] * e2
    # keep those within the cone about the vertical
    off = np.arccos(np.clip(-pts[:, 2] / np.linalg.norm(pts, axis=1), -1, 1))
    area = np.pi * radius**2
    pts = pts[off <= max_off_nadir_rad]
    d_a = area / n_scatterers
    body = pts @ rot  # scene -> body (rot is body -> scene)
    lam = array.wavelength_m
    centre = array.phase_centre_m
    r = np.linalg.norm(body - centre, axis=1)
    d = (body - centre) / r[:, None]
    g = np.ones(pts.shape[0]) if element_pattern is None else element_pattern.gain_direction(d)
    # incidence: sigma0 per unit area is taken constant ("constant sigma0")
    power = transmit_power_w * g**2 * lam**2 * sigma0 * d_a / ((4 * np.pi) ** 3 * r**4)
    v_body = None if velocity_scene is None else rot.T @ np.asarray(velocity_scene, dtype=float).reshape(3)
    return point_scatterer_paths(array, body, np.sqrt(power), rng=rng, random_phase=True,
                                 target_class=np.full(pts.shape[0], TARGET_CLASSES.index("ground")),
                                 velocity_body=v_body)


def specular_plane_path(array: ArrayGeometry, rotation, altitude_m: float, normal_scene=(0.0, 0.0, 1.0),
                        reflection_coefficient: complex = 0.5, transmit_power_w: float = 1.0,
                        element_pattern=None) -> PathSet:
    """The specular return of a smooth plane: one path per element from the transmitter's mirror image.

    The plane passes ``altitude_m`` straight below the array with upward normal ``normal_scene``. Its
    mirror image of the transmitter (at the phase centre) is tx' = tx - 2 ((tx - q) . n) n, q a point of
    the plane; the path to element m is |p_m - tx'| long and arrives from the foot of the perpendicular
    (geometrical optics, exact for an infinite plane). Power P_t G_tx G_rx lambda^2 |Gamma|^2 /
    ((4 pi)^2 (2 D)^2), D the distance to the plane, both gains towards the foot.
    """
    rot = np.asarray(rotation, dtype=float)
    n_s = np.asarray(normal_scene, dtype=float)
    n_s = n_s / np.linalg.norm(n_s)
    n_b = rot.T @ n_s
    q_b = rot.T @ np.array([0.0, 0.0, -altitude_m])
    tx = array.phase_centre_m
    dist = float((tx - q_b) @ n_b)
    if dist <= 0:
        raise ConfigError("altitude_m: the array must be above the plane")
    image = tx - 2 * dist * n_b
    r = np.linalg.norm(array.positions_m - image, axis=1)
    foot_dir = -n_b
    g = 1.0 if element_pattern is None else float(element_pattern.gain_direction(foot_dir))
    power = (transmit_power_w * g**2 * array.wavelength_m**2 * abs(reflection_coefficient) ** 2
             / ((4 * np.pi) ** 2 * (2 * dist) ** 2))
    amp = np.sqrt(power) * np.exp(1j * np.angle(reflection_coefficient))
    m = array.n_elements
    return PathSet(
        n_elements=m, element=np.arange(m), delay_s=r / SPEED_OF_LIGHT_M_S, delay_rate=np.zeros(m),
        amplitude=np.full(m, amp), direction=np.tile(foot_dir, (m, 1)),
        target_class=np.zeros(m, dtype=np.int64), point=np.tile(tx - dist * n_b, (m, 1)),
        is_los=np.ones(m, dtype=bool),
    )


#: The landing paper's Fig. 12/14 geometry as used here: LOS ground return straight below at 10 m, NLOS_1
#: and NLOS_2 from obstacles at 2 m and 5 m (Fig. 14's caption), placed off to the side; powers relative
#: to the per-sample noise (dB), the obstacles the stronger, as Fig. 14 shows NLOS_1 dominating.
FIG12_RANGES_M = (10.0, 2.0, 5.0)
FIG12_AZEL_DEG = ((0.0, 90.0), (40.0, 50.0), (-130.0, 65.0))
FIG12_SNR_DB = (10.0, 30.0, 18.0)


def fig12_paths(array: ArrayGeometry, rng: np.random.Generator) -> tuple[PathSet, np.ndarray]:
    """Paths of the Fig. 12 geometry in level flight (body = level frame): returns the PathSet and the
    true directions (3, 3) in the body frame, LOS first. Random phase per path."""
    az, el = np.radians(np.array(FIG12_AZEL_DEG)).T
    dirs = direction_from_azel(az, el)
    pts = array.phase_centre_m + dirs * np.array(FIG12_RANGES_M)[:, None]
    amps = np.sqrt(10 ** (np.array(FIG12_SNR_DB) / 10))
    cls = np.array([TARGET_CLASSES.index("ground"), TARGET_CLASSES.index("building"), TARGET_CLASSES.index("building")])
    return point_scatterer_paths(array, pts, amps, target_class=cls, rng=rng, random_phase=True), dirs


def reference_beat_signal(params: FMCWParams, paths: PathSet, n_ramps: int, noise_power_w: float,
                          rng: np.random.Generator, first_ramp_index: int = 0,
                          look_amplitudes=None) -> np.ndarray:
    """Beat samples of every element over ``n_ramps`` ramps for static paths: (M, R, N), complex for I/Q
    sampling, real otherwise.

    IF = sum_k a_k exp(j 2 pi (f_0 tau_k + s tau_k t - s tau_k^2 / 2)) (t from the ramp start, f_0 and
    s the ramp's start frequency and signed slope); real sampling takes sqrt(2) Re(.) so the variance is
    sum |a_k|^2. Noise: white Gaussian of power ``noise_power_w`` (complex circular for I/Q). The sum
    over paths is a type-1 non-uniform FFT (finufft) per element and ramp (a direct sum when small).
    This is a reference for the imaging chain, independent of :mod:`radar.synthesis`; paths are static
    (delay_rate ignored).

    ``look_amplitudes`` (L, K) complex, optional: L sets of path amplitudes on the same geometry (e.g.
    independent speckle phases, the looks of a multi-look frame); the output is then (M, L R, N), look
    major.
    """
    import finufft

    if not (isinstance(n_ramps, int) and n_ramps >= 1):
        raise ConfigError(f"n_ramps: must be a positive integer, got {n_ramps!r}")
    amps = paths.amplitude[None] if look_amplitudes is None else np.asarray(look_amplitudes, dtype=complex)
    if amps.ndim != 2 or amps.shape[1] != paths.n_paths:
        raise ConfigError(f"look_amplitudes: shape {amps.shape}, expected (looks, {paths.n_paths})")
    n_looks = amps.shape[0]
    m = paths.n_elements
    n = params.n_samples
    t0 = params.blanking_s
    dt = 1.0 / params.sample_rate_hz
    tau = paths.delay_s + params.installation_delay_s
    out = np.zeros((m, n_looks, n_ramps, n), dtype=complex)
    half = n // 2
    for r in range(n_ramps):  # ramps x elements transforms, each over all paths and looks
        idx = first_ramp_index + r
        f0 = params.ramp_start_hz(idx)
        s = params.ramp_slope_hz_per_s(idx)
        phase0 = 2 * np.pi * (f0 * tau + s * tau * t0 - s * tau**2 / 2)
        x = 2 * np.pi * s * tau * dt  # phase advance per sample
        for e in range(m):
            sel = paths.element == e
            if not np.any(sel):
                continue
            xe = np.angle(np.exp(1j * x[sel]))
            c = amps[:, sel] * np.exp(1j * phase0[sel])  # (L, K_e)
            if xe.size * n <= 200_000:
                out[e, :, r] = c @ np.exp(1j * np.outer(xe, np.arange(n)))
                continue
            # sum_k c_k e^{i n x_k}, n = 0..N-1, equals modes n - N/2 of c_k e^{i (N/2) x_k}
            cw = np.ascontiguousarray(c * np.exp(1j * half * xe))
            out[e, :, r] = finufft.nufft1d1(xe, cw, n, eps=1e-12, isign=1, nthreads=1)
    out = out.reshape(m, n_looks * n_ramps, n)
    if params.sampling == "iq":
        noise = (rng.standard_normal(out.shape) + 1j * rng.standard_normal(out.shape)) * np.sqrt(noise_power_w / 2)
        return out + noise
    return np.sqrt(2) * out.real + rng.standard_normal(out.shape) * np.sqrt(noise_power_w)


def speckle_looks(paths: PathSet, n_looks: int, rng: np.random.Generator) -> np.ndarray:
    """(L, K) amplitudes: ``paths.amplitude`` times an independent uniform phase per scatterer and look,
    the same for all elements (paths of one scatterer share its ``point``)."""
    _, scatterer = np.unique(paths.point, axis=0, return_inverse=True)
    scatterer = scatterer.ravel()
    ph = np.exp(2j * np.pi * rng.random((n_looks, int(scatterer.max()) + 1)))
    return paths.amplitude[None] * ph[:, scatterer]


__all__ = [
    "FIG12_AZEL_DEG",
    "FIG12_RANGES_M",
    "FIG12_SNR_DB",
    "fig12_paths",
    "plane_scatterer_paths",
    "point_scatterer_paths",
    "reference_beat_signal",
    "speckle_looks",
    "specular_plane_path",
]
