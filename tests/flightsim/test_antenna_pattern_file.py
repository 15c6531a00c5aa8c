"""radar.antenna_pattern_file: a tabulated pattern (radar.apertures.read_pattern_file) reached from a scenario,
resolved relative to the scenario file, each bad case one line naming the file and the field."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from flightsim.errors import UserError
from flightsim.scenario import load_scenario
from flightsim.scenario.checks import radar_setup_without_scene
from radar.apertures import TabulatedPattern

SCENARIO = """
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
tx_gain_dbi = 12.0
rx_gain_dbi = 9.0
antenna_pattern_file = "%s"
%s
"""

# one way -1.5 dB at 20 deg: the two-way -3 dB half angle is 20 deg exactly
TABLE = "off_boresight_deg, gain_db\n0, 3.0\n20, 1.5\n40, -6.0\n90, -27.0\n"


def _write(tmp_path: Path, table: str = TABLE, ref: str = "antenna/pattern.csv", extra: str = "") -> Path:
    (tmp_path / "antenna").mkdir(exist_ok=True)
    (tmp_path / "antenna" / "pattern.csv").write_text(table)
    p = tmp_path / "s.toml"
    p.write_text(SCENARIO % (ref, extra))
    return p


def _error(path, **kw) -> str:
    with pytest.raises(UserError) as e:
        sc = load_scenario(path, **kw)
        radar_setup_without_scene(sc.config, sc.source, sc.base_dir)
    msg = str(e.value)
    assert "\n" not in msg and msg.startswith(str(path)), msg
    assert "radar.antenna_pattern_file" in msg
    return msg


def test_the_file_is_the_antenna_with_the_budgets_peak_gains(tmp_path):
    sc = load_scenario(_write(tmp_path))
    setup = radar_setup_without_scene(sc.config, sc.source, sc.base_dir)
    tx, rx = setup.modes[0].front.tx_pattern, setup.modes[0].front.rx_patterns[0]
    assert isinstance(tx, TabulatedPattern) and isinstance(rx, TabulatedPattern)
    assert 10 * math.log10(tx.gain(0.0)) == pytest.approx(12.0, abs=1e-9)
    assert 10 * math.log10(rx.gain(0.0)) == pytest.approx(9.0, abs=1e-9)
    # relative to its maximum, interpolated in dB: 30 deg is halfway between -1.5 and -9 dB
    assert 10 * math.log10(tx.gain(math.radians(30.0))) == pytest.approx(12.0 - 5.25, abs=1e-9)
    assert math.degrees(setup.beam_half_angle_rad) == pytest.approx(20.0, abs=0.05)


def test_bad_files_are_one_line_naming_the_field(tmp_path):
    msg = _error(_write(tmp_path, ref="antenna/missing.csv"))
    assert "no such file" in msg
    msg = _error(_write(tmp_path, table="off_boresight_deg, gain_db\n0, 0\n20, loud\n"))
    assert "line 3" in msg and "off_boresight_deg, gain_db" in msg
    msg = _error(_write(tmp_path, table="0, 0\n30, -3\n20, -6\n"))
    assert "increase strictly" in msg
    msg = _error(_write(tmp_path, extra='pattern = "cos_n"'))
    assert "not both" in msg
    msg = _error(_write(tmp_path, ref="../pattern.csv"), allow_outside_paths=False)
    assert "leaves the scenario's folder" in msg
