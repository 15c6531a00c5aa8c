"""The scenario's ``[[interference.sources]]``: other transmitters in the altimeter's IF (radar.interference), none
by default; flightsim.scenario.schema places the table at the top level, and :func:`build_interference` turns it
into the run's :class:`radar.interference.InterferenceModel` (degrees to radians, dBm kept, a trajectory file
read).

Each source has a ``type`` and that type's keys, with their units:

- ``base_station_5g``: ``position_m`` (the mast's foot, scene ENU), ``antenna_height_m``, ``azimuth_deg`` (the
  sector's boresight from North towards East), ``downtilt_deg``, ``beamwidth_h_deg``, ``beamwidth_v_deg``,
  ``front_to_back_db``, ``sidelobe_db`` (the 3GPP sector pattern), ``eirp_dbm_per_channel``, ``channels_hz``
  (centres in 3.7-3.98 GHz), ``channel_bandwidth_hz``, ``oob_dbm_per_mhz`` (the out-of-band EIRP density in the
  altimeter's band), ``selectivity_hz`` and ``selectivity_db`` (the altimeter's RF front-end rejection).
- ``fmcw_altimeter``: ``position_m`` or ``trajectory_file`` (a CSV with the header ``t,x,y,z``: seconds and the
  scene ENU in metres), ``eirp_dbm``, ``beamwidth_deg`` (its antenna looking down), ``carrier_hz``,
  ``sweep_bandwidth_hz`` (0: an unmodulated carrier), ``modulation_hz``, ``shape``, ``start_time_s``.
- ``cw``: ``position_m``, ``eirp_dbm``, ``if_frequency_hz`` (the tone the receiver sees).
- ``noise``: ``position_m``, ``psd_dbm_per_mhz`` (the EIRP density over the altimeter's band).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Literal

import numpy as np
from pydantic import Field, model_validator

from flightsim.config import StrictModel, vector
from flightsim.errors import UserError
from radar import interference as ri
from radar.errors import ConfigError

_Coord = Annotated[float, Field(ge=-1e6, le=1e6)]
_Position = vector(_Coord, _Coord, Annotated[float, Field(ge=-2e4, le=1e5)])
_Power = Annotated[float, Field(ge=-200, le=120)]


class BaseStation5GConfig(StrictModel):
    type: Literal["base_station_5g"]
    position_m: _Position = Field(..., description="the mast's foot, scene ENU")
    antenna_height_m: float = Field(25.0, ge=0, le=1000, description="the antenna above position_m")
    azimuth_deg: float = Field(0.0, ge=-360, le=360, description="sector boresight, from North towards East")
    downtilt_deg: float = Field(6.0, ge=-90, le=90, description="boresight below the horizon")
    beamwidth_h_deg: float = Field(70.0, gt=0, le=360, description="horizontal -3 dB beamwidth")
    beamwidth_v_deg: float = Field(10.0, gt=0, le=180, description="vertical -3 dB beamwidth")
    front_to_back_db: float = Field(25.0, ge=0, le=100, description="the pattern's floor A_m")
    sidelobe_db: float = Field(20.0, ge=0, le=100, description="the vertical side-lobe level SLA_V")
    eirp_dbm_per_channel: _Power = Field(..., description="EIRP of each channel at the sector's peak")
    channels_hz: list[Annotated[float, Field(ge=3.7e9, le=3.98e9)]] = Field(
        ..., min_length=1, max_length=16, description="channel centres in 3.7-3.98 GHz")
    channel_bandwidth_hz: float = Field(100e6, gt=0, le=280e6, description="each channel's bandwidth")
    oob_dbm_per_mhz: _Power = Field(..., description="out-of-band EIRP density in the altimeter's band")
    selectivity_hz: list[Annotated[float, Field(gt=0, le=1e11)]] = Field(
        default_factory=list, max_length=64, description="frequencies of the altimeter's front-end mask, increasing")
    selectivity_db: list[Annotated[float, Field(ge=0, le=300)]] = Field(
        default_factory=list, max_length=64, description="the front end's rejection at those frequencies")

    @model_validator(mode="after")
    def _check(self):
        half = self.channel_bandwidth_hz / 2
        for f in self.channels_hz:
            if f - half < ri.C_BAND_HZ[0] - 1.0 or f + half > ri.C_BAND_HZ[1] + 1.0:
                raise ValueError(f"channels_hz: {f:g} Hz with channel_bandwidth_hz {self.channel_bandwidth_hz:g} "
                                 "leaves 3.7-3.98 GHz")
        if len(self.selectivity_hz) != len(self.selectivity_db):
            raise ValueError(f"selectivity_db has {len(self.selectivity_db)} values for {len(self.selectivity_hz)} "
                             "selectivity_hz")
        if any(b <= a for a, b in zip(self.selectivity_hz, self.selectivity_hz[1:], strict=False)):
            raise ValueError("selectivity_hz must increase")
        return self


class FMCWAltimeterConfig(StrictModel):
    type: Literal["fmcw_altimeter"]
    position_m: _Position | None = Field(None, description="a fixed position, scene ENU")
    trajectory_file: str | None = Field(None, min_length=1, description="a CSV t,x,y,z (s, scene ENU m)")
    eirp_dbm: _Power = Field(..., description="EIRP at its antenna's peak")
    beamwidth_deg: float = Field(60.0, gt=0, lt=180, description="its antenna's -3 dB beamwidth, looking down")
    carrier_hz: float = Field(4.3e9, gt=0, le=1e11)
    sweep_bandwidth_hz: float = Field(..., ge=0, le=1e10, description="0: an unmodulated carrier")
    modulation_hz: float = Field(..., gt=0, le=1e7, description="f_m: ramps of 1/f_m (sawtooth) or 1/(2 f_m)")
    shape: Literal["sawtooth", "triangle"] = "sawtooth"
    start_time_s: float = Field(0.0, ge=0, le=86_400.0, description="when its sweep starts, simulation time")

    @model_validator(mode="after")
    def _where(self):
        if (self.position_m is None) == (self.trajectory_file is None):
            raise ValueError("give position_m or trajectory_file (one of them)")
        if self.sweep_bandwidth_hz >= 2 * self.carrier_hz:
            raise ValueError("sweep_bandwidth_hz must be below twice carrier_hz")
        return self


class CWConfig(StrictModel):
    type: Literal["cw"]
    position_m: _Position
    eirp_dbm: _Power
    if_frequency_hz: float = Field(..., ge=-1e9, le=1e9, description="the tone in the IF")


class NoiseConfig(StrictModel):
    type: Literal["noise"]
    position_m: _Position
    psd_dbm_per_mhz: _Power = Field(..., description="EIRP density over the altimeter's band")


Source = Annotated[BaseStation5GConfig | FMCWAltimeterConfig | CWConfig | NoiseConfig, Field(discriminator="type")]


class InterferenceConfig(StrictModel):
    """``[interference]``: ``[[interference.sources]]``, none by default."""

    sources: list[Source] = Field(default_factory=list, max_length=32)


def read_xyz_csv(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """A trajectory CSV with the header ``t,x,y,z`` (at least one row, times increasing): (times, positions)."""
    try:
        lines = [ln.strip() for ln in Path(path).read_text().splitlines() if ln.strip()]
    except (OSError, UnicodeDecodeError) as err:
        raise UserError(f"{path}: cannot read the trajectory ({type(err).__name__})") from None
    if not lines or [c.strip() for c in lines[0].split(",")] != ["t", "x", "y", "z"]:
        raise UserError(f"{path}: the header must be t,x,y,z")
    try:
        rows = np.array([[float(v) for v in ln.split(",")] for ln in lines[1:]], dtype=float)
    except ValueError as err:
        raise UserError(f"{path}: not a number ({err})") from None
    if rows.ndim != 2 or rows.shape[0] < 1 or rows.shape[1] != 4 or not np.all(np.isfinite(rows)):
        raise UserError(f"{path}: every row needs 4 finite values t,x,y,z")
    if np.any(np.diff(rows[:, 0]) <= 0):
        raise UserError(f"{path}: the times t must increase")
    return rows[:, 0], rows[:, 1:]


def _source(s, base_dir: Path):
    if s.type == "base_station_5g":
        foot = np.asarray(s.position_m, float)
        pattern = ri.SectorPattern(math.radians(s.azimuth_deg), math.radians(s.downtilt_deg),
                                   math.radians(s.beamwidth_h_deg), math.radians(s.beamwidth_v_deg),
                                   s.front_to_back_db, s.sidelobe_db)
        return ri.BaseStation5G((0.0,), (tuple(foot + [0.0, 0.0, s.antenna_height_m]),), pattern,
                                s.eirp_dbm_per_channel, tuple(s.channels_hz), s.channel_bandwidth_hz,
                                s.oob_dbm_per_mhz, tuple(s.selectivity_hz), tuple(s.selectivity_db))
    if s.type == "fmcw_altimeter":
        if s.trajectory_file is not None:
            t, p = read_xyz_csv(base_dir / s.trajectory_file)
        else:
            t, p = np.zeros(1), np.asarray([s.position_m], float)
        ramp = 1.0 / s.modulation_hz / (2 if s.shape == "triangle" else 1)
        sweep = ri.Sweep(s.carrier_hz, s.sweep_bandwidth_hz, ramp, s.shape, s.start_time_s)
        return ri.FMCWAltimeter(tuple(t), tuple(map(tuple, p)), sweep, s.eirp_dbm,
                                ri.DownPattern(math.radians(s.beamwidth_deg)))
    if s.type == "cw":
        return ri.CWSource((0.0,), (tuple(s.position_m),), s.eirp_dbm, s.if_frequency_hz)
    return ri.NoiseSource((0.0,), (tuple(s.position_m),), s.psd_dbm_per_mhz)


def build_interference(cfg, base_dir: Path, src: str, seed: int) -> ri.InterferenceModel | None:
    """The run's interference model from ``cfg.interference`` (None without sources); ``src`` names the file."""
    sources = cfg.interference.sources
    if not sources:
        return None
    built = []
    for i, s in enumerate(sources):
        try:
            built.append(_source(s, Path(base_dir)))
        except ConfigError as err:
            raise UserError(f"{src}: interference.sources.{i}.{err}") from None
    return ri.InterferenceModel(built, seed)
