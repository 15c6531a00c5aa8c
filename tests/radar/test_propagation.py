"""Propagation: ray hits to paths. The physics bars (delays, incoherent power against the
extended-target radar equation, image-method multipath, convergence, frozen speckle)."""

import math
from dataclasses import dataclass

import numpy as np
import pytest

from radar import presets
from radar.antenna import GaussianBeam, IsotropicElement
from radar.backscatter import ConstantSigma0, Hagfors, mars_estimate
from radar.budget import received_power_eq10_w, received_power_footprint_w
from radar.constants import SPEED_OF_LIGHT_M_S as C
from radar.errors import ConfigError
from radar.paths import TARGET_CLASSES
from radar.propagation import (
    DEFAULT_RAYS,
    Pose,
    PropagationSettings,
    RadarFrontEnd,
    RadioMaterial,
    beam_rays,
    complex_permittivity,
    fresnel_coefficients,
    propagate,
)
from terrain import generators as g
from terrain.rays import RayCaster
from terrain.scene import Scene

GROUND = RadioMaterial(ConstantSigma0(-10.0), complex_permittivity(15.0, 0.035, 4.3e9))
CONCRETE = RadioMaterial(ConstantSigma0(-10.0), complex_permittivity(5.24, 0.0462 * 4.3**0.7822, 4.3e9), "building")


def _front(preset_name, rx_positions=None):
    pre = presets.get(preset_name)
    tx, rx = pre.budget.antenna_patterns()
    kw = {} if rx_positions is None else {"rx_positions_m": rx_positions}
    return RadarFrontEnd(pre.fmcw.carrier_hz, pre.budget.tx_power_w, tx, rx, loss_db=pre.budget.feeder_loss_db,
                         **kw), pre


def _flat(h):
    s = Scene(seed=5)
    s.add("ground", g.flat_ground(max(200.0 * h, 2000.0)), "medium_dry_ground")
    return RayCaster(s)


def _power(paths, element=0):
    return float(np.sum(np.abs(paths.amplitude[paths.element == element]) ** 2))


@pytest.mark.parametrize("preset_name", ["landing_paper", "mars_table2"])
@pytest.mark.parametrize("h", [10.0, 100.0, 1000.0, 10_000.0])
def test_incoherent_power_matches_extended_target_integral(preset_name, h):
    front, pre = _front(preset_name)
    sigma0 = ConstantSigma0(-10.0)
    paths = propagate(_flat(h), {0: GROUND.__class__(sigma0, GROUND.permittivity)}, front, Pose([0.0, 0.0, h]), 1)
    tx, rx = pre.budget.antenna_patterns()
    reference = received_power_footprint_w(front.tx_power_w, tx, rx, front.wavelength_m, sigma0, h,
                                           loss_db=pre.budget.feeder_loss_db)
    err_db = 10 * math.log10(_power(paths) / reference)
    assert abs(err_db) < 0.3
    # shortest delay: 2h/c to float64 precision (refined on the hit triangle, foot-point scatterer)
    assert paths.delay_s.min() / (2 * h / C) - 1 == pytest.approx(0.0, abs=1e-9)
    assert paths.is_los.any() and np.all(paths.bounces == 1)


@pytest.mark.parametrize("h", [100.0, 10_000.0])
def test_mars_eq10_closed_form_beside_the_integral(h):
    """Eq. (10)'s footprint (1.33 factor) sits about 1 dB below the Gaussian-beam integral."""
    front, pre = _front("mars_table2")
    sigma0 = ConstantSigma0(-20.0)
    paths = propagate(_flat(h), {0: RadioMaterial(sigma0, GROUND.permittivity)}, front, Pose([0.0, 0.0, h]), 1)
    b = pre.budget
    eq10 = received_power_eq10_w(b.tx_power_w, b.tx_gain, b.rx_gain, front.wavelength_m, 0.01, h, b.beamwidth_rad,
                                 b.feeder_loss_db)
    gap_db = 10 * math.log10(_power(paths) / eq10)
    print(f"h = {h:.0f} m: rays vs eq. (10): {gap_db:+.2f} dB")
    assert gap_db == pytest.approx(1.06, abs=0.3)


def test_tilted_beam_and_table_sigma0_match_the_integral():
    front, pre = _front("mars_table2")
    tilt = math.radians(20.0)
    # pitch the aircraft nose-up by 20 deg: the body-fixed beam looks 20 deg ahead of nadir
    c, s = math.cos(tilt), math.sin(tilt)
    rot = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]]) @ np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    sigma0 = mars_estimate()
    h = 2000.0
    paths = propagate(_flat(h), {0: RadioMaterial(sigma0, GROUND.permittivity)}, front, Pose([0, 0, h], rot), 2)
    tx, rx = pre.budget.antenna_patterns()
    ref = received_power_footprint_w(front.tx_power_w, tx, rx, front.wavelength_m, sigma0, h, tilt_rad=tilt,
                                     loss_db=pre.budget.feeder_loss_db)
    assert abs(10 * math.log10(_power(paths) / ref)) < 0.3


def _city():
    rng = np.random.default_rng(8)
    s = Scene(seed=9)
    ground = g.fractal_heightfield(rng, 400.0, 4.0, hurst=0.8, rms_height_m=0.5)
    s.add("ground", ground.to_mesh(), "medium_dry_ground")
    s.add("city", g.city_blocks(rng, 300.0, ground=ground), "concrete")
    return s


@pytest.fixture(scope="module")
def city():
    s = _city()
    return RayCaster(s), {s.material_id("medium_dry_ground"): GROUND, s.material_id("concrete"): CONCRETE}


@pytest.mark.parametrize("where", ["flat", "city_60m", "city_120m"])
def test_power_converges_when_rays_double(where, city):
    front, _ = _front("landing_paper")
    if where == "flat":
        scene, mats, pose = _flat(50.0), {0: GROUND}, Pose([0.0, 0.0, 50.0])
    elif where == "city_60m":
        (scene, mats), pose = city, Pose([7.0, -3.0, 60.0])
    else:  # the worst pose found over this city: 0.32 dB
        (scene, mats), pose = city, Pose([-50.0, 10.0, 120.0])
    p1 = _power(propagate(scene, mats, front, pose, 3))
    p2 = _power(propagate(scene, mats, front, pose, 3, PropagationSettings(n_rays=2 * DEFAULT_RAYS)))
    assert abs(10 * math.log10(p2 / p1)) < 0.5


def test_same_seed_same_paths_and_frozen_speckle(city):
    scene, mats = city
    front, _ = _front("landing_paper", rx_positions=np.array([[0.0, 0.0, 0.0], [0.0, 0.035, 0.0]]))
    pose = Pose([7.0, -3.0, 60.0])
    a = propagate(scene, mats, front, pose, 3)
    b = propagate(scene, mats, front, pose, 3)
    for name in ("element", "delay_s", "delay_rate", "amplitude", "direction", "bounces", "point", "is_los"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    # hovering: frame after frame the coherent sum (the speckle) is the same number
    frames = [np.sum(propagate(scene, mats, front, pose, 3).amplitude) for _ in range(3)]
    assert frames[0] == frames[1] == frames[2]
    # another scene seed: other scatterers, other speckle, same incoherent power
    other = propagate(scene, mats, front, pose, 4)
    assert np.sum(other.amplitude) != frames[0]
    assert 10 * math.log10(_power(other) / _power(a)) == pytest.approx(0.0, abs=0.2)


def test_scatterers_belong_to_the_terrain():
    """Move the aircraft 2 m sideways: most scatterers keep their exact positions and phases."""
    scene = _flat(100.0)
    front, _ = _front("mars_table2")
    a = propagate(scene, {0: GROUND}, front, Pose([0.0, 0.0, 100.0]), 1)
    b = propagate(scene, {0: GROUND}, front, Pose([2.0, 0.0, 100.0]), 1)
    key_a = {tuple(p): ph for p, ph in zip(a.point.round(9), np.angle(a.amplitude).round(9))}
    shared = [tuple(p) for p in b.point.round(9) if tuple(p) in key_a]
    assert len(shared) > 0.3 * a.n_paths
    phases_b = dict(zip(map(tuple, b.point.round(9)), np.angle(b.amplitude).round(9)))
    assert all(key_a[k] == phases_b[k] for k in shared)


def test_doppler_of_a_descent():
    """Descending at 3 m/s over flat ground: the LOS path closes at 3 m/s, delay rate -2 v / c."""
    front, pre = _front("landing_paper")
    v = 3.0
    paths = propagate(_flat(30.0), {0: GROUND}, front, Pose([0, 0, 30.0], velocity_m_s=[0, 0, -v]), 1)
    k = np.argmin(paths.delay_s)
    assert paths.delay_rate[k] == pytest.approx(-2 * v / C, rel=1e-12, abs=0)
    assert -pre.fmcw.carrier_hz * paths.delay_rate[k] == pytest.approx(2 * v * 4.3e9 / C, rel=1e-12, abs=0)
    # every path closes no faster than the vertical speed allows
    assert np.all(paths.delay_rate >= -2 * v / C * (1 + 1e-12))


def _wall_scene(d_wall):
    s = Scene(seed=2)
    s.add("ground", g.flat_ground(600.0), "medium_dry_ground")
    s.add("wall", g.vertical_wall([d_wall, -100.0], [d_wall, 100.0], 40.0), "concrete")
    return RayCaster(s), {0: GROUND, 1: CONCRETE}


def _mirror(p, axis, at):
    """Points mirrored in the plane where coordinate ``axis`` is ``at`` (the wall x = d, the ground z = 0)."""
    q = np.array(p, dtype=float)
    q[..., axis] = 2 * at - q[..., axis]
    return q


def _through(a, b, axis, at):
    """The point on the line a -> b (extended) where coordinate ``axis`` is ``at``."""
    return a + ((at - a[:, axis]) / (b[:, axis] - a[:, axis]))[:, None] * (b - a)


def _length(*pts):
    return sum(np.linalg.norm(pts[i + 1] - pts[i], axis=-1) for i in range(len(pts) - 1))


def _double_bounce_kinds(t, e, pt, d_wall):
    """For double bounces ending at ``pt`` (last point) from transmitter ``t`` to elements ``e``, off the wall
    x = d_wall and the ground z = 0: each of the four image-method paths' length (4, K) and its diffuse
    scatterer (4, K, 3), the point that stays put while the radar moves (a reflection point moves with it).
    (a) ground scatterer S -> wall reflection -> element: S on the line E' -> Q (E' the element mirrored in
    the wall), |T - S| + |S - E'|; (b) ground reflection -> wall scatterer S = Q -> element, |T'' - S| + |S - E|
    (T'' mirrored in the ground); (c) wall reflection -> ground scatterer S -> element, |T' - S| + |S - E|;
    (d) wall scatterer S -> ground reflection Q -> element, S on the line E'' -> Q, |T - S| + |S - E''|. The
    kinds that cannot end at ``pt`` (a and b off the wall, c and d off the ground) are NaN."""
    on_wall = np.abs(pt[:, 0] - d_wall) < 1e-9
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.stack([_through(_mirror(e, 0, d_wall), pt, 2, 0.0), pt, pt,
                      _through(_mirror(e, 2, 0.0), pt, 0, d_wall)])
        lengths = _kind_lengths(t, e, s, d_wall)
    lengths[:2, ~on_wall] = np.nan
    lengths[2:, on_wall] = np.nan
    return lengths, s


def _kind_lengths(t, e, s, d_wall):
    """(4, K) lengths of the four double-bounce kinds of :func:`_double_bounce_kinds` through the diffuse
    scatterers ``s`` (4, K, 3), from transmitter ``t`` to elements ``e`` (K, 3)."""
    ew, eg = _mirror(e, 0, d_wall), _mirror(e, 2, 0.0)
    return np.stack([_length(t, s[0], ew), _length(_mirror(t, 2, 0.0), s[1], e),
                     _length(_mirror(t, 0, d_wall), s[2], e), _length(t, s[3], eg)])


def test_wall_double_bounce_delays_equal_image_method():
    d_wall, h = 6.0, 12.0
    scene, mats = _wall_scene(d_wall)
    rx = np.array([[0.0, 0.0, 0.0], [0.0, 0.05, 0.0], [0.0, 0.10, 0.0]])  # along body y = east, towards the wall
    front, _ = _front("landing_paper", rx_positions=rx)
    pose = Pose([0.0, 0.0, h], velocity_m_s=[0.5, 0.2, -1.0])
    paths = propagate(scene, mats, front, pose, 1)
    two = paths.bounces == 2
    assert two.sum() > 100
    tx = pose.position_m
    elem = pose.position_m + rx @ pose.body_to_scene.T

    e = elem[paths.element[two]]
    pt = paths.point[two]
    lengths, _ = _double_bounce_kinds(np.broadcast_to(tx, pt.shape), e, pt, d_wall)
    rel = np.abs(paths.delay_s[two] * C / lengths - 1)
    best = np.nanmin(rel, axis=0)
    print(f"double-bounce delay vs image method: max rel error {np.max(best):.1e} over {two.sum()} paths")
    assert np.max(best) < 1e-9
    # all four kinds of double bounce occur
    which = np.nanargmin(rel, axis=0)
    assert np.all(np.bincount(which, minlength=4) > 20)
    delay = paths.delay_s[two]
    # the shortest double bounce is close to the dihedral corner path 2 sqrt(d^2 + h^2)
    assert delay.min() * C == pytest.approx(2 * math.hypot(d_wall, h), rel=0.02, abs=0)
    assert set(np.unique(paths.target_class[two])) == {TARGET_CLASSES.index("ground"),
                                                       TARGET_CLASSES.index("building")}
    assert np.isfinite(paths.delay_rate[two]).all()


def test_wall_double_bounce_delay_rates_are_the_image_paths_derivatives():
    """Each double bounce's delay rate against the central difference of its image-method length while the
    radar moves (velocity and a yaw rate, so the elements' velocities differ), its diffuse scatterer fixed: a
    wrong sign, a velocity left unmirrored or a missing leg is off by the whole closing speed of a leg."""
    d_wall, h = 6.0, 12.0
    scene, mats = _wall_scene(d_wall)
    rx = np.array([[0.0, 0.0, 0.0], [0.0, 0.05, 0.0], [0.0, 0.10, 0.0]])
    front, _ = _front("landing_paper", rx_positions=rx)
    vel, omega = np.array([0.8, 0.3, -1.5]), np.array([0.0, 0.0, 0.4])  # m/s; rad/s about body z
    pose = Pose([0.0, 0.0, h], velocity_m_s=vel, angular_rate_rad_s=omega)
    paths = propagate(scene, mats, front, pose, 1)
    two = paths.bounces == 2
    rot = pose.body_to_scene
    w = rot @ omega
    tx = pose.position_m + rot @ front.tx_position_m
    elem = pose.position_m + rx @ rot.T
    e, pt = elem[paths.element[two]], paths.point[two]
    t = np.broadcast_to(tx, pt.shape)
    lengths, s = _double_bounce_kinds(t, e, pt, d_wall)
    kind = np.nanargmin(np.abs(paths.delay_s[two] * C / lengths - 1), axis=0)
    k = np.arange(len(kind))
    s = s[kind, k]  # each path's own diffuse scatterer

    def moved(p, dt):  # a point of the rigid radar after dt: translation plus the rotation about the CG
        r = p - pose.position_m
        return p + vel * dt + np.cross(w, r) * dt

    def path_length(dt):
        return _kind_lengths(moved(t, dt), moved(e, dt), np.broadcast_to(s, (4, *s.shape)), d_wall)[kind, k]

    dt = 1e-4
    fd = (path_length(dt) - path_length(-dt)) / (2 * dt)  # m/s
    err = np.abs(paths.delay_rate[two] * C - fd)
    print(f"double-bounce delay rate vs image-path derivative: max {err.max():.1e} m/s over {two.sum()} paths, "
          f"rates up to {np.abs(fd).max():.2f} m/s")
    assert np.bincount(kind, minlength=4).min() > 20
    assert np.abs(fd).max() > 1.0
    assert err.max() < 1e-6


def test_fresnel_coefficients():
    eps = 4.0 + 0j
    te, tm = fresnel_coefficients(np.array([1.0]), eps)
    assert te[0] == pytest.approx((1 - 2) / (1 + 2))
    assert tm[0] == pytest.approx(te[0])
    brewster = math.atan(2.0)
    _, tm_b = fresnel_coefficients(np.array([math.cos(brewster)]), eps)
    assert abs(tm_b[0]) < 1e-12
    metal = complex_permittivity(1.0, 1e7, 24e9)
    te_m, tm_m = fresnel_coefficients(np.array([1.0, 0.5]), metal)
    # a good conductor reflects almost everything: 1 - |Gamma| ~ sqrt(8 omega eps0 / sigma) / 2 ~ 5e-4 here
    assert np.allclose(np.abs(te_m), 1.0, atol=2e-3) and np.allclose(np.abs(tm_m), 1.0, atol=2e-3)


def test_specular_near_nadir_path_power_and_no_double_count():
    h = 20.0
    front, _ = _front("landing_paper")
    eps = GROUND.permittivity
    smooth = RadioMaterial(ConstantSigma0(-30.0), eps, near_nadir="specular")
    paths = propagate(_flat(h), {0: smooth}, front, Pose([0.0, 0.0, h]), 1)
    spec = (paths.bounces == 1) & (np.abs(paths.point[:, 0]) < 1e-9) & (np.abs(paths.point[:, 1]) < 1e-9)
    # image method: P_t G_t G_r lambda^2 |Gamma|^2 / ((4 pi)^2 (2h)^2)
    gamma = (1 - np.sqrt(eps)) / (1 + np.sqrt(eps))
    g0 = front.tx_pattern.peak_gain
    lam = front.wavelength_m
    expected = front.tx_power_w * g0 * g0 * lam**2 * abs(gamma) ** 2 / ((4 * math.pi) ** 2 * (2 * h) ** 2)
    powers = np.abs(paths.amplitude[spec]) ** 2
    assert powers.max() == pytest.approx(expected, rel=1e-9, abs=0)
    # a quasi-specular sigma0 carries the near-nadir return itself: no specular path is added
    rough = RadioMaterial(Hagfors(), eps)
    p2 = propagate(_flat(h), {0: rough}, front, Pose([0.0, 0.0, h]), 1)
    assert np.abs(p2.amplitude).max() ** 2 < 0.5 * expected
    with pytest.raises(ConfigError, match="near_nadir"):
        RadioMaterial(Hagfors(), eps, near_nadir="specular")


@dataclass
class _Plane:
    """An analytic infinite ground plane z = 0 implementing the ray protocol (no mesh library)."""

    def cast(self, origins, directions):
        o, d = np.asarray(origins, float), np.asarray(directions, float)
        with np.errstate(divide="ignore", invalid="ignore"):
            t = np.where(d[:, 2] < 0, -o[:, 2] / d[:, 2], np.inf)
        hit = np.isfinite(t) & (t >= 0)
        t = np.where(hit, t, np.inf)
        point = np.where(hit[:, None], o + d * np.where(hit, t, 0)[:, None], np.nan)
        normal = np.where(hit[:, None], [[0.0, 0.0, 1.0]], np.nan)
        ids = np.where(hit, 0, -1)
        return type("Hits", (), dict(distance=t, point=point, normal=normal, triangle=ids, material=ids))

    def occluded(self, origins, targets):
        return np.zeros(len(origins), dtype=bool)


def test_protocol_scene_without_a_mesh_library():
    beam = GaussianBeam(20.0, math.radians(15.0))
    front = RadarFrontEnd(24e9, 0.1, beam, beam)
    h = 50.0
    paths = propagate(_Plane(), {0: GROUND}, front, Pose([0.0, 0.0, h]), 0)
    ref = received_power_footprint_w(0.1, beam, beam, front.wavelength_m, ConstantSigma0(-10.0), h)
    assert abs(10 * math.log10(_power(paths) / ref)) < 0.3
    assert paths.delay_s.min() * C / (2 * h) == pytest.approx(1.0, abs=1e-12)
    assert np.all(paths.object_id == -1)


def test_beam_rays_integrate_the_solid_angle():
    iso = IsotropicElement()
    rays = beam_rays(iso, iso, 4096)
    assert rays.solid_angle_sr.sum() == pytest.approx(2 * math.pi, rel=1e-3, abs=0)
    assert np.allclose(np.linalg.norm(rays.directions, axis=1), 1.0)
    assert np.all(rays.directions[:, 2] >= 0)  # front hemisphere of the nadir antenna (body +z)


def test_bad_input():
    front, _ = _front("landing_paper")
    with pytest.raises(ConfigError, match="materials"):
        propagate(_flat(10.0), {3: GROUND}, front, Pose([0, 0, 10.0]), 0)
    with pytest.raises(ConfigError, match="seed"):
        propagate(_flat(10.0), {0: GROUND}, front, Pose([0, 0, 10.0]), -1)
    with pytest.raises(ConfigError, match="n_rays"):
        PropagationSettings(n_rays=3)
    with pytest.raises(ConfigError, match="rx_patterns"):
        RadarFrontEnd(4.3e9, 0.1, front.tx_pattern, (front.tx_pattern,) * 2, rx_positions_m=np.zeros((3, 3)))


def test_dihedral_double_specular_equals_image_path():
    """Smooth ground and a smooth wall beside the aircraft: tx -> ground -> wall -> rx (and the reverse) by two
    Fresnel reflections, length |T - E''| = 2 sqrt(d^2 + h^2) (E'' the element mirrored in both planes)."""
    d_wall, h = 6.0, 12.0
    s = Scene(seed=2)
    s.add("ground", g.flat_ground(600.0), "medium_dry_ground")
    s.add("wall", g.vertical_wall([d_wall, -100.0], [d_wall, 100.0], 40.0), "concrete")
    eps_g, eps_w = GROUND.permittivity, CONCRETE.permittivity
    mats = {0: RadioMaterial(ConstantSigma0(-30.0), eps_g, near_nadir="specular"),
            1: RadioMaterial(ConstantSigma0(-30.0), eps_w, "building", near_nadir="specular")}
    front, _ = _front("landing_paper")
    pose = Pose([0.0, 0.0, h])
    paths = propagate(RayCaster(s), mats, front, pose, 1)
    corner = (paths.bounces == 2) & (np.abs(paths.point[:, 0] - d_wall) < 1e-9) & (np.abs(paths.point[:, 2]) < 1e-9)
    assert corner.sum() == 2  # ground first and wall first
    expected = 2 * math.hypot(d_wall, h)
    assert np.max(np.abs(paths.delay_s[corner] * C / expected - 1)) < 1e-9
    cos_g, cos_w = h / math.hypot(d_wall, h), d_wall / math.hypot(d_wall, h)
    gg = fresnel_coefficients(np.array([cos_g]), eps_g)[0][0]
    gw = fresnel_coefficients(np.array([cos_w]), eps_w)[0][0]
    gain = front.tx_pattern.gain(math.atan2(d_wall, h))
    friis = front.tx_power_w * gain**2 * front.wavelength_m**2 * abs(gg * gw) ** 2 / ((4 * math.pi) ** 2 * expected**2)
    assert np.abs(paths.amplitude[corner]) ** 2 == pytest.approx([friis, friis], rel=1e-9, abs=0)


def test_stage_benchmark_helper_counts_rays(city):
    from flightsim.bench.kernels import stage_rays_per_second

    scene, mats = city
    front, _ = _front("landing_paper")
    out = stage_rays_per_second(scene, mats, front, Pose([7.0, -3.0, 60.0]), 3,
                                PropagationSettings(n_rays=512), repeats=1)
    assert out["rays"] == out["cast_rays"] + out["occlusion_rays"] > 512
    assert out["rays_per_s"] > 0


def test_radio_material_from_terrain_material_data():
    from terrain.materials import MATERIALS

    m = MATERIALS["concrete"]
    spec = {"itu_abcd": m.itu_abcd, "backscatter": dict(m.backscatter), "near_nadir": m.near_nadir,
            "target_class": m.target_class}
    rm = RadioMaterial.from_spec(spec, 4.3e9)
    assert rm.permittivity == pytest.approx(m.complex_permittivity(4.3e9))
    assert rm.sigma0_of(np.array([0.3]))[0] == pytest.approx(0.1)
    assert rm.target_class == "building"
    with pytest.raises(ConfigError, match="backscatter"):
        RadioMaterial.from_spec({"itu_abcd": (1, 0, 0, 0), "backscatter": {}}, 4.3e9)


def test_per_element_occlusion():
    """Element 1 sits inside a closed box: its occlusion rays are all blocked, element 0 still sees the ground."""
    h = 20.0
    s = Scene(seed=1)
    s.add("ground", g.flat_ground(2000.0), "medium_dry_ground")
    # body y (right) is east = scene +x for a level aircraft heading north
    s.add("hood", g.boxes(np.array([[3.0, 0.0]]), np.array([[1.0, 1.0]]), np.array([h - 0.5]), np.array([1.0])),
          "metal")
    front, _ = _front("mars_table2", rx_positions=np.array([[0.0, 0.0, 0.0], [0.0, 3.0, 0.0]]))
    mats = {0: GROUND, 1: CONCRETE}
    paths = propagate(RayCaster(s), mats, front, Pose([0.0, 0.0, h]), 1, PropagationSettings(max_bounces=1))
    assert np.sum(paths.element == 1) == 0
    assert np.sum(paths.element == 0) > 1000


def test_scene_material_specs_feed_propagation():
    s = Scene(seed=3)
    s.add("ground", g.flat_ground(4000.0), "mars_regolith")
    mats = {i: RadioMaterial.from_spec(spec, 24.15e9) for i, spec in s.material_specs().items()}
    front, pre = _front("mars_table2")
    paths = propagate(RayCaster(s), mats, front, Pose([0.0, 0.0, 300.0]), s.seed)
    tx, rx = pre.budget.antenna_patterns()
    ref = received_power_footprint_w(front.tx_power_w, tx, rx, front.wavelength_m, ConstantSigma0(-10.0), 300.0,
                                     loss_db=pre.budget.feeder_loss_db)
    assert abs(10 * math.log10(_power(paths) / ref)) < 0.3
    assert np.all(paths.object_id == 0)


def test_speckle_is_fully_developed():
    """Over scene seeds, the coherent power |sum a|^2 is exponential with mean sum |a|^2 (Rayleigh speckle):
    mean ratio 1 and coefficient of variation 1, each within 4 standard errors for 300 seeds."""
    scene = _flat(100.0)
    front, _ = _front("mars_table2")
    settings = PropagationSettings(n_rays=256, max_bounces=1)
    ratio = []
    for seed in range(300):
        p = propagate(scene, {0: GROUND}, front, Pose([0.0, 0.0, 100.0]), seed, settings)
        ratio.append(abs(np.sum(p.amplitude)) ** 2 / np.sum(np.abs(p.amplitude) ** 2))
    ratio = np.asarray(ratio)
    se = 1.0 / math.sqrt(len(ratio))
    assert ratio.mean() == pytest.approx(1.0, abs=4 * se)
    assert ratio.std() / ratio.mean() == pytest.approx(1.0, abs=4 * 1.1 * se)
