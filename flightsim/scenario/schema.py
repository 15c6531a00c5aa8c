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

from pydantic import ConfigDict, Field, ValidationInfo, field_validator

from flightsim.config import StrictModel
from flightsim.radar_config import RadarConfig

Vec3 = tuple[float, float, float]
Vec2 = tuple[float, float]

SCHEMA_VERSION = 1


class Model(StrictModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


# ------------------------------------------------------------------------------------------ simulation
class SimulationConfig(Model):
    name: str = Field("scenario", description="scenario name")
    planet: Literal["earth", "mars"] = "earth"
    duration_s: float = Field(60.0, gt=0, description="simulated time; the run ends earlier at touchdown or crash")
    seed: int = Field(0, ge=0, description="fixes every random draw of the run")
    fdm_rate_hz: float = Field(120.0, ge=20, le=1000, description="JSBSim integration rate")
    origin_lat_deg: float = Field(0.0, ge=-90, le=90)
    origin_lon_deg: float = Field(0.0, ge=-180, le=360)
    origin_alt_m: float = Field(0.0, description="height of the scene origin above the ellipsoid")


# ------------------------------------------------------------------------------------------- aircraft
class InitialStateConfig(Model):
    position_enu_m: Vec3 = Field(..., description="centre of gravity, scene frame")
    heading_deg: float = 0.0
    airspeed_m_s: float = Field(0.0, ge=0)
    flight_path_deg: float = 0.0
    bank_deg: float = 0.0
    trim: bool = True


AltitudeSourceName = Literal["truth", "single", "single_track", "array_track", "baro"]


class _Seg(Model):
    """What every ``[[aircraft.plan]]`` segment says about the altitude its vertical channel flies on
    (flightsim.fdm.autopilot, altitude sources)."""

    type: str  # each segment narrows it to its Literal (the Segment union's tag); declared here, it comes first
    altitude_source: AltitudeSourceName = Field("truth", description="what the vertical channel flies on: the "
                                                "truth, the single antenna (slant corrected), the tracked single "
                                                "antenna or array, or the barometer")
    baro_bias_m: float = Field(0.0, description="altitude_source = 'baro': the error of its reference pressure "
                               "setting; it reads this much high")

    @field_validator("baro_bias_m")
    @classmethod
    def _bias_needs_baro(cls, v: float, info: ValidationInfo) -> float:
        if v and info.data.get("altitude_source") != "baro":
            raise ValueError("only with altitude_source = 'baro'")
        return v


class CruiseSeg(_Seg):
    type: Literal["cruise"]
    duration_s: float = Field(..., gt=0)
    altitude_m: float
    airspeed_m_s: float = Field(..., gt=0)
    heading_deg: float | None = None


class ClimbSeg(_Seg):
    type: Literal["climb"]
    vertical_speed_m_s: float
    airspeed_m_s: float = Field(..., gt=0)
    altitude_m: float | None = None
    duration_s: float = Field(600.0, gt=0)
    heading_deg: float | None = None


class GlideSeg(_Seg):
    type: Literal["glide"]
    duration_s: float = Field(..., gt=0)
    airspeed_m_s: float = Field(..., gt=0)
    heading_deg: float | None = None


class PitchStepSeg(_Seg):
    type: Literal["pitch_step"]
    duration_s: float = Field(..., gt=0)
    pitch_deg: float
    airspeed_m_s: float = Field(..., gt=0)


class BankStepSeg(_Seg):
    type: Literal["bank_step"]
    duration_s: float = Field(..., gt=0)
    bank_deg: float
    altitude_m: float
    airspeed_m_s: float = Field(..., gt=0)


class ApproachSeg(_Seg):
    type: Literal["approach"]
    touchdown_enu_m: Vec3
    heading_deg: float
    slope_deg: float = Field(..., gt=0, lt=30)
    airspeed_m_s: float = Field(..., gt=0)
    flare_height_m: float = Field(3.0, ge=0)
    flare_tau_s: float = Field(1.5, gt=0)
    duration_s: float = Field(600.0, gt=0)


class HoverSeg(_Seg):
    type: Literal["hover"]
    duration_s: float = Field(..., gt=0)
    position_enu_m: Vec3 | None = None
    yaw_deg: float = 0.0


class TranslateSeg(_Seg):
    type: Literal["translate"]
    target_enu_m: Vec3
    speed_m_s: float = Field(..., gt=0)
    tolerance_m: float = Field(0.5, gt=0)
    duration_s: float = Field(600.0, gt=0)
    yaw_deg: float = 0.0


class VerticalDescentSeg(_Seg):
    type: Literal["vertical_descent"]
    rate_m_s: float = Field(..., gt=0)
    duration_s: float = Field(600.0, gt=0)
    yaw_deg: float = 0.0
    flare_height_m: float | None = Field(None, gt=0, description="skids' height above the ground below which the "
                                         "sink rate becomes min(rate, touchdown rate + h / tau); None: no flare")
    flare_tau_s: float = Field(1.0, gt=0)
    touchdown_rate_m_s: float = Field(0.3, gt=0)


Segment = Annotated[
    CruiseSeg | ClimbSeg | GlideSeg | PitchStepSeg | BankStepSeg | ApproachSeg | HoverSeg | TranslateSeg
    | VerticalDescentSeg,
    Field(discriminator="type"),
]


class AircraftConfig(Model):
    model: str = Field(..., description="a name of flightsim.fdm.AIRCRAFT")
    initial: InitialStateConfig | None = None
    plan: list[Segment] = Field(default_factory=list)
    trajectory_file: str | None = Field(None, description="kinematic mode: a trajectory CSV instead of a plan")
    airframe_box_m: Vec3 | None = Field(None, description="collision box (x, y, z) in the body frame")


# ----------------------------------------------------------------------------------------- navigation
class NavigationConfig(Model):
    attitude_noise_deg: float = Field(0.5, ge=0, description="white noise per frame on roll and pitch (1 sigma)")
    attitude_bias_deg: float = Field(0.5, description="fixed error added to roll and pitch")


# ----------------------------------------------------------------------------------------------- wind
class GustConfig(Model):
    start_s: float = Field(..., ge=0)
    magnitude_m_s: float = Field(..., ge=0)
    direction_enu: Vec3 = (0.0, 0.0, 1.0)
    ramp_s: float = Field(..., gt=0)
    steady_s: float = Field(0.0, ge=0)
    end_s: float | None = Field(None, gt=0)


class TurbulenceConfig(Model):
    severity: Literal["none", "light", "moderate", "severe"] = "light"
    wind_at_20ft_m_s: float | None = Field(None, ge=0)


class WindConfig(Model):
    steady_enu_m_s: Vec3 = (0.0, 0.0, 0.0)
    gusts: list[GustConfig] = Field(default_factory=list)
    turbulence: TurbulenceConfig | None = None


# -------------------------------------------------------------------------------------------- terrain
class _Layer(Model):
    name: str | None = Field(None, description="scene object name (default: type and index)")
    material: str | None = Field(None, description="material name (library or [terrain.materials])")
    type: str  # each layer narrows it to its Literal (the Layer union's tag); declared here, it precedes size_m


class _Patch(_Layer):
    """A layer generated on a footprint of ``size_m`` (a square side or x, y)."""

    size_m: float | Vec2 = 1000.0


class FlatLayer(_Patch):
    type: Literal["flat"]
    height_m: float = 0.0
    center_m: Vec2 = (0.0, 0.0)
    pixel_m: float | None = Field(None, gt=0)


class TiltedLayer(_Patch):
    type: Literal["tilted"]
    slope_deg: float = Field(..., ge=0, lt=80)
    aspect_deg: float = 0.0
    height_m: float = 0.0
    center_m: Vec2 = (0.0, 0.0)
    pixel_m: float | None = Field(None, gt=0)


class FractalLayer(_Patch):
    type: Literal["fractal"]
    pixel_m: float = Field(4.0, gt=0)
    hurst: float = Field(0.8, gt=0, lt=1)
    rms_height_m: float = Field(10.0, ge=0)
    height_m: float = 0.0


class CratersLayer(_Patch):
    type: Literal["craters"]
    size_m: float | Vec2 = 2000.0
    pixel_m: float = Field(4.0, gt=0)
    d_min_m: float = Field(10.0, gt=0, description="smallest crater diameter")
    d_max_m: float = Field(400.0, gt=0, description="largest crater diameter")
    density_per_km2: float = Field(50.0, ge=0, description="craters wider than d_min_m per km^2")
    slope: float = Field(2.0, gt=0, description="cumulative size-frequency power law N(>D) ~ D^-slope")
    depth_ratio: float = Field(0.2, ge=0, description="bowl depth over diameter (fresh simple craters: 0.2)")
    rim_ratio: float = Field(0.04, ge=0, description="rim height over diameter (fresh simple craters: 0.04)")
    base_rms_height_m: float = Field(0.0, ge=0, description="fractal relief under the craters")


class HeightfieldFileLayer(_Layer):
    type: Literal["heightfield_file"]
    path: str
    pixel_m: float | None = Field(None, gt=0)
    z_scale: float = 1.0


class MeshFileLayer(_Layer):
    type: Literal["mesh_file"]
    path: str
    building: bool = False


class CityBlocksLayer(_Patch):
    type: Literal["city_blocks"]
    size_m: float | Vec2 = 500.0
    block_m: float = Field(60.0, gt=0)
    street_m: float = Field(15.0, ge=0)
    lots_per_side: int = Field(2, ge=1)
    fill: float = Field(0.8, gt=0, le=1)
    height_median_m: float = Field(15.0, gt=0)
    height_sigma: float = Field(0.5, ge=0)
    max_height_m: float = Field(150.0, gt=0)
    occupancy: float = Field(0.9, ge=0, le=1)
    center_m: Vec2 = (0.0, 0.0)


class BuildingConfig(Model):
    center_m: Vec2
    size_m: Vec2
    height_m: float = Field(..., gt=0)
    base_m: float = -0.1


class BoxesLayer(_Layer):
    type: Literal["boxes"]
    boxes: list[BuildingConfig] = Field(..., min_length=1)


class WallLayer(_Layer):
    type: Literal["wall"]
    start_m: Vec2
    end_m: Vec2
    height_m: float = Field(..., gt=0)
    base_m: float = 0.0
    thickness_m: float = Field(0.0, ge=0)


Layer = Annotated[
    FlatLayer | TiltedLayer | FractalLayer | CratersLayer | HeightfieldFileLayer | MeshFileLayer | CityBlocksLayer
    | BoxesLayer | WallLayer,
    Field(discriminator="type"),
]
BUILDING_LAYERS = ("city_blocks", "boxes", "wall")


class MaterialConfig(Model):
    base: str = Field(..., description="library material it starts from (terrain.materials)")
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
    element_gain_dbi: float | None = None
    centre_m: Vec3 = Field((0.0, 0.0, 0.0), description="array centre relative to the mount, radar frame")


class MountConfig(Model):
    position_m: Vec3 = Field((0.0, 0.0, 0.0), description="antenna position in the body frame (FRD)")
    orientation_deg: Vec3 = Field((0.0, 0.0, 0.0), description="roll, pitch, yaw of the radar frame vs the body")


class RadarModeConfig(RadarConfig):
    """One entry of ``[[radar.modes]]``: a radar of its own (a preset and overrides, the keys of
    ``flightsim budget``'s table; the ``[radar]`` table's waveform and budget keys do not carry over) that
    the single antenna switches to below ``below_agl_m`` of estimated AGL, and back above
    ``below_agl_m + hysteresis_m``."""

    name: str | None = Field(None, description="label in telemetry and events (default: the preset)")
    below_agl_m: float = Field(..., gt=0, description="active below this estimated AGL")
    hysteresis_m: float = Field(100.0, ge=0, description="switch back up only above below_agl_m + this")


class ScenarioRadarConfig(RadarConfig):
    modes: list[RadarModeConfig] = Field(default_factory=list, description="radar modes switched by "
                                         "estimated AGL; the [radar] table itself is the mode above them all")
    array: ArrayConfig = Field(default_factory=ArrayConfig)
    mount: MountConfig = Field(default_factory=MountConfig)
    frame_rate_hz: float = Field(10.0, gt=0, le=1000)
    ramps_per_frame: int = Field(2, ge=1, le=64, description="ramps synthesised per frame (a triangle is 2)")
    coupling_power_dbm: float | None = Field(None, description="transmitter-to-receiver leakage")
    polarization: Literal["linear", "circular", "te", "tm"] = Field(
        "linear", description="the antenna's polarization through the specular reflections (radar.propagation."
        "polarization); te/tm: that Fresnel coefficient for every reflection")
    polarization_angle_deg: float = Field(0.0, ge=-180.0, le=180.0, description="linear: the E field's direction "
                                          "in the radar frame, from +x (forward) towards +y")


# ----------------------------------------------------------------------------------------- processing
class TrackerConfig(StrictModel):
    """``[processing.tracker]``: the altitude trackers' settings (flightsim.estimators.track); each left out is
    the default."""

    accel_noise_mps2: float | None = Field(None, gt=0, description="white vertical acceleration of the "
                                           "constant-rate model, m/s^2 (default 0.3)")
    gate_sigma: float | None = Field(None, gt=0, description="innovations beyond this many sigma are outliers "
                                     "(default 3)")
    coast_s: float | None = Field(None, gt=0, description="seconds without an accepted measurement before the "
                                  "output is no computed data (default 1)")
    latency_s: float | None = Field(None, ge=0, description="the output bus's transport delay (default 0.02 s)")


class ProcessingConfig(Model):
    n_rays: int = Field(4096, ge=16, le=10_000_000)
    max_bounces: Literal[1, 2] = 2
    max_reflectors: int = Field(8, ge=0)
    window: Literal["chebyshev", "hann", "rect"] = "chebyshev"
    sidelobe_db: float = Field(80.0, gt=0)
    oversample: int = Field(8, ge=1, le=64)
    threshold_db: float = Field(20.0, gt=0, description="array first-return threshold above the noise floor")
    min_rho: float = Field(0.3, ge=0, le=1)
    nadir_tolerance_deg: float | None = Field(None, gt=0, lt=90, description="array: a return's MUSIC "
                                              "direction must lie this close to nadir; None: the angular radius "
                                              "sqrt(2 w / R) of the first range kernel (width w) on a surface R "
                                              "below, at least 4 deg, at most half the -3 dB beamwidth")
    array_dynamic_range_db: float | None = Field(15.0, gt=0, description="array: a return more than this below "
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
    single_threshold_db: float = Field(20.0, gt=0, description="single antenna leading-edge threshold")
    single_dynamic_range_db: float | None = Field(40.0, gt=0, description="single antenna: a return more than "
                                                  "this below its strongest starts no return (None: off)")
    nearest_in_beam_level_db: float | None = Field(None, gt=0, le=80, description="nearest_in_beam_m's cone: "
                                                   "where the single antenna's two-way gain falls this far below "
                                                   "boresight (None: to half, the -3 dB beam; a leading-edge "
                                                   "detector with tens of dB of SNR sees further out)")
    single_min_range_m: float = Field(0.3, ge=0, description="single antenna minimum-range gate")
    max_radial_speed_m_s: float = Field(30.0, gt=0, description="up/down ramp ranges further apart than this "
                                        "speed's Doppler shift measured two different returns: invalid")
    obstacles: bool = Field(True, description="run discrete_returns (MUSIC) for obstacles")
    obstacles_every_n_frames: int = Field(1, ge=1, description="obstacle search on every n-th frame")
    obstacles_near_field: bool = Field(False, description="polish obstacle directions with spherical waves")
    max_obstacles: int = Field(4, ge=1, le=32)
    inclination: bool = Field(False, description="estimate the ground's slope under the array each frame "
                              "(radar.imaging.ground_inclination); adds ground_slope_deg columns")
    snr_reference: bool = Field(False, description="add snr_eq10_db: the Mars paper's eqs. (9)-(10) at agl_true_m "
                                "with sigma0 of the surface below at normal incidence (noise k T_sys B_n)")
    doa_grid: int = Field(15, ge=3, le=101, description="DOA image size (az x el points)")
    tracker: TrackerConfig = Field(default_factory=TrackerConfig)


class OutputConfig(Model):
    max_rays: int = Field(200, ge=0, description="rays logged per frame (decimated)")
    rerun: bool = True
    every_n_frames: int = Field(1, ge=1, description="log 3-D data every n frames (scalars every frame)")


# --------------------------------------------------------------------------------------------- expect
class BoundConfig(Model):
    metric: Literal["rmse", "max_abs", "bias", "mean", "std", "fraction_valid", "false_rate"] = "rmse"
    estimate: str = Field(..., description="telemetry column")
    truth: str | None = Field(None, description="telemetry column (not for std, fraction_valid)")
    where_column: str | None = Field(None, description="score the frames where this column ...")
    where_min: float | None = None
    where_max: float | None = None
    time_min_s: float | None = None
    time_max_s: float | None = None
    max: float | None = None
    min: float | None = None
    tolerance_m: float | None = Field(None, gt=0, description="false_rate: error beyond this is a false estimate")
    min_valid_fraction: float = Field(0.95, ge=0, le=1, description="error metrics: fewer valid frames fail")


class ExpectConfig(Model):
    bounds: list[BoundConfig] = Field(default_factory=list)
    baseline: Literal["constant_initial_altitude", "zero_vertical_speed", "uncorrected_single"] | None = None
    touchdown: bool | None = None
    crash: bool | None = None
    false_estimate_tolerance_m: float | None = Field(
        None, gt=0, description="count the single antenna's false estimates in summary.json: invalid, or "
        "farther than this from nearest_in_beam_m")


class ScenarioConfig(Model):
    simulation: SimulationConfig = Field(default_factory=SimulationConfig)
    aircraft: AircraftConfig
    navigation: NavigationConfig = Field(default_factory=NavigationConfig)
    wind: WindConfig = Field(default_factory=WindConfig)
    terrain: TerrainConfig
    radar: ScenarioRadarConfig
    processing: ProcessingConfig = Field(default_factory=ProcessingConfig)
    output: OutputConfig = Field(default_factory=OutputConfig)
    expect: ExpectConfig = Field(default_factory=ExpectConfig)
