"""Radar modes switched by altitude (``[[radar.modes]]``) and the shipped Mars descent: the SNR column
against the Mars paper's eqs. (9)-(10) at every 1 km of the descent in the mode that serves it, the switch
from mars_20hz to mars_table2 at 2.5 km on the estimate, its hysteresis, and the telemetry column and
event that record it."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from flightsim.errors import UserError
from flightsim.radar_setup import ModeSelector
from flightsim.record.rerun_log import read_rrd
from flightsim.record.telemetry import labels, units
from flightsim.runner import Simulation
from flightsim.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[2]
DESCENT = ROOT / "scenarios" / "mars_descent.toml"


def descent(*overrides: str):
    return load_scenario(DESCENT, ["output.rerun=false", *overrides])


def start_at(agl_m: float, duration_s: float = 2.0, *more: str):
    return descent(f"aircraft.initial.position_enu_m=[-20000.0,0.0,{agl_m}]", f"simulation.duration_s={duration_s}",
                   *more)


# ------------------------------------------------------------------------------- SNR at every 1 km
@pytest.mark.parametrize("km", range(1, 10))
def test_descent_snr_within_2_db_of_eq10_at_every_km(km):
    """Three frames from each 1 km step of the descent, in the mode that serves it (mars_20hz above 2.5 km,
    mars_table2 below). The propagation integrates the Gaussian two-way pattern where eq. (10) takes a
    flat beam: measured 1.03-1.07 dB above it at every step (the full descent: the same)."""
    frames = list(Simulation(start_at(1000.0 * km)).frames())
    assert len(frames) == 3
    want = 0 if km >= 3 else 1  # 2.5 km
    for f in frames:
        e = f.estimates
        assert e["radar_mode"] == want
        assert abs(e["agl_true_m"] - 1000.0 * km) < 30.0
        delta = e["snr_db"] - e["snr_eq10_db"]
        assert abs(delta) < 2.0
        assert 0.5 < delta < 1.6, delta  # the Gaussian-vs-flat-beam offset, not noise
    # the column is eqs. (9)-(10) with the serving preset's budget at the true AGL
    assert frames[0].estimates["snr_eq10_db"] == pytest.approx(_eq10_at(frames[0]), abs=1e-9)


def _eq10_at(f) -> float:
    from radar import presets
    from radar.budget import snr_eq10_db

    radar = presets.get("mars_20hz" if f.estimates["radar_mode"] == 0 else "mars_table2")
    return float(snr_eq10_db(radar.budget, radar.fmcw.wavelength_m, radar.fmcw.effective_noise_bandwidth_hz,
                             f.estimates["agl_true_m"], -10.0, form="tsys"))


def _switch_frame(mode: list[int], estimate: list[float]) -> int:
    """The frame the radar first measured in mode 1, checked against the rule: mode 0 until the previous
    frame's estimate is under 2.5 km, then mode 1 (no climb back above 2.6 km in these runs)."""
    assert mode[0] == 0 and 1 in mode
    k = mode.index(1)
    assert all(m == 1 for m in mode[k:])
    assert estimate[k - 1] < 2500.0 and all(e >= 2500.0 for e in estimate[: k - 1])
    return k


def test_eq10_column_uses_the_active_modes_budget():
    """A low mode with 10 dB less transmit power: at the switch both the simulated SNR and the eq. (10)
    column drop by 10 dB, and they stay within 2 dB of each other."""
    fr = list(Simulation(start_at(2510.0, 5.0, "radar.modes.0.tx_power_dbm=13.0")).frames())
    k = _switch_frame([f.estimates["radar_mode"] for f in fr], [f.estimates["agl_slant_corrected_m"] for f in fr])
    snr = np.array([f.estimates["snr_db"] for f in fr])
    eq10 = np.array([f.estimates["snr_eq10_db"] for f in fr])
    assert np.all(np.abs(snr - eq10) < 2.0)
    # a few metres of altitude between frames change eq. (10) by hundredths of a dB; the mode's 10 dB dominates
    assert eq10[k - 1] - eq10[k] == pytest.approx(10.0, abs=0.1)
    assert snr[k - 1] - snr[k] == pytest.approx(10.0, abs=0.5)


# -------------------------------------------------------------------------------- the switch itself
def test_switch_is_recorded_in_telemetry_summary_and_events(tmp_path):
    sc = start_at(2510.0, 5.0, "output.rerun=true", "output.max_rays=10")
    table, summary = Simulation(sc).run(tmp_path)
    mode = table.column("radar_mode").to_pylist()
    est = table.column("agl_slant_corrected_m").to_pylist()
    k = _switch_frame(mode, est)
    assert labels(table, "radar_mode") == ["mars_20hz", "mars_table2"]
    assert units(table)["radar_mode"] == "1"
    sw = summary["radar_modes"]["switches"]
    assert [s["to"] for s in sw] == ["mars_20hz", "mars_table2"]
    assert sw[0]["agl_source"] == "agl_true_m" and sw[0]["agl_m"] == pytest.approx(2510.0, abs=1.0)
    # decided on the previous frame's estimate (under 2.5 km while the truth is not)
    assert sw[1]["frame"] == k and sw[1]["agl_source"] == "agl_slant_corrected_m"
    assert sw[1]["agl_m"] == pytest.approx(est[k - 1])
    assert table.column("agl_true_m").to_pylist()[k - 1] > 2500.0
    on_disk = json.loads((tmp_path / "summary.json").read_text())
    assert on_disk["radar_modes"]["names"] == ["mars_20hz", "mars_table2"]
    rrd = read_rrd(tmp_path / "recording.rrd")
    modes = [t for t in rrd.texts["events"] if not t.startswith(("start:", "end:"))]  # beside the run's own
    assert len(modes) == 2, modes  # the start mode and the switch
    assert rrd.frames == table.num_rows


def test_hysteresis_keeps_a_noisy_estimate_from_chattering():
    sim = Simulation(start_at(3000.0))
    assert [m.name for m in sim.modes] == ["mars_20hz", "mars_table2"]
    sel = ModeSelector(sim.modes)
    assert sel.band_for(2499.0, None) == 1 and sel.band_for(2500.0, None) == 0
    assert sel.band_for(2550.0, 1) == 1  # inside the 100 m band: stays low
    assert sel.band_for(2601.0, 1) == 0
    assert sel.band_for(2550.0, 0) == 0
    # an estimate wandering +-60 m (uniform) around 2.5 km for 200 frames switches down once and stays
    rng = np.random.default_rng(1)
    agl = 2500.0 + rng.uniform(-60.0, 60.0, 200)
    m, switches = 0, 0
    for a in agl:
        new = sel.band_for(float(a), m)
        switches += new != m
        m = new
    assert switches == 1 and m == 1
    # without the hysteresis the same estimates flip the mode about every other frame
    flat = ModeSelector(Simulation(start_at(3000.0, 2.0, "radar.modes.0.hysteresis_m=0.0")).modes)
    m, switches = 0, 0
    for a in agl:
        new = flat.band_for(float(a), m)
        switches += new != m
        m = new
    assert switches > 50


def test_lost_ground_holds_the_mode_then_returns_to_mode_0():
    """An invalid estimate holds the mode (a dropout near the ground does not flip it); three in a row
    send the radar back to the long-range mode, where a climb out of mars_table2's 3.1 km reach finds
    the ground again."""
    sim = Simulation(start_at(2000.0))
    sel = ModeSelector(sim.modes)
    sel.current = 1
    modes, events = [], []
    for t, agl in enumerate([2000.0, math.nan, math.nan, math.nan, 2000.0]):
        mode, ev = sel.select(t + 1, float(t + 1), agl)
        events.append(ev)
        modes.append(mode)
        assert sim.modes[mode].fmcw.modulation_hz == (20.0 if mode == 0 else 66.7)
    assert modes == [1, 1, 1, 0, 1]
    assert events[3] == [("INFO", "radar mode mars_table2 -> mars_20hz at t = 4.00 s (no AGL estimate for 3 "
                                  "frames)")]
    assert [s["to"] for s in sel.switches] == ["mars_20hz", "mars_table2"]


def test_no_modes_no_column():
    sim = Simulation(start_at(3000.0, 1.0, "radar.modes=[]", 'expect.bounds.1.where_column="agl_true_m"'))
    assert sim.modes == ()
    f = next(iter(sim.frames()))
    assert "radar_mode" not in f.estimates


@pytest.mark.parametrize(("override", "match"), [
    ("radar.modes.0.below_agl_m=3500.0", r"radar\.modes\.0\.below_agl_m: .*beyond its design range 3095 m"),
    ('radar.array.type="ula"', r"radar\.modes: radar modes switch the single antenna"),
    ('radar.modes=[{preset="mars_table2", below_agl_m=2000.0}, {preset="mars_table2", below_agl_m=1000.0}]',
     r"radar\.modes\.1\.name: 'mars_table2' names two modes"),
])
def test_bad_modes_are_one_line_errors(override, match):
    with pytest.raises(UserError, match=match):
        Simulation(start_at(3000.0, 1.0, override))


def test_modes_must_go_from_the_highest_band_down():
    with pytest.raises(UserError, match=r"radar\.modes\.1\.below_agl_m: list the modes from the highest band down"):
        start_at(3000.0, 1.0, 'radar.modes=[{preset="mars_table2", below_agl_m=1000.0}, '
                              '{preset="mars_table2", name="low2", below_agl_m=2000.0}]')  # refused when loaded


# ------------------------------------------------------------------------------- the full descent
@pytest.mark.slow
def test_full_descent_snr_at_every_km_and_one_switch(tmp_path):
    """The shipped descent as shipped (9.5 km to 0.2 km, about 21 min of flight)."""
    table, summary = Simulation(descent()).run(tmp_path)
    assert summary["expect"]["pass"], summary["expect"]
    col = {n: np.asarray(table.column(n).to_numpy(zero_copy_only=False), float)
           for n in ("agl_true_m", "snr_db", "snr_eq10_db", "radar_mode")}
    for km in range(1, 10):
        i = int(np.argmin(np.abs(col["agl_true_m"] - 1000.0 * km)))
        assert abs(col["agl_true_m"][i] - 1000.0 * km) < 10.0
        assert abs(col["snr_db"][i] - col["snr_eq10_db"][i]) < 2.0
        assert col["radar_mode"][i] == (0 if km >= 3 else 1)
    sw = summary["radar_modes"]["switches"]
    assert len(sw) == 2 and sw[1]["to"] == "mars_table2"
    k = sw[1]["frame"]
    assert np.all(col["radar_mode"][:k] == 0) and np.all(col["radar_mode"][k:] == 1)
    # on the previous frame's estimate, within one 20 m FFT bin of mars_20hz of the true 2.5 km
    assert sw[1]["agl_m"] < 2500.0 and abs(col["agl_true_m"][k] - 2500.0) < 40.0
    assert math.isclose(col["agl_true_m"].min(), 200.0, abs_tol=15.0)
