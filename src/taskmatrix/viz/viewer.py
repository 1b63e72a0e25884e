"""The live viewer: a recorded run in a web 3D view (viser), with a time slider.

:class:`Viewer` serves on 127.0.0.1 (a free port unless one is given) and draws the robot,
the scene, held objects, the targets and hand paths of the tasks running at the current
time; its panel has a time slider, play and pause, a speed choice and the list of running
states. Geometry is sent once; a tick moves one mesh per robot joint and the bodies that
move, so seeking is a few dozen pose updates whatever the length of the run. It never opens
a browser. ``stop()`` ends the server and the play thread.
"""

from __future__ import annotations

import contextlib
import io
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from taskmatrix.viz.playback import Playback, color_of_status, load_playback

PLAY_RATE_HZ = 30.0


def quaternion_wxyz(R: np.ndarray) -> np.ndarray:
    """The unit quaternion (w, x, y, z), shape (4,), of a rotation matrix (3, 3); or one a row,
    (N, 4), of a stack of them (N, 3, 3). SciPy's, scalar first as viser takes it; the
    matrices are taken to be rotations (recorded frames are, to rounding).
    """
    rotations = Rotation.from_matrix(np.asarray(R, dtype=float), assume_valid=True)
    return np.asarray(rotations.as_quat(scalar_first=True))


def _rgb255(color: tuple[float, ...]) -> tuple[int, int, int]:
    r, g, b = (int(round(255 * c)) for c in color[:3])
    return r, g, b


def _running_markdown(playback: Playback, t: float) -> str:
    running = playback.running(t)
    lines = [f"**t = {t:.2f} s** of {playback.duration:.2f} s"]
    if not running:
        lines.append("no state running")
    for s in running:
        mark = "●" if s.end > t + 1e-9 else "✓" if s.status == "task-complete" else "✗"
        lines.append(f"{'&nbsp;' * 4 * s.depth}{mark} {s.label}")
    return "  \n".join(lines)


class Viewer:
    """A viser server showing ``playback``.

    Args:
        playback: the run to show (:func:`~taskmatrix.viz.playback.load_playback`).
        host: the address to serve on; 127.0.0.1 by default (this machine only).
        port: the port; 0 picks a free one (read it back from :attr:`port`).
        shadows: whether meshes cast shadows (off draws faster in software WebGL).
    """

    def __init__(self, playback: Playback, *, host: str = "127.0.0.1", port: int = 0,
                 shadows: bool = True) -> None:
        import viser

        self.playback = playback
        self.shadows = shadows
        with contextlib.redirect_stdout(io.StringIO()):  # viser's banner: stdout is ours
            self.server: Any = viser.ViserServer(
                host=host, port=port, verbose=False,
                label=f"taskmatrix: {playback.record.path.name}")
        self._lock = threading.RLock()
        self._stop = threading.Event()
        self._playing = False
        self._time = 0.0
        self._tick = -1
        self._updating_slider = False
        self._build_scene()
        self._build_panel()
        self.set_time(0.0)
        self._thread = threading.Thread(target=self._play_loop, name="taskmatrix-viewer-play",
                                        daemon=True)
        self._thread.start()

    # -- public ------------------------------------------------------------------------------
    @property
    def port(self) -> int:
        """The port the server listens on."""
        return int(self.server.get_port())

    @property
    def url(self) -> str:
        """The address to open in a browser."""
        return f"http://{self.server.get_host()}:{self.port}"

    @property
    def time(self) -> float:
        """The time shown, seconds."""
        return self._time

    @property
    def tick(self) -> int:
        """The tick shown."""
        return self._tick

    def set_time(self, t: float) -> None:
        """Show the run at time ``t`` (clamped to the run) and move the slider there."""
        t = float(np.clip(t, 0.0, self.playback.duration))
        with self._lock:
            self._show(t)
            self._updating_slider = True
            try:
                self.slider.value = t
            finally:
                self._updating_slider = False

    def play(self) -> None:
        """Play from the current time (from the start when at the end)."""
        if self._time >= self.playback.duration - 1e-9:
            self.set_time(0.0)
        self._playing = True
        self.play_button.label = "Pause"

    def pause(self) -> None:
        """Stop playing: once this returns, the time shown stays (until set again)."""
        with self._lock:  # not between the play loop's look at _playing and its step
            self._playing = False
        self.play_button.label = "Play"

    @property
    def playing(self) -> bool:
        """Whether the run is playing."""
        return self._playing

    def stop(self) -> None:
        """Stop playing and serving; returns once the server thread has ended."""
        self._stop.set()
        self._thread.join(timeout=5.0)
        with contextlib.redirect_stdout(io.StringIO()):
            self.server.stop()

    def wait(self) -> None:
        """Block until :meth:`stop` is called (or Ctrl-C)."""
        try:
            while not self._stop.wait(0.5):
                pass
        except KeyboardInterrupt:
            pass

    def __enter__(self) -> Viewer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()

    # -- scene -------------------------------------------------------------------------------
    def _build_scene(self) -> None:
        pb, scene = self.playback, self.server.scene
        scene.set_up_direction("+z")
        scene.configure_default_lights(cast_shadow=self.shadows)
        shade = {"cast_shadow": self.shadows, "receive_shadow": self.shadows}
        boxes = pb.fixture_boxes()
        if boxes:
            low = np.min([b[1] for b in boxes], axis=0)
            high = np.max([b[2] for b in boxes], axis=0)
            size = high - low
            center = (low + high) / 2
        else:
            size, center = np.array([6.0, 6.0, 0.0]), np.zeros(3)
        scene.add_grid("/floor", width=float(size[0]), height=float(size[1]), plane="xy",
                       cell_size=0.5, position=(float(center[0]), float(center[1]), 0.001))
        self.link_handles = [
            scene.add_mesh_simple(f"/robot/link_{k}", link.mesh.vertices, link.mesh.faces,
                                  color=_rgb255(link.mesh.color), flat_shading=True,
                                  side="double", **shade)
            for k, link in enumerate(pb.links)]
        self.body_handles = []
        for body in pb.bodies:
            opacity = None if body.mesh.color[3] >= 1 else float(body.mesh.color[3])
            handle = scene.add_mesh_simple(f"/scene/{body.kind}s/{body.name}",
                                           body.mesh.vertices, body.mesh.faces,
                                           color=_rgb255(body.mesh.color), opacity=opacity,
                                           **shade)
            self.body_handles.append(handle)
            T = body.pose(0)
            self._place(handle, T)
        self.target_handles = []
        for k, target in enumerate(pb.targets):
            h = scene.add_icosphere(f"/targets/{k}", radius=0.05, color=(255, 140, 0),
                                    opacity=0.45,
                                    position=tuple(float(x) for x in target.position),
                                    visible=False)
            self.target_handles.append(h)
        self.path_handles = []
        for k, path in enumerate(pb.paths):
            segments = np.stack([path.points[:-1], path.points[1:]], axis=1).astype(np.float32)
            color = (40, 110, 230) if path.side != "base" else (120, 60, 200)
            h = scene.add_line_segments(f"/paths/{k}_{path.side}", segments, color,
                                        thickness=4.0, thickness_units="screen", visible=False)
            self.path_handles.append(h)
        view = pb.view(0)
        self.server.initial_camera.position = tuple(float(x) for x in view.eye)
        self.server.initial_camera.look_at = tuple(float(x) for x in view.target)
        self.server.initial_camera.fov = float(np.radians(view.fov_deg))

    @staticmethod
    def _place(handle: Any, T: np.ndarray | None) -> None:
        if T is None:
            handle.visible = False
            return
        handle.visible = True
        handle.position = tuple(float(x) for x in T[:3, 3])
        handle.wxyz = tuple(float(x) for x in quaternion_wxyz(T[:3, :3]))

    def _build_panel(self) -> None:
        pb, gui = self.playback, self.server.gui
        status = pb.record.meta.get("status", "?")
        gui.add_markdown(f"**{pb.record.meta.get('program', '')}** on **{pb.robot.name}**: "
                         f"{status}")
        step = float(np.median(np.diff(pb.times))) if pb.n_ticks > 1 else 0.01
        self.slider = gui.add_slider("time (s)", min=0.0, max=max(pb.duration, step),
                                     step=step, initial_value=0.0)
        self.play_button = gui.add_button("Play")
        self.speed = gui.add_dropdown("speed", options=("0.25", "0.5", "1", "2", "4"),
                                      initial_value="1")
        self.show_paths = gui.add_checkbox("targets and paths", initial_value=True)
        self.running_text = gui.add_markdown(_running_markdown(pb, 0.0))
        colors = {s: "#{:02x}{:02x}{:02x}".format(*_rgb255(color_of_status(s)))
                  for s in ("task-complete", "task-failed", "force-quit")}
        gui.add_markdown("  \n".join(f"<span style='color:{c}'>■</span> {s}"
                                     for s, c in colors.items()))

        @self.slider.on_update
        def _(_: Any) -> None:
            if not self._updating_slider:
                with self._lock:
                    self._show(float(self.slider.value))

        @self.play_button.on_click
        def _(_: Any) -> None:
            if self._playing:
                self.pause()
            else:
                self.play()

        @self.show_paths.on_update
        def _(_: Any) -> None:
            with self._lock:
                self._tick = -1
                self._show(self._time)

    # -- drawing -----------------------------------------------------------------------------
    def _show(self, t: float) -> None:
        pb = self.playback
        tick = pb.tick(t)
        self._time = t
        with self.server.atomic():
            if tick != self._tick:
                for handle, T in zip(self.link_handles, pb.link_poses(tick), strict=True):
                    self._place(handle, T)
                for handle, body in zip(self.body_handles, pb.bodies, strict=True):
                    if body.moves:
                        self._place(handle, body.pose(tick))
                self._tick = tick
            show = bool(self.show_paths.value)
            for handle, target in zip(self.target_handles, pb.targets, strict=True):
                handle.visible = show and target.start <= t <= target.end
            for handle, path in zip(self.path_handles, pb.paths, strict=True):
                handle.visible = show and path.start <= t <= path.end
            self.running_text.content = _running_markdown(pb, t)

    def _play_loop(self) -> None:
        last = time.perf_counter()
        while not self._stop.wait(1.0 / PLAY_RATE_HZ):
            now = time.perf_counter()
            elapsed, last = now - last, now
            with self._lock:  # a pause() meanwhile waits for this step, or stops it
                if not self._playing:
                    continue
                t = self._time + elapsed * float(self.speed.value)
                if t >= self.playback.duration:
                    t = self.playback.duration
                    self.pause()
                self.set_time(t)


def serve(directory: str | Path, *, host: str = "127.0.0.1", port: int = 0,
          shadows: bool = True) -> Viewer:
    """Load the trace directory and start a viewer on it (see :class:`Viewer`)."""
    return Viewer(load_playback(directory), host=host, port=port, shadows=shadows)
