"""The scenario runner: :class:`Simulation` flies a scenario and measures it frame by frame.

Per scenario, once (``Simulation(scenario)``): the scene (flightsim.scene_builder), the ray caster, the radar
and its modes, mount and array (flightsim.radar_setup), the collision world and the aircraft. Per run:

    frames():  the flight's states (flightsim.flying) -> at each radar frame, the frame pipeline
               (flightsim.pipeline: truth, ray stage, receiver, range cube, registered estimators) -> Frame
    run():     the frames handed to the registered output sinks (flightsim.sinks), each closed at the end

A frame is measured once the FDM has flown its ramps; the collision world watches every FDM step, and a crash
ends the run at its time, without the frame in flight. The seed fixes every draw through independent
``numpy.random.SeedSequence`` sub-streams (scene generation, attitude-estimate noise, receiver noise,
turbulence, the barometer).

A plan segment flying on a radar estimate (``altitude_source``) closes the loop: each processed frame's row is
handed to the flight (flightsim.flying.Flight.hand_over) before the FDM steps on, so that frame loop is
serial.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import signal
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from flightsim import sinks as sink_registry
from flightsim.errors import Terminated, UserError
from flightsim.fdm import EARTH, FDM, MARS, DivergedError, SceneFrame, aircraft_spec
from flightsim.flying import ContactWatch, Flight
from flightsim.pipeline import Frame, FramePipeline, Probes, RayStage
from flightsim.radar_setup import ModeSelector, build_radar_setup
from flightsim.run_state import LEFT_TERRAIN_S, RunState
from flightsim.scenario.interference import build_interference
from flightsim.scenario.loader import Scenario
from flightsim.scene_builder import build_plan, build_scene, footprint_points
from radar.frames import body_to_scene
from terrain.collision import CollisionWorld
from terrain.scene import FollowingCaster

_PIPELINE_BY_DEFAULT = True


def set_pipeline_default(enabled: bool) -> bool:
    """Whether Simulations built without ``pipeline=`` pipeline their frame loop on two or more cores (True
    to start with); returns the previous setting. Sweep workers, one process per core, set False."""
    global _PIPELINE_BY_DEFAULT
    previous, _PIPELINE_BY_DEFAULT = _PIPELINE_BY_DEFAULT, bool(enabled)
    return previous


class Simulation:
    """A scenario ready to run: everything fixed per scenario is built here, once.

    ``frames()`` yields :class:`flightsim.pipeline.Frame` objects; ``run(out_dir)`` hands them to the output
    sinks and returns the telemetry table and the summary dict. ``pipeline`` (None: by the cores) runs the
    next frame's ray stage beside this frame's processing, the telemetry the same bit for bit; ``probes`` are a
    benchmark's hooks (:class:`flightsim.pipeline.Probes`).
    """

    def __init__(self, scenario: Scenario, pipeline: bool | None = None, probes: Probes | None = None):
        if not isinstance(scenario, Scenario):
            raise UserError(f"scenario: expected a flightsim Scenario (load_scenario), got {type(scenario).__name__}")
        self.scenario = scenario
        self.pipeline = pipeline
        self.probes = probes or Probes()
        #: the kind of ray-stage worker of the last pipelined run ("process" or "thread"), None when serial
        self.ray_stage_worker: str | None = None
        cfg = self.cfg = scenario.config
        ss = np.random.SeedSequence(cfg.simulation.seed)
        s_scene, s_nav, s_noise, s_turb, s_baro = ss.spawn(5)  # the first four as spawn(4) gives them
        self._nav_seed, self._noise_seed = s_nav, s_noise
        self.baro_seed = s_baro
        self.turbulence_seed = int(s_turb.generate_state(1)[0] % (2**31 - 1))
        # scene, rays, radar
        self.scene, self.building_names = build_scene(cfg, np.random.default_rng(s_scene), scenario.base_dir,
                                                    scenario.source)
        self.ray_backend = cfg.terrain.ray_backend
        # a streamed scene's caster changes with its tiles: the radar holds one that follows it
        own = FollowingCaster(self.scene) if self.scene.streams else self.scene.caster
        self.caster = self.probes.wrap(self.probes.ray_caster, own)
        self.setup = build_radar_setup(cfg, self.scene, self.caster, f"{scenario.source}: radar", scenario.base_dir)
        intf = build_interference(cfg, scenario.base_dir, scenario.source, cfg.simulation.seed)
        if intf is not None:  # [[interference.sources]] (radar.interference)
            self.setup = dataclasses.replace(self.setup, interference=intf)
        self._mode_index = 0
        # flight
        s = cfg.simulation
        planet = MARS if s.planet == "mars" else EARTH
        self.scene_frame = SceneFrame(planet, math.radians(s.origin_lat_deg), math.radians(s.origin_lon_deg),
                                      s.origin_alt_m)
        self.fdm_dt_s = 1.0 / s.fdm_rate_hz
        self.fdm_class = FDM
        self.fdm = None
        spec = aircraft_spec(cfg.aircraft.model)
        if spec.planet != s.planet:
            raise UserError(f"{scenario.source}: aircraft.model = {cfg.aircraft.model!r}: flies on {spec.planet}, "
                            f"the scenario is on {s.planet}")
        self.spec = spec
        if not cfg.aircraft.plan and cfg.aircraft.trajectory_file is None:
            raise UserError(f"{scenario.source}: aircraft.plan: give [[aircraft.plan]] segments or trajectory_file")
        if cfg.aircraft.trajectory_file is None and cfg.aircraft.initial is None:
            raise UserError(f"{scenario.source}: aircraft.initial: required with a plan")
        self.plan = build_plan(cfg)
        #: the Flight of the last run (its contact watch's first contact, the segment it ended in)
        self.flight: Flight | None = None
        self.airframe_box_m = cfg.aircraft.airframe_box_m or (max(spec.chord_m, 0.3), spec.span_m, 0.12)
        self.collision = CollisionWorld(self.scene)
        self.truth_rays = 1024
        self.state = RunState()
        self._check_sources()

    def _check_sources(self) -> None:
        """Every radar altitude source of the plan has its columns in this run's telemetry."""
        from flightsim.flying import RADAR_SOURCES

        if self.cfg.aircraft.trajectory_file is not None:
            return
        names = None
        for i, seg in enumerate(self.plan):
            if seg.altitude_source not in RADAR_SOURCES:
                continue
            names = {o.name for o in self.outputs()} if names is None else names
            for col in RADAR_SOURCES[seg.altitude_source]:
                if col not in names:
                    raise UserError(f"{self.scenario.source}: aircraft.plan.{i}.altitude_source = "
                                    f"{seg.altitude_source!r}: this run writes no {col} column")

    @property
    def reads_radar(self) -> bool:
        """Whether a plan segment flies on a radar estimate: the next frame's state depends on this frame's."""
        from flightsim.flying import RADAR_SOURCES

        return self.cfg.aircraft.trajectory_file is None and any(seg.altitude_source in RADAR_SOURCES
                                                                 for seg in self.plan)

    # --- the radar of the frame being processed (its mode's) -------------------------------------------------
    @property
    def mode(self):
        """The radar mode (flightsim.radar_setup.RadarMode: radar, fmcw, receiver, front, materials) of the frame
        being processed; mode 0, the [radar] table, between runs."""
        return self.setup.modes[self._mode_index]

    @property
    def mode_index(self) -> int:
        """The index of :attr:`mode` in ``setup.modes``."""
        return self._mode_index

    @property
    def modes(self) -> tuple:
        """The radar modes of ``[[radar.modes]]`` (mode 0 the [radar] table); empty without them."""
        return self.setup.modes if self.setup.switching else ()

    def ray_stage(self) -> RayStage:
        """The ray stage of this Simulation's frames (what a pipelined loop's worker runs)."""
        return self.probes.wrap(self.probes.ray_stage, RayStage(self.setup, self.scene.seed, lambda: self.mode))

    # --- frames ---------------------------------------------------------------------------------------------
    def frames(self, duration_s: float | None = None) -> Iterator[Frame]:
        """Fly the scenario and yield each radar frame; ``self.state`` (a RunState) says how the run ends.

        A frame is measured at the state where it is due, once the FDM has flown its ramps (or, when the ramps
        fill the frame to within an FDM step, as the next frame falls due; the last frame, when the flight or
        the duration ends first): the collision world watches every FDM step, and a crash during a frame's
        ramps ends the run without that frame (its echoes would come from inside the ground)."""
        from flightsim import raystage
        from flightsim.allocator import frame_settings
        from radar.synthesis import set_threads

        # freed memory kept for the frames' numpy temporaries, one BLAS thread while the frames run (restored
        # when they end): flightsim.allocator
        with frame_settings():
            duration = self.cfg.simulation.duration_s if duration_s is None else duration_s
            run = _FrameLoop(self)
            pipelined = self._pipelined()
            # pipelined: a frame's ray stage starts in a worker (flightsim.raystage: a forked process, or a thread)
            # as the frame falls due, and the frame is processed once the next frame has fallen due and its ray
            # stage is under way beside it. The FDM flies no differently (nothing the frames compute feeds back
            # into it), and every end is decided in the serial order: a frame flown before an end is processed
            # before it.
            pool = raystage.start(run.ray_stage) if pipelined else None
            self.ray_stage_worker = pool.kind if pool is not None else None
            threads_before = set_threads(1) if pipelined else None  # the second core runs the ray stage
            try:
                yield from run.frames(duration, pool)
            finally:
                if pool is not None:
                    pool.close()
                    set_threads(threads_before)
                self._mode_index = 0  # the Simulation's radar is mode 0 again between runs

    def _pipelined(self) -> bool:
        """Whether the frame loop runs the next frame's ray stage beside this frame's processing: with two
        cores or more (unless :func:`set_pipeline_default` turned that off, as sweep workers do), never when a
        radar mode (chosen from the previous frame's estimate) decides the next frame's radar or the flight
        control flies on the radar's estimate (:attr:`reads_radar`); ``self.pipeline`` True or False overrides
        the cores."""
        serial = self.setup.switching or self.reads_radar or bool(self.scene.streams)  # a worker's scene is a copy
        if self.pipeline is not None:
            return bool(self.pipeline) and not serial
        from radar.numeric import available_cores

        return _PIPELINE_BY_DEFAULT and available_cores() >= 2 and not serial

    # --- run ------------------------------------------------------------------------------------------------
    def run(self, out_dir, *, overwrite: bool = False, progress: bool = False, spawn: bool = False,
            connect_url: str | None = None, duration_s: float | None = None, save_if: bool = False):
        """Run the scenario into ``out_dir`` through the registered sinks (telemetry.parquet, recording.rrd,
        summary.json, scenario.resolved.toml). Returns (telemetry table, summary dict). The directory is locked
        for the run (a second run into it is a one-line error) and a previous run's files in it are replaced
        only now, when this one starts writing. Every sink is closed whatever ends the run: a failure mid-run
        keeps the frames computed so far and writes a summary with end_reason "error" ("interrupted" on
        Ctrl-C, "terminated" on SIGTERM) before re-raising; a sink that fails to finish its file (a full disk)
        sets ``end.error`` and the run ends the same way. ``save_if`` also writes the raw data (if.zarr,
        paths.parquet: flightsim.sinks.raw). A signal that arrives while the sinks close is held
        until they have closed."""
        from flightsim.rundir import RunDirLock, check_out_dir

        with RunDirLock(check_out_dir(out_dir, overwrite)), _sigterm_raises():
            return self._run(out_dir, overwrite, progress, spawn, connect_url, duration_s, save_if)

    def _run(self, out_dir, overwrite, progress, spawn, connect_url, duration_s, save_if=False):
        from flightsim.rundir import prepare_out_dir
        from flightsim.sinks.base import RunContext, RunEnd

        out = prepare_out_dir(out_dir, overwrite)
        wall0 = time.perf_counter()
        duration = self.cfg.simulation.duration_s if duration_s is None else duration_s
        frames = self.frames(duration)
        ctx = RunContext(self, out, self.outputs(), {"spawn": spawn, "connect_url": connect_url,
                                                    "save_if": save_if})
        opened = []
        error: BaseException | None = None
        n, last_t = 0, 0.0
        bar = _progress(duration) if progress else None
        self.state = RunState()
        try:
            for cls in list(sink_registry.SINKS.values()):
                if cls.enabled(ctx):
                    opened.append(cls(ctx))
            for f in frames:
                n += 1
                if bar is not None:  # the last frame may end a rounding past the duration: the bar stops at it
                    bar.update(min(f.estimates["sim_time_s"], duration) - min(last_t, duration))
                last_t = f.estimates["sim_time_s"]
                for sink in opened:
                    sink.write(f)
        except KeyboardInterrupt as err:
            self.state.end("interrupted")
            error = err
        except Terminated as err:
            self.state.end("terminated")
            error = err
        except Exception as err:
            self.state.end("error")
            error = err
        finally:
            with _signals_held():  # a second Ctrl-C must not cut the closing short
                frames.close()
                if bar is not None:
                    bar.close()
                end = RunEnd(self.state, n, last_t, error, 0.0)
                for sink in opened:
                    if sink.name == "summary":
                        end.wall_time_s = time.perf_counter() - wall0
                    end.results[sink.name] = sink.close(end)
        if end.error is not None:  # the run's, or one a sink met closing (a full disk), which it recorded
            raise end.error
        return end.results["telemetry"], end.results["summary"]

    def outputs(self) -> tuple:
        """Every telemetry column a run of this scenario writes (flightsim.estimators.Output), in file order."""
        from flightsim.record.telemetry import telemetry_columns

        outs = FramePipeline(self.setup, self.scene, self.collision, self.cfg.navigation, lambda: self.mode).outputs()
        order = [c.name for c in telemetry_columns(o.column() for o in outs)]
        by_name = {o.name: o for o in outs}
        return tuple(by_name[n] for n in order)


class _FrameLoop:
    """One run of the frame loop: the flight stepped to each frame, the frames processed in order, every end
    (duration, flight's end, crash, touchdown, divergence) decided in the serial order."""

    def __init__(self, sim: Simulation):
        self.sim = sim
        self.state = sim.state = RunState()
        self.selector = ModeSelector(sim.setup.modes) if sim.setup.switching else None
        if self.selector is not None:
            self.state.mode_switches = self.selector.switches
        self.pipeline = FramePipeline(sim.setup, sim.scene, sim.collision, sim.cfg.navigation, lambda: sim.mode,
                                      sim.truth_rays)
        self.ray_stage = sim.ray_stage()
        self.rng_nav = np.random.default_rng(sim._nav_seed)
        self.rng_noise = np.random.default_rng(sim._noise_seed)
        self.flight = sim.flight = Flight(sim)
        self.watch: ContactWatch | None = None
        self._mode_agl_m = math.nan
        self._no_terrain_since: float | None = None  # the first of the frames finding no terrain, s

    def frames(self, duration: float, pool) -> Iterator[Frame]:
        sim, st = self.sim, self.state
        states = self.flight.states()
        k = 0
        next_t = None
        pending = pending_fut = None  # the state of the next frame, waiting for its ramps to be flown
        ready = None  # pipelined: (k, state, future) of a frame flown and not yet processed

        def flush():
            nonlocal ready
            if ready is not None:
                job, ready = ready, None
                yield self.measure(*job)

        try:
            while True:
                try:
                    s = next(states)
                except StopIteration as stop:
                    yield from flush()
                    if st.stopped:
                        break
                    if pending is not None:
                        yield self.measure(k, pending, pending_fut)
                    if stop.value == "touchdown" and st.end_reason == "duration":
                        st.set_touchdown(s)
                        st.end("touchdown")
                    break
                if self.watch is None:  # the flight's first state: its gear is known
                    self._started()
                if sim.scene.streams and sim.scene.follow(footprint_points(s.position_enu_m, s.velocity_enu_m_s)):
                    sim.collision.refresh()  # the tiles around the aircraft changed
                if s.time_s > duration + 1e-9:
                    yield from flush()
                    if st.stopped:
                        break
                    if pending is not None:
                        yield self.measure(k, pending, pending_fut)
                    break
                # a pending frame is measured once its ramps are flown, or at the latest when the next frame
                # falls due (ramps that fill the frame to within one FDM step)
                flown = pending is not None and (s.time_s + 1e-9 >= pending.time_s + sim.setup.frame_time_s
                                                 or s.time_s + 1e-9 >= next_t)
                crash = self.watch.crash(s)
                if flown:
                    if pool is not None:
                        ready = (k, pending, pending_fut)
                    else:
                        yield self.measure(k, pending, None)
                    k += 1
                    pending = pending_fut = None
                    if st.stopped:
                        break
                if crash is not None:
                    yield from flush()  # the frame flown before the crash comes first
                    if st.stopped:
                        break
                    st.crash = crash
                    st.end("crash")
                    st.end_events.append((crash["time_s"], "ERROR", f"crash at t = {crash['time_s']:.2f} s into "
                                                                    f"{crash['object']}"))
                    break
                if next_t is None:
                    next_t = s.time_s
                if s.time_s + 1e-9 < next_t:
                    continue
                pending = s
                pending_fut = pool.submit(s) if pool is not None else None
                next_t += sim.setup.frame_dt_s
                yield from flush()  # processed while the new frame's ray stage runs
                if st.stopped:
                    break
        except DivergedError as err:
            yield from flush()
            if not st.stopped:
                st.end("diverged")
                st.diverged = str(err)

    def _started(self) -> None:
        sim, f = self.sim, self.flight
        fixed_wing = sim.spec.kind != "multirotor"
        self.watch = f.watch = ContactWatch(sim.collision, sim.airframe_box_m, f.gear_body, fixed_wing, sim.fdm_dt_s,
                                            sim.spec.landing_sink_limit_m_s)
        self.state.gravity_mps2 = f.gravity
        self.state.initial_atmosphere = f.initial_atmosphere

    def measure(self, k: int, s, fut) -> Frame:
        """Radar frame ``k`` at state ``s`` (in the radar mode it selects), with its contact check; ``fut`` the
        pipelined ray stage's handle (None: the stage runs here)."""
        sim, st, probes = self.sim, self.state, self.sim.probes
        events = []
        if self.selector is not None:
            if self.selector.current is None:
                r_body = body_to_scene(s.roll_rad, s.pitch_rad, s.yaw_rad)
                antenna = np.asarray(s.position_enu_m, float) + r_body @ sim.setup.antenna_offset_body_m
                agl = float(sim.scene.agl_true_m(antenna[None])[0])
            else:
                agl = self._mode_agl_m
            sim._mode_index, events = self.selector.select(k, float(s.time_s), agl)
        paths, report = fut.result() if fut is not None else self.ray_stage(s)
        if probes.on_report is not None:
            probes.on_report(report)
        with probes.processing():
            f = self.pipeline.frame(k, s, paths, self.watch.airframe, self.rng_nav, self.rng_noise)
        if self.selector is not None:
            f.estimates["radar_mode"] = sim._mode_index
            self._mode_agl_m = f.estimates["agl_slant_corrected_m"]
            f.events[:0] = events
        self.flight.hand_over(float(s.time_s), f.estimates, f.attitude_estimate_rad)  # the flight control's word
        contact = self.watch.contact(s, f.extras["r_body"])
        if contact.kind == "crash":
            st.crash = {"time_s": float(s.time_s), "object": ", ".join(contact.objects) or "unknown",
                        "vertical_speed_mps": float(s.velocity_enu_m_s[2])}
            f.events.append(("ERROR", f"crash at t = {s.time_s:.2f} s into {st.crash['object']}"))
            st.end("crash")
        elif (contact.kind == "touchdown" or s.wow) and s.velocity_enu_m_s[2] > -0.5 and k > 0:
            st.set_touchdown(s)
            f.events.append(("INFO", f"touchdown at t = {s.time_s:.2f} s, v_z = {s.velocity_enu_m_s[2]:.2f} m/s"))
            st.end("touchdown")
        elif self._off_terrain(f, s):
            t0 = st.left_terrain["since_s"]
            f.events.append(("WARN", f"left the terrain: no surface below or in the beam since t = {t0:.2f} s"))
            st.end("left_terrain")
        st.frames += 1
        return f

    def _off_terrain(self, f: Frame, s) -> bool:
        """Whether the frame ends the run off the terrain: its vertical and its beam have found no surface for
        LEFT_TERRAIN_S (run_state)."""
        e = f.estimates
        if math.isfinite(e["agl_true_m"]) or math.isfinite(e["nearest_in_beam_m"]):
            self._no_terrain_since = None
            return False
        if self._no_terrain_since is None:
            self._no_terrain_since = float(s.time_s)
        if float(s.time_s) - self._no_terrain_since < LEFT_TERRAIN_S - 1e-9:
            return False
        self.state.left_terrain = {"time_s": float(s.time_s), "since_s": self._no_terrain_since,
                                   "position_enu_m": [float(v) for v in s.position_enu_m]}
        return True


@contextlib.contextmanager
def _sigterm_raises():
    """While a run writes, SIGTERM raises :class:`flightsim.errors.Terminated` in the main thread (the run then
    ends as on Ctrl-C); the previous handler comes back after. Off the main thread signals cannot be caught:
    nothing changes there."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum, frame):
        raise Terminated(f"signal {signum} (SIGTERM)")

    previous = signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


@contextlib.contextmanager
def _signals_held():
    """While a run's sinks close, SIGINT and SIGTERM are held (a second Ctrl-C, or the second signal of a
    scheduler, would leave the run without its summary or its compacted telemetry) and raised once they are
    closed, as KeyboardInterrupt or :class:`flightsim.errors.Terminated`. Off the main thread nothing changes."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    held: list[int] = []
    previous = {sig: signal.signal(sig, lambda signum, frame: held.append(signum))
                for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    if held and held[0] == signal.SIGINT:
        raise KeyboardInterrupt
    if held:
        raise Terminated(f"signal {held[0]} (SIGTERM)")


def _progress(total_s: float):
    from tqdm import tqdm

    return tqdm(total=total_s, unit="sim s", bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} s [{elapsed}<{remaining}]")


__all__ = ["Frame", "Path", "Simulation", "set_pipeline_default"]
