"""The :class:`Recording`: a rerun ``.rrd`` file streamed from its first frame (see the package docstring)."""

from __future__ import annotations

import math
import os
import sys
from pathlib import Path

import numpy as np

from .geometry import LEDGER_TERMS, ProbeGeometry, read_frame, run_events, shape_mesh, site_patch, vertex_normals

#: the rerun-sdk version the recordings are written with (the ``viz`` extra pins it).
RERUN_VERSION = "0.41.0"
#: the timeline every frame is logged on: simulated seconds.
TIMELINE = "sim_time"
#: jet arrows: metres of arrow per newton of force (as in the env's rgb_array picture).
ARROW_PER_NEWTON = 0.5
#: runs that get a tab of their own in the viewer layout.
LAYOUT_RUNS = 10
#: wall seconds between the batcher's writes to the file (what a killed process can lose at most).
FLUSH_SECONDS = 1.0
#: the live targets a recording may stream to instead of a file: "spawn" starts a rerun viewer and streams to it
#: (without a display, as on a headless server, it serves the stream like "serve"),
#: "serve" serves the stream over gRPC for viewers that connect (its address is printed), "memory" keeps it in
#: memory (``Recording.memory``; for notebooks and tests); a ``rerun+http://`` address streams to a running viewer.
LIVE_TARGETS = ("spawn", "serve", "memory")


def has_display() -> bool:
    """False on Linux without an X or Wayland display (where "spawn" serves the stream instead)."""
    return not sys.platform.startswith("linux") or bool(os.environ.get("DISPLAY")
                                                        or os.environ.get("WAYLAND_DISPLAY"))


def is_live(target) -> bool:
    """True when ``target`` is a live target (:data:`LIVE_TARGETS` or a ``rerun+http://`` address), not a file."""
    return isinstance(target, str) and (target in LIVE_TARGETS or target.startswith("rerun+http://"))

COLOURS = {"asteroid": (150, 130, 110), "surface": (181, 155, 124), "chassis": (217, 83, 79),
           "blocks": (60, 60, 60), "centre_of_mass": (255, 200, 0), "trajectory": (255, 160, 0), "contacts": (40, 200, 60),
           "jets": (31, 119, 180), "site": (44, 160, 44)}


def import_rerun():
    """The ``rerun`` module, or an ImportError saying how to install it."""
    try:
        import rerun
    except ImportError:
        raise ImportError(f"rerun recordings need rerun-sdk=={RERUN_VERSION}: pip install -e .[viz]") from None
    if rerun.__version__ != RERUN_VERSION:
        import warnings

        warnings.warn(f"rerun-sdk {rerun.__version__} is installed; recordings are made with {RERUN_VERSION} "
                      f"(pip install -e .[viz])", stacklevel=3)
    return rerun


class Recording:
    """A rerun recording of one or more runs of the simulator, written to ``path`` as it goes.

    Args:
        path: the ``.rrd`` file to write (its folder must exist; an existing file is replaced), or a live
            target (:data:`LIVE_TARGETS`: "spawn" a viewer, "serve" over gRPC, "memory", or a viewer's
            ``rerun+http://`` address).
        sim: a :class:`flexland_env.dynamics.Simulator` to start a run with at once (named
            ``run``), or None to start runs later with :meth:`start_run`.
        run: the name of that first run (the entity subtree ``/<run>``).
        site: the landing site [m, body frame] the drift is measured from and the surface patch is
            centred on (default: ``sim.asteroid.site``, the surface point below the start).
        patch_half_width, patch_spacing: the contact-surface patch around the site [m].
        trajectory_points: the centre-of-mass line strip logged per frame holds at most
            ``trajectory_points + 1`` points: the frames at a stride (1, 2, 4, ...) doubled whenever
            more than ``stride * trajectory_points`` frames were logged, plus the last frame.
        application_id: rerun's application id (the viewer groups recordings by it).

    The file is streamed from the start (written at least every ``FLUSH_SECONDS`` of wall time);
    :meth:`close` (or leaving the ``with`` block, also on an exception) flushes and finalises it.
    """

    def __init__(self, path, sim=None, *, run: str = "landing", site=None, patch_half_width: float = 15.0,
                 patch_spacing: float = 0.5, trajectory_points: int = 250, application_id: str = "flexland"):
        rr = import_rerun()
        self._rr = rr
        self.path = path if is_live(path) else Path(path)
        if not is_live(path) and not self.path.parent.is_dir():
            raise FileNotFoundError(f"rerun recording {str(path)!r}: folder {str(self.path.parent)!r} does not exist")
        if not (isinstance(trajectory_points, int) and trajectory_points >= 2):
            raise ValueError(f"trajectory_points={trajectory_points!r}: must be an integer >= 2")
        self.patch = (float(patch_half_width), float(patch_spacing))
        self.trajectory_points = trajectory_points
        self.stream = rr.RecordingStream(application_id,
                                         batcher_config=rr.ChunkBatcherConfig(flush_tick=FLUSH_SECONDS))
        self.stream.set_log_tick_enabled(False)
        self.stream.set_log_time_enabled(False)
        self.memory = None
        if not is_live(path):
            self.stream.save(str(self.path))
        elif path == "spawn" and has_display():
            self.stream.spawn()
        elif path in ("spawn", "serve"):  # no screen for a viewer's window: serve the stream instead
            reason = "" if path == "serve" else " (no display for a viewer window)"
            print(f"rerun: serving the recording at {self.stream.serve_grpc()}{reason}; watch it with: "
                  f"rerun --connect ADDRESS")
        elif path == "memory":
            self.memory = self.stream.memory_recording()
        else:
            self.stream.connect_grpc(path)
        self.stream.log("/", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        self.frames: dict[str, int] = {}  # frames logged per run
        self.sim = None
        self.run = None
        self._shape_logged = False
        self._closed = False
        if sim is not None:
            try:
                self.start_run(sim, run, site=site)
            except BaseException:
                self.close()
                raise

    # ------------------------------------------------------------------ runs
    def start_run(self, sim, run: str, site=None) -> None:
        """Start logging ``sim`` under ``/<run>``: logs the run's static geometry (the asteroid's shape
        once per recording, the surface patch around ``site``, the chassis triangles)."""
        rr = self._rr
        if self._closed:
            raise RuntimeError(f"rerun recording {str(self.path)!r} is closed")
        if not run or run.startswith("/") or run in self.frames or run == "asteroid":
            raise ValueError(f"run={run!r}: must be a new, non-empty name not starting with '/' (runs so far: "
                             f"{sorted(self.frames)}, and 'asteroid' is taken)")
        self.sim, self.run = sim, run
        self.geometry = ProbeGeometry.of(sim, site)
        self.frames[run] = 0
        self._trajectory: list[np.ndarray] = []
        self._events_seen = 0
        log = self.stream.log
        if not self._shape_logged:
            vertices, faces, name = shape_mesh(sim)
            log("asteroid/shape", rr.Mesh3D(vertex_positions=vertices.astype(np.float32), triangle_indices=faces,
                                            vertex_normals=vertex_normals(vertices, faces).astype(np.float32),
                                            albedo_factor=COLOURS["asteroid"]), static=True)
            log("asteroid/shape", rr.TextDocument(f"shape model {name}: {len(vertices)} vertices, {len(faces)} faces, "
                                                  "body frame [m]"), static=True)
            self._shape_logged = True
        vertices, triangles, normals = site_patch(sim, self.geometry, *self.patch)
        log(f"{run}/site/surface", rr.Mesh3D(vertex_positions=vertices.astype(np.float32), triangle_indices=triangles,
                                             vertex_normals=normals.astype(np.float32),
                                             albedo_factor=COLOURS["surface"]), static=True)
        log(f"{run}/site/point", rr.Points3D([self.geometry.site], colors=COLOURS["site"], radii=0.05), static=True)
        log(f"{run}/probe/chassis", rr.Mesh3D.from_fields(triangle_indices=self.geometry.triangles,
                                                          albedo_factor=COLOURS["chassis"]), static=True)
        n_blocks = len(self.geometry.footprints)
        log(f"{run}/probe/blocks", rr.Cylinders3D.from_fields(
            lengths=[self.geometry.block_height] * n_blocks, radii=[self.geometry.block_radius] * n_blocks,
            colors=COLOURS["blocks"]), static=True)
        for name, radius in (("centre_of_mass", 0.04), ("contacts", 0.02)):
            log(f"{run}/probe/{name}", rr.Points3D.from_fields(colors=COLOURS[name], radii=radius), static=True)
        log(f"{run}/probe/trajectory", rr.LineStrips3D.from_fields(colors=COLOURS["trajectory"], radii=0.01), static=True)
        log(f"{run}/probe/jets", rr.Arrows3D.from_fields(colors=COLOURS["jets"]), static=True)
        log(f"{run}/scalars/energy", rr.SeriesLines(names=list(LEDGER_TERMS)), static=True)
        self._send_layout()

    def _send_layout(self) -> None:
        """The viewer layout: a tab per run (the first ``LAYOUT_RUNS``) with a close-up of its site, its
        plots and events, and a tab of the whole asteroid."""
        import rerun.blueprint as rrb

        runs = [rrb.Horizontal(
            rrb.Spatial3DView(name=f"{run}: landing site", origin="/", contents=[f"/{run}/site/**", f"/{run}/probe/**"]),
            rrb.Vertical(rrb.TimeSeriesView(name=f"{run}: energy [J]", origin=f"/{run}/scalars/energy"),
                         rrb.TimeSeriesView(name=f"{run}: scalars", origin=f"/{run}/scalars",
                                            contents=["$origin/**", "- $origin/energy"])),
            rrb.TextLogView(name=f"{run}: events", origin=f"/{run}/events"), column_shares=[3, 2, 1], name=run)
            for run in list(self.frames)[:LAYOUT_RUNS]]
        self.stream.send_blueprint(rrb.Blueprint(rrb.Tabs(
            *runs, rrb.Spatial3DView(name="asteroid", origin="/", contents=["/asteroid/**", "/*/probe/**"]))))

    # ------------------------------------------------------------------ frames
    def frame(self, time: float | None = None, scalars: dict | None = None, jets=None, sim=None) -> None:
        """Log the simulator's current state as one frame at ``time`` [s] on ``sim_time`` (default: the
        simulator's time), with extra ``scalars`` (name -> finite number, logged as
        ``/<run>/scalars/<name>``; e.g. ``{"reward/drift": -0.1}``) and ``jets`` (B, 3) [N, body frame]
        (default: the force the simulator applies now); ``sim`` replaces the run's simulator object from
        here on (an env hands out its simulator with the current pose written in)."""
        rr = self._rr
        if self.sim is None or self._closed:
            raise RuntimeError(f"rerun recording {str(self.path)!r}: "
                               + ("closed" if self._closed else "no run started (pass sim or call start_run)"))
        if sim is not None:
            self.sim = sim
        extra = {}
        for name, value in (scalars or {}).items():
            if not isinstance(name, str) or not name or name.startswith("/"):
                raise ValueError(f"scalar name {name!r}: must be a non-empty string not starting with '/'")
            try:
                extra[name] = float(value)
            except (TypeError, ValueError):
                raise ValueError(f"scalar {name!r} = {value!r}: not a number") from None
            if not math.isfinite(extra[name]):
                raise ValueError(f"scalar {name!r} = {value!r}: not finite")
        f = read_frame(self.sim, self.geometry, jets)
        time = f.time if time is None else float(time)
        if not math.isfinite(time):
            raise ValueError(f"time={time!r}: must be finite [s]")
        positions = np.concatenate([f.chassis, f.block_centres, f.com[None]])
        if not np.all(np.isfinite(positions)):
            raise ValueError(f"{self.run} at t = {time} s: the probe's positions are not finite")
        run, log = self.run, self.stream.log
        self.stream.set_time(TIMELINE, duration=time)
        log(f"{run}/probe/chassis", rr.Mesh3D.from_fields(vertex_positions=f.chassis.astype(np.float32),
                                                          vertex_normals=f.normals.astype(np.float32)))
        log(f"{run}/probe/blocks", rr.Cylinders3D.from_fields(centers=f.block_centres.astype(np.float32),
                                                              quaternions=f.block_quaternions.astype(np.float32)))
        log(f"{run}/probe/centre_of_mass", rr.Points3D([f.com]))
        self._trajectory.append(f.com)
        stride = 1
        while len(self._trajectory) > stride * self.trajectory_points:
            stride *= 2
        strip = self._trajectory[::stride] + ([f.com] if (len(self._trajectory) - 1) % stride else [])
        log(f"{run}/probe/trajectory", rr.LineStrips3D([np.array(strip)]))
        log(f"{run}/probe/contacts", rr.Points3D(f.contacts.reshape(-1, 3)))
        on = np.any(f.jets != 0.0, axis=1)
        log(f"{run}/probe/jets", rr.Arrows3D(origins=f.block_centres[on], vectors=ARROW_PER_NEWTON * f.jets[on]))
        log(f"{run}/scalars/energy", rr.Scalars(f.energy))
        for name, value in {**f.scalars, **extra}.items():
            log(f"{run}/scalars/{name}", rr.Scalars(value))
        events = run_events(self.sim, self._events_seen)
        self._events_seen += len(events)
        for t, kind, point in events:  # at their own time (the frame's logs are done)
            self.stream.set_time(TIMELINE, duration=t)
            log(f"{run}/events", rr.TextLog(f"{kind} at t = {t:.3f} s, point {np.round(point, 3).tolist()} m"))
        self.frames[run] += 1

    def note(self, text: str, error: bool = False) -> None:
        """A line of text on ``/<run>/events`` at the simulator's current time (an error, if ``error``)."""
        rr = self._rr
        if self.sim is None or self._closed:
            return
        self.stream.set_time(TIMELINE, duration=float(self.sim.state.time))
        level = rr.TextLogLevel.ERROR if error else rr.TextLogLevel.INFO
        self.stream.log(f"{self.run}/events", rr.TextLog(text, level=level))

    # ------------------------------------------------------------------ closing
    def flush(self) -> None:
        """Wait until everything logged so far is in the file."""
        if not self._closed:
            self.stream.flush()

    def close(self) -> None:
        """Flush and finalise the file (idempotent)."""
        if not self._closed:
            self.stream.flush()
            self.stream.disconnect()
            self._closed = True

    def __enter__(self) -> "Recording":
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        try:
            if exc is not None:
                self.note(f"run stopped: {type(exc).__name__}: {exc}", error=True)
        finally:
            self.close()


def run_recorded(sim, recording: Recording, until: float | None = None, every: float | None = None,
                 progress: bool = False):
    """Run ``sim`` to ``until`` [s] (default: the scene's duration) like ``sim.run``, logging a frame
    at the start and every ``every`` simulated seconds (default: the scene's sample interval, so a
    frame per recorded sample, and the run is ``sim.run(until)``'s bit for bit; a longer ``every``
    keeps sampling at the sample interval in between, a shorter one also samples that often).
    Returns the landing metrics."""
    until = sim.scene.simulation.duration if until is None else float(until)
    every = sim.scene.simulation.sample_interval if every is None else float(every)
    if not (math.isfinite(every) and every > 0):
        raise ValueError(f"every={every!r}: the logging interval must be a positive number of seconds")
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=until, unit="s sim", bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} s [{elapsed}<{remaining}]")
    recording.frame()
    try:
        while sim.state.time < until - 1e-9:
            before = sim.state.time
            sim.run(min(until, sim.state.time + every))
            recording.frame()
            if bar is not None:
                bar.update(sim.state.time - before)
    finally:
        if bar is not None:
            bar.close()
    return sim.metrics()
