"""Scenario files: one-line errors naming file, field, value; overrides; the shipped files validate; the
resolved scenario round-trips; the budget reads a scenario's [radar] table."""

from __future__ import annotations

import json
import tomllib
from pathlib import Path

import pytest

from flightsim.cli import main
from flightsim.errors import UserError
from flightsim.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[2]
SHIPPED = sorted((ROOT / "scenarios").glob("*.toml"))
URBAN = ROOT / "scenarios" / "earth_landing_urban.toml"


def _write(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "s.toml"
    p.write_text(text)
    return p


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
[radar]
preset = "landing_paper"
"""


def test_shipped_scenarios_exist_and_validate():
    names = {p.name for p in SHIPPED}
    assert "earth_landing_urban.toml" in names
    for p in SHIPPED:
        sc = load_scenario(p)
        assert sc.config.expect.bounds, f"{p.name}: no [expect] bounds"
        assert sc.config.expect.baseline is not None, f"{p.name}: no naive baseline"


def test_typo_is_one_line_error_naming_file_and_field(tmp_path):
    p = _write(tmp_path, MINIMAL.replace("duration_s = 1.0", "duraton_s = 1.0"))
    with pytest.raises(UserError) as e:
        load_scenario(p)
    msg = str(e.value)
    assert "\n" not in msg and msg.startswith(str(p)) and "simulation.duraton_s" in msg and "unknown field" in msg


def test_bad_value_names_field_value_and_reason(tmp_path):
    p = _write(tmp_path, MINIMAL.replace('preset = "landing_paper"', 'preset = "landing_paper"\nframe_rate_hz = -3'))
    with pytest.raises(UserError) as e:
        load_scenario(p)
    msg = str(e.value)
    assert "radar.frame_rate_hz = -3" in msg and "greater than 0" in msg and "\n" not in msg


def test_unknown_segment_type_and_planet(tmp_path):
    p = _write(tmp_path, MINIMAL.replace('type = "hover"', 'type = "loop"'))
    with pytest.raises(UserError, match="aircraft.plan.0"):
        load_scenario(p)
    with pytest.raises(UserError, match='simulation.planet = "venus"'):
        load_scenario(_write(tmp_path, MINIMAL), ["simulation.planet=venus"])


def test_set_overrides_apply_and_are_validated(tmp_path):
    p = _write(tmp_path, MINIMAL)
    sc = load_scenario(p, ["simulation.seed=11", "radar.array.nx=4", "aircraft.plan.0.duration_s=2.5"])
    assert sc.config.simulation.seed == 11 and sc.config.radar.array.nx == 4
    assert sc.config.aircraft.plan[0].duration_s == 2.5
    assert sc.config.navigation.attitude_noise_deg == 0.5  # the default attitude estimate error
    with pytest.raises(UserError, match="radar.array.nx"):
        load_scenario(p, ["radar.array.nx=0"])


def test_resolved_toml_round_trips(tmp_path):
    sc = load_scenario(URBAN, ["simulation.seed=3"])
    text = sc.to_toml()
    again = load_scenario(_write(tmp_path, text))
    assert again.hash == sc.hash
    assert tomllib.loads(text)["simulation"]["seed"] == 3


def test_validate_and_schema_commands(capsys, tmp_path):
    assert main(["validate", str(URBAN), "--set", "simulation.seed=2"]) == 0
    assert "ok" in capsys.readouterr().out
    bad = _write(tmp_path, MINIMAL.replace("[radar]", "[radar]\nfoo_hz = 1"))
    assert main(["validate", str(bad)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "radar.foo_hz" in err
    assert main(["schema"]) == 0
    schema = json.loads(capsys.readouterr().out)
    assert {"simulation", "aircraft", "radar", "terrain", "expect"} <= set(schema["properties"])


def test_budget_reads_a_scenario_radar_table(capsys):
    assert main(["budget", "--radar", str(URBAN), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc  # the array/mount/frame keys of a scenario's [radar] do not break the budget


def test_package_exports_the_api():
    import flightsim
    from flightsim.runner import Simulation

    assert flightsim.load_scenario is load_scenario and flightsim.Simulation is Simulation


def test_terrain_layer_keys_keep_their_order_and_size_defaults():
    # the schema (and the resolved scenario) list a layer's keys in this order: name, material, type, its own
    from flightsim.scenario.schema import ScenarioConfig

    defs = ScenarioConfig.model_json_schema()["$defs"]
    assert list(defs["FlatLayer"]["properties"]) == ["name", "material", "type", "size_m", "height_m", "center_m",
                                                     "pixel_m"]
    assert list(defs["TiltedLayer"]["properties"]) == ["name", "material", "type", "size_m", "slope_deg",
                                                       "aspect_deg", "height_m", "center_m", "pixel_m"]
    assert list(defs["WallLayer"]["properties"])[:4] == ["name", "material", "type", "start_m"]
    sizes = {k: defs[k]["properties"]["size_m"]["default"]
             for k in ("FlatLayer", "TiltedLayer", "FractalLayer", "CratersLayer", "CityBlocksLayer")}
    assert sizes == {"FlatLayer": 1000.0, "TiltedLayer": 1000.0, "FractalLayer": 1000.0, "CratersLayer": 2000.0,
                     "CityBlocksLayer": 500.0}
    assert defs["TiltedLayer"]["required"] == ["type", "slope_deg"]
