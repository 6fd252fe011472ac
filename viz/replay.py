"""Replay a run log in Meshcat: the robot's blocks, trunk reference, corner forces, support.

Pinocchio's :class:`~pinocchio.visualize.MeshcatVisualizer` draws the URDF's blocks and
places them from ``q``; meshcat's :class:`~meshcat.animation.Animation` records one
keyframe per shown sample at the log's time, which gives the page its time slider
("Open Controls", Animations). On top of the robot:

- the trunk position reference (``trunk_ref``): a semi-transparent magenta sphere, drawn
  through the trunk;
- the corner forces (``corner_force``, force on the robot): red tapered rods from each
  corner along the force, ``ReplayStyle.force_scale`` metres per newton, drawn over the
  feet;
- the support phase (``phase``): a green pad under each supporting foot (both in double
  support, the right one in right support, the left one in left support).

The floor is a checkerboard of 0.5 m tiles (meshcat's grid and axes are hidden).
Meshcat's camera always looks at the world origin, so the scene is shifted instead: the
robot, its markers and the floor move by minus the trunk's x (and the run's mean trunk y
and a fixed height), which keeps the robot in view while the floor passes under it.
"""

from __future__ import annotations

import re
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import meshcat
import meshcat.geometry as mg
import numpy as np
import pinocchio as pin
from meshcat.animation import Animation, AnimationFrameVisualizer
from pinocchio.visualize import MeshcatVisualizer

from hybrid_walk.log import RunLog
from hybrid_walk.mari2 import SIDES, URDF_PATH, corner_frames, sole_frame
from hybrid_walk.phase import STANCE_SIDE, Phase

#: Default animation rate [frames/s]: a 40 s run gives 1201 keyframes.
DEFAULT_FPS = 30.0

WORLD = "walk"  # group shifted to follow the robot; everything of the run is under it
ROBOT = f"{WORLD}/mari2"  # Pinocchio's root node
TRUNK_REF = f"{WORLD}/trunk_ref"
FORCES = f"{WORLD}/corner_forces"
SUPPORT = f"{WORLD}/support"
FLOOR = f"{WORLD}/floor"
CAMERA = "/Cameras/default/rotated/<object>"

#: URL prefixes a self-contained page may hold, as none is fetched: XML namespace names, and
#: the websocket address of the live viewer's ``connect()``, which a static page never calls.
UNFETCHED_URLS = ("http://www.w3.org/", "ws://${location.host}")

_TINY = 1e-4  # scale of a hidden marker (three.js dislikes a zero scale)
_FULL_WIDTH = 0.05  # arrows shorter than this [m] are thinner in proportion
_Y_AXIS = np.array([0.0, 1.0, 0.0])  # three.js cylinders run along y
_Z_AXIS = np.array([0.0, 0.0, 1.0])


@dataclass(frozen=True)
class ReplayStyle:
    """How the replay looks."""

    force_scale: float = 1e-3  # arrow length per newton [m/N]: 86 kg on 8 corners ~ 0.1 m
    arrow_radius: float = 0.01  # at the corner; the tip is a quarter of it [m]
    ghost_radius: float = 0.04  # trunk reference sphere [m]
    pad_size: tuple[float, float, float] = (0.29, 0.15, 0.002)  # support pad (x, y, z) [m]
    pad_offset: float = 0.05  # pad centre ahead of the sole centre (the foot's middle) [m]
    floor_tile: float = 0.5  # [m]
    floor_margin: float = 3.0  # floor beyond the trunk's path [m]
    follow_height: float = 0.5  # height of the point the camera looks at [m]
    #: Camera position from the looked-at point [m], world axes: ahead and to the right.
    camera_offset: tuple[float, float, float] = (1.1, -2.3, 0.6)
    camera_fov: float = 40.0  # vertical field of view [deg]: the robot fills ~half the height


def frame_samples(t: np.ndarray, fps: float) -> np.ndarray:
    """Indices of the samples shown at ``fps`` frames per second: first, ~1/fps apart, last."""
    if len(t) == 0:
        raise ValueError("empty log: nothing to replay")
    if fps <= 0:
        raise ValueError(f"fps must be positive, got {fps}")
    grid = np.append(np.arange(t[0], t[-1], 1.0 / fps), t[-1])
    return np.unique(np.clip(np.searchsorted(t, grid), 0, len(t) - 1))


def remote_urls(html: str) -> list[str]:
    """URLs in ``html`` a browser could try to fetch (:data:`UNFETCHED_URLS` left out)."""
    urls = re.findall(r"\b(?:https?|wss?|ftp)://[^\s\"'<>)]+", html)
    relative = re.findall(r"\b(?:src|href)\s*=\s*[\"']?(//[^\s\"'<>]+)", html)
    return [u for u in urls if not u.startswith(UNFETCHED_URLS)] + relative


def arrow_placement(
    corner: np.ndarray, force: np.ndarray, scale: float
) -> tuple[np.ndarray, list[float]]:
    """Pose (4 x 4) and scale of a centred unit rod on y drawn from ``corner`` along ``force``."""
    norm = float(np.linalg.norm(force))
    direction = force / norm if norm > 1e-9 else _Z_AXIS
    rotation = pin.Quaternion.FromTwoVectors(_Y_AXIS, direction).toRotationMatrix()
    length = max(norm * scale, _TINY)
    width = min(1.0, length / _FULL_WIDTH)  # short arrows thin out, none leaves a disc
    middle = np.asarray(corner, dtype=float) + 0.5 * length * direction
    return pin.SE3(rotation, middle).homogeneous, [width, length, width]


def checkerboard(
    x: tuple[float, float], y: tuple[float, float], tile: float, z: float = 0.0
) -> mg.TriangularMeshGeometry:
    """A floor of square tiles of side ``tile`` [m] covering ``x`` and ``y`` (ranges [m])."""
    xs = np.arange(np.floor(x[0] / tile), np.ceil(x[1] / tile)) * tile
    ys = np.arange(np.floor(y[0] / tile), np.ceil(y[1] / tile)) * tile
    tx, ty = (a.ravel() for a in np.meshgrid(xs, ys, indexing="ij"))
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]) * tile
    corners = np.stack([tx[:, None] + square[:, 0], ty[:, None] + square[:, 1]], axis=-1)
    vertices = np.concatenate([corners, np.full((*corners.shape[:2], 1), z)], axis=-1)
    first = 4 * np.arange(len(tx))[:, None]
    faces = np.concatenate([first + [0, 1, 2], first + [0, 2, 3]])
    dark = np.rint((tx + ty) / tile) % 2 == 1
    shade = np.where(dark, 0.62, 0.82)
    return mg.TriangularMeshGeometry(
        vertices.reshape(-1, 3), faces, color=np.repeat(shade, 4)[:, None].repeat(3, axis=1)
    )


def follow_points(q: np.ndarray, height: float) -> np.ndarray:
    """Points the camera looks at (n, 3) [m]: the trunk's x, its mean y over the run, ``height``."""
    return np.column_stack([q[:, 0], np.full(len(q), q[:, 1].mean()), np.full(len(q), height)])


def support_sides(phase: int) -> tuple[str, ...]:
    """Sides whose foot supports the robot in ``phase``."""
    return SIDES if phase == Phase.DOUBLE else (STANCE_SIDE[Phase(phase)],)


def _translation(p: np.ndarray) -> np.ndarray:
    return pin.SE3(np.eye(3), np.asarray(p, dtype=float)).homogeneous


def _set_scale(node: Any, scale: list[float]) -> None:
    """Scale a node of the live scene or of an animation frame."""
    if isinstance(node, AnimationFrameVisualizer):
        node.set_property("scale", "vector3", scale)
    else:
        node.set_property("scale", scale)


@contextmanager
def _drawing_on(viz: MeshcatVisualizer, target: Any) -> Iterator[None]:
    """Let ``viz.display`` write to ``target`` (e.g. an animation frame) for a while."""
    viewer = viz.viewer
    viz.viewer = target
    try:
        yield
    finally:
        viz.viewer = viewer


class Replay:
    """A run log's replay in a Meshcat scene (starts a meshcat server unless given one).

    Use it as a context manager, or call :meth:`close`, to stop the server it started.
    """

    def __init__(
        self,
        log: RunLog,
        fps: float = DEFAULT_FPS,
        style: ReplayStyle = ReplayStyle(),
        zmq_url: str | None = None,
        play: bool = True,
    ) -> None:
        self.log = log
        self.fps = fps
        self.style = style
        self.samples = frame_samples(log["t"], fps)
        model, collision, visual = pin.buildModelsFromUrdf(
            str(URDF_PATH), root_joint=pin.JointModelFreeFlyer()
        )
        _check_joint_names(model, log.joint_names)
        self._corners = [(n, model.getFrameId(n)) for s in SIDES for n in corner_frames(s)]
        self._soles = {s: model.getFrameId(sole_frame(s)) for s in SIDES}
        self._follow = follow_points(log["q"], style.follow_height)
        self.viz = MeshcatVisualizer(model, collision, visual)
        self.viz.initViewer(zmq_url=zmq_url)
        self.vis: meshcat.Visualizer = self.viz.viewer
        try:
            self.viz.loadViewerModel(rootNodeName=ROBOT)
            self._add_scenery()
            self._add_markers()
            self._draw(self.vis, int(self.samples[0]))
            self.animation = self._animate()
            self.vis.set_animation(self.animation, play=play)
        except BaseException:
            self.close()
            raise

    @property
    def url(self) -> str:
        """Address of the live viewer."""
        return self.vis.url()

    @property
    def duration(self) -> float:
        """Time of the last keyframe [s] (the animation's end)."""
        return float(self.log["t"][self.samples[-1]])

    def html(self) -> str:
        """The scene as one self-contained page (meshcat's ``static_html``)."""
        return self.vis.static_html()

    def close(self) -> None:
        """Stop the meshcat server this replay started, if any."""
        server = getattr(self.vis.window, "server_proc", None)
        if server is not None and server.poll() is None:
            server.kill()
            server.wait()

    def __enter__(self) -> Replay:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _add_scenery(self) -> None:
        """A tiled floor under the whole walk (no default grid and axes), the camera."""
        s, trunk = self.style, self.log["q"][:, 0:2]
        x = (trunk[:, 0].min() - s.floor_margin, trunk[:, 0].max() + s.floor_margin)
        y = (trunk[:, 1].mean() - s.floor_margin, trunk[:, 1].mean() + s.floor_margin)
        floor = checkerboard(x, y, s.floor_tile, z=-0.001)
        self.vis[FLOOR].set_object(floor, mg.MeshLambertMaterial(vertexColors=True))
        self.vis["/Grid"].set_property("visible", False)
        self.vis["/Axes"].set_property("visible", False)
        cx, cy, cz = s.camera_offset
        self.vis[CAMERA].set_property("position", [cx, cz, -cy])  # three.js's y-up axes
        self.vis[CAMERA].set_property("fov", s.camera_fov)

    def _add_markers(self) -> None:
        s = self.style
        ghost = mg.MeshPhongMaterial(color=0xD000D0, opacity=0.5, depthTest=False)
        self.vis[TRUNK_REF].set_object(mg.Sphere(s.ghost_radius), ghost)
        rod = mg.Cylinder(1.0, radiusTop=s.arrow_radius / 4, radiusBottom=s.arrow_radius)
        # Transparent without depth test: drawn last, over the foot blocks they start in.
        red = mg.MeshPhongMaterial(color=0xE01010, opacity=0.9, depthTest=False)
        for name, _ in self._corners:
            self.vis[f"{FORCES}/{name}"].set_object(rod, red)
        green = mg.MeshPhongMaterial(color=0x20C040)
        for side in SIDES:
            self.vis[f"{SUPPORT}/{side}"].set_object(mg.Box(s.pad_size), green)

    def _animate(self) -> Animation:
        animation = Animation(default_framerate=self.fps)
        times = self.log["t"]
        for k in self.samples:
            with animation.at_frame(self.vis, float(times[k]) * self.fps) as frame:
                self._draw(frame, int(k))
        return animation

    def _draw(self, target: Any, k: int) -> None:
        """Pose everything at sample ``k`` on ``target`` (the scene or an animation frame)."""
        with _drawing_on(self.viz, target):
            self.viz.display(self.log["q"][k])
        pin.updateFramePlacements(self.viz.model, self.viz.data)
        target[WORLD].set_transform(_translation(-self._follow[k]))
        target[TRUNK_REF].set_transform(_translation(self.log["trunk_ref"][k]))
        self._draw_forces(target, k)
        self._draw_support(target, k)

    def _draw_forces(self, target: Any, k: int) -> None:
        for i, (name, fid) in enumerate(self._corners):
            corner = self.viz.data.oMf[fid].translation
            force = self.log["corner_force"][k, i]
            placement, scale = arrow_placement(corner, force, self.style.force_scale)
            target[f"{FORCES}/{name}"].set_transform(placement)
            _set_scale(target[f"{FORCES}/{name}"], scale)

    def _draw_support(self, target: Any, k: int) -> None:
        supporting = support_sides(int(self.log["phase"][k]))
        lift = np.array([self.style.pad_offset, 0.0, 0.5 * self.style.pad_size[2]])
        for side, fid in self._soles.items():
            pad = self.viz.data.oMf[fid] * pin.SE3(np.eye(3), lift)
            target[f"{SUPPORT}/{side}"].set_transform(pad.homogeneous)
            _set_scale(target[f"{SUPPORT}/{side}"], [1.0 if side in supporting else _TINY] * 3)


def _check_joint_names(model: pin.Model, names: list[str]) -> None:
    expected = list(model.names)[2:]
    if list(names) != expected:
        raise ValueError(f"log joints {list(names)} are not the URDF's order {expected}")


def replay(log: RunLog, open: bool = False, fps: float = DEFAULT_FPS, **kwargs: Any) -> str:
    """Start a live Meshcat viewer (a zmq server) playing ``log``; print and return its URL.

    The server runs until this process exits. ``kwargs`` go to :class:`Replay`.
    """
    scene = Replay(log, fps=fps, **kwargs)
    print(f"replay of {len(scene.samples)} frames ({scene.duration:.2f} s): {scene.url}")
    if open:
        scene.vis.open()
    return scene.url


def write_html(log: RunLog, path: str | Path, fps: float = DEFAULT_FPS, **kwargs: Any) -> Path:
    """Write ``log``'s replay as a self-contained page that works offline; returns the path.

    Raises:
        RuntimeError: if the page would reference a remote URL.

    """
    with Replay(log, fps=fps, **kwargs) as scene:
        html = scene.html()
    remote = remote_urls(html)
    if remote:
        raise RuntimeError(f"replay page references remote URLs: {sorted(set(remote))[:5]}")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(html, encoding="utf-8")
    return path
