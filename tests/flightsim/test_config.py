import pytest
from pydantic import Field

from flightsim.config import StrictModel, apply_overrides, load_toml, parse_override, validate
from flightsim.errors import UserError


class Radar(StrictModel):
    modulation_hz: float = Field(gt=0)
    name: str = "r"


class Top(StrictModel):
    radar: Radar
    seeds: list[int] = [0]


def test_parse_override_reads_toml_values():
    assert parse_override("radar.modulation_hz=300") == (["radar", "modulation_hz"], 300)
    assert parse_override("a.b=true") == (["a", "b"], True)
    assert parse_override('a="x y"') == (["a"], "x y")
    assert parse_override("a=bare") == (["a"], "bare")
    assert parse_override("plan.1.duration_s=2.5") == (["plan", 1, "duration_s"], 2.5)


def test_apply_overrides_on_nested_tables_and_lists():
    data = {"radar": {"modulation_hz": 1.0}, "plan": [{"d": 1}, {"d": 2}]}
    out = apply_overrides(data, ["radar.modulation_hz=300", "plan.1.d=5", "new.key=1"])
    assert out == {"radar": {"modulation_hz": 300}, "plan": [{"d": 1}, {"d": 5}], "new": {"key": 1}}
    assert data["radar"]["modulation_hz"] == 1.0  # the input is not changed
    with pytest.raises(UserError, match="plan.7 is not an item of the list"):
        apply_overrides(data, ["plan.7.d=1"])
    with pytest.raises(UserError, match="field.path=value"):
        apply_overrides(data, ["radar"])


def test_validation_error_names_file_field_value_and_reason():
    with pytest.raises(UserError) as err:
        validate(Top, {"radar": {"modulation_hz": -3}}, "s.toml")
    assert str(err.value) == "s.toml: radar.modulation_hz = -3: Input should be greater than 0"
    with pytest.raises(UserError, match=r"s.toml: radar.modulaton_hz = 3: unknown field \(a typo\?\)"):
        validate(Top, {"radar": {"modulation_hz": 3, "modulaton_hz": 3}}, "s.toml")
    with pytest.raises(UserError, match="s.toml: radar: required field is missing"):
        validate(Top, {}, "s.toml")


def test_load_toml_errors_are_one_line(tmp_path):
    with pytest.raises(UserError, match="no such file"):
        load_toml(tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("a = [1,\n")
    with pytest.raises(UserError, match="bad.toml: not valid TOML"):
        load_toml(bad)
