"""scenarios/two_uav_altimeters.toml's other altimeter (an ``fmcw_altimeter`` source 12 m east, 10 m below,
its 150 MHz sawtooth at 500 Hz crossing this altimeter's triangle) raised to 60 dBm EIRP, flown 2 s (21 frames,
1024 rays) three ways on the same seed: without mitigation, with ``processing.burst_excision = "interpolate"``,
and without the source. At the shipped 20 dBm (and at 30-40 dBm) the bursts, 33-53 dB over the thermal noise
averaged over a frame, leave the estimates as they are; at 60 dBm (73 dB) they lift the range spectrum's floor
over the ground's leading edge and almost every frame has no detection, while the interpolated IF gives the
interference-free altitudes back. Measured so: without excision the array 21 of 21 frames invalid, the single
antenna 20 of 21; with it none, the array 0.371 m RMS against nadir AGL and the single antenna 0.402 m against
nearest_in_beam, the same as without the source (0.371 m, 0.402 m)."""

from __future__ import annotations

import numpy as np
import pytest

from flightsim import Simulation, load_scenario
from flightsim.shipped import scenario

#: the source as the scenario shipped it at first (its waveform and place set here, whatever the file says now),
#: at 60 dBm; no excision unless a run asks for it
SHORT = ["simulation.duration_s=2.0", "processing.n_rays=1024", "output.rerun=false",
         "interference.sources.0.position_m=[12.0,0.0,20.0]", "interference.sources.0.modulation_hz=500.0",
         "interference.sources.0.sweep_bandwidth_hz=150e6", "interference.sources.0.eirp_dbm=60.0",
         "processing.burst_excision=off"]
#: without the source its i_over_n_db bound has nothing to read: the RMSE bound alone
NO_SOURCE = ["interference.sources=[]",
             'expect.bounds=[{metric = "rmse", estimate = "agl_array_m", truth = "agl_true_m", max = 0.6}]']


def _fly(tmp_path, name, sets):
    sim = Simulation(load_scenario(scenario("two_uav_altimeters.toml"), SHORT + sets))
    table, _ = sim.run(tmp_path / name)

    def col(n):
        return np.asarray(table.column(n).to_numpy(zero_copy_only=False), float)

    out = {"frames": table.num_rows}
    for est, truth in (("agl_array_m", "agl_true_m"), ("agl_single_m", "nearest_in_beam_m")):
        e = col(est) - col(truth)
        ok = np.isfinite(e)
        key = est.split("_")[1]
        out[f"invalid_{key}"] = float(np.mean(~ok))
        out[f"rmse_{key}"] = float(np.sqrt(np.mean(e[ok] ** 2))) if ok.any() else float("nan")
    out["i_over_n_db"] = float(np.nanmean(col("i_over_n_db"))) if "i_over_n_db" in table.column_names else None
    return out


def test_excision_restores_the_altitude_against_another_uavs_altimeter(tmp_path):
    off = _fly(tmp_path, "off", [])
    fixed = _fly(tmp_path, "interpolate", ["processing.burst_excision=interpolate"])
    clean = _fly(tmp_path, "clean", NO_SOURCE)
    print({"off": off, "interpolate": fixed, "clean": clean})
    assert off["frames"] == fixed["frames"] == clean["frames"] == 21
    # the real source's bursts: 73 dB over the thermal noise at element 0, averaged over each frame (measured)
    assert off["i_over_n_db"] == pytest.approx(73.0, abs=1.5)
    assert fixed["i_over_n_db"] == off["i_over_n_db"] and clean["i_over_n_db"] is None
    # without excision: most frames have no detection, on the array and on the single antenna
    assert clean["invalid_array"] == 0.0 and clean["invalid_single"] == 0.0
    assert off["invalid_array"] >= 0.5 and off["invalid_single"] >= 0.5
    # interpolated across: every frame valid, each RMSE within 20 % of the interference-free run's
    assert fixed["invalid_array"] == 0.0 and fixed["invalid_single"] == 0.0
    assert fixed["rmse_array"] <= 1.2 * clean["rmse_array"]
    assert fixed["rmse_single"] <= 1.2 * clean["rmse_single"]
    assert clean["rmse_array"] == pytest.approx(0.37, abs=0.1)
    assert clean["rmse_single"] == pytest.approx(0.40, abs=0.1)
