"""The scenario's ``[radar.receiver]`` table: the receiver's impairments (radar.impairments), each off by
default; flightsim.scenario.schema places it in ``[radar]``."""

from __future__ import annotations

import itertools
from typing import Annotated

from pydantic import ConfigDict, Field, model_validator

from flightsim.config import StrictModel


class ReceiverConfig(StrictModel):
    """``[radar.receiver]``: the receiver's impairments (radar.impairments, docs/conventions.md "Receiver
    impairments"), each off by default."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    phase_noise_offsets_hz: list[Annotated[float, Field(gt=0, le=1e11)]] = Field(
        default_factory=list, max_length=64, description="offsets of the phase-noise mask, increasing")
    phase_noise_dbc_hz: list[Annotated[float, Field(ge=-250, le=0)]] = Field(
        default_factory=list, max_length=64, description="L(f) at those offsets, dBc/Hz (one oscillator for the "
        "transmitter and the LO)")
    sweep_error_hz: list[Annotated[float, Field(ge=-1e10, le=1e10)]] = Field(
        default_factory=list, max_length=16, description="polynomial frequency error c0, c1, ... over x = 2 u / T_r "
        "- 1 of each ramp, Hz")
    dac_bits: int | None = Field(None, ge=1, le=32, description="stepped sweep: the DAC driving the VCO")
    dac_step_rate_hz: float | None = Field(None, gt=0, le=1e11, description="stepped sweep: DAC updates per second")
    dac_full_scale_v: float | None = Field(None, gt=0, le=1e3, description="stepped sweep: the DAC's voltage span")
    vco_tuning_hz_per_v: float | None = Field(None, gt=0, le=1e12, description="stepped sweep: the VCO's slope")
    iq_gain_error_db: float = Field(0.0, ge=-20, le=20, description="Q branch gain against I")
    iq_phase_error_deg: float = Field(0.0, ge=-90, le=90, description="Q branch phase error")
    dc_offset_dbm: float | None = Field(None, ge=-300, le=90, description="DC offset at the receiver input")
    dc_offset_phase_deg: float = Field(0.0, ge=-360, le=360, description="I/Q: the DC offset's phase")
    lna_input_p1db_dbm: float | None = Field(None, ge=-200, le=90, description="LNA input 1 dB compression point "
                                             "(Rapp AM/AM)")
    lna_smoothness: float = Field(2.0, gt=0, le=100, description="Rapp smoothness p (large: a hard limiter)")
    adc_full_scale_dbm: float | None = Field(None, ge=-300, le=90, description="ADC clipping: a full-scale sine's "
                                             "power at the receiver input (peak sqrt(2 P) per real channel)")

    @model_validator(mode="after")
    def _mask(self):
        off, lev = self.phase_noise_offsets_hz, self.phase_noise_dbc_hz
        if len(off) != len(lev):
            raise ValueError(f"phase_noise_dbc_hz has {len(lev)} levels for {len(off)} phase_noise_offsets_hz")
        if any(b <= a for a, b in itertools.pairwise(off)):
            raise ValueError("phase_noise_offsets_hz must increase")
        dac = (self.dac_bits, self.dac_step_rate_hz, self.dac_full_scale_v, self.vco_tuning_hz_per_v)
        if any(v is not None for v in dac) and any(v is None for v in dac):
            raise ValueError("the stepped sweep needs dac_bits, dac_step_rate_hz, dac_full_scale_v and "
                             "vco_tuning_hz_per_v together")
        return self
