"""Bad input is one line naming the file and the field, at validation, for `validate` and `run` alike: absurd
values, names that do not resolve, files that do not open, contradictory [expect] bounds, impossible scenes,
coerced types, overrides, paths outside the scenario's folder, sweep task modules, memory a run cannot have."""

from __future__ import annotations

import json
import tomllib
from pathlib import Path

import numpy as np
import pytest

from flightsim.cli import main
from flightsim.errors import UserError
from flightsim.scenario import load_scenario, scenario_from_dict

ROOT = Path(__file__).resolve().parents[2]
URBAN = ROOT / "scenarios" / "earth_landing_urban.toml"

MINIMAL = """
[simulation]
duration_s = 1.0
[aircraft]
model = "earth_quad"
initial = { position_enu_m = [0.0, 0.0, 20.0] }
[[aircraft.plan]]
type = "hover"
duration_s = 5.0
[[terrain.layers]]
type = "flat"
size_m = 200.0
[radar]
preset = "landing_paper"
[[expect.bounds]]
metric = "rmse"
estimate = "agl_single_m"
truth = "agl_true_m"
max = 1.0
"""


def _scenario(tmp_path: Path, text: str = MINIMAL, name: str = "s.toml") -> Path:
    p = tmp_path / name
    p.parent.mkdir(parents=True, exist_ok=True)
    p.write_text(text)
    return p


def _error(path, overrides=(), **kw) -> str:
    with pytest.raises(UserError) as e:
        load_scenario(path, list(overrides), **kw)
    msg = str(e.value)
    assert "\n" not in msg and msg.startswith(str(path)), msg
    return msg


def _cli_error(capsys, argv) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    return err


# --------------------------------------------------------------------------------- absurd finite values
@pytest.mark.parametrize(("override", "field"), [
    ("radar.tx_power_dbm=1e6", "radar.tx_power_dbm = 1000000.0: Input should be less than or equal to 90"),
    ("radar.coupling_power_dbm=1e6", "radar.coupling_power_dbm = 1000000.0: Input should be less than or equal"),
    ("processing.sidelobe_db=1e6", "processing.sidelobe_db = 1000000.0: Input should be less than or equal to 300"),
    ("radar.carrier_hz=1e30", "radar.carrier_hz"),
    ("radar.modulation_hz=1e300", "radar.modulation_hz"),
    ("aircraft.initial.position_enu_m=[0.0,0.0,1e300]", "aircraft.initial.position_enu_m.2 = 1e+300"),
    ("wind.steady_enu_m_s=[1e6,0.0,0.0]", "wind.steady_enu_m_s.0 = 1000000.0: Input should be less than or equal "
                                          "to 150"),
    ('wind.gusts=[{start_s=0.0, magnitude_m_s=1e6, ramp_s=1.0}]', "wind.gusts.0.magnitude_m_s"),
    ("terrain.layers.0.size_m=1e300", "terrain.layers.0.size_m"),
    ("simulation.duration_s=1e300", "simulation.duration_s"),
    ("radar.frame_rate_hz=inf", "radar.frame_rate_hz = inf: Input should be a finite number"),
])
def test_absurd_values_are_bounded(tmp_path, override, field):
    assert field in _error(_scenario(tmp_path), [override])


def test_absurd_backscatter_level_names_the_material(tmp_path):
    text = MINIMAL + ('[terrain.materials.facade]\nbase = "concrete"\n'
                      'backscatter = { model = "constant_gamma", gamma_db = 1e6 }\n')
    msg = _error(_scenario(tmp_path, text))
    assert "terrain.materials.facade.backscatter.gamma_db = 1000000.0: must be within -100 to 50 dB" in msg
    text = MINIMAL + '[terrain.materials.x]\nbase = "concrete"\nbackscatter = { model = "constant", gama_db = 1.0 }\n'
    assert "terrain.materials.x.backscatter: gama_db: not a parameter" in _error(_scenario(tmp_path, text))
    text = MINIMAL + '[terrain.materials.x]\nbase = "concrete"\nbackscatter = { model = "muhleman", k = 1e300 }\n'
    assert "terrain.materials.x.backscatter.k = 1e+300: must be within +-1e+06" in _error(_scenario(tmp_path, text))


def test_a_bound_admits_the_papers_values(tmp_path):
    """Mars presets, 24.15 GHz, tens of dBm, 4.3 GHz with the urban scenario's installation delay."""
    p = _scenario(tmp_path)
    sc = load_scenario(p, ["radar.carrier_hz=24.15e9", "radar.tx_power_dbm=40.0"])
    assert sc.config.radar.carrier_hz == 24.15e9 and sc.config.radar.tx_power_dbm == 40.0
    for name in ("mars_cruise", "mars_descent", "mars_gust_doppler", "earth_landing_urban"):
        load_scenario(ROOT / "scenarios" / f"{name}.toml")


# ------------------------------------------------------------------------------------------- memory
def test_memory_is_estimated_and_refused_with_the_number(tmp_path, monkeypatch):
    from flightsim.scenario import resources

    p = _scenario(tmp_path)
    sc = load_scenario(p)
    from flightsim.scenario.checks import radar_setup_without_scene

    need = resources.estimate_memory(sc.config, radar_setup_without_scene(sc.config, str(p)))
    # 4096 rays x (1 + 9) elements x 2 bounces x 300 B; the IF cube of 10 elements x 2 ramps
    assert need["rays"] == pytest.approx(4096 * 10 * 2 * 300, rel=1e-12, abs=0)
    assert 1e6 < need["if_cube"] < 1e8 and need["meshes"] < 1e4
    monkeypatch.setattr(resources, "machine_memory_bytes", lambda: 16 * 10**9)
    msg = _error(p, ["processing.n_rays=10000000"])
    assert "processing.n_rays = 10000000: the run needs about 60" in msg and "more than this machine's 16 GB" in msg
    msg = _error(p, ['terrain.layers.0={type="fractal", size_m=100000.0, pixel_m=1.0}'])
    assert "terrain.layers (size_m / pixel_m): the run needs about 1.2e+04 GB" in msg


# -------------------------------------------------------------------------------------------- files
def test_trajectory_file_that_is_not_a_text_file(tmp_path):
    text = MINIMAL.replace('[[aircraft.plan]]\ntype = "hover"\nduration_s = 5.0\n', "")
    text = text.replace('initial = { position_enu_m = [0.0, 0.0, 20.0] }', 'trajectory_file = "/dev/urandom"')
    p = _scenario(tmp_path, text)
    assert "aircraft.trajectory_file = \"/dev/urandom\": an absolute path" in _error(p, allow_outside_paths=False)
    assert "not a regular file" in _error(p)  # the library's default allows it; the command line does not
    (tmp_path / "bin.csv").write_bytes(bytes(range(256)) * 4)
    assert "aircraft.trajectory_file = \"bin.csv\": not a text (CSV) file" in _error(
        p, ['aircraft.trajectory_file="bin.csv"'])
    (tmp_path / "short.csv").write_text("time_s,east_m,north_m,up_m,roll_deg,pitch_deg,yaw_deg\n0,0,0,10,0,0,0\n")
    assert "need at least 4 samples" in _error(p, ['aircraft.trajectory_file="short.csv"'])
    assert "no such file (relative to the scenario file)" in _error(p, ['aircraft.trajectory_file="nope.csv"'])


def test_out_under_a_file_is_one_line(tmp_path, capsys):
    (tmp_path / "f").write_text("x")
    err = _cli_error(capsys, ["run", str(_scenario(tmp_path)), "--out", str(tmp_path / "f" / "sub")])
    assert "--out" in err and "exists and is not a directory" in err


@pytest.mark.parametrize(("override", "expected"), [
    ('radar.preset="landing_papr"', "radar.preset: unknown radar 'landing_papr'"),
    ('aircraft.model="earth_qaud"', 'aircraft.model = "earth_qaud": unknown aircraft'),
    ('aircraft.model="mars_airplane"', "flies on mars, the scenario is on earth"),
    ('terrain.layers.0.material="conrete"', 'terrain.layers.0.material = "conrete": unknown material'),
    ('terrain.materials.x={base="stone"}', 'terrain.materials.x.base = "stone": unknown library material'),
    ('terrain.layers.0={type="mesh_file", path="missing.obj"}', 'terrain.layers.0.path = "missing.obj": no such file'),
    ('terrain.layers.0={type="heightfield_file", path="s.toml"}', "unknown format '.toml'"),
    ("radar.ramps_per_frame=3", "radar.ramps_per_frame: a triangle needs an even number of ramps"),
])
def test_validate_resolves_every_name_and_file(tmp_path, capsys, override, expected):
    """What `run` refuses, `validate` refuses, without building the scene."""
    p = _scenario(tmp_path)
    assert expected in _error(p, [override])
    assert expected in _cli_error(capsys, ["validate", str(p), "--set", override])


def test_a_layer_error_at_build_names_the_file_and_the_field(tmp_path):
    from flightsim.runner import Simulation

    np.save(tmp_path / "hf.npy", np.zeros(7))  # one-dimensional: no height field
    p = _scenario(tmp_path, MINIMAL.replace('type = "flat"\nsize_m = 200.0', 'type = "heightfield_file"\n'
                                            'path = "hf.npy"\npixel_m = 1.0'))
    sc = load_scenario(p)  # opened, not read, by validation
    with pytest.raises(UserError) as e:
        Simulation(sc)
    assert str(e.value).startswith(f"{p}: terrain.layers.0: ") and "\n" not in str(e.value)


# ------------------------------------------------------------------------------------------- [expect]
@pytest.mark.parametrize(("bound", "expected"), [
    ('estimate = "agl_foo_m"\ntruth = "agl_true_m"\nmax = 1.0',
     "expect.bounds.1.estimate = \"agl_foo_m\": not a telemetry column of this run; did you mean"),
    ('estimate = "agl_single_m"\ntruth = "agl_ture_m"\nmax = 1.0', "expect.bounds.1.truth = \"agl_ture_m\""),
    ('estimate = "ground_slope_deg"\ntruth = "ground_slope_true_deg"\nmax = 1.0',
     "written only with processing.inclination = true"),
    ('estimate = "agl_single_m"\ntruth = "agl_true_m"', "give max or min (a bound without either always passes)"),
    ('estimate = "agl_single_m"\ntruth = "agl_true_m"\nmin = 5.0\nmax = 1.0', "min = 5 must be below max = 1"),
    ('metric = "false_rate"\nestimate = "agl_single_m"\ntruth = "agl_true_m"\nmax = 0.1',
     "metric false_rate needs tolerance_m"),
    ('estimate = "agl_single_m"\ntruth = "agl_true_m"\nmax = 1.0\ntolerance_m = 2.0',
     "tolerance_m is only for metric false_rate"),
    ('estimate = "agl_single_m"\nmax = 1.0', "metric rmse needs truth"),
    ('metric = "std"\nestimate = "agl_single_m"\ntruth = "agl_true_m"\nmax = 1.0', "metric std scores the estimate "
                                                                                  "alone"),
    ('estimate = "agl_single_m"\ntruth = "agl_true_m"\nmax = -1.0', "rmse is never below it"),
    ('metric = "fraction_valid"\nestimate = "agl_single_m"\nmin = 2.0', "a fraction, never above 1"),
    ('estimate = "agl_single_m"\ntruth = "agl_true_m"\nmax = 1.0\nwhere_min = 2.0', "where_min and where_max need "
                                                                                   "where_column"),
    ('estimate = "agl_single_m"\ntruth = "agl_true_m"\nmax = 1.0\ntime_min_s = 5.0\ntime_max_s = 1.0',
     "time_min_s = 5 is above time_max_s = 1"),
])
def test_expect_bounds_are_checked_at_validation(tmp_path, bound, expected):
    msg = _error(_scenario(tmp_path, MINIMAL + "[[expect.bounds]]\n" + bound + "\n"))
    assert expected in msg and "expect.bounds.1" in msg


def test_baseline_that_replaces_no_bound_is_refused(tmp_path):
    msg = _error(_scenario(tmp_path, MINIMAL + '[expect]\nbaseline = "zero_vertical_speed"\n'))
    assert 'expect.baseline = "zero_vertical_speed": replaces a vertical-speed estimate' in msg


# ------------------------------------------------------------------------------------ impossible scenes
@pytest.mark.parametrize(("layer", "expected"), [
    ("{ center_m = [0.0, 0.0], size_m = [-5.0, 5.0], height_m = 10.0 }", "boxes.0.size_m.0 = -5.0: Input should "
                                                                           "be greater than 0"),
    ("{ center_m = [0.0, 0.0], size_m = [0.0, 5.0], height_m = 10.0 }", "boxes.0.size_m.0 = 0.0"),
    ("{ center_m = [0.0, 0.0], size_m = [5.0, 5.0], height_m = 0.0 }", "boxes.0.height_m = 0.0"),
    ("{ center_m = [0.0, 0.0], size_m = [5.0, 5.0], height_m = 10.0, base_m = 12.0 }",
     "terrain.layers.1.boxes.0: base_m = 12 must be below height_m = 10 (the top)"),
])
def test_impossible_buildings(tmp_path, layer, expected):
    text = MINIMAL + f'[[terrain.layers]]\ntype = "boxes"\nboxes = [{layer}]\n'
    assert expected in _error(_scenario(tmp_path, text))


def test_a_radar_that_cannot_see_the_ground_is_refused(tmp_path):
    p = _scenario(tmp_path)
    msg = _error(p, ["radar.max_range_m=1.0"])
    assert "radar.max_range_m = 1: the flight starts 20 m above the ground, beyond the radar's design range" in msg
    assert "the flight starts 100 m above" in _error(URBAN, ["radar.max_range_m=1.0"])  # a descent too
    assert "not beyond processing.single_min_range_m" in _error(p, ["radar.max_range_m=0.2"])
    assert load_scenario(p, ["radar.max_range_m=25.0"]).config.radar.max_range_m == 25.0


def test_wall_and_crater_contradictions(tmp_path):
    text = MINIMAL + '[[terrain.layers]]\ntype = "wall"\nstart_m = [1.0, 1.0]\nend_m = [1.0, 1.0]\nheight_m = 3.0\n'
    assert "start_m and end_m must differ" in _error(_scenario(tmp_path, text))
    p = _scenario(tmp_path)
    assert "d_min_m = 50 must be below d_max_m = 40" in _error(
        p, ['terrain.layers.0={type="craters", size_m=200.0, d_min_m=50.0, d_max_m=40.0}'])


# ---------------------------------------------------------------------------------------- strict types
@pytest.mark.parametrize(("override", "expected"), [
    ('terrain.include_buildings="yes"', 'terrain.include_buildings = "yes": Input should be a valid boolean'),
    ("simulation.seed=true", "simulation.seed = true: Input should be a valid integer"),
    ('radar.samples_per_ramp="1024"', 'radar.samples_per_ramp = "1024": Input should be a valid integer'),
    ("radar.array.nx=3.0", "radar.array.nx = 3.0: Input should be a valid integer"),
    ("processing.obstacles=1", "processing.obstacles = 1: Input should be a valid boolean"),
    ('simulation.duration_s="2"', 'simulation.duration_s = "2": Input should be a valid number'),
    ("simulation.name=3", "simulation.name = 3: Input should be a valid string"),
    ('processing.tracker.coast_s="1"', "processing.tracker.coast_s"),
])
def test_types_are_strict_in_every_table(tmp_path, override, expected):
    assert expected in _error(_scenario(tmp_path), [override])


def test_an_integer_is_a_float(tmp_path):
    sc = load_scenario(_scenario(tmp_path), ["simulation.duration_s=2", "aircraft.initial.position_enu_m=[0, 0, 20]"])
    assert sc.config.simulation.duration_s == 2.0 and sc.config.aircraft.initial.position_enu_m == (0.0, 0.0, 20.0)


# --------------------------------------------------------------------------------------------- overrides
def test_set_of_a_table_to_a_value_is_refused_by_validate_and_run_alike(tmp_path, capsys):
    p = _scenario(tmp_path)
    args = ["--set", "simulation=3", "--duration", "2"]
    v = _cli_error(capsys, ["validate", str(p), *args])
    r = _cli_error(capsys, ["run", str(p), "--out", str(tmp_path / "out"), *args])
    assert "simulation is 3, not a table" in v and v.split("error:")[1] == r.split("error:")[1]
    assert not (tmp_path / "out").exists()


def test_validate_takes_run_seed_and_duration(tmp_path, capsys):
    p = _scenario(tmp_path)
    assert main(["validate", str(p), "--seed", "4", "--duration", "0.5"]) == 0
    assert "ok" in capsys.readouterr().out
    assert "simulation.seed = -1" in _cli_error(capsys, ["validate", str(p), "--set", "simulation.seed=-1"])


# ------------------------------------------------------------------------------------------------ paths
def _with_mesh(tmp_path: Path, path: str, folder: str = "scen") -> Path:
    import trimesh

    (tmp_path / folder).mkdir(exist_ok=True)
    trimesh.creation.box((2.0, 2.0, 2.0)).export(tmp_path / "box.obj")
    trimesh.creation.box((2.0, 2.0, 2.0)).export(tmp_path / folder / "box.obj")
    return _scenario(tmp_path, MINIMAL + f'[[terrain.layers]]\ntype = "mesh_file"\npath = "{path}"\n',
                     f"{folder}/s.toml")


def test_scenario_paths_resolve_relative_to_the_scenario_file(tmp_path, monkeypatch):
    p = _with_mesh(tmp_path, "box.obj")
    monkeypatch.chdir(tmp_path.parent)  # anywhere else
    sc = load_scenario(p.relative_to(tmp_path.parent), allow_outside_paths=False)
    assert sc.config.terrain.layers[1].path == "box.obj"


def test_absolute_paths_and_escapes_need_allow_outside_paths(tmp_path, capsys):
    up = _with_mesh(tmp_path, "../box.obj")
    assert "leaves the scenario's folder; pass --allow-outside-paths" in _error(up, allow_outside_paths=False)
    absolute = _with_mesh(tmp_path, str(tmp_path / "box.obj"), "scen2")
    assert "an absolute path" in _error(absolute, allow_outside_paths=False)
    assert "--allow-outside-paths" in _cli_error(capsys, ["validate", str(up)])
    assert main(["validate", str(up), "--allow-outside-paths"]) == 0
    assert main(["validate", str(absolute), "--allow-outside-paths"]) == 0


# ------------------------------------------------------------------------------------------------ sweeps
def test_sweep_task_modules_outside_the_allow_list_are_refused_before_import(tmp_path, capsys):
    from flightsim.sweep import load_sweep

    p = tmp_path / "evil.toml"
    p.write_text('[sweep]\nname = "x"\ntask = "os:system"\n')
    err = _cli_error(capsys, ["sweep", str(p), "--out", str(tmp_path / "o"), "--workers", "0"])
    assert "sweep.task = 'os:system': would import and run module 'os'" in err and "--allow-task-modules" in err
    p.write_text('[sweep]\nname = "x"\ntask = "no_such_module_xyz:f"\n')
    with pytest.raises(UserError, match="not in the allow-list"):  # refused before any import is tried
        load_sweep(p)
    with pytest.raises(UserError, match="cannot be imported"):
        load_sweep(p, allow_task_modules=True)
    p.write_text('[sweep]\nname = "x"\ntask = "flightsim.studies:beat_snr"\n')
    assert load_sweep(p).task == "flightsim.studies:beat_snr"


def test_sweep_base_outside_needs_allow_outside_paths_and_outputs_are_relative(tmp_path):
    from flightsim.sweep import load_sweep
    from flightsim.sweep.store import _prepare_out_dir

    (tmp_path / "a" / "b").mkdir(parents=True)
    _scenario(tmp_path, name="far.toml")
    sweep_file = tmp_path / "a" / "b" / "sw.toml"
    sweep_file.write_text('[sweep]\nname = "x"\nbase = "../../far.toml"\n')
    with pytest.raises(UserError, match="outside the sweep file's folder and the one above it"):
        load_sweep(sweep_file, allow_outside_paths=False)
    sweep = load_sweep(sweep_file, allow_outside_paths=True)
    out = tmp_path / "a" / "out"
    _prepare_out_dir(out, sweep, [], False)
    resolved = tomllib.loads((out / "sweep.resolved.toml").read_text())
    assert resolved["sweep"]["base"] == "../../far.toml"
    assert str(tmp_path) not in (out / "sweep.resolved.toml").read_text() + (out / "sweep.json").read_text()
    again = load_sweep(out / "sweep.resolved.toml")
    assert again.spec_hash == sweep.spec_hash and again.base == sweep.base


def test_error_strings_of_a_sweep_run_carry_relative_paths(tmp_path):
    from flightsim.sweep.tasks import execute_run

    base = _scenario(tmp_path)
    out = tmp_path / "sweep_out"
    from flightsim.sweep.plan import Run

    run = Run(run_id=0, point_id=0, repeat=0, seed=1, overrides={"radar.tx_power_dbm": 1e6}).to_dict()
    row = execute_run("scenario", str(base.resolve()), run, str(out), limit_threads=False)
    assert row["status"] == "error" and "radar.tx_power_dbm" in row["error"]
    assert str(tmp_path) not in row["error"] and "../s.toml" in row["error"]


def test_shipped_scenarios_and_sweeps_validate_as_the_command_line_reads_them(capsys):
    files = sorted((ROOT / "scenarios").glob("*.toml"))
    assert main(["validate", *map(str, files)]) == 0
    assert capsys.readouterr().out.count(": ok (") == len(files)
    from flightsim.sweep import load_sweep

    for p in sorted((ROOT / "scenarios" / "sweeps").glob("*.toml")):
        assert load_sweep(p, allow_outside_paths=False).name == p.stem


def test_scenario_from_dict_is_checked_too():
    data = tomllib.loads(MINIMAL)
    data["radar"]["tx_power_dbm"] = 1e6
    with pytest.raises(UserError, match="<dict>: radar.tx_power_dbm"):
        scenario_from_dict(data)
    with pytest.raises(UserError, match="a scenario is a table"):
        scenario_from_dict(json.loads("[1]"))


def test_a_sweep_refuses_a_base_scenario_reading_outside_its_folder(tmp_path):
    from flightsim.sweep import load_sweep

    _with_mesh(tmp_path, "../box.obj")  # scen/s.toml reads box.obj beside scen/
    sweep_file = tmp_path / "scen" / "sw.toml"
    sweep_file.write_text('[sweep]\nname = "x"\nbase = "s.toml"\n[[sweep.parameter]]\nfield = "simulation.seed"\n'
                          "values = [1, 2]\n")
    with pytest.raises(UserError, match=r"terrain\.layers\.1\.path = \"\.\./box\.obj\": leaves the scenario's folder"):
        load_sweep(sweep_file, allow_outside_paths=False)
    assert load_sweep(sweep_file).name == "x"


def test_a_scenario_that_is_no_regular_file(capsys):
    assert "/dev/nul: no such file" in _cli_error(capsys, ["validate", "/dev/nul"])
    assert "/dev/urandom: not a regular file" in _cli_error(capsys, ["validate", "/dev/urandom"])
