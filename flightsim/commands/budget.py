"""``flightsim budget``: the link budget and the FM-CW design numbers of a preset or a ``[radar]`` table."""

from __future__ import annotations

import json
import math
from pathlib import Path

from flightsim.errors import UserError

NAME = "budget"
HELP = "print the link budget and FM-CW design numbers of a radar preset or of a TOML file's [radar] table"

SIGMA0_DB = (-20.0, -10.0, 0.0)
MIN_SNR_DB = 6.0  # the Mars paper's line for reliable operation (Fig. 12)


def add_arguments(p) -> None:
    p.add_argument("--radar", required=True, metavar="PRESET_OR_TOML",
                   help="a preset name (see radar.presets) or a TOML file with a [radar] table")
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")


def resolve_radar(spec: str):
    """A preset by name, or the ``[radar]`` table of a TOML file. Raises UserError."""
    from flightsim.radar_config import load_radar_file
    from radar import presets

    if spec in presets.names():
        return presets.get(spec)
    path = Path(spec)
    if path.suffix.lower() == ".toml" or path.exists():
        return load_radar_file(path)
    raise UserError(f"--radar: {spec!r} is neither a preset ({', '.join(presets.names())}) nor a TOML file")


def budget_document(radar) -> dict:
    """Everything ``flightsim budget --json`` prints, as a dict."""
    from radar.budget import design_numbers, snr_rows

    design = design_numbers(radar.fmcw, radar.budget)
    rows = snr_rows(radar.fmcw, radar.budget, sigma0_db=SIGMA0_DB)
    return {
        "radar": radar.name,
        "description": radar.description,
        **design,
        "snr_convention": ("snr_db: Mars paper eqs. (9)-(10) as printed, noise k T B F_n; snr_tsys_db: the same "
                           "with k T_sys B_noise, T_sys = T_ant + 290 (F - 1) (the simulation uses T_sys); "
                           "snr_footprint_tsys_db: numerical footprint integral of the antenna pattern, T_sys"),
        "min_snr_db": MIN_SNR_DB,
        "snr": rows,
        "notes": list(radar.notes),
    }


def _fmt(v) -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        if v == 0 or 1e-3 <= abs(v) < 1e7:
            return f"{v:.6g}"
        return f"{v:.4e}"
    return str(v)


def _text(doc: dict) -> str:
    lines = [f"radar: {doc['radar']}: {doc['description']}", ""]
    groups = [
        ("FM-CW design", ("carrier_hz", "wavelength_m", "sweep_bandwidth_hz", "modulation_hz", "shape", "sampling",
                          "sample_rate_hz", "samples_per_ramp", "fft_points", "beat_hz_per_m", "range_resolution_m",
                          "fft_bin_range_m", "ramp_bin_range_m", "max_unambiguous_range_m", "max_range_m",
                          "max_beat_hz", "nyquist_hz", "installation_delay_equivalent_m", "highpass_hz")),
        ("link budget", ("tx_power_dbm", "tx_gain_dbi", "rx_gain_dbi", "beamwidth_deg", "two_way_half_angle_deg",
                         "feeder_loss_db", "noise_figure_db", "temperature_k", "antenna_temperature_k",
                         "system_temperature_k", "eq9_bandwidth_hz", "noise_bandwidth_hz", "noise_power_eq9_dbm",
                         "noise_power_tsys_dbm")),
    ]
    for title, keys in groups:
        lines.append(f"{title}:")
        lines += [f"  {k:34s} {_fmt(doc[k])}" for k in keys]
        lines.append("")
    lines.append("SNR over flat ground (per-sample IF SNR, dB; the simulation uses T_sys):")
    lines.append(f"  {'altitude_m':>12s} {'sigma0_db':>10s} {'snr_db (eq.9)':>14s} {'snr_tsys_db':>12s} "
                 f"{'footprint,T_sys':>16s}")
    for r in doc["snr"]:
        flag = "" if r["snr_tsys_db"] >= MIN_SNR_DB else f"  < {MIN_SNR_DB:g} dB"
        lines.append(f"  {r['altitude_m']:12.6g} {r['sigma0_db']:10.1f} {r['snr_db']:14.2f} {r['snr_tsys_db']:12.2f} "
                     f"{r['snr_footprint_tsys_db']:16.2f}{flag}")
    if doc["notes"]:
        lines += ["", "notes:"] + [f"  - {n}" for n in doc["notes"]]
    return "\n".join(lines)


def _clean(obj):
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, dict):
        return {k: _clean(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_clean(v) for v in obj]
    return obj


def run(args) -> int:
    radar = resolve_radar(args.radar)
    doc = budget_document(radar)
    if args.json:
        print(json.dumps(_clean(doc), indent=2))
    else:
        print(_text(doc))
    return 0
