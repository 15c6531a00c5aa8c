"""A real .rrd written by the recorder and read back with rerun.chunk.RrdReader."""

from pathlib import Path

import numpy as np
import pytest

from flightsim.record.rerun_log import ENTITY_PATHS, FrameLog, RerunRecorder, read_rrd
from flightsim.record.telemetry import read_telemetry

SCALAR_SERIES = {"plots/agl/true": "agl_true_m", "plots/vz/true": "vz_true_mps", "plots/snr_db": "snr_db"}


def test_recording_reads_back_with_contract_paths_and_frame_count(tmp_path):
    rrd = tmp_path / "recording.rrd"
    n = 70  # more than one scalar batch
    with RerunRecorder(rrd, recording_id="test", series=SCALAR_SERIES, scalar_batch=32) as rec:
        v = np.array([[0, 0, 0], [10, 0, 0], [0, 10, 0]], float)
        rec.log_mesh("terrain", v, np.array([[0, 1, 2]]))
        rec.log_mesh("buildings", v + [0, 0, 5], np.array([[0, 1, 2]]))
        rec.log_array(np.zeros((4, 3)))
        for i in range(n):
            rec.log_frame(
                FrameLog(
                    frame=i,
                    sim_time_s=0.05 * i,
                    position_m=np.array([0.0, 0.0, 100.0 - i]),
                    rotation_body_to_scene=np.diag([1.0, -1.0, -1.0]),
                    scalars={"agl_true_m": 100.0 - i, "snr_db": 20.0},
                    rays_los=np.zeros((3, 2, 3)),
                    rays_nlos=np.zeros((2, 3, 3)),
                    hits=np.zeros((3, 3)),
                    beat_spectrum_db=np.linspace(-60, 0, 64),
                    range_time_row=np.zeros(64),
                    events=[("INFO", "touchdown")] if i == n - 1 else (),
                )
            )
    s = read_rrd(rrd)
    assert s.frames == n
    assert set(s.timelines) >= {"frame", "sim_time"}
    for key in ("terrain", "buildings", "aircraft", "rx_array", "trail", "rays_los", "rays_nlos", "hits",
                "beat_spectrum", "range_time", "events"):
        assert ENTITY_PATHS[key] in s.entity_paths, key
    for path in SCALAR_SERIES:
        assert s.rows[path] == n, path
    assert s.rows["world/aircraft"] == n
    assert s.rows["world/terrain"] == 1


# ------------------------------------------------------------------------------------ what each view can show
#: The archetypes each kind of view of the blueprint shows (Rerun 0.41's view classes).
VIEW_ARCHETYPES = {
    "3D": {"Mesh3D", "Points3D", "LineStrips3D", "Transform3D", "ViewCoordinates", "Boxes3D", "Arrows3D", "Asset3D",
           "Clear"},
    "2D": {"Image", "Points2D", "LineStrips2D", "Boxes2D", "Arrows2D", "DepthImage", "SegmentationImage"},
    "TimeSeries": {"Scalars", "SeriesLines", "SeriesPoints"},
    "TextLog": {"TextLog"},
    "BarChart": {"BarChart"},
    "Tensor": {"Tensor"},
}
STYLE_ONLY = {"SeriesLines", "SeriesPoints", "ViewCoordinates", "Transform3D", "Clear"}  # no data of their own


def _under(entity: str, origin: str) -> bool:
    return entity == origin or entity.startswith(origin.rstrip("/") + "/")


def view_problems(s) -> list[str]:
    """What is wrong between a read-back recording's entities and its default blueprint: an entity whose
    archetype its view cannot show, a view without data at the last frame, data no view shows."""
    problems, last = [], s.frames - 1
    assert s.views, "the recording has no blueprint"
    for v in s.views:
        shown = [e for e in s.archetypes if _under(e, v.origin)]
        for e in shown:
            bad = set(s.archetypes[e]) - VIEW_ARCHETYPES[v.kind]
            if bad:
                problems.append(f"{v.name!r} ({v.kind}) holds {e} as {sorted(bad)}")
        data = [e for e in shown if set(s.archetypes[e]) - STYLE_ONLY
                and (s.last_frame[e] is None or s.last_frame[e] <= last)]
        if not data:
            problems.append(f"{v.name!r} ({v.kind}, {v.origin}) has no data at frame {last}")
    for e, arch in s.archetypes.items():
        if set(arch) - STYLE_ONLY and not any(_under(e, v.origin) for v in s.views):
            problems.append(f"{e} ({sorted(arch)}) is in no view")
    return problems


def test_every_quantity_has_its_own_colour_and_name():
    from flightsim.record.rerun_log import QUANTITY_COLOURS, QUANTITY_NAMES, series_style

    agl = ["true", "nearest_in_beam", "single", "slant_corrected", "array", "single_track", "array_track"]
    styles = [series_style(f"plots/agl/{q}") for q in agl]
    assert len({c for c, _ in styles}) == len(agl)  # no two series of the AGL plot alike
    assert len(set(QUANTITY_COLOURS.values())) == len(QUANTITY_COLOURS)
    assert [n for _, n in styles] == [QUANTITY_NAMES[q] for q in agl]
    assert series_style("plots/vz/array") == series_style("plots/agl/array")  # the same colour in every panel
    # a series of another estimator takes a spare colour, not one of a quantity
    assert series_style("plots/slope/ground_slope")[0] not in QUANTITY_COLOURS.values()


def test_line_plot_draws_louder_higher_with_axes_ticks_and_marks():
    from flightsim.record.plots2d import heat_image, line_plot

    r = np.linspace(0.0, 200.0, 101)
    db = -170.0 + 80.0 * np.exp(-((r - 50.0) / 5.0) ** 2)  # a return at 50 m, 80 dB over the floor
    plot = line_plot(r, db, "m", [("array 50 m", 50.0, (0, 0, 255)), ("outside", 500.0, (1, 1, 1))])
    assert plot.top_db == -90.0 and np.allclose(plot.curve[:, 0], r)
    peak = int(np.argmax(db))
    assert plot.curve[peak, 1] == 0.0 and np.all(plot.curve[:, 1] >= 0.0)  # screen y down: the peak on top
    assert plot.curve[0, 1] == pytest.approx(80.0 * plot.scale, rel=1e-9, abs=0)  # the floor 80 dB below
    width, height = 200.0, 80.0 * plot.scale
    assert width / height == pytest.approx(2.5, rel=1e-9, abs=0)
    assert "0 m" in plot.tick_labels and "200 m" in plot.tick_labels and "-90 dB" in plot.tick_labels
    assert plot.mark_labels == ["array 50 m"] and plot.marks[0, :, 0].tolist() == [50.0, 50.0]
    img = heat_image(np.array([[0.0, -10.0], [-30.0, np.nan]]), 30.0)
    assert img.shape == (2, 2, 3) and img.dtype == np.uint8
    assert img[0, 0].tolist() == [253, 231, 37] and img[1, 0].tolist() == img[1, 1].tolist() == [68, 1, 84]


def test_a_synthetic_recording_places_each_archetype_in_a_view_that_shows_it(tmp_path):
    rrd = tmp_path / "recording.rrd"
    series = {"plots/agl/true": "agl_true_m", "plots/agl/array": "agl_array_m", "plots/snr_db": "snr_db"}
    n_el, n_az = 8, 16
    with RerunRecorder(rrd, recording_id="views", series=series, scene_bounds_m=[[-100, -100, 0], [100, 100, 30]]) \
            as rec:
        rec.log_mesh("terrain", np.array([[0, 0, 0], [10, 0, 0], [0, 10, 0]], float), np.array([[0, 1, 2]]))
        rec.log_mesh("aircraft_body", *_body())
        rec.log_array(np.zeros((4, 3)))
        for i in range(5):
            rec.log_frame(FrameLog(
                frame=i, sim_time_s=0.1 * i, position_m=np.array([0.0, 0.0, 50.0]), rotation_body_to_scene=np.eye(3),
                scalars={"agl_true_m": 50.0, "agl_array_m": 50.1, "snr_db": 20.0},
                rays_los=np.zeros((2, 2, 3)), rays_nlos=np.zeros((300, 2, 3)), hits=np.zeros((4, 3)),
                hit_is_los=np.array([True, False, False, True]), obstacles=np.zeros((1, 3)),
                terrain_map=np.zeros((5, 3)), beam_footprint=np.zeros((33, 3)),
                beat_spectrum_db=np.linspace(-170, -90, 64), beat_range_axis_m=np.linspace(0, 100, 64),
                beat_marks=[("true", 50.0), ("array", 50.1)],
                doa_spectrum=np.zeros((n_el, n_az)), doa_axes=(np.linspace(-np.pi, np.pi, n_az, endpoint=False),
                                                               np.linspace(np.pi / 6, np.pi / 2, n_el)),
                doa_marks=[("array", 0.0, np.pi / 2)], range_time_row=np.zeros(64),
                events=[("INFO", "start")] if i == 0 else ()))
    s = read_rrd(rrd)
    assert view_problems(s) == []
    assert {v.kind for v in s.views} == {"3D", "2D", "TimeSeries", "TextLog"}
    assert s.archetypes["radar/doa_spectrum"] == ("Image",) and s.archetypes["radar/beat_spectrum"] == ("LineStrips2D",)
    assert s.archetypes["world/aircraft/body"] == ("Mesh3D",)


def _body():
    from flightsim.record.aircraft_mesh import body_mesh

    verts, faces = body_mesh("multirotor", (0.5, 0.5, 0.2))
    assert verts.shape == (56, 3) and faces.shape == (84, 3) and faces.max() == 55
    assert np.ptp(verts[:, 0]) == pytest.approx(0.5 + 2 * 0.07, rel=0.2, abs=0)  # arms to the corners, rotors
    return verts, faces


# --------------------------------------------------------------------------------------------- real runs
ROOT = Path(__file__).resolve().parents[2]


def test_a_landing_recording_fills_every_view_and_logs_the_touchdown_once(tmp_path):
    """The urban landing from 4 m (touchdown in about 1.5 s, at 4 Hz): read back from the .rrd, every view of
    the default blueprint shows an archetype it can draw and has data at the last frame, and the events hold
    the start, the touchdown once and the end."""
    from flightsim import Simulation, load_scenario
    from flightsim.record.telemetry import read_telemetry

    sim = Simulation(load_scenario(ROOT / "scenarios" / "earth_landing_urban.toml", [
        "aircraft.initial.position_enu_m=[0.0,0.0,4.0]", "simulation.duration_s=5.0", "radar.frame_rate_hz=4.0",
        "processing.n_rays=2048"]))
    _, summary = sim.run(tmp_path)
    assert summary["end_reason"] == "touchdown"
    s = read_rrd(tmp_path / "recording.rrd")
    assert s.frames == read_telemetry(tmp_path).num_rows >= 4
    assert view_problems(s) == []
    kinds = sorted(v.kind for v in s.views)
    assert kinds == ["2D", "2D", "2D", "3D", "TextLog", "TimeSeries", "TimeSeries", "TimeSeries"]
    events = s.texts["events"]
    assert sum(t.startswith("touchdown") for t in events) == 1
    assert events[0].startswith("start: earth_landing_urban")
    assert events[-1] == f"end: touchdown after {s.frames} frames"
    assert s.archetypes["world/aircraft/body"] == ("Mesh3D",)
    assert "Points2D" in s.archetypes["radar/doa_spectrum/estimates"]


def test_an_obstacle_held_over_twenty_frames_is_one_event(tmp_path):
    """Hovering at 20 m beside a 2 m square post 10 m tall, its face 4 m east: the array reports it on every
    frame (26 of 26), and the recording's events name it once, on its track's first frame."""
    from flightsim import Simulation
    from flightsim.scenario import scenario_from_dict
    from tests.flightsim.test_runner import hover_data

    d = hover_data(duration_s=2.5)
    d["terrain"]["layers"].append({"type": "boxes", "name": "post", "material": "ground",
                                   "boxes": [{"center_m": [5.0, 0.0], "size_m": [2.0, 2.0], "height_m": 10.0}]})
    d["terrain"]["include_buildings"] = True
    d["processing"]["obstacles"] = True
    table, _ = Simulation(scenario_from_dict(d)).run(tmp_path)
    assert sum(table.column("obstacle_valid").to_pylist()) >= 20
    events = read_rrd(tmp_path / "recording.rrd").texts["events"]
    obstacle = [t for t in events if t.startswith("obstacle at")]
    assert len(obstacle) == 1, obstacle


def test_a_ula_recording_draws_its_doa_spectrum_as_a_line_with_marks(tmp_path):
    """A 4-element ULA over flat ground (hovering, 3 frames): the DOA spectrum is a line over the angle from
    broadside with its marks, and every view shows what it holds."""
    from flightsim import Simulation
    from flightsim.scenario import scenario_from_dict
    from tests.flightsim.test_runner import hover_data

    d = hover_data(duration_s=0.25)
    d["radar"]["array"] = {"type": "ula", "nx": 4}
    Simulation(scenario_from_dict(d)).run(tmp_path)
    s = read_rrd(tmp_path / "recording.rrd")
    assert view_problems(s) == []
    assert s.archetypes["radar/doa_spectrum"] == ("LineStrips2D",)
    assert "LineStrips2D" in s.archetypes["radar/doa_spectrum/estimates"]


def _entity_frames(path: Path) -> dict[str, list[tuple[int, str]]]:
    """Entity -> (frame, archetype) of each of its rows on the frame timeline, read back with RrdReader."""
    from rerun.chunk import RrdReader

    out: dict[str, list[tuple[int, str]]] = {}
    for c in RrdReader(str(path)).stream().to_chunks():
        batch = c.to_record_batch()
        if c.is_static or "frame" not in batch.schema.names:
            continue
        archs = {(f.metadata or {}).get(b"rerun:archetype", b"").decode().rsplit(".", 1)[-1] for f in batch.schema}
        arch = "Clear" if "Clear" in archs else "Mesh3D" if "Mesh3D" in archs else "other"
        entity = str(c.entity_path).lstrip("/")
        out.setdefault(entity, []).extend((int(k), arch) for k in batch.column("frame").to_pylist())
    return out


def test_a_streamed_recording_logs_each_tile_when_it_is_made_and_clears_it_when_dropped(tmp_path):
    """A cruise over streamed ground: an entity per tile, ``world/terrain/tiles/<i>_<j>`` (and the streamed
    rocks' under ``world/terrain/<name>``), its mesh logged at the frame it is first loaded and cleared at the
    frame it has been dropped; the static terrain mesh is not logged."""
    from flightsim import Simulation
    from flightsim.scenario import scenario_from_dict

    from .test_runner import hover_data

    d = hover_data(duration_s=2.0)
    d["terrain"]["layers"] = [{"type": "fractal", "tile_m": 8.0, "pixel_m": 2.0, "rms_height_m": 0.3,
                               "material": "ground"},
                              {"type": "rocks", "tile_m": 8.0, "density_per_km2": 20000.0, "name": "rocks"}]
    d["aircraft"]["plan"] = [{"type": "translate", "target_enu_m": [200.0, 0.0, 20.0], "speed_m_s": 10.0}]
    d["processing"]["n_rays"] = 512
    sim = Simulation(scenario_from_dict(d))
    sim.run(tmp_path)
    s = read_rrd(tmp_path / "recording.rrd")
    assert "world/terrain" not in s.entity_paths  # the streamed ground is logged tile by tile
    frames = _entity_frames(tmp_path / "recording.rrd")
    tiles = {e: v for e, v in frames.items() if e.startswith("world/terrain/tiles/")}
    assert len(tiles) <= sim.scene.streams["fractal_0"].made  # a tile made and dropped between frames is not seen
    for e, rows in tiles.items():
        kinds = [a for _, a in rows]
        # logged when seen loaded, cleared when dropped (and logged again if the aircraft comes back to it)
        assert kinds == ["Mesh3D", "Clear"] * (len(kinds) // 2) + ["Mesh3D"] * (len(kinds) % 2), e
    cleared = {e for e, rows in tiles.items() if rows[-1][1] == "Clear"}
    first = {e: rows[0][0] for e, rows in tiles.items()}
    assert cleared and min(first.values()) == 0 and max(first.values()) > 5  # made along the way, dropped behind
    # at every frame the tile under the aircraft is shown: logged by then and not cleared yet
    east = read_telemetry(tmp_path).column("east_m").to_numpy()
    assert east[-1] - east[0] > 4.0
    for k, x in enumerate(east):
        rows = tiles[f"world/terrain/tiles/{int(np.floor(x / 8.0))}_0"]
        assert [a for f, a in rows if f <= k][-1] == "Mesh3D", (k, x, rows)
    # and the tiles shown at the end are those around the aircraft and ahead of it (5 s at under 10 m/s)
    ahead = np.array([(int(e.rsplit("/", 1)[1].split("_")[0]) + 0.5) * 8.0 - east[-1] for e in tiles
                      if e not in cleared])
    assert np.all((ahead > -8.0) & (ahead < 5 * 10.0 + 8.0)) and len(ahead) < len(tiles)
    assert any(e.startswith("world/terrain/rocks/") for e in frames)
    assert not view_problems(s)
