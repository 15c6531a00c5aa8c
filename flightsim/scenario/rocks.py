"""The scenario's ``type = "rocks"`` terrain layer: rocks on the ground layer listed before it
(terrain.generators.rocks, or streamed in tiles with ``tile_m``: terrain.tiled_objects.RockTiling);
flightsim.scenario.schema lists it among the layers."""

from __future__ import annotations

from typing import Literal

from pydantic import ConfigDict, Field, model_validator

from flightsim.config import StrictModel


class RocksLayer(StrictModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    name: str | None = Field(None, min_length=1, max_length=200, description="scene object name (default: type "
                             "and index)")
    material: str | None = Field(None, min_length=1, description="material name (library or [terrain.materials]); "
                                 "default mars_rock on Mars, very_dry_ground on Earth")
    type: Literal["rocks"]
    density_per_km2: float = Field(1000.0, gt=0, le=1e7, description="rocks per km^2 (between d_min_m and d_max_m)")
    cumulative_fraction_k: float = Field(0.05, gt=0, lt=1, description="Golombek & Rapp's cumulative fractional area "
                                         "k of rocks: F(D) = k exp(-q D), q = 1.79 + 0.152 / k")
    d_min_m: float = Field(0.3, gt=0, le=100, description="smallest rock diameter")
    d_max_m: float = Field(3.0, gt=0, le=100, description="largest rock diameter")
    tile_m: float | None = Field(None, gt=0, le=1e5, description="streamed in square tiles of this side made around "
                                 "the aircraft and dropped behind it, each tile's rocks drawn from the seed and its "
                                 "index (terrain.tiled_objects), on the streamed ground layer listed before it")

    @model_validator(mode="after")
    def _diameters(self):
        if self.d_min_m >= self.d_max_m:
            raise ValueError(f"d_min_m = {self.d_min_m:g} must be below d_max_m = {self.d_max_m:g}")
        return self
