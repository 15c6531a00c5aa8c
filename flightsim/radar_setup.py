"""The radar of a scenario, built once: its modes (waveform, link budget, receive chain, front end, radio
materials), the mount, the receive array and the ray-stage settings; and the choice of mode frame by frame.

Element 0 of the front end is the single antenna (co-located with the transmitter, the link budget's rx
pattern); elements 1..M are the receive array. With ``[[radar.modes]]`` every mode's radar, receiver and
front end are built here, and :class:`ModeSelector` picks the mode of each frame from the previous frame's
estimate.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from flightsim.errors import UserError
from flightsim.radar_config import RadarConfig, impairments_from_config, radar_from_config
from flightsim.run_state import finite_or_none
from radar.antenna import CosinePowerPattern, two_way_half_angle_rad
from radar.antialias import AntiAliasFilter
from radar.apertures import read_pattern_file
from radar.array import ULA, URA
from radar.dust import DustStorm
from radar.errors import ConfigError
from radar.frames import NED_TO_ENU, body_to_scene
from radar.propagation import PropagationSettings, RadarFrontEnd, RadioMaterial

#: Invalid single-antenna estimates in a row after which a mode-switching radar returns to mode 0.
MODE_LOST_FRAMES = 3


@dataclass(frozen=True)
class RadarMode:
    """One radar mode: the radar, its receive chain, the front end and the radio materials at its carrier, the
    two-way half angle of the truth's cone (``processing.nearest_in_beam_level_db``), and the band it serves
    (below ``below_agl_m``, back up above ``below_agl_m + hysteresis_m``; infinite for mode 0, the [radar]
    table)."""

    name: str
    radar: object
    fmcw: object
    receiver: object
    front: object
    materials: dict
    half_angle_rad: float
    below_agl_m: float = math.inf
    hysteresis_m: float = 0.0
    antialias: object = None  # radar.antialias.AntiAliasFilter when echoes beyond the design range alias
    dust: object = None  # radar.dust.DustStorm on Mars in a storm


@dataclass(frozen=True)
class RadarSetup:
    """Everything per scenario the frames' processing reads. ``modes[0]`` is the [radar] table; more modes
    only with ``[[radar.modes]]`` (``switching``)."""

    modes: tuple[RadarMode, ...]
    switching: bool
    processing: object  # the scenario's [processing]
    caster: object  # the scene's ray caster
    array: object | None  # radar.array geometry of elements 1..M, radar frame
    r_mount: np.ndarray  # (3, 3) radar frame -> body frame
    antenna_offset_body_m: np.ndarray  # (3,) the antenna from the CG, body frame
    beam_half_angle_rad: float  # the -3 dB two-way half angle: the footprint the recording draws
    half_beam_rad: float  # the array's -3 dB half beamwidth, the widest nadir tolerance
    settings: PropagationSettings
    ramps: int
    frame_dt_s: float
    frame_time_s: float  # the longest mode's ramps of one frame
    interference: object = None  # radar.interference.InterferenceModel of [[interference.sources]], or None


def antenna_patterns(cfg, budget, base_dir, where: str):
    """(tx, rx) patterns of a link budget: its own, or ``radar.antenna_pattern_file`` (read relative to
    ``base_dir``, the scenario's folder) with the budget's peak gains. Raises UserError naming the field."""
    name = cfg.radar.antenna_pattern_file
    if name is None:
        return budget.antenna_patterns()
    if cfg.radar.pattern is not None:
        raise UserError(f"{where}.antenna_pattern_file: give pattern or antenna_pattern_file, not both")
    path = Path(base_dir or ".") / name
    try:
        return (read_pattern_file(path, budget.tx_gain_dbi), read_pattern_file(path, budget.rx_gain_dbi))
    except ConfigError as err:
        reason = str(err).removeprefix("pattern_file: ").removeprefix(f"{path.name}: ")
        reason = reason.replace("angles_rad, gains_db:", "rows:").replace("angles_rad:", "off_boresight_deg:")
        raise UserError(f'{where}.antenna_pattern_file = "{name}": {reason}') from None


def build_radar_setup(cfg, scene, caster, where: str, base_dir=None) -> RadarSetup:
    """The radar of ``cfg`` over ``scene``; ``where`` prefixes error messages (the scenario's source);
    ``base_dir`` the scenario's folder, which the files it names are relative to."""
    radar_fields = {k: v for k, v in cfg.radar.model_dump().items() if k in RadarConfig.model_fields}
    radar = radar_from_config(RadarConfig(**radar_fields), where)
    fmcw = radar.fmcw
    budget = radar.budget
    carrier = fmcw.carrier_hz
    materials = {i: RadioMaterial.from_spec(spec, carrier) for i, spec in scene.material_specs().items()}
    rcv = {}
    if cfg.radar.coupling_power_dbm is not None:
        rcv = dict(coupling_range_m=0.0, coupling_power_w=10 ** (cfg.radar.coupling_power_dbm / 10) * 1e-3)
    impairments = impairments_from_config(cfg.radar.receiver)
    if impairments is not None:  # [radar.receiver], in every mode alike
        rcv["impairments"] = impairments
        if (impairments.iq_gain_db or impairments.iq_phase_rad) and fmcw.sampling != "iq":
            raise UserError(f"{where}.receiver.iq_gain_error_db: IQ imbalance needs I/Q sampling "
                            f'(radar.sampling = "iq"), got {fmcw.sampling!r}')
    receiver = radar.receiver(**rcv)
    tx_pat, rx_pat = antenna_patterns(cfg, budget, base_dir, where)
    beam_half_angle_rad = float(two_way_half_angle_rad(tx_pat, rx_pat))  # -3 dB, the footprint drawn
    level = cfg.processing.nearest_in_beam_level_db
    half_angle_rad = min(float(two_way_half_angle_rad(tx_pat, rx_pat, level)), math.pi / 2)
    # mount and array, in the radar frame (body frame rotated by the mount orientation); body_to_scene gives
    # body -> ENU for level-north, the mount rotation is body -> radar relative: strip NED -> ENU
    m = cfg.radar.mount
    r_mount = NED_TO_ENU.T @ body_to_scene(*np.radians(m.orientation_deg))
    antenna_offset_body_m = np.asarray(m.position_m, float)
    tx_radar = r_mount.T @ antenna_offset_body_m
    a = cfg.radar.array
    array = None
    rx_positions = [tx_radar]
    patterns = [rx_pat]
    if a.type != "none":
        elem = CosinePowerPattern.from_beamwidth(math.radians(a.element_beamwidth_deg), a.element_gain_dbi)
        nx, ny = (a.nx, a.ny) if a.type == "ura" else (a.nx, 1)
        if a.type == "ula":
            array = ULA(a.nx, a.spacing_wavelengths, carrier)
        else:
            array = URA(nx, ny, a.spacing_wavelengths, carrier, centre_m=tuple(tx_radar + np.asarray(a.centre_m)))
        rx_positions.extend(array.positions_m)
        patterns.extend([elem] * array.n_elements)
    half_beam_rad = math.radians(30.0)
    if array is not None and a.type == "ura":
        try:
            half_beam_rad = max(array.beamwidth_cut_rad(-3.0) / 2, math.radians(4.0))
        except ConfigError:  # a beam that does not fall to -3 dB within 90 deg keeps 30 deg
            pass
    front = RadarFrontEnd(carrier, budget.tx_power_w, tx_pat, tuple(patterns), np.array(rx_positions), tx_radar, 0.0)
    p = cfg.processing
    settings = PropagationSettings(n_rays=p.n_rays, max_bounces=p.max_bounces, max_reflectors=p.max_reflectors,
                                   polarization=cfg.radar.polarization,
                                   polarization_angle_rad=math.radians(cfg.radar.polarization_angle_deg),
                                   scatterers_on_facets=cfg.radar.scatterers_on_facets,
                                   corner_law=cfg.radar.corner_law,
                                   occlusion=cfg.radar.occlusion)
    ramps = cfg.radar.ramps_per_frame
    if fmcw.shape == "triangle" and ramps % 2:
        raise UserError(f"{where}.ramps_per_frame: a triangle needs an even number of ramps, got {ramps}")
    frame_dt_s = 1.0 / cfg.radar.frame_rate_hz
    frame_time = ramps * fmcw.ramp_duration_s
    if frame_time > frame_dt_s + 1e-12:
        raise UserError(f"{where}.ramps_per_frame: {ramps} ramps last {frame_time:.4g} s, longer than a "
                        f"frame at {cfg.radar.frame_rate_hz} Hz")
    first = RadarMode(cfg.radar.preset or "radar", radar, fmcw, receiver, front, materials, half_angle_rad,
                      antialias=_antialias(cfg, fmcw), dust=_dust(cfg, where))
    modes = (first, *_more_modes(cfg, scene, first, rcv, tx_radar, ramps, frame_dt_s, where, base_dir))
    return RadarSetup(modes, len(modes) > 1, p, caster, array, r_mount, antenna_offset_body_m, beam_half_angle_rad,
                      half_beam_rad, settings, ramps, frame_dt_s,
                      max([frame_time] + [ramps * m.fmcw.ramp_duration_s for m in modes[1:]]))


def _antialias(cfg, fmcw):
    """The IF anti-alias filter of a mode of sweep ``fmcw`` when ``radar.beyond_range`` is "alias", else None."""
    r = cfg.radar
    if r.beyond_range != "alias":
        return None
    return AntiAliasFilter.for_waveform(fmcw, r.antialias_hz, r.antialias_order)


def _dust(cfg, where: str):
    """The dust storm of ``radar.dust_storm`` (None without one); refused off Mars."""
    r = cfg.radar
    if r.dust_storm == "none":
        return None
    if cfg.simulation.planet != "mars":
        raise UserError(f"{where}.dust_storm: a dust storm is a Mars option; this scenario flies on "
                        f"{cfg.simulation.planet}")
    return DustStorm(r.dust_zenith_db, r.dust_top_m)


def _more_modes(cfg, scene, first: RadarMode, rcv: dict, tx_radar, ramps: int, frame_dt_s: float,
                where: str, base_dir=None) -> list[RadarMode]:
    """The modes of ``[[radar.modes]]`` after mode 0, each built once."""
    where = f"{where}.modes"
    if not cfg.radar.modes:
        return []
    if cfg.radar.array.type != "none":
        raise UserError(f'{where}: radar modes switch the single antenna; set radar.array.type = "none" '
                        f"(got {cfg.radar.array.type!r})")
    level = cfg.processing.nearest_in_beam_level_db  # the truth's cone, in every mode alike
    modes = [first]
    for i, m in enumerate(cfg.radar.modes):
        w = f"{where}.{i}"
        if m.below_agl_m >= modes[-1].below_agl_m:
            raise UserError(f"{w}.below_agl_m: list the modes from the highest band down ({m.below_agl_m:g} m "
                            f"after {modes[-1].below_agl_m:g} m)")
        radar = radar_from_config(RadarConfig(**{k: v for k, v in m.model_dump().items()
                                                 if k in RadarConfig.model_fields}), w)
        fm = radar.fmcw
        if fm.shape == "triangle" and ramps % 2:
            raise UserError(f"{w}.shape: a triangle needs an even radar.ramps_per_frame, got {ramps}")
        frame_time = ramps * fm.ramp_duration_s
        if frame_time > frame_dt_s + 1e-12:
            raise UserError(f"{w}.modulation_hz: {ramps} ramps last {frame_time:.4g} s, longer than a "
                            f"frame at {cfg.radar.frame_rate_hz} Hz")
        top = m.below_agl_m + m.hysteresis_m
        if top > radar.max_range_m:
            raise UserError(f"{w}.below_agl_m: the mode serves up to {top:g} m (below_agl_m + hysteresis_m), "
                            f"beyond its design range {radar.max_range_m:.0f} m")
        name = m.name or m.preset or f"mode_{i + 1}"
        if name in [x.name for x in modes]:
            raise UserError(f"{w}.name: {name!r} names two modes; give each mode a name")
        tx_pat, rx_pat = antenna_patterns(cfg, radar.budget, base_dir, where)
        front = RadarFrontEnd(fm.carrier_hz, radar.budget.tx_power_w, tx_pat, (rx_pat,), np.array([tx_radar]),
                              tx_radar, 0.0)
        materials = first.materials if fm.carrier_hz == first.fmcw.carrier_hz else {
            j: RadioMaterial.from_spec(spec, fm.carrier_hz) for j, spec in scene.material_specs().items()}
        modes.append(RadarMode(name, radar, fm, radar.receiver(**rcv), front, materials,
                               min(float(two_way_half_angle_rad(tx_pat, rx_pat, level)), math.pi / 2),
                               m.below_agl_m, m.hysteresis_m, _antialias(cfg, fm), _dust(cfg, where)))
    return modes[1:]


class ModeSelector:
    """The radar mode of each frame of one run, and the switches it made (summary.json's ``radar_modes``).

    The mode follows the single antenna's slant-corrected AGL estimate of the previous frame: the altimeter's
    own measurement, vertical like the thresholds (the raw range reads the slant range); the truth never
    steers it after the start. Frame 0 has no estimate yet, so it takes the mode of the antenna's true AGL,
    standing in for the altitude navigation hands the altimeter at switch-on. An invalid estimate holds the
    mode; after :data:`MODE_LOST_FRAMES` invalid frames in a row the radar goes back to mode 0 (the [radar]
    table, the longest range) to find the ground again.
    """

    def __init__(self, modes: tuple[RadarMode, ...]):
        self.modes = modes
        self.current: int | None = None
        self.lost = 0
        self.switches: list[dict] = []

    def band_for(self, agl_m: float, current: int | None) -> int:
        """The mode serving ``agl_m``: the lowest band whose ``below_agl_m`` it is under; from ``current``,
        down as soon as it is under a lower band's threshold, up only once it is ``hysteresis_m`` above the
        current band's (a noisy estimate at a threshold does not chatter)."""
        modes = self.modes
        if current is None:
            return max([0] + [i for i, m in enumerate(modes) if agl_m < m.below_agl_m])
        m = current
        while m + 1 < len(modes) and agl_m < modes[m + 1].below_agl_m:
            m += 1
        while m > 0 and agl_m >= modes[m].below_agl_m + modes[m].hysteresis_m:
            m -= 1
        return m

    def select(self, k: int, time_s: float, agl_m: float) -> tuple[int, list]:
        """The mode of frame ``k`` at ``time_s`` and its events: ``agl_m`` is the antenna's true AGL at frame 0,
        the previous frame's slant-corrected estimate after."""
        events = []
        if self.current is None:
            new = self.band_for(agl_m if np.isfinite(agl_m) else math.inf, None)
            events.append(("INFO", f"radar mode {self.modes[new].name} at frame 0 (true AGL {agl_m:.0f} m)"))
            self.switches.append({"frame": k, "time_s": float(time_s), "from": None, "to": self.modes[new].name,
                                  "agl_m": finite_or_none(agl_m), "agl_source": "agl_true_m"})
        else:
            if np.isfinite(agl_m):
                self.lost = 0
                new = self.band_for(agl_m, self.current)
            else:
                self.lost += 1
                new = 0 if self.lost >= MODE_LOST_FRAMES else self.current
            if new != self.current:
                old = self.modes[self.current].name
                why = (f"estimated AGL {agl_m:.0f} m" if np.isfinite(agl_m)
                       else f"no AGL estimate for {self.lost} frames")
                events.append(("INFO", f"radar mode {old} -> {self.modes[new].name} at t = {time_s:.2f} s ({why})"))
                self.switches.append({"frame": k, "time_s": float(time_s), "from": old, "to": self.modes[new].name,
                                      "agl_m": finite_or_none(agl_m), "agl_source": "agl_slant_corrected_m"})
        self.current = new
        return new, events
