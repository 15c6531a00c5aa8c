import json

import pytest

from flightsim.cli import main
from flightsim.errors import UserError
from flightsim.radar_config import RadarConfig, load_radar_file, radar_config_from_table, radar_from_config


def _json(capsys, *argv):
    assert main(["budget", *argv, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_budget_json_keys_and_numbers(capsys):
    doc = _json(capsys, "--radar", "mars_20hz")
    for key in ("beat_hz_per_m", "range_resolution_m", "fft_bin_range_m", "max_unambiguous_range_m", "snr"):
        assert key in doc
    assert doc["range_resolution_m"] == pytest.approx(299792458 / (2 * 72.6e6))
    rows = doc["snr"]
    assert {tuple(sorted(r)) for r in rows} >= {("altitude_m", "sigma0_db", "snr_db", "snr_footprint_tsys_db",
                                                 "snr_tsys_db")}
    alts = sorted({r["altitude_m"] for r in rows})
    assert alts[0] == 200.0 and alts[-1] == 10_000.0
    assert sorted({r["sigma0_db"] for r in rows}) == [-20.0, -10.0, 0.0]
    (r,) = [r for r in rows if r["altitude_m"] == 10_000.0 and r["sigma0_db"] == -20.0]
    assert r["snr_db"] == pytest.approx(6.7, abs=0.05)
    # T_sys instead of T F (1.09 dB) over the real IF's two sidebands, f_s = 400 kHz (3.01 dB)
    assert r["snr_tsys_db"] == pytest.approx(2.64, abs=0.02)
    assert doc["noise_bandwidth_hz"] == 400e3


def test_budget_landing_and_bench(capsys):
    doc = _json(capsys, "--radar", "landing_paper")
    assert doc["beat_hz_per_m"] == pytest.approx(800.0, rel=1e-3, abs=0)
    assert max(r["altitude_m"] for r in doc["snr"]) == pytest.approx(doc["max_unambiguous_range_m"])
    doc = _json(capsys, "--radar", "mars_bench")
    assert doc["fft_bin_range_m"] == pytest.approx(0.146, abs=0.001)
    assert doc["highpass_hz"] == 15e3
    doc = _json(capsys, "--radar", "mars_table2")
    assert doc["fft_bin_range_m"] == pytest.approx(6.05, abs=0.01)
    assert doc["max_unambiguous_range_m"] == pytest.approx(3100, abs=10)


def test_budget_text_output(capsys):
    assert main(["budget", "--radar", "itu_altimeter"]) == 0
    out = capsys.readouterr().out
    assert "beat_hz_per_m" in out and "1676" in out


def test_budget_from_toml_with_overrides(tmp_path, capsys):
    f = tmp_path / "scenario.toml"
    f.write_text('[aircraft]\nname = "x"\n\n[radar]\npreset = "mars_table2"\ntx_power_dbm = 20.0\n'
                 'modulation_hz = 20.0\nmax_range_m = 10000.0\n')
    doc = _json(capsys, "--radar", str(f))
    assert doc["tx_power_dbm"] == 20.0
    (r,) = [r for r in doc["snr"] if r["altitude_m"] == 10_000.0 and r["sigma0_db"] == -20.0]
    assert r["snr_db"] == pytest.approx(6.7 - 3.0, abs=0.06)
    g = tmp_path / "custom.toml"
    g.write_text('[radar]\ncarrier_hz = 4.3e9\nsweep_bandwidth_hz = 200e6\nmodulation_hz = 300.0\n'
                 'sample_rate_hz = 1e6\ntx_power_dbm = 20.0\ntx_gain_dbi = 10.0\nbeamwidth_deg = 60.0\n'
                 'installation_delay_m = 1.5\n')
    radar = load_radar_file(g)
    assert radar.budget.rx_gain_dbi == 10.0
    assert radar.fmcw.installation_delay_s == pytest.approx(1e-8, rel=1e-3, abs=0)


@pytest.mark.parametrize(
    ("content", "expected"),
    [
        ('[radar]\npreset = "mars"\n', "radar.preset: unknown radar 'mars'"),
        ('[radar]\npreset = "mars_table2"\ntx_powr_dbm = 20\n', "radar.tx_powr_dbm: Extra inputs are not permitted"),
        ('[radar]\npreset = "mars_table2"\nbeamwidth_deg = -1\n', "radar.beamwidth_deg: Input should be greater"),
        ('[radar]\npreset = "mars_table2"\nmax_range_m = 5000.0\n', "radar.max_range_m: 5000 m is beyond"),
        ('[radar]\ncarrier_hz = 4.3e9\n', "radar.sweep_bandwidth_hz: required when no preset is given"),
        ('[scene]\nx = 1\n', "radar: no [radar] table"),
        ('[radar\n', "not valid TOML"),
    ],
)
def test_budget_bad_toml_is_one_line_exit_2(tmp_path, capsys, content, expected):
    f = tmp_path / "bad.toml"
    f.write_text(content)
    assert main(["budget", "--radar", str(f)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert str(f) in err and expected in err, err


def test_budget_bad_preset_is_one_line_exit_2(capsys):
    assert main(["budget", "--radar", "mars_table3"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("flightsim budget: error: --radar: 'mars_table3'")
    assert main(["budget", "--radar", "missing.toml"]) == 2
    assert "missing.toml: no such file" in capsys.readouterr().err


def test_radar_config_model_for_the_scenario_schema():
    cfg = radar_config_from_table({"preset": "landing_paper", "noise_figure_db": 4.0})
    assert isinstance(cfg, RadarConfig)
    radar = radar_from_config(cfg)
    assert radar.budget.noise_figure_db == 4.0 and radar.fmcw.modulation_hz == 300.0
    with pytest.raises(UserError, match=r"^scen.toml: radar.installation_delay_m"):
        radar_from_config(RadarConfig(preset="mars_bench", installation_delay_s=1e-8, installation_delay_m=1.0),
                          "scen.toml: radar")


def test_random_overrides_build_or_fail_with_one_line_user_error():
    from hypothesis import given, settings
    from hypothesis import strategies as st

    keys = {
        "modulation_hz": st.floats(-10, 2000), "sample_rate_hz": st.floats(-1e3, 5e6),
        "max_range_m": st.floats(-1, 2e4), "samples_per_ramp": st.integers(-5, 5000),
        "tx_power_dbm": st.floats(allow_nan=True, allow_infinity=True), "beamwidth_deg": st.floats(-10, 200),
        "fft_points": st.integers(-3, 4096), "installation_delay_m": st.floats(-1, 1e6),
        "carrier_hz": st.floats(1.0, 1e11), "noise_figure_db": st.floats(-5, 30),
    }

    @settings(max_examples=60, deadline=None, derandomize=True)
    @given(preset=st.sampled_from(["mars_table2", "landing_paper", "mars_bench"]),
           over=st.dictionaries(st.sampled_from(sorted(keys)), st.none(), max_size=4).flatmap(
               lambda d: st.fixed_dictionaries({k: keys[k] for k in d})))
    def check(preset, over):
        try:
            radar = radar_from_config(radar_config_from_table({"preset": preset, **over}, "f.toml: radar"),
                                      "f.toml: radar")
        except UserError as err:
            msg = str(err)
            assert "\n" not in msg and msg.startswith("f.toml: radar"), msg
        else:
            assert radar.fmcw.modulation_hz > 0

    check()
