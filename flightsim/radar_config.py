"""The ``[radar]`` table of a scenario file (or a file given to ``flightsim budget --radar``).

Every key carries its unit (``_hz``, ``_m``, ``_deg``, ``_dbm``, ``_dbi``, ``_db``, ``_k``, ``_s``); counts
(``samples_per_ramp``, ``fft_points``, ``adc_bits``), ``time_window`` (a fraction of T) and the names
(``preset``, ``shape``, ``sampling``, ``pattern``) have none. ``preset = "name"`` starts from a preset of
:mod:`radar.presets`; any other key overrides it. Without a preset, the waveform keys
(``carrier_hz``, ``sweep_bandwidth_hz``, ``modulation_hz``, ``sample_rate_hz``) and ``tx_power_dbm``,
``tx_gain_dbi``, ``beamwidth_deg`` are required. Example::

    [radar]
    preset = "mars_20hz"
    tx_power_dbm = 20.0
    max_range_m = 8000.0

A typo is an error (``extra="forbid"``). Errors are one line: the file, the field path, the reason.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from pathlib import Path
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from flightsim.errors import UserError
from radar import presets
from radar.budget import LinkBudget
from radar.constants import SPEED_OF_LIGHT_M_S
from radar.errors import ConfigError
from radar.impairments import ReceiverImpairments
from radar.presets import RadarPreset
from radar.waveform import FMCWParams

_FMCW_KEYS = ("carrier_hz", "sweep_bandwidth_hz", "modulation_hz", "sample_rate_hz", "shape", "sampling",
              "samples_per_ramp", "time_window", "max_range_m", "noise_bandwidth_hz", "adc_bits",
              "installation_delay_s")
_BUDGET_KEYS = ("tx_power_dbm", "tx_gain_dbi", "rx_gain_dbi", "feeder_loss_db", "noise_figure_db", "temperature_k",
                "antenna_temperature_k", "eq9_bandwidth_hz", "highpass_hz", "fft_points", "pattern")
_REQUIRED_WITHOUT_PRESET = ("carrier_hz", "sweep_bandwidth_hz", "modulation_hz", "sample_rate_hz", "tx_power_dbm",
                            "tx_gain_dbi", "beamwidth_deg")


#: Keys a scenario's ``[radar]`` table adds (flightsim.scenario.schema.ScenarioRadarConfig); the budget
#: ignores them.
SCENARIO_ONLY_KEYS = ("array", "mount", "frame_rate_hz", "ramps_per_frame", "coupling_power_dbm", "modes",
                      "receiver", "beyond_range", "antialias_hz", "antialias_order", "dust_storm", "dust_zenith_db",
                      "dust_top_m", "scatterers_on_facets", "occlusion")


class RadarConfig(BaseModel):
    """The ``[radar]`` table. Every field is optional; see the module docstring for what is required."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)

    preset: str | None = Field(None, min_length=1, description="start from this preset of radar.presets")
    # waveform (radar.waveform.FMCWParams); the bounds are what a real radar altimeter could have (they keep the
    # physics finite): carriers from 1 MHz to 300 GHz, powers of at most a megawatt (90 dBm)
    carrier_hz: float | None = Field(None, ge=1e6, le=3e11)
    sweep_bandwidth_hz: float | None = Field(None, gt=0, le=1e11, description="peak-to-peak sweep B")
    modulation_hz: float | None = Field(None, gt=0, le=1e8, description="f_m; T = 1/f_m")
    sample_rate_hz: float | None = Field(None, gt=0, le=1e11)
    shape: Literal["triangle", "sawtooth"] | None = None
    sampling: Literal["real", "iq"] | None = None
    samples_per_ramp: int | None = Field(None, ge=2, le=2**22)
    time_window: float | None = Field(None, gt=0, le=1, description="fraction of T")
    max_range_m: float | None = Field(None, gt=0, le=1e6)
    noise_bandwidth_hz: float | None = Field(None, gt=0, le=1e11)
    adc_bits: int | None = Field(None, ge=1, le=32)
    installation_delay_s: float | None = Field(None, ge=0, le=1e-3)
    installation_delay_m: float | None = Field(None, ge=0, le=1e5, description="one-way equivalent length: 2 L / c")
    # link budget (radar.budget.LinkBudget)
    tx_power_dbm: float | None = Field(None, ge=-100, le=90)
    tx_gain_dbi: float | None = Field(None, ge=-30, le=60)
    rx_gain_dbi: float | None = Field(None, ge=-30, le=60, description="default: tx_gain_dbi")
    beamwidth_deg: float | None = Field(None, gt=0, lt=180)
    feeder_loss_db: float | None = Field(None, ge=0, le=100)
    noise_figure_db: float | None = Field(None, ge=0, le=50)
    temperature_k: float | None = Field(None, ge=0, le=1e4, description="T of the Mars paper's eq. (9)")
    antenna_temperature_k: float | None = Field(None, ge=0, le=1e4, description="T_ant of T_sys")
    eq9_bandwidth_hz: float | None = Field(None, gt=0, le=1e11, description="B of eq. (9) as printed")
    highpass_hz: float | None = Field(None, gt=0, le=1e11)
    fft_points: int | None = Field(None, ge=2, le=2**24, description="N of eq. (8)")
    pattern: Literal["gaussian", "cos_n", "uniform_aperture", "tapered_aperture"] | None = None


def impairments_from_config(rc) -> ReceiverImpairments | None:
    """The receiver's impairments of a validated ``[radar.receiver]`` table (None: every one off)."""
    def w(dbm):
        return None if dbm is None else 10.0 ** (dbm / 10.0) * 1e-3

    imp = ReceiverImpairments(
        iq_gain_db=rc.iq_gain_error_db, iq_phase_rad=math.radians(rc.iq_phase_error_deg),
        dc_offset_w=w(rc.dc_offset_dbm) or 0.0, dc_offset_phase_rad=math.radians(rc.dc_offset_phase_deg),
        lna_p1db_w=w(rc.lna_input_p1db_dbm), lna_smoothness=rc.lna_smoothness,
        adc_full_scale=None if rc.adc_full_scale_dbm is None else math.sqrt(2.0 * w(rc.adc_full_scale_dbm)),
        phase_noise_offsets_hz=tuple(rc.phase_noise_offsets_hz), phase_noise_dbc_hz=tuple(rc.phase_noise_dbc_hz),
        sweep_error_hz=tuple(rc.sweep_error_hz), dac_bits=rc.dac_bits, dac_step_rate_hz=rc.dac_step_rate_hz,
        vco_tuning_hz_per_v=rc.vco_tuning_hz_per_v, dac_full_scale_v=rc.dac_full_scale_v)
    return imp if imp.active else None


def _given(cfg: RadarConfig) -> dict:
    return {k: v for k, v in cfg.model_dump().items() if v is not None}


def radar_from_config(cfg: RadarConfig, where: str = "radar") -> RadarPreset:
    """Build the radar of a validated ``[radar]`` table. ``where`` prefixes the field path in errors
    (e.g. ``"scenario.toml: radar"``). Raises UserError."""
    given = _given(cfg)
    if "installation_delay_s" in given and "installation_delay_m" in given:
        raise UserError(f"{where}.installation_delay_m: give installation_delay_s or installation_delay_m, not both")
    if "installation_delay_m" in given:
        given["installation_delay_s"] = 2.0 * given.pop("installation_delay_m") / SPEED_OF_LIGHT_M_S
    name = given.pop("preset", None)
    try:
        if name is not None:
            if name not in presets.names():
                raise UserError(f"{where}.preset: unknown radar {name!r}; known: {', '.join(presets.names())}")
            base = presets.get(name)
            fmcw_kw = {f.name: getattr(base.fmcw, f.name) for f in dataclasses.fields(base.fmcw) if f.init}
            budget_kw = dataclasses.asdict(base.budget)
            description, notes = base.description, base.notes
        else:
            missing = [k for k in _REQUIRED_WITHOUT_PRESET if k not in given]
            if missing:
                raise UserError(f"{where}.{missing[0]}: required when no preset is given")
            fmcw_kw, budget_kw = {}, {}
            description, notes = "radar from a [radar] table", ()
        fmcw_over = {k: given[k] for k in _FMCW_KEYS if k in given}
        if "samples_per_ramp" in fmcw_over:
            fmcw_kw.pop("time_window", None)
        if "time_window" in fmcw_over:
            fmcw_kw.pop("samples_per_ramp", None)
        fmcw_kw.update(fmcw_over)
        budget_kw.update({k: given[k] for k in _BUDGET_KEYS if k in given})
        if "beamwidth_deg" in given:
            budget_kw["beamwidth_rad"] = math.radians(given["beamwidth_deg"])
        if "tx_gain_dbi" in given and "rx_gain_dbi" not in given:
            budget_kw["rx_gain_dbi"] = given["tx_gain_dbi"]  # one antenna design for both
        fmcw = FMCWParams(**fmcw_kw)
        budget = LinkBudget(**budget_kw)
    except ConfigError as err:
        raise UserError(f"{where}.{err}") from None
    label = "custom" if name is None else (f"{name} (with overrides)" if given else name)
    return RadarPreset(label, description, fmcw, budget, tuple(notes))


def _pydantic_message(err: ValidationError, where: str) -> str:
    first = err.errors()[0]
    path = ".".join(str(p) for p in first["loc"])
    return f"{where}.{path}: {first['msg']}" if path else f"{where}: {first['msg']}"


def radar_config_from_table(table: dict, where: str = "radar") -> RadarConfig:
    """Validate a ``[radar]`` table (a dict). Raises UserError with the field path and the reason."""
    if not isinstance(table, dict):
        raise UserError(f"{where}: must be a table, got {type(table).__name__}")
    try:
        return RadarConfig.model_validate(table)
    except ValidationError as err:
        raise UserError(_pydantic_message(err, where)) from None


def load_radar_file(path: str | Path) -> RadarPreset:
    """The radar of the ``[radar]`` table of a TOML file (a scenario or a radar file). Raises UserError."""
    path = Path(path)
    try:
        with open(path, "rb") as fh:
            data = tomllib.load(fh)
    except FileNotFoundError:
        raise UserError(f"{path}: no such file") from None
    except tomllib.TOMLDecodeError as err:
        raise UserError(f"{path}: not valid TOML: {err}") from None
    except OSError as err:
        raise UserError(f"{path}: cannot read: {err.strerror}") from None
    if "radar" not in data:
        raise UserError(f"{path}: radar: no [radar] table in the file")
    where = f"{path}: radar"
    table = data["radar"]
    if isinstance(table, dict):  # a scenario's [radar] also holds the array, mount and frame keys
        table = {k: v for k, v in table.items() if k not in SCENARIO_ONLY_KEYS}
    return radar_from_config(radar_config_from_table(table, where), where)
