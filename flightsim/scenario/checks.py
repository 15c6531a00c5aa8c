"""What a scenario needs beyond its schema, checked when it is loaded (``flightsim validate`` and ``flightsim run``
alike), before anything is built: every name resolves (the aircraft, the radar presets, the materials and their
backscatter models), every referenced file opens (the trajectory is read; mesh and height-field files are
opened, and loaded only when the scene is built), the radar is built as a run builds it (its modes, ramps and
frame), the radar can see the ground somewhere on the flight, every ``[expect]`` column is one the run writes,
and the memory the run needs fits the machine (:mod:`flightsim.scenario.resources`).

Every problem is one :class:`UserError` line: ``FILE: field.path = value: reason``.

Paths in a scenario (``aircraft.trajectory_file``, a layer's ``path``) are relative to the scenario file. With
``allow_outside_paths`` false (the command line's default) an absolute path, or one whose ``..`` leaves the
scenario's folder, is refused: a scenario file from elsewhere then reads nothing outside its own folder.
"""

from __future__ import annotations

import difflib
import math
from pathlib import Path

from flightsim.config import toml_literal
from flightsim.errors import UserError
from radar.errors import ConfigError
from terrain.errors import TerrainError

#: a backscatter level in dB beyond these is no surface (10^(dB/10) must stay a finite number)
BACKSCATTER_DB_RANGE = (-100.0, 50.0)

#: a backscatter model's other parameters (Muhleman's k and c, Hagfors's reflectivity and 1 / slope^2)
BACKSCATTER_PARAMETER_MAX = 1e6

OUTSIDE_PATHS_HINT = "pass --allow-outside-paths to read it"


def _q(value) -> str:
    try:
        return toml_literal(value)
    except UserError:
        return repr(value)


def check_scenario(scenario, *, allow_outside_paths: bool = True) -> None:
    """Raise :class:`UserError` for the first thing a run of ``scenario`` (flightsim.scenario.Scenario) would
    refuse, short of building the scene and flying."""
    cfg, src = scenario.config, scenario.source
    _check_aircraft(cfg, src)
    _check_materials(cfg, src)
    _check_files(scenario, allow_outside_paths)
    setup = radar_setup_without_scene(cfg, src, scenario.base_dir)
    _check_range(scenario, setup)
    _check_columns(cfg, setup, src)
    from flightsim.scenario.resources import check_memory

    check_memory(cfg, setup, src, scenario.base_dir)


# --------------------------------------------------------------------------------------------- names
def _check_aircraft(cfg, src: str) -> None:
    from flightsim.fdm.aircraft import AIRCRAFT

    model = cfg.aircraft.model
    spec = AIRCRAFT.get(model)
    if spec is None:
        raise UserError(f"{src}: aircraft.model = {_q(model)}: unknown aircraft; known: {', '.join(AIRCRAFT)}")
    if spec.planet != cfg.simulation.planet:
        raise UserError(f"{src}: aircraft.model = {_q(model)}: flies on {spec.planet}, the scenario is on "
                        f"{cfg.simulation.planet} (simulation.planet)")


def _check_materials(cfg, src: str) -> None:
    from radar.backscatter import sigma0_model
    from terrain.materials import MATERIALS

    lo, hi = BACKSCATTER_DB_RANGE
    for name, m in cfg.terrain.materials.items():
        where = f"{src}: terrain.materials.{name}"
        if m.base not in MATERIALS:
            raise UserError(f"{where}.base = {_q(m.base)}: unknown library material; known: {', '.join(MATERIALS)}")
        if m.backscatter is None:
            continue
        params = dict(m.backscatter)
        model = params.pop("model", None)
        if not isinstance(model, str):
            raise UserError(f"{where}.backscatter: needs model = a sigma0 model's name")
        for key, value in params.items():
            if isinstance(value, str):
                raise UserError(f"{where}.backscatter.{key} = {_q(value)}: must be a number")
            if key.endswith("_db") and not lo <= value <= hi:
                raise UserError(f"{where}.backscatter.{key} = {_q(value)}: must be within {lo:g} to {hi:g} dB")
            if not abs(value) <= BACKSCATTER_PARAMETER_MAX:
                raise UserError(f"{where}.backscatter.{key} = {_q(value)}: must be within "
                                f"+-{BACKSCATTER_PARAMETER_MAX:g}")
        try:
            sigma0_model(model, **params)
        except ConfigError as err:
            raise UserError(f"{where}.backscatter: {err}") from None
    for i, layer in enumerate(cfg.terrain.layers):
        if layer.material is not None and layer.material not in cfg.terrain.materials \
                and layer.material not in MATERIALS:
            known = sorted(set(MATERIALS) | set(cfg.terrain.materials))
            raise UserError(f"{src}: terrain.layers.{i}.material = {_q(layer.material)}: unknown material (neither "
                            f"[terrain.materials] nor the library); known: {', '.join(known)}")


# --------------------------------------------------------------------------------------------- files
def scenario_file(scenario, field: str, value: str, allow_outside_paths: bool) -> Path:
    """The file a scenario field names (relative to the scenario file), checked: inside the scenario's folder
    unless ``allow_outside_paths``, present, a regular file, readable. The error names the field and the path as
    given, never the machine's absolute path."""
    src = scenario.source
    path = Path(scenario.base_dir) / value
    if not allow_outside_paths:
        _inside(src, field, value, scenario.base_dir)
    if not path.exists():
        raise UserError(f"{src}: {field} = {_q(value)}: no such file (relative to the scenario file)")
    if not path.is_file():
        raise UserError(f"{src}: {field} = {_q(value)}: not a regular file")
    try:
        with open(path, "rb") as fh:
            fh.read(1)
    except OSError as err:
        raise UserError(f"{src}: {field} = {_q(value)}: cannot be read ({err.strerror})") from None
    return path


def _inside(src: str, field: str, value: str, base_dir) -> None:
    """Refuse a path that is absolute or whose ``..`` leaves ``base_dir``."""
    base = Path(base_dir)
    if Path(value).is_absolute():
        raise UserError(f"{src}: {field} = {_q(value)}: an absolute path; give it relative to the scenario file, or "
                        f"{OUTSIDE_PATHS_HINT}")
    if not (base / value).resolve().is_relative_to(base.resolve()):
        raise UserError(f"{src}: {field} = {_q(value)}: leaves the scenario's folder; {OUTSIDE_PATHS_HINT}")


def path_fields(data) -> list[tuple[str, str]]:
    """The (field path, value) of every file a scenario's data names (before validation: what is not a path
    string is left to the schema)."""
    out = []
    if not isinstance(data, dict):
        return out
    aircraft = data.get("aircraft")
    if isinstance(aircraft, dict) and isinstance(aircraft.get("trajectory_file"), str):
        out.append(("aircraft.trajectory_file", aircraft["trajectory_file"]))
    intf = data.get("interference")
    sources = intf.get("sources") if isinstance(intf, dict) else None
    for i, source in enumerate(sources if isinstance(sources, list) else ()):
        if isinstance(source, dict) and isinstance(source.get("trajectory_file"), str):
            out.append((f"interference.sources.{i}.trajectory_file", source["trajectory_file"]))
    radar = data.get("radar")
    if isinstance(radar, dict) and isinstance(radar.get("antenna_pattern_file"), str):
        out.append(("radar.antenna_pattern_file", radar["antenna_pattern_file"]))
    terrain = data.get("terrain")
    layers = terrain.get("layers") if isinstance(terrain, dict) else None
    for i, layer in enumerate(layers if isinstance(layers, list) else ()):
        if isinstance(layer, dict) and isinstance(layer.get("path"), str):
            out.append((f"terrain.layers.{i}.path", layer["path"]))
    return out


def check_paths_inside(data, base_dir, src: str) -> None:
    """Refuse the scenario data (a dict, ``--set`` applied) when a file it names is outside ``base_dir``, the
    scenario's folder (what ``allow_outside_paths`` false refuses, without validating the rest)."""
    for field, value in path_fields(data):
        _inside(src, field, value, base_dir)


def _check_files(scenario, allow_outside_paths: bool) -> None:
    from terrain.loaders import MESH_SUFFIXES, RASTER_SUFFIXES

    cfg, src = scenario.config, scenario.source
    for i, layer in enumerate(cfg.terrain.layers):
        if layer.type not in ("mesh_file", "heightfield_file"):
            continue
        field = f"terrain.layers.{i}.path"
        path = scenario_file(scenario, field, layer.path, allow_outside_paths)
        suffixes = MESH_SUFFIXES if layer.type == "mesh_file" else RASTER_SUFFIXES
        if path.suffix.lower() not in suffixes:
            raise UserError(f"{src}: {field} = {_q(layer.path)}: unknown format {path.suffix!r}; expected one of "
                            f"{', '.join(suffixes)}")
    pattern = cfg.radar.antenna_pattern_file
    if pattern is not None:
        scenario_file(scenario, "radar.antenna_pattern_file", pattern, allow_outside_paths)
    traj = cfg.aircraft.trajectory_file
    if traj is not None:
        path = scenario_file(scenario, "aircraft.trajectory_file", traj, allow_outside_paths)
        from flightsim.fdm.trajectory import read_trajectory_csv

        try:
            read_trajectory_csv(path, scene_frame(cfg))
        except UserError as err:
            reason = str(err).removeprefix(f"{path}: ")
            raise UserError(f"{src}: aircraft.trajectory_file = {_q(traj)}: {reason}") from None
    for i, source in enumerate(cfg.interference.sources):
        other = getattr(source, "trajectory_file", None)
        if other is None:
            continue
        field = f"interference.sources.{i}.trajectory_file"
        path = scenario_file(scenario, field, other, allow_outside_paths)
        from flightsim.scenario.interference import read_xyz_csv

        try:
            read_xyz_csv(path)
        except UserError as err:
            reason = str(err).removeprefix(f"{path}: ")
            raise UserError(f"{src}: {field} = {_q(other)}: {reason}") from None


def scene_frame(cfg):
    from flightsim.fdm.planet import EARTH, MARS, SceneFrame

    s = cfg.simulation
    return SceneFrame(MARS if s.planet == "mars" else EARTH, math.radians(s.origin_lat_deg),
                      math.radians(s.origin_lon_deg), s.origin_alt_m)


# --------------------------------------------------------------------------------------------- radar
class _NoScene:
    """Stands for the scene while the radar is built for a check: no materials (they are the scene's)."""

    @staticmethod
    def material_specs() -> dict:
        return {}


def radar_setup_without_scene(cfg, src: str, base_dir=None):
    """The run's radar (flightsim.radar_setup.build_radar_setup, the same code a run builds it with), without
    the scene's radio materials; ``base_dir`` the scenario's folder."""
    from flightsim.radar_setup import build_radar_setup

    try:
        return build_radar_setup(cfg, _NoScene(), None, f"{src}: radar", base_dir)
    except (ConfigError, TerrainError) as err:
        raise UserError(f"{src}: radar: {err}") from None


def _ground_height_m(cfg) -> float | None:
    """The height of the first ground layer where it is given (flat, tilted, fractal: ``height_m``; craters: 0),
    None for a loaded one."""
    from flightsim.scenario.schema import BUILDING_LAYERS

    for layer in cfg.terrain.layers:
        if layer.type in BUILDING_LAYERS:
            continue
        if layer.type in ("flat", "tilted", "fractal"):
            return layer.height_m
        if layer.type == "craters":
            return 0.0
        return None
    return None


def _check_range(scenario, setup) -> None:
    """The radar must be able to measure the ground: its design range (the largest of its modes') beyond its
    minimum-range gate, and beyond the antenna's height above the ground where the flight starts (a radar that
    is switched on beyond its design range would report nothing, and a descent that flies into it is a radar
    designed for a lower height: raise ``max_range_m``)."""
    cfg, src = scenario.config, scenario.source
    reach = max(m.radar.max_range_m for m in setup.modes)
    gate = cfg.processing.single_min_range_m
    if reach <= gate:
        raise UserError(f"{src}: radar.max_range_m = {reach:g}: not beyond processing.single_min_range_m = "
                        f"{gate:g} (every estimate would be invalid)")
    ground = _ground_height_m(cfg)
    if ground is None or cfg.aircraft.initial is None:
        return
    # the antenna sits below the CG by the mount's z (body FRD; level at the start)
    agl = cfg.aircraft.initial.position_enu_m[2] - ground - setup.antenna_offset_body_m[2]
    if agl > reach and cfg.radar.beyond_range != "alias":  # "alias": the aliased echo is what is studied
        raise UserError(f"{src}: radar.max_range_m = {reach:g}: the flight starts {agl:.0f} m above the ground, "
                        "beyond the radar's design range (its estimates would be invalid; radar.beyond_range = "
                        '"alias" lets its echo alias)')


# ------------------------------------------------------------------------------------------- columns
def run_outputs(cfg, setup) -> tuple:
    """The telemetry columns a run of ``cfg`` writes (flightsim.estimators.Output), as the run declares them."""
    from flightsim import estimators as registry
    from flightsim.pipeline import FRAME_OUTPUTS, mode_output

    outs = tuple(o for cls in registry.ESTIMATORS.values() if cls.enabled(setup) or cls.enabled_by_config(cfg)
                 for o in cls.outputs_for(setup))
    extra = (mode_output(m.name for m in setup.modes),) if setup.switching else ()
    return FRAME_OUTPUTS + outs + extra


def _unknown_column(src: str, field: str, name: str, names: set[str], cfg, setup) -> UserError:
    from flightsim import estimators as registry

    for cls in registry.ESTIMATORS.values():
        if cls.flag and name in {o.name for o in cls.outputs}:
            return UserError(f"{src}: {field} = {_q(name)}: written only with processing.{cls.flag} = true")
        if cls.optional and name in {o.name for o in cls.outputs}:
            return UserError(f"{src}: {field} = {_q(name)}: written only with {cls.requires}")
    close = difflib.get_close_matches(name, sorted(names), n=1)
    hint = f"; did you mean {close[0]!r}?" if close else ""
    return UserError(f"{src}: {field} = {_q(name)}: not a telemetry column of this run{hint}")


def _check_columns(cfg, setup, src: str) -> set[str]:
    """Every column ``[expect]`` and the plan's altitude sources read is one the run writes; a baseline
    replaces at least one bound's estimate."""
    from flightsim.flying import RADAR_SOURCES

    outputs = run_outputs(cfg, setup)
    names = {o.name for o in outputs}
    quantity = {o.name: o.quantity for o in outputs}
    e = cfg.expect
    for i, b in enumerate(e.bounds):
        for key in ("estimate", "truth", "where_column"):
            name = getattr(b, key)
            if name is not None and name not in names:
                raise _unknown_column(src, f"expect.bounds.{i}.{key}", name, names, cfg, setup)
    if e.baseline is not None:
        replaced = {"constant_initial_altitude": "agl", "uncorrected_single": "agl", "zero_vertical_speed": "vz"}
        want = replaced[e.baseline]
        if not any(quantity.get(b.estimate) == want for b in e.bounds):
            what = "an altitude (AGL)" if want == "agl" else "a vertical-speed"
            raise UserError(f"{src}: expect.baseline = {_q(e.baseline)}: replaces {what} estimate, and no "
                            "[[expect.bounds]] scores one (the baseline could never fail)")
    if cfg.aircraft.trajectory_file is None:
        for i, seg in enumerate(cfg.aircraft.plan):
            for col in RADAR_SOURCES.get(seg.altitude_source, ()):
                if col not in names:
                    raise UserError(f"{src}: aircraft.plan.{i}.altitude_source = {_q(seg.altitude_source)}: this "
                                    f"run writes no {col} column")
    return names
