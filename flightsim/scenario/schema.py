"""The scenario file: pydantic models of its tables (``extra="forbid"``: a typo is an error).

Every key carries its unit (``_hz``, ``_m``, ``_deg``, ``_s``, ``_m_s``, ``_db``, ``_dbm``); counts and names
have none. Angles are degrees in the file and radians in code. Tables:

- ``[simulation]``: name, planet, duration, seed, FDM rate, origin (geodetic).
- ``[aircraft]``: model, initial state, ``[[aircraft.plan]]`` segments (``type`` names the
  :mod:`flightsim.fdm.autopilot` segment) or a kinematic ``trajectory_file``.
- ``[navigation]``: the attitude estimate's error (white noise per frame and a fixed bias, default 0.5 deg
  each, roll and pitch); the array and the slant correction use the estimate, never the truth.
- ``[wind]``: steady wind, cosine gusts, turbulence.
- ``[terrain]``: ``[[terrain.layers]]`` (generators, loaders, buildings) and material overrides.
- ``[radar]``: the table ``flightsim budget`` reads (:mod:`flightsim.radar_config`) plus the receive array,
  the mount, the frame rate, the ramps per frame and ``[[radar.modes]]`` (radars the single antenna
  switches to by estimated AGL).
- ``[processing]``: ray count, propagation and estimator settings.
- ``[output]``: what the recording holds.
- ``[expect]``: metric bounds and the naive baseline that must fail them.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import ConfigDict, Field, ValidationInfo, field_validator, model_validator

from flightsim.config import StrictModel, vector
from flightsim.radar_config import RadarConfig
from flightsim.scenario.interference import InterferenceConfig
from flightsim.scenario.mitigation import MitigationConfig
from flightsim.scenario.receiver import ReceiverConfig
from flightsim.scenario.rocks import RocksLayer

# Bounds a real system could have (a value beyond them is a typo or a unit slip, not a scenario): they keep
# every quantity finite through the physics (powers of ten of dB, squares of ranges) and admit the papers'
# values and the shipped scenarios.
#: horizontal extent of a scene: 1000 km either way of its origin
HORIZONTAL_M = 1.0e6
#: heights: the deepest Martian basin (Hellas, about -8 km) to 100 km
HEIGHT_MIN_M, HEIGHT_MAX_M = -2.0e4, 1.0e5
#: the longest run or segment: a day
DURATION_MAX_S = 86_400.0
#: airspeeds and speeds over the ground (hypersonic is no UAV)
SPEED_MAX_M_S = 1000.0
#: wind components and gusts (the strongest measured surface gusts are about 113 m/s)
WIND_MAX_M_S = 150.0
#: sizes of things on the ground (a layer's footprint, a building, a crater)
SIZE_MAX_M = 1.0e6

Coord = Annotated[float, Field(ge=-HORIZONTAL_M, le=HORIZONTAL_M)]
Height = Annotated[float, Field(ge=HEIGHT_MIN_M, le=HEIGHT_MAX_M)]
Duration = Annotated[float, Field(gt=0, le=DURATION_MAX_S)]
Speed = Annotated[float, Field(gt=0, le=SPEED_MAX_M_S)]
Angle = Annotated[float, Field(ge=-360, le=360)]
Tilt = Annotated[float, Field(ge=-90, le=90)]
Size = Annotated[float, Field(gt=0, le=SIZE_MAX_M)]
Wind = Annotated[float, Field(ge=-WIND_MAX_M_S, le=WIND_MAX_M_S)]
Offset = Annotated[float, Field(ge=-100, le=100)]  # on the airframe, metres

Vec3 = vector(float, float, float)
Vec2 = vector(float, float)
Position = vector(Coord, Coord, Height)
Point2 = vector(Coord, Coord)
Size2 = vector(Size, Size)

SCHEMA_VERSION = 1


class Model(StrictModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


# ------------------------------------------------------------------------------------------ simulation
class SimulationConfig(Model):
    name: str = Field("scenario", min_length=1, max_length=200, description="scenario name")
    planet: Literal["earth", "mars"] = "earth"
    duration_s: float = Field(60.0, gt=0, le=DURATION_MAX_S, description="simulated time; the run ends earlier "
                              "at touchdown or crash")
    seed: int = Field(0, ge=0, le=2**63 - 1, description="fixes every random draw of the run")
    fdm_rate_hz: float = Field(120.0, ge=20, le=1000, description="JSBSim integration rate")
    origin_lat_deg: float = Field(0.0, ge=-90, le=90)
    origin_lon_deg: float = Field(0.0, ge=-180, le=360)
    origin_alt_m: Height = Field(0.0, description="height of the scene origin above the ellipsoid")


# ------------------------------------------------------------------------------------------- aircraft
class InitialStateConfig(Model):
    position_enu_m: Position = Field(..., description="centre of gravity, scene frame")
    heading_deg: Angle = 0.0
    airspeed_m_s: float = Field(0.0, ge=0, le=SPEED_MAX_M_S)
    flight_path_deg: Tilt = 0.0
    bank_deg: Tilt = 0.0
    trim: bool = True


AltitudeSourceName = Literal["truth", "single", "single_track", "array_track", "baro"]


class _Seg(Model):
    """What every ``[[aircraft.plan]]`` segment says about the altitude its vertical channel flies on
    (flightsim.fdm.autopilot, altitude sources)."""

    type: str  # each segment narrows it to its Literal (the Segment union's tag); declared here, it comes first
    altitude_source: AltitudeSourceName = Field("truth", description="what the vertical channel flies on: the "
                                                "truth, the single antenna (slant corrected), the tracked single "
                                                "antenna or array, or the barometer")
    baro_bias_m: float = Field(0.0, ge=-1e4, le=1e4, description="altitude_source = 'baro': the error of its "
                               "reference pressure setting; it reads this much high")

    @field_validator("baro_bias_m")
    @classmethod
    def _bias_needs_baro(cls, v: float, info: ValidationInfo) -> float:
        if v and info.data.get("altitude_source") != "baro":
            raise ValueError("only with altitude_source = 'baro'")
        return v


class CruiseSeg(_Seg):
    type: Literal["cruise"]
    duration_s: Duration
    altitude_m: Height
    airspeed_m_s: Speed
    heading_deg: Angle | None = None


class ClimbSeg(_Seg):
    type: Literal["climb"]
    vertical_speed_m_s: float = Field(..., ge=-200, le=200)
    airspeed_m_s: Speed
    altitude_m: Height | None = None
    duration_s: Duration = 600.0
    heading_deg: Angle | None = None


class GlideSeg(_Seg):
    type: Literal["glide"]
    duration_s: Duration
    airspeed_m_s: Speed
    heading_deg: Angle | None = None


class PitchStepSeg(_Seg):
    type: Literal["pitch_step"]
    duration_s: Duration
    pitch_deg: Tilt
    airspeed_m_s: Speed


class BankStepSeg(_Seg):
    type: Literal["bank_step"]
    duration_s: Duration
    bank_deg: Tilt
    altitude_m: Height
    airspeed_m_s: Speed


class ApproachSeg(_Seg):
    type: Literal["approach"]
    touchdown_enu_m: Position
    heading_deg: Angle
    slope_deg: float = Field(..., gt=0, lt=30)
    airspeed_m_s: Speed
    flare_height_m: float = Field(3.0, ge=0, le=1000)
    flare_tau_s: float = Field(1.5, gt=0, le=100)
    duration_s: Duration = 600.0


class HoverSeg(_Seg):
    type: Literal["hover"]
    duration_s: Duration
    position_enu_m: Position | None = None
    yaw_deg: Angle = 0.0


class TranslateSeg(_Seg):
    type: Literal["translate"]
    target_enu_m: Position
    speed_m_s: Speed
    tolerance_m: float = Field(0.5, gt=0, le=1000)
    duration_s: Duration = 600.0
    yaw_deg: Angle = 0.0


class VerticalDescentSeg(_Seg):
    type: Literal["vertical_descent"]
    rate_m_s: float = Field(..., gt=0, le=200)
    duration_s: Duration = 600.0
    yaw_deg: Angle = 0.0
    flare_height_m: float | None = Field(None, gt=0, le=1000, description="skids' height above the ground below "
                                         "which the sink rate becomes min(rate, touchdown rate + h / tau); None: "
                                         "no flare")
    flare_tau_s: float = Field(1.0, gt=0, le=100)
    touchdown_rate_m_s: float = Field(0.3, gt=0, le=200)


Segment = Annotated[
    CruiseSeg | ClimbSeg | GlideSeg | PitchStepSeg | BankStepSeg | ApproachSeg | HoverSeg | TranslateSeg
    | VerticalDescentSeg,
    Field(discriminator="type"),
]


class AircraftConfig(Model):
    model: str = Field(..., min_length=1, description="a name of flightsim.fdm.AIRCRAFT")
    initial: InitialStateConfig | None = None
    plan: list[Segment] = Field(default_factory=list)
    trajectory_file: str | None = Field(None, min_length=1, description="kinematic mode: a trajectory CSV "
                                        "instead of a plan (relative to the scenario file)")
    airframe_box_m: vector(Size, Size, Size) | None = Field(None, description="collision box (x, y, z) in the "
                                                             "body frame")

    @model_validator(mode="after")
    def _plan_or_trajectory(self):
        if not self.plan and self.trajectory_file is None:
            raise ValueError("give [[aircraft.plan]] segments or trajectory_file")
        if self.plan and self.trajectory_file is not None:
            raise ValueError("give [[aircraft.plan]] segments or trajectory_file, not both")
        if self.plan and self.initial is None:
            raise ValueError("initial is required with a plan")
        return self


# ----------------------------------------------------------------------------------------- navigation
class NavigationConfig(Model):
    attitude_noise_deg: float = Field(0.5, ge=0, le=30, description="white noise per frame on roll and pitch "
                                      "(1 sigma)")
    attitude_bias_deg: float = Field(0.5, ge=-30, le=30, description="fixed error added to roll and pitch")
    accel_noise_density_mps2: float = Field(
        0.001, ge=0, le=1.0, description="vertical accelerometer's white noise, m/s^2 per root Hz (0.001: about "
        "100 micro-g per root Hz, a MEMS IMU)")
    accel_bias_mps2: float = Field(0.02, ge=-1.0, le=1.0, description="vertical accelerometer's uncompensated bias, "
                                   "m/s^2 (0.02: 2 milli-g)")


# ----------------------------------------------------------------------------------------------- wind
class GustConfig(Model):
    start_s: float = Field(..., ge=0, le=DURATION_MAX_S)
    magnitude_m_s: float = Field(..., ge=0, le=WIND_MAX_M_S)
    direction_enu: vector(Tilt, Tilt, Tilt) = (0.0, 0.0, 1.0)
    ramp_s: Duration
    steady_s: float = Field(0.0, ge=0, le=DURATION_MAX_S)
    end_s: Duration | None = None

    @field_validator("direction_enu")
    @classmethod
    def _direction(cls, v):
        if not any(v):
            raise ValueError("must not be the zero vector")
        return v


class TurbulenceConfig(Model):
    severity: Literal["none", "light", "moderate", "severe"] = "light"
    wind_at_20ft_m_s: float | None = Field(None, ge=0, le=WIND_MAX_M_S)


class WindConfig(Model):
    steady_enu_m_s: vector(Wind, Wind, Wind) = (0.0, 0.0, 0.0)
    gusts: list[GustConfig] = Field(default_factory=list)
    turbulence: TurbulenceConfig | None = None


# -------------------------------------------------------------------------------------------- terrain
TILE_M = ("streamed in square tiles of this side (a multiple of pixel_m) made around the aircraft and dropped "
          "behind it, from the tileable generator (terrain.tiles), without bounds: size_m is not used")


class _Layer(Model):
    name: str | None = Field(None, min_length=1, max_length=200, description="scene object name (default: type "
                             "and index)")
    material: str | None = Field(None, min_length=1, description="material name (library or [terrain.materials])")
    type: str  # each layer narrows it to its Literal (the Layer union's tag); declared here, it precedes size_m


class _Patch(_Layer):
    """A layer generated on a footprint of ``size_m`` (a square side or x, y)."""

    size_m: Size | Size2 = 1000.0


class FlatLayer(_Patch):
    type: Literal["flat"]
    height_m: Height = 0.0
    center_m: Point2 = (0.0, 0.0)
    pixel_m: float | None = Field(None, gt=0, le=1e4)


class TiltedLayer(_Patch):
    type: Literal["tilted"]
    slope_deg: float = Field(..., ge=0, lt=80)
    aspect_deg: Angle = 0.0
    height_m: Height = 0.0
    center_m: Point2 = (0.0, 0.0)
    pixel_m: float | None = Field(None, gt=0, le=1e4)


class FractalLayer(_Patch):
    type: Literal["fractal"]
    pixel_m: float = Field(4.0, gt=0, le=1e4)
    hurst: float = Field(0.8, gt=0, lt=1)
    rms_height_m: float = Field(10.0, ge=0, le=1e4)
    height_m: Height = 0.0
    tile_m: float | None = Field(None, gt=0, le=1e6, description=TILE_M)


class CratersLayer(_Patch):
    type: Literal["craters"]
    size_m: Size | Size2 = 2000.0
    pixel_m: float = Field(4.0, gt=0, le=1e4)
    d_min_m: float = Field(10.0, gt=0, le=1e5, description="smallest crater diameter")
    d_max_m: float = Field(400.0, gt=0, le=1e5, description="largest crater diameter")
    density_per_km2: float = Field(50.0, ge=0, le=1e4, description="craters wider than d_min_m per km^2")
    slope: float = Field(2.0, gt=0, le=10, description="cumulative size-frequency power law N(>D) ~ D^-slope")
    depth_ratio: float = Field(0.2, ge=0, le=1, description="bowl depth over diameter (fresh simple craters: 0.2)")
    rim_ratio: float = Field(0.04, ge=0, le=1, description="rim height over diameter (fresh simple craters: 0.04)")
    base_rms_height_m: float = Field(0.0, ge=0, le=1e4, description="fractal relief under the craters")
    tile_m: float | None = Field(None, gt=0, le=1e6, description=TILE_M)

    @model_validator(mode="after")
    def _diameters(self):
        if self.d_min_m >= self.d_max_m:
            raise ValueError(f"d_min_m = {self.d_min_m:g} must be below d_max_m = {self.d_max_m:g}")
        return self


class HeightfieldFileLayer(_Layer):
    type: Literal["heightfield_file"]
    path: str = Field(..., min_length=1, description="relative to the scenario file")
    pixel_m: float | None = Field(None, gt=0, le=1e4)
    z_scale: float = Field(1.0, gt=0, le=1e3)


class MeshFileLayer(_Layer):
    type: Literal["mesh_file"]
    path: str = Field(..., min_length=1, description="relative to the scenario file")
    building: bool = False


class CityBlocksLayer(_Patch):
    type: Literal["city_blocks"]
    size_m: Size | Size2 = 500.0
    block_m: float = Field(60.0, gt=0, le=1e4)
    street_m: float = Field(15.0, ge=0, le=1e4)
    lots_per_side: int = Field(2, ge=1, le=100)
    fill: float = Field(0.8, gt=0, le=1)
    height_median_m: float = Field(15.0, gt=0, le=1000)
    height_sigma: float = Field(0.5, ge=0, le=5)
    max_height_m: float = Field(150.0, gt=0, le=1000)
    occupancy: float = Field(0.9, ge=0, le=1)
    center_m: Point2 = (0.0, 0.0)
    tile_m: float | None = Field(None, gt=0, le=1e6, description="streamed in square tiles (terrain.tiled_objects) "
                                 "on one street grid anchored at center_m: size_m is not used")


class BuildingConfig(Model):
    center_m: Point2
    size_m: vector(Annotated[float, Field(gt=0, le=1e4)], Annotated[float, Field(gt=0, le=1e4)])
    height_m: float = Field(..., gt=0, le=HEIGHT_MAX_M, description="its top, scene z")
    base_m: Height = Field(-0.1, description="its bottom, scene z")

    @model_validator(mode="after")
    def _base_below_top(self):
        if self.base_m >= self.height_m:
            raise ValueError(f"base_m = {self.base_m:g} must be below height_m = {self.height_m:g} (the top)")
        return self


class BoxesLayer(_Layer):
    type: Literal["boxes"]
    boxes: list[BuildingConfig] = Field(..., min_length=1)


class WallLayer(_Layer):
    type: Literal["wall"]
    start_m: Point2
    end_m: Point2
    height_m: float = Field(..., gt=0, le=HEIGHT_MAX_M, description="its top, scene z")
    base_m: Height = 0.0
    thickness_m: float = Field(0.0, ge=0, le=1000)

    @model_validator(mode="after")
    def _extent(self):
        if self.base_m >= self.height_m:
            raise ValueError(f"base_m = {self.base_m:g} must be below height_m = {self.height_m:g} (the top)")
        if self.start_m == self.end_m:
            raise ValueError("start_m and end_m must differ")
        return self


# georeferenced terrain: elevation models and building footprints (flightsim.scene_builder, terrain.dem)
class DemLayer(_Layer):
    type: Literal["dem"]
    path: str = Field(..., description="a raster GDAL reads (GeoTIFF, ...) with a CRS on the scenario's planet")
    vertical_datum: Literal["ellipsoid", "geoid", "areoid"] = Field(
        ..., description="what the heights are above: the CRS's ellipsoid (or sphere), a geoid (Earth) or an "
        "areoid (Mars) datum_height_m above it over the scene")
    datum_height_m: float = Field(0.0, description="the geoid's or areoid's height above the CRS's ellipsoid "
                                  "over the scene (its undulation N)")
    z_scale: float = Field(1.0, gt=0, description="height = raw value * z_scale")
    band: int = Field(1, ge=1)
    window_m: float | Vec2 | None = Field(None, description="side (or x, y) of the scene rectangle read, centred "
                                          "on center_m; None: the planned track's extent plus margin_m")
    center_m: Vec2 = (0.0, 0.0)
    margin_m: float = Field(1000.0, ge=0, description="read around the planned track (window_m None)")
    tile_px: int | None = Field(None, ge=2, description="streamed in square blocks of this many pixels read around "
                                "the aircraft and dropped behind it, instead of one window")


class FootprintsLayer(_Layer):
    type: Literal["footprints"]
    path: str = Field(..., description="a GeoJSON file of Polygon or MultiPolygon features")
    height_property: str = Field("height", description="the feature property holding its height above the ground, m")
    default_height_m: float | None = Field(None, gt=0, description="the height of a feature without one")
    crs: str | None = Field(None, description="the coordinates' CRS; None: WGS84 longitude and latitude (RFC 7946), "
                            "on Earth only")
    sink_m: float = Field(0.1, ge=0, description="walls sunk below the lowest ground under the corners")


Layer = Annotated[
    FlatLayer | TiltedLayer | FractalLayer | CratersLayer | HeightfieldFileLayer | MeshFileLayer | CityBlocksLayer
    | BoxesLayer | WallLayer | DemLayer | FootprintsLayer | RocksLayer,
    Field(discriminator="type"),
]
BUILDING_LAYERS = ("city_blocks", "boxes", "wall", "footprints")


class MaterialConfig(Model):
    base: str = Field(..., min_length=1, description="library material it starts from (terrain.materials)")
    backscatter: dict[str, float | str] | None = Field(None, description='e.g. {model = "constant", sigma0_db = -10}')
    near_nadir: Literal["sigma0", "specular"] | None = None
    target_class: str | None = None
    rms_height_m: float | None = Field(None, ge=0, description="RMS roughness height, m: the Ament factor "
                                       "exp(-(2 k sigma_h cos theta)^2) on the coherent (specular) reflections")
    texture_shape: float | None = Field(None, gt=0, description="K-distributed clutter texture: the Gamma shape "
                                        "nu of the power over patches of texture_cell_m (vegetation)")
    texture_cell_m: float | None = Field(None, gt=0, description="side of the texture's patches, m (default 10)")
    correlation_time_s: float | None = Field(None, gt=0, description="speckle correlation time of a moving "
                                             "surface (wind-blown vegetation, water), s")


class TerrainConfig(Model):
    layers: list[Layer] = Field(..., min_length=1)
    materials: dict[str, MaterialConfig] = Field(default_factory=dict)
    include_buildings: bool = Field(True, description="false drops every building layer (the no-building control)")
    ray_backend: Literal["embree", "fcl"] = "embree"


# ---------------------------------------------------------------------------------------------- radar
class ArrayConfig(Model):
    type: Literal["ura", "ula", "none"] = "ura"
    nx: int = Field(3, ge=1, le=16)
    ny: int = Field(3, ge=1, le=16)
    spacing_wavelengths: float = Field(0.5, gt=0, le=0.5)
    element_beamwidth_deg: float = Field(90.0, gt=0, lt=180, description="element -3 dB beamwidth (cos^n pattern)")
    element_gain_dbi: float | None = Field(None, ge=-30, le=40)
    centre_m: vector(Offset, Offset, Offset) = Field((0.0, 0.0, 0.0), description="array centre relative to the "
                                                      "mount, radar frame")


class MountConfig(Model):
    position_m: vector(Offset, Offset, Offset) = Field((0.0, 0.0, 0.0), description="antenna position in the "
                                                        "body frame (FRD)")
    orientation_deg: vector(Angle, Angle, Angle) = Field((0.0, 0.0, 0.0), description="roll, pitch, yaw of the "
                                                         "radar frame vs the body")


class RadarModeConfig(RadarConfig):
    """One entry of ``[[radar.modes]]``: a radar of its own (a preset and overrides, the keys of
    ``flightsim budget``'s table; the ``[radar]`` table's waveform and budget keys do not carry over) that
    the single antenna switches to below ``below_agl_m`` of estimated AGL, and back above
    ``below_agl_m + hysteresis_m``."""

    name: str | None = Field(None, description="label in telemetry and events (default: the preset)")
    below_agl_m: float = Field(..., gt=0, le=HEIGHT_MAX_M, description="active below this estimated AGL")
    hysteresis_m: float = Field(100.0, ge=0, le=HEIGHT_MAX_M, description="switch back up only above "
                                "below_agl_m + this")


class ScenarioRadarConfig(RadarConfig):
    modes: list[RadarModeConfig] = Field(default_factory=list, description="radar modes switched by "
                                         "estimated AGL; the [radar] table itself is the mode above them all")
    array: ArrayConfig = Field(default_factory=ArrayConfig)
    mount: MountConfig = Field(default_factory=MountConfig)
    frame_rate_hz: float = Field(10.0, gt=0, le=1000)
    ramps_per_frame: int = Field(2, ge=1, le=64, description="ramps synthesised per frame (a triangle is 2)")
    coupling_power_dbm: float | None = Field(None, ge=-200, le=90, description="transmitter-to-receiver leakage")
    receiver: ReceiverConfig = Field(default_factory=ReceiverConfig, description="the receiver's impairments")
    polarization: Literal["linear", "circular", "te", "tm"] = Field(
        "linear", description="the antenna's polarization through the specular reflections (radar.propagation."
        "polarization); te/tm: that Fresnel coefficient for every reflection")
    polarization_angle_deg: float = Field(0.0, ge=-180.0, le=180.0, description="linear: the E field's direction "
                                          "in the radar frame, from +x (forward) towards +y")
    # echoes from beyond the design range (radar.antialias)
    beyond_range: Literal["drop", "alias"] = Field("drop", description="echoes delayed beyond the design range: "
                                                   "dropped, or through the IF anti-alias filter and aliased as "
                                                   "the ADC samples them")
    antialias_hz: float | None = Field(None, gt=0, le=1e11, description="the anti-alias low-pass's -3 dB "
                                       "frequency (beyond_range = \"alias\"), Hz; default the Nyquist frequency")
    antialias_order: int = Field(6, ge=1, le=12, description="its Butterworth order")
    # Mars: a dust storm's attenuation beside the negligible clear-air CO2 loss (radar.dust)
    dust_storm: Literal["none", "large"] = Field("none", description="large: a storm of dust_zenith_db one way "
                                                 "at Ka-band, proportional to the frequency (Mars only)")
    dust_zenith_db: float = Field(3.0, gt=0, le=100, description="the storm's one-way zenith loss at 32 GHz, dB")
    dust_top_m: float = Field(20_000.0, gt=0, le=200_000, description="top of the uniform dust layer above "
                              "the ground, m")
    scatterers_on_facets: bool = Field(False, description="the footprint's scatterers enumerated on the facets, "
                                       "fixed on the ground whatever the rays do (radar.propagation.ground_cells)")
    corner_law: Literal["geometric_mean", "bisector"] = Field("geometric_mean", description="the double bounces' "
                                                              "diffuse sigma0 (radar.propagation.bistatic)")
    antenna_pattern_file: str | None = Field(None, description="a CSV of off_boresight_deg, gain_db rows, relative "
                                             "to the scenario file: the antenna's pattern (radar.apertures)")
    occlusion: Literal["per_element", "array_hull"] = Field("per_element", description="the direct paths' "
                                                            "occlusion rays: every element's, or the array's "
                                                            "corners' (radar.propagation.occlusion)")


# ----------------------------------------------------------------------------------------- processing
class TrackerConfig(Model):
    """``[processing.tracker]``: the altitude trackers' settings (flightsim.estimators.track); each left out is
    the default."""

    accel_noise_mps2: float | None = Field(None, gt=0, le=1000, description="white vertical acceleration of the "
                                           "constant-rate model, m/s^2 (default 0.3)")
    gate_sigma: float | None = Field(None, gt=0, le=100, description="innovations beyond this many sigma are outliers "
                                     "(default 3)")
    coast_s: float | None = Field(None, gt=0, le=DURATION_MAX_S, description="seconds without an accepted "
                                  "height before the track is lost, no computed data (default 1)")
    latency_s: float | None = Field(None, ge=0, le=10, description="the output bus's transport delay (default 0.02 s)")
    inertial: bool | None = Field(None, description="predict with navigation's vertical velocity change (the "
                                  "accelerometer) instead of a constant rate (default true)")
    inertial_accel_noise_mps2: float | None = Field(None, gt=0, le=1000, description="white vertical acceleration "
                                                    "the inertially aided prediction allows, m/s^2 (default 0.05)")
    acquire_s: float | None = Field(None, ge=0, le=DURATION_MAX_S, description="a new track is no computed data "
                                    "for this long (default 0.3 s)")
    terrain_slope: float | None = Field(None, ge=0, le=10, description="RMS slope of the ground the track expects "
                                        "(rise over run, default 0.1): its height's noise is that times the ground "
                                        "speed")


class ProcessingConfig(MitigationConfig, Model):  # the mitigation keys: flightsim.scenario.mitigation
    n_rays: int = Field(4096, ge=16, le=10_000_000)
    max_bounces: Literal[1, 2] = 2
    max_reflectors: int = Field(8, ge=0, le=1000)
    window: Literal["chebyshev", "hann", "rect"] = "chebyshev"
    sidelobe_db: float = Field(80.0, gt=0, le=300)
    oversample: int = Field(8, ge=1, le=64)
    threshold_db: float = Field(20.0, gt=0, le=200, description="array first-return threshold above the noise floor")
    min_rho: float = Field(0.3, ge=0, le=1)
    nadir_tolerance_deg: float | None = Field(None, gt=0, lt=90, description="array: a return's MUSIC "
                                              "direction must lie this close to nadir; None: the angular radius "
                                              "sqrt(2 w / R) of the first range kernel (width w) on a surface R "
                                              "below, at least 4 deg, at most half the -3 dB beamwidth")
    array_dynamic_range_db: float | None = Field(15.0, gt=0, le=300, description="array: a return more than this below "
                                                 "the nadir beam's strongest starts no return (None: off)")
    array_track: bool = Field(True, description="array: a return within two range kernels of the altitude "
                              "predicted from the last frames may lie up to twice the nadir tolerance off nadir "
                              "(radar.imaging.array_altitude's track gate)")
    max_candidates: int = Field(24, ge=1, le=200, description="array: returns tried along the nadir beam")
    array_edge_fit: Literal["step", "flat"] = Field("step", description="array leading edge: least-squares "
                                                    "step fit, or the maximum-likelihood fit of a flat "
                                                    "surface's profile in the nadir beam (extended ground)")
    single_method: Literal["leading_edge", "peak"] = Field("leading_edge", description="single antenna: "
                                                           "first strong return, or the strongest (FFT peak)")
    doppler_method: Literal["beats", "edges"] = Field("beats", description="single antenna radial speed: "
                                                      "mean over triangles of (f_b2 - f_b1) lambda / 4 from the "
                                                      "ML-refined FFT beats, or from the up/down leading edges")
    single_threshold_db: float = Field(20.0, gt=0, le=200, description="single antenna leading-edge threshold")
    single_dynamic_range_db: float | None = Field(40.0, gt=0, le=300, description="single antenna: a return more than "
                                                  "this below its strongest starts no return (None: off)")
    nearest_in_beam_level_db: float | None = Field(None, gt=0, le=80, description="nearest_in_beam_m's cone: "
                                                   "where the single antenna's two-way gain falls this far below "
                                                   "boresight (None: to half, the -3 dB beam; a leading-edge "
                                                   "detector with tens of dB of SNR sees further out)")
    single_min_range_m: float = Field(0.3, ge=0, le=1e4, description="single antenna minimum-range gate")
    max_radial_speed_m_s: float = Field(30.0, gt=0, le=SPEED_MAX_M_S, description="up/down ramp ranges further "
                                        "apart than this speed's Doppler shift measured two different returns: invalid")
    obstacles: bool = Field(True, description="run discrete_returns (MUSIC) for obstacles")
    obstacles_every_n_frames: int = Field(1, ge=1, le=1_000_000, description="obstacle search on every n-th frame")
    obstacles_near_field: bool = Field(False, description="polish obstacle directions with spherical waves")
    max_obstacles: int = Field(4, ge=1, le=32)
    inclination: bool = Field(False, description="estimate the ground's slope under the array each frame "
                              "(radar.imaging.ground_inclination); adds ground_slope_deg columns")
    snr_reference: bool = Field(False, description="add snr_eq10_db: the Mars paper's eqs. (9)-(10) at agl_true_m "
                                "with sigma0 of the surface below at normal incidence (noise k T_sys B_n)")
    doa_grid: int = Field(15, ge=3, le=101, description="DOA image size (az x el points)")
    tracker: TrackerConfig = Field(default_factory=TrackerConfig)


class OutputConfig(Model):
    max_rays: int = Field(200, ge=0, le=1_000_000, description="rays logged per frame (decimated)")
    rerun: bool = True
    every_n_frames: int = Field(1, ge=1, le=1_000_000, description="log 3-D data every n frames (scalars every frame)")
    save_if: bool = Field(False, description="also write each frame's IF samples (if.zarr) and paths (paths.parquet), "
                          "as flightsim run --save-if does")


# --------------------------------------------------------------------------------------------- expect
#: metrics of an estimate against its truth, of the estimate alone, that are never negative, and fractions
ERROR_METRICS = ("rmse", "max_abs", "bias", "false_rate")
ESTIMATE_METRICS = ("mean", "std", "fraction_valid")
NONNEGATIVE_METRICS = ("rmse", "max_abs", "std", "fraction_valid", "false_rate")
FRACTION_METRICS = ("fraction_valid", "false_rate")


class BoundConfig(Model):
    metric: Literal["rmse", "max_abs", "bias", "mean", "std", "fraction_valid", "false_rate"] = "rmse"
    estimate: str = Field(..., min_length=1, description="telemetry column")
    truth: str | None = Field(None, min_length=1, description="telemetry column (required for rmse, max_abs, bias, "
                              "false_rate; not for mean, std, fraction_valid)")
    where_column: str | None = Field(None, description="score the frames where this column ...")
    where_min: float | None = None
    where_max: float | None = None
    time_min_s: float | None = Field(None, ge=0)
    time_max_s: float | None = Field(None, ge=0)
    max: float | None = None
    min: float | None = None
    tolerance_m: float | None = Field(None, gt=0, le=1e6, description="false_rate: error beyond this is a false "
                                      "estimate (required with false_rate, and only there)")
    min_valid_fraction: float = Field(0.95, ge=0, le=1, description="error metrics: fewer valid frames fail")

    @model_validator(mode="after")
    def _consistent(self):
        """A bound that can be scored and can fail: the checks that need no telemetry (the column names are
        checked against the run's columns by flightsim.scenario.checks)."""
        m = self.metric
        if self.max is None and self.min is None:
            raise ValueError(f"{m}({self.estimate}): give max or min (a bound without either always passes)")
        if self.max is not None and self.min is not None and not self.min < self.max:
            raise ValueError(f"min = {self.min:g} must be below max = {self.max:g} (no value can pass)")
        if m in ERROR_METRICS and self.truth is None:
            raise ValueError(f"metric {m} needs truth (the column {self.estimate} is scored against)")
        if m in ESTIMATE_METRICS and self.truth is not None:
            raise ValueError(f"metric {m} scores the estimate alone; truth = {self.truth!r} is not used")
        if m == "false_rate" and self.tolerance_m is None:
            raise ValueError("metric false_rate needs tolerance_m (the error beyond which an estimate is false)")
        if m != "false_rate" and self.tolerance_m is not None:
            raise ValueError(f"tolerance_m is only for metric false_rate, not {m}")
        if m in NONNEGATIVE_METRICS:
            if self.max is not None and self.max <= 0:
                raise ValueError(f"max = {self.max:g}: {m} is never below it (it is >= 0)")
            if self.min is not None and self.min <= 0 and self.max is None:
                raise ValueError(f"min = {self.min:g}: {m} is >= 0, the bound always passes")
        if m in FRACTION_METRICS:
            if self.min is not None and self.min > 1:
                raise ValueError(f"min = {self.min:g}: {m} is a fraction, never above 1")
            if self.max is not None and self.max > 1 and self.min is None:
                raise ValueError(f"max = {self.max:g}: {m} is a fraction, the bound always passes")
        if (self.where_min is not None or self.where_max is not None) and self.where_column is None:
            raise ValueError("where_min and where_max need where_column")
        if self.where_column is not None and self.where_min is None and self.where_max is None:
            raise ValueError(f"where_column = {self.where_column!r} needs where_min or where_max")
        if self.where_min is not None and self.where_max is not None and self.where_min > self.where_max:
            raise ValueError(f"where_min = {self.where_min:g} is above where_max = {self.where_max:g} (no frame)")
        if self.time_min_s is not None and self.time_max_s is not None and self.time_min_s > self.time_max_s:
            raise ValueError(f"time_min_s = {self.time_min_s:g} is above time_max_s = {self.time_max_s:g} "
                             "(no frame)")
        return self


class ExpectConfig(Model):
    bounds: list[BoundConfig] = Field(default_factory=list)
    baseline: Literal["constant_initial_altitude", "zero_vertical_speed", "uncorrected_single"] | None = None
    touchdown: bool | None = None
    crash: bool | None = None
    false_estimate_tolerance_m: float | None = Field(
        None, gt=0, le=1e6, description="count the single antenna's false estimates in summary.json: invalid, or "
        "farther than this from nearest_in_beam_m")


class ScenarioConfig(Model):
    simulation: SimulationConfig = Field(default_factory=SimulationConfig)
    aircraft: AircraftConfig
    navigation: NavigationConfig = Field(default_factory=NavigationConfig)
    wind: WindConfig = Field(default_factory=WindConfig)
    terrain: TerrainConfig
    radar: ScenarioRadarConfig
    interference: InterferenceConfig = Field(default_factory=InterferenceConfig)
    processing: ProcessingConfig = Field(default_factory=ProcessingConfig)
    output: OutputConfig = Field(default_factory=OutputConfig)
    expect: ExpectConfig = Field(default_factory=ExpectConfig)
