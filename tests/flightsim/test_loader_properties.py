"""Property: any TOML that parses gives either a valid scenario or one UserError line naming the file and a field,
never another exception (the scenario loader: TOML, --set, schema, names, files, radar, columns, memory)."""

from __future__ import annotations

import copy
import datetime as dt
import re
import tempfile
import tomllib
from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from flightsim.config import dump_toml
from flightsim.errors import UserError
from flightsim.scenario import Scenario, load_scenario

ROOT = Path(__file__).resolve().parents[2]
SHIPPED = sorted((ROOT / "scenarios").glob("*.toml"))
BASES = [tomllib.loads(p.read_text()) for p in SHIPPED]

KEY = st.text(st.sampled_from("abcdefghijklmnopqrstuvwxyz_0123456789"), min_size=1, max_size=12)
SCALAR = st.one_of(
    st.booleans(),
    st.integers(min_value=-(2**63), max_value=2**63 - 1),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0, 1, -1, 0.0, -0.0, 1e300, -1e300, 1e-300, 1e6, 10_000_000, 3, 2.5, 90.0, 1e12]),
    st.text(max_size=20),
    st.sampled_from(["earth", "mars", "flat", "boxes", "hover", "vertical_descent", "landing_paper", "mars_20hz",
                     "agl_single_m", "agl_true_m", "rmse", "false_rate", "none", "ura", "yes", "1024",
                     "/dev/urandom", "../x.obj", "box.obj", "concrete", "os:system"]),
    st.dates(min_value=dt.date(1, 1, 1)),
)
VALUE = st.recursive(SCALAR, lambda inner: st.one_of(st.lists(inner, max_size=4),
                                                      st.dictionaries(KEY, inner, max_size=4)), max_leaves=8)


def _paths(node, prefix=()):
    """Every (path, value) inside a scenario table."""
    yield prefix, node
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _paths(v, (*prefix, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _paths(v, (*prefix, i))


@st.composite
def mutated_scenario(draw):
    """A shipped scenario with a few of its values replaced, keys dropped or unknown keys added."""
    data = copy.deepcopy(draw(st.sampled_from(BASES)))
    for _ in range(draw(st.integers(1, 3))):
        paths = [p for p, _ in _paths(data) if p]
        path = draw(st.sampled_from(paths))
        parent = data
        for part in path[:-1]:
            parent = parent[part]
        action = draw(st.sampled_from(["replace", "replace", "drop", "add"]))
        if action == "drop" and isinstance(parent, dict):
            del parent[path[-1]]
        elif action == "add" and isinstance(parent[path[-1]], dict):
            parent[path[-1]][draw(KEY)] = draw(VALUE)
        else:
            parent[path[-1]] = draw(VALUE)
    return data


def _check(data) -> None:
    try:
        text = dump_toml(data)
        tomllib.loads(text)
    except (UserError, tomllib.TOMLDecodeError, TypeError, ValueError):
        return  # not a TOML document this writer can make: nothing to load
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "s.toml"
        path.write_text(text)
        try:
            sc = load_scenario(path)
        except UserError as err:
            msg = str(err)
            assert "\n" not in msg, msg
            # the file, then a field path (or the top level), then the reason
            assert re.match(rf"{re.escape(str(path))}: (\(top level\)|[A-Za-z_][\w.\-]*)", msg), msg
            return
        assert isinstance(sc, Scenario)


@settings(max_examples=100, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(mutated_scenario())
def test_a_mutated_scenario_loads_or_is_one_user_error_naming_a_field(data):
    _check(data)


@settings(max_examples=50, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(st.dictionaries(st.sampled_from(["simulation", "aircraft", "navigation", "wind", "terrain", "radar",
                                        "processing", "output", "expect", "extra"]) | KEY, VALUE, max_size=6))
def test_any_table_loads_or_is_one_user_error_naming_a_field(data):
    _check(data)
