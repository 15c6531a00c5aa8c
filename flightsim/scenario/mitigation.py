"""The ``[processing]`` keys of interference mitigation: adaptive nulling in the array altimeter
(radar.imaging.adaptive) and burst excision on the IF before the range FFT (radar.excision), each off by
default; flightsim.scenario.schema's ``ProcessingConfig`` takes them in."""

from __future__ import annotations

from typing import Literal

from pydantic import ConfigDict, Field

from flightsim.config import StrictModel


class MitigationConfig(StrictModel):
    """Interference mitigation's ``[processing]`` keys (docs/scenarios.md, "Interference mitigation")."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    array_beamformer: Literal["conventional", "mvdr", "lcmv"] = Field(
        "conventional", description="array altimeter's beam: conventional (steered, Hann-tapered), or adaptive from "
        "the frame's interference-plus-noise covariance: mvdr (unity toward nadir against the conventional beam) or "
        "lcmv (that and the beam's slope at nadir); radar.imaging.adaptive")
    array_diagonal_loading_db: float = Field(10.0, ge=-30, le=60, description="adaptive beams: diagonal loading, dB "
                                             "above the noise power per element")
    burst_excision: Literal["off", "blank", "interpolate"] = Field(
        "off", description="IF samples of chirp-crossing bursts (the envelope above the ramp's median by "
        "burst_threshold_db) set to zero, or interpolated across, before the range FFT; radar.excision")
    burst_threshold_db: float = Field(12.0, gt=0, le=100, description="burst excision: envelope threshold above the "
                                      "ramp's median envelope, dB (of amplitude squared)")
