"""Every shipped scenario's telemetry, short, against the values recorded in ``data/golden_telemetry.json``.

The frame pipeline may be rearranged (stages, estimators, sinks) but what it computes may not change: each
shipped scenario is flown for a few frames and every telemetry column (its values, units and order) is
compared with the recording. Floats are compared to a relative 1e-8: the same code on another CPU rounds
numpy's transcendental functions differently in the last digits, and the single antenna's Doppler (a small
difference of two large beat frequencies) carries a last-digit change of the geometry to about 1.5e-9 (the
body-to-scene rotation computed in closed form since the values were recorded). ``FLIGHTSIM_GOLDEN_EXACT=1``
asks for the values bit for bit, as on the machine that recorded them. The summary's RMSE block is compared
alike. An invalid value compares equal as null or NaN (the telemetry writes null; older recordings hold NaN).

Regenerate (only for a change that means to alter the physics, said so in its commit):
``python -m tests.flightsim.test_golden``. To check a refactoring bit for bit on one's own machine, record
before it into a file of one's own (``python -m tests.flightsim.test_golden --out /some/file.json``) and run
the test with ``FLIGHTSIM_GOLDEN=/some/file.json FLIGHTSIM_GOLDEN_EXACT=1`` after it.
"""

from __future__ import annotations

import json
import math
import os
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
GOLDEN = Path(os.environ.get("FLIGHTSIM_GOLDEN") or Path(__file__).resolve().parent / "data" / "golden_telemetry.json")

#: scenario -> overrides: a few frames of each, every estimator and option the scenario turns on still run
SHORT = {
    "earth_landing_urban.toml": ["simulation.duration_s=2.0", "radar.frame_rate_hz=4.0", "processing.n_rays=2048"],
    "tilted_ground.toml": ["simulation.duration_s=1.5", "radar.frame_rate_hz=4.0", "processing.n_rays=2048"],
    "fig12_geometry.toml": ["simulation.duration_s=1.0", "processing.n_rays=4096"],
    "mars_cruise.toml": ["simulation.duration_s=6.0"],
    "mars_descent.toml": ["aircraft.initial.position_enu_m=[-20000.0,0.0,2530.0]", "simulation.duration_s=8.0"],
    "mars_gust_doppler.toml": ["simulation.duration_s=4.0"],
    "earth_approach_hills.toml": ["simulation.duration_s=2.0", "radar.frame_rate_hz=4.0", "processing.n_rays=2048"],
    "two_uav_altimeters.toml": ["simulation.duration_s=1.0", "processing.n_rays=2048"],
    "earth_approach_5g.toml": ["simulation.duration_s=2.0", "radar.frame_rate_hz=4.0"],
}


def _fly(name: str, out: Path) -> dict:
    from flightsim.cli import main
    from flightsim.record.telemetry import read_telemetry, units

    args = ["run", str(ROOT / "scenarios" / name), "--out", str(out), "--quiet", "--set", "output.rerun=false"]
    for o in SHORT[name]:
        args += ["--set", o]
    assert main(args) == 0, name
    table = read_telemetry(out)
    summary = json.loads((out / "summary.json").read_text())
    u = units(table)
    return {"columns": [[c, u[c]] for c in table.column_names],
            "values": {c: table.column(c).to_pylist() for c in table.column_names},
            "rmse": summary["rmse"], "end_reason": summary["end_reason"]}


def _invalid(v) -> bool:
    """An invalid value: null (the telemetry's form) or NaN (the form values were once recorded in)."""
    return v is None or (isinstance(v, float) and math.isnan(v))


def _same(a, b, exact: bool, where: str) -> None:
    if _invalid(a) or _invalid(b):
        assert _invalid(a) and _invalid(b), f"{where}: {b!r} != {a!r}"
    elif isinstance(a, dict):
        assert isinstance(b, dict) and sorted(a) == sorted(b), f"{where}: keys {sorted(b)} != {sorted(a)}"
        for k in a:
            _same(a[k], b[k], exact, f"{where}.{k}")
    elif isinstance(a, list):
        assert isinstance(b, list) and len(a) == len(b), f"{where}: length {len(b)} != {len(a)}"
        for i, (x, y) in enumerate(zip(a, b)):
            _same(x, y, exact, f"{where}[{i}]")
    elif isinstance(a, float) and not isinstance(b, bool) and isinstance(b, int | float):
        if exact:
            assert a == b, f"{where}: {b!r} != {a!r} (bit for bit)"
        else:
            assert b == pytest.approx(a, rel=1e-8, abs=1e-12), f"{where}: {b!r} != {a!r}"
    else:
        assert a == b, f"{where}: {b!r} != {a!r}"


@pytest.mark.parametrize("name", sorted(SHORT))
def test_shipped_scenario_telemetry_is_unchanged(name, tmp_path):
    golden = json.loads(GOLDEN.read_text())[name]
    got = _fly(name, tmp_path)
    assert len(got["values"]["frame"]) >= 4, name
    _same(golden, json.loads(json.dumps(got)), os.environ.get("FLIGHTSIM_GOLDEN_EXACT") == "1", name)


def test_every_shipped_scenario_is_recorded():
    assert {p.name for p in (ROOT / "scenarios").glob("*.toml")} == set(SHORT) == set(json.loads(GOLDEN.read_text()))


if __name__ == "__main__":  # regenerate the recording
    import tempfile

    args = sys.argv[1:]
    if "--out" in args:
        i = args.index("--out")
        GOLDEN = Path(args[i + 1])
        del args[i:i + 2]
    names = args or sorted(SHORT)
    data = json.loads(GOLDEN.read_text()) if GOLDEN.exists() else {}
    for n in names:
        with tempfile.TemporaryDirectory() as d:
            data[n] = json.loads(json.dumps(_fly(n, Path(d))))
            print(n, len(data[n]["values"]["frame"]), "frames")
    GOLDEN.parent.mkdir(exist_ok=True)
    GOLDEN.write_text(json.dumps(data, indent=1, sort_keys=True) + "\n")
