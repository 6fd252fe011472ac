"""Replay a run log in Meshcat: the robot's blocks, trunk reference, corner forces, support.

The URDF's visual blocks are drawn as Pinocchio's ``MeshcatVisualizer`` names them
(``ROBOT/visuals/<geometry>``) and placed from ``q`` by Pinocchio's kinematics;
meshcat's :class:`~meshcat.animation.Animation` records one keyframe per shown sample
at the log's time, which gives the page its time slider
("Open Controls", Animations). On top of the robot:

- the trunk position reference (``trunk_ref``): a semi-transparent magenta sphere, drawn
  through the trunk;
- the corner forces (``corner_force``, force on the robot): red tapered rods from each
  corner along the force, ``ReplayStyle.force_scale`` metres per newton, drawn over the
  feet;
- the support phase (``phase``): a green pad under each supporting foot (both in double
  support, the right one in right support, the left one in left support).

A page (:func:`write_html`) is written without a server: :class:`StaticScene` keeps
the scene in this process, as a meshcat server would, and writes it out with meshcat's
viewer script. Only :func:`replay` starts a server (a live viewer).

The floor is a checkerboard of 0.5 m tiles (meshcat's grid and axes are hidden).
Meshcat's camera always looks at the world origin, so the scene is shifted instead: the
robot, its markers and the floor move by minus the trunk's x (and the run's mean trunk y
and a fixed height), which keeps the robot in view while the floor passes under it.
"""

from __future__ import annotations

import base64
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import meshcat
import meshcat.geometry as mg
import numpy as np
import pinocchio as pin
import umsgpack
from meshcat.animation import AnimationFrameVisualizer
from meshcat.servers.tree import SceneTree, find_node, walk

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


class StaticScene:
    """A meshcat window without a server: the scene tree kept here, written as one page.

    It takes the drawing commands a :class:`meshcat.Visualizer` sends and keeps them as
    the meshcat server does (an object, its properties, a transform and an animation per
    node), and :meth:`get_scene` writes the page the server's ``static_html`` would: the
    viewer's script inline, then the commands.
    """

    server_proc = None
    web_url = None

    def __init__(self) -> None:
        self.tree = SceneTree()

    def send(self, command: Any) -> None:
        """Keep one drawing command (``set_object``, ``set_transform`` ...)."""
        data = command.lower()
        packed = _pack(data)
        path = [p for p in data["path"].split("/") if p]
        kind = data["type"]
        if kind == "delete":
            if not path:
                self.tree = SceneTree()
            else:
                find_node(self.tree, path[:-1]).pop(path[-1], None)
            return
        node = find_node(self.tree, path)
        if kind == "set_object":
            node.object = packed
            node.properties = []
        elif kind == "set_transform":
            node.transform = packed
        elif kind == "set_property":
            node.properties.append(packed)
        elif kind == "set_animation":
            node.animation = packed
        else:
            raise ValueError(f"a static scene cannot take a '{kind}' command")

    def get_scene(self, commands: bool = True) -> str:
        """The scene as one self-contained HTML page (without the scene: ``commands=False``)."""
        script = (Path(meshcat.__file__).parent / "viewer" / "dist" / "main.min.js").read_text()
        blobs = []
        for node in walk(self.tree) if commands else ():
            for item in (node.object, *node.properties, node.transform, node.animation):
                if item is not None:
                    blobs.append(base64.b64encode(item).decode("ascii"))
        drawing = "".join(
            f'\nfetch("data:application/octet-binary;base64,{b}")'
            ".then(res => res.arrayBuffer())"
            ".then(buffer => viewer.handle_command_bytearray(new Uint8Array(buffer)));"
            for b in blobs
        )
        return (
            "<!DOCTYPE html>\n<html>\n<head><meta charset=utf-8><title>MeshCat</title></head>\n"
            '<body>\n<div id="meshcat-pane"></div>\n'
            f"<script>\n{script}\n</script>\n"
            '<script>\nvar viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));'
            f"{drawing}\n</script>\n"
            "<style>body {margin: 0;} #meshcat-pane {width: 100vw; height: 100vh; "
            "overflow: hidden;}</style>\n"
            '<script id="embedded-json"></script>\n</body>\n</html>\n'
        )

    def open(self) -> None:
        """There is nothing to open: write the page (:func:`write_html`)."""
        raise RuntimeError("a static scene has no viewer to open; use replay() for one")


def _pack(data: dict[str, Any]) -> bytes:
    """A command as msgpack bytes: with the msgpack library if there, else meshcat's own."""
    try:
        import msgpack
    except ImportError:
        return umsgpack.packb(data)

    def ext(obj: Any) -> Any:
        if isinstance(obj, umsgpack.Ext):
            return msgpack.ExtType(obj.type, obj.data)
        raise TypeError(f"cannot pack {type(obj).__name__}")

    return msgpack.packb(data, default=ext, use_bin_type=True)


class _Blocks:
    """The URDF's visual blocks in a meshcat scene, named as Pinocchio's MeshcatVisualizer."""

    def __init__(self, model: pin.Model, visual: pin.GeometryModel) -> None:
        self.model, self.data = model, model.createData()
        self.visual, self.visual_data = visual, visual.createData()
        self.nodes = [f"{ROBOT}/visuals/{g.name}" for g in visual.geometryObjects]

    def load(self, vis: meshcat.Visualizer) -> None:
        """Add one box per visual geometry, coloured as the URDF says."""
        for node, g in zip(self.nodes, self.visual.geometryObjects, strict=True):
            if not hasattr(g.geometry, "halfSide"):
                raise ValueError(f"visual geometry {g.name} is not a box")
            r, gr, b, a = (float(c) for c in g.meshColor)
            material = mg.MeshPhongMaterial(
                color=int(r * 255) * 65536 + int(gr * 255) * 256 + int(b * 255)
            )
            if a != 1.0:
                material.transparent, material.opacity = True, a
            vis[node].set_object(mg.Box(tuple(2.0 * np.asarray(g.geometry.halfSide))), material)

    def display(self, target: Any, q: np.ndarray) -> None:
        """Place the blocks at ``q`` on ``target`` (the scene or an animation frame)."""
        pin.forwardKinematics(self.model, self.data, q)
        pin.updateGeometryPlacements(self.model, self.data, self.visual, self.visual_data)
        for node, placement in zip(self.nodes, self.visual_data.oMg, strict=True):
            target[node].set_transform(placement.homogeneous)


class Replay:
    """A run log's replay in a Meshcat scene.

    ``live``: in a meshcat server's scene (started unless ``zmq_url`` names one), for
    :meth:`url`; else (default) in a :class:`StaticScene` of this process, for
    :meth:`html`. Use it as a context manager, or call :meth:`close`, to stop the server
    it started.
    """

    def __init__(
        self,
        log: RunLog,
        fps: float = DEFAULT_FPS,
        style: ReplayStyle = ReplayStyle(),
        zmq_url: str | None = None,
        play: bool = True,
        live: bool = False,
    ) -> None:
        self.log = log
        self.fps = fps
        self.style = style
        self.samples = frame_samples(log["t"], fps)
        model = pin.buildModelFromUrdf(str(URDF_PATH), pin.JointModelFreeFlyer())
        visual = pin.buildGeomFromUrdf(model, str(URDF_PATH), pin.GeometryType.VISUAL)
        _check_joint_names(model, log.joint_names)
        self._corners = [(n, model.getFrameId(n)) for s in SIDES for n in corner_frames(s)]
        self._soles = {s: model.getFrameId(sole_frame(s)) for s in SIDES}
        self._follow = follow_points(log["q"], style.follow_height)
        self.blocks = _Blocks(model, visual)
        self.live = live = live or zmq_url is not None
        window = None if live else StaticScene()
        self.vis = meshcat.Visualizer(zmq_url=zmq_url, window=window)
        try:
            self.blocks.load(self.vis)
            self._add_scenery()
            self._add_markers()
            self._draw(self.vis, int(self.samples[0]))
            self.animation = self._animate()
            self.animation.play = play
            self.vis.window.send(self.animation)
        except BaseException:
            self.close()
            raise

    @property
    def url(self) -> str:
        """Address of the live viewer (``live=True``)."""
        if isinstance(self.vis.window, StaticScene):
            raise RuntimeError("a static replay has no URL: make it with live=True")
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

    def _animate(self) -> _SetAnimation:
        """Every node's keyframes at the shown samples, computed for all of them at once.

        The same tracks as meshcat's :class:`~meshcat.animation.Animation` would record
        from :meth:`_draw` at each frame (position, quaternion, and scale for the arrows
        and pads), built from arrays: the kinematics per sample, the rest vectorized.
        """
        log, blocks, style = self.log, self.blocks, self.style
        samples = self.samples
        n, geoms = len(samples), len(blocks.nodes)
        block_pos, block_rot = np.zeros((n, geoms, 3)), np.zeros((n, geoms, 3, 3))
        corner_ids = [fid for _, fid in self._corners]
        sole_ids = list(self._soles.values())
        corners, soles_p, soles_R = np.zeros((n, 8, 3)), np.zeros((n, 2, 3)), np.zeros((n, 2, 3, 3))
        model, data, visual, vdata = blocks.model, blocks.data, blocks.visual, blocks.visual_data
        q = log["q"]
        for i, k in enumerate(samples):
            pin.forwardKinematics(model, data, q[k])
            pin.updateGeometryPlacements(model, data, visual, vdata)
            pin.updateFramePlacements(model, data)
            for g, placement in enumerate(vdata.oMg):
                block_pos[i, g], block_rot[i, g] = placement.translation, placement.rotation
            for c, fid in enumerate(corner_ids):
                corners[i, c] = data.oMf[fid].translation
            for f, fid in enumerate(sole_ids):
                soles_p[i, f], soles_R[i, f] = data.oMf[fid].translation, data.oMf[fid].rotation
        tracks: dict[str, list[tuple[str, str, np.ndarray]]] = {}

        def place(node: str, position: np.ndarray, quaternion: np.ndarray | None = None) -> None:
            if quaternion is None:
                quaternion = np.tile([0.0, 0.0, 0.0, 1.0], (n, 1))
            tracks[node] = [("position", "vector3", position), ("quaternion", "quaternion",
                            quaternion)]  # fmt: skip

        for g, node in enumerate(blocks.nodes):
            place(node, block_pos[:, g], _quaternions(block_rot[:, g]))
        place(WORLD, -self._follow[samples])
        place(TRUNK_REF, log["trunk_ref"][samples])
        force = log["corner_force"][samples]
        for c, (name, _) in enumerate(self._corners):
            position, quaternion, scale = _arrows(corners[:, c], force[:, c], style.force_scale)
            place(f"{FORCES}/{name}", position, quaternion)
            tracks[f"{FORCES}/{name}"].append(("scale", "vector3", scale))
        lift = np.array([style.pad_offset, 0.0, 0.5 * style.pad_size[2]])
        phases = log["phase"][samples]
        for f, side in enumerate(self._soles):
            position = soles_p[:, f] + soles_R[:, f] @ lift
            place(f"{SUPPORT}/{side}", position, _quaternions(soles_R[:, f]))
            shown = np.array([side in support_sides(int(p)) for p in phases])
            scale = np.where(shown, 1.0, _TINY)[:, None].repeat(3, axis=1)
            tracks[f"{SUPPORT}/{side}"].append(("scale", "vector3", scale))
        frames = (log["t"][samples] * self.fps).tolist()
        animations = []
        for node, node_tracks in tracks.items():
            lowered = [
                {
                    "name": "." + prop,
                    "type": jstype,
                    "keys": [
                        {"time": f, "value": v}
                        for f, v in zip(frames, values.tolist(), strict=True)
                    ],
                }
                for prop, jstype, values in node_tracks
            ]
            clip = {"fps": self.fps, "name": "default", "tracks": lowered}
            animations.append({"path": self.vis[node].path.lower(), "clip": clip})
        return _SetAnimation(animations)

    def _draw(self, target: Any, k: int) -> None:
        """Pose everything at sample ``k`` on ``target`` (the scene or an animation frame)."""
        self.blocks.display(target, self.log["q"][k])
        pin.updateFramePlacements(self.blocks.model, self.blocks.data)
        target[WORLD].set_transform(_translation(-self._follow[k]))
        target[TRUNK_REF].set_transform(_translation(self.log["trunk_ref"][k]))
        self._draw_forces(target, k)
        self._draw_support(target, k)

    def _draw_forces(self, target: Any, k: int) -> None:
        for i, (name, fid) in enumerate(self._corners):
            corner = self.blocks.data.oMf[fid].translation
            force = self.log["corner_force"][k, i]
            placement, scale = arrow_placement(corner, force, self.style.force_scale)
            target[f"{FORCES}/{name}"].set_transform(placement)
            _set_scale(target[f"{FORCES}/{name}"], scale)

    def _draw_support(self, target: Any, k: int) -> None:
        supporting = support_sides(int(self.log["phase"][k]))
        lift = np.array([self.style.pad_offset, 0.0, 0.5 * self.style.pad_size[2]])
        for side, fid in self._soles.items():
            pad = self.blocks.data.oMf[fid] * pin.SE3(np.eye(3), lift)
            target[f"{SUPPORT}/{side}"].set_transform(pad.homogeneous)
            _set_scale(target[f"{SUPPORT}/{side}"], [1.0 if side in supporting else _TINY] * 3)


@dataclass
class _SetAnimation:
    """A meshcat ``set_animation`` command from already lowered clips."""

    animations: list[dict[str, Any]]
    play: bool = True

    def lower(self) -> dict[str, Any]:
        """The command as meshcat sends it."""
        options = {"play": self.play, "repetitions": 1}
        return {"type": "set_animation", "animations": self.animations, "options": options,
                "path": ""}  # fmt: skip


def _quaternions(R: np.ndarray) -> np.ndarray:
    """Unit quaternions (x, y, z, w) of rotation matrices (n, 3, 3).

    Shepperd's method: from the largest of w and the three diagonal terms, so that no
    division is by a small number.
    """
    m00, m11, m22 = R[:, 0, 0], R[:, 1, 1], R[:, 2, 2]
    trace = m00 + m11 + m22
    candidates = np.column_stack([m00, m11, m22, trace])  # x, y, z, w largest
    pick = np.argmax(candidates, axis=1)
    q = np.zeros((len(R), 4))
    d = R[:, 2, 1] - R[:, 1, 2], R[:, 0, 2] - R[:, 2, 0], R[:, 1, 0] - R[:, 0, 1]
    s = R[:, 0, 1] + R[:, 1, 0], R[:, 0, 2] + R[:, 2, 0], R[:, 1, 2] + R[:, 2, 1]
    for i, row in enumerate(
        (
            (1 + 2 * m00 - trace, s[0], s[1], d[0]),
            (s[0], 1 + 2 * m11 - trace, s[2], d[1]),
            (s[1], s[2], 1 + 2 * m22 - trace, d[2]),
            (d[0], d[1], d[2], 1 + trace),
        )
    ):
        chosen = pick == i
        q[chosen] = np.column_stack(row)[chosen]
    q /= np.linalg.norm(q, axis=1)[:, None]
    return q


def _arrows(
    corner: np.ndarray, force: np.ndarray, scale: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`arrow_placement` for (n, 3) corners and forces: positions, quaternions, scales."""
    norm = np.linalg.norm(force, axis=1)
    safe = norm > 1e-9
    direction = np.where(safe[:, None], force / np.where(safe, norm, 1.0)[:, None], _Z_AXIS)
    # The rotation taking y to the direction: half-way quaternion (y x d, 1 + y . d);
    # a direction along -y turns about x.
    q = np.column_stack([np.cross(_Y_AXIS, direction), 1.0 + direction @ _Y_AXIS])
    opposite = q[:, 3] < 1e-9
    q[opposite] = [1.0, 0.0, 0.0, 0.0]
    q /= np.linalg.norm(q, axis=1)[:, None]
    length = np.maximum(norm * scale, _TINY)
    width = np.minimum(1.0, length / _FULL_WIDTH)
    middle = corner + 0.5 * length[:, None] * direction
    return middle, q, np.column_stack([width, length, width])


def _check_joint_names(model: pin.Model, names: list[str]) -> None:
    expected = list(model.names)[2:]
    if list(names) != expected:
        raise ValueError(f"log joints {list(names)} are not the URDF's order {expected}")


def replay(log: RunLog, open: bool = False, fps: float = DEFAULT_FPS, **kwargs: Any) -> str:
    """Start a live Meshcat viewer (a zmq server) playing ``log``; print and return its URL.

    The server runs until this process exits. ``kwargs`` go to :class:`Replay`.
    """
    scene = Replay(log, fps=fps, live=True, **kwargs)
    print(f"replay of {len(scene.samples)} frames ({scene.duration:.2f} s): {scene.url}")
    if open:
        scene.vis.open()
    return scene.url


def write_html(log: RunLog, path: str | Path, fps: float = DEFAULT_FPS, **kwargs: Any) -> Path:
    """Write ``log``'s replay as a self-contained page that works offline; returns the path.

    No server is started: the scene is built in this process (:class:`StaticScene`).

    Raises:
        RuntimeError: if the page would reference a remote URL.

    """
    with Replay(log, fps=fps, **kwargs) as scene:
        html = scene.html()
        # The drawing commands are base64 (no URL can show in them): check the rest.
        shell = scene.vis.window.get_scene(commands=False) if not scene.live else html
    remote = remote_urls(shell)
    if remote:
        raise RuntimeError(f"replay page references remote URLs: {sorted(set(remote))[:5]}")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(html, encoding="utf-8")
    return path
