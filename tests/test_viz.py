"""viz: figures read back from their matplotlib artists; the replay page in a real browser.

The log is synthetic (no simulator): the stand-up posture moved a few centimetres, with a
small roll, support phases switching, forces on the supporting corners, QP statuses of
every kind. The browser tests need Debian's headless Chromium (``.ci/run`` installs it).
"""

from __future__ import annotations

import base64
import json
import re
import subprocess
import urllib.request
from pathlib import Path

import matplotlib.image
import numpy as np
import pinocchio as pin
import pytest
import umsgpack
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from scipy.spatial.transform import Rotation

from hybrid_walk.log import SAMPLE_KEYS, RunLog
from hybrid_walk.mari2 import URDF_PATH, sole_frame
from hybrid_walk.model import RobotModel
from hybrid_walk.phase import Phase
from hybrid_walk.posture import stand_configuration
from viz import (
    FIGURES,
    Replay,
    figure_data,
    frame_samples,
    make_figure,
    replay,
    write_figures,
    write_html,
)
from viz.replay import ROBOT, remote_urls

DT, DURATION = 0.01, 3.0  # [s]
#: (start [s], phase) of the synthetic log's support phases.
SCHEDULE = (
    (0.0, Phase.DOUBLE),
    (0.6, Phase.RIGHT),
    (1.3, Phase.DOUBLE),
    (1.6, Phase.LEFT),
    (2.3, Phase.DOUBLE),
)
WEIGHT = 86.0 * 9.80621  # [N]
CHROMIUM = Path("/usr/bin/chromium")
needs_chromium = pytest.mark.skipif(
    not CHROMIUM.exists(),
    reason="no headless browser: /usr/bin/chromium is absent (.ci/run apt-installs chromium)",
)


def phase_at(t: float) -> Phase:
    return [p for start, p in SCHEDULE if t >= start - 1e-9][-1]


def corner_forces(phase: Phase) -> np.ndarray:
    f = np.zeros((8, 3))
    loaded = {Phase.DOUBLE: slice(0, 8), Phase.RIGHT: slice(0, 4), Phase.LEFT: slice(4, 8)}
    f[loaded[phase], 2] = WEIGHT / (8 if phase == Phase.DOUBLE else 4)
    f[loaded[phase], 0] = 5.0
    return f


def synthetic_log(duration: float = DURATION, dt: float = DT) -> RunLog:
    robot = RobotModel()
    model, data = robot.model, robot.model.createData()
    stand = stand_configuration(robot)
    soles = [model.getFrameId(sole_frame(s)) for s in ("r", "l")]
    log = RunLog(list(model.names)[2:], meta={"scenario": "synthetic", "outcome": "ok"})
    for k, t in enumerate(np.arange(0.0, duration + 1e-9, dt)):
        q = stand.copy()
        q[0:3] += [0.04 * t, -0.03 * np.sin(np.pi * t / 1.5), 0.005 * np.sin(t)]
        q[3:7] = pin.Quaternion(pin.rpy.rpyToMatrix(0.02 * np.sin(t), 0.01, 0.0)).coeffs()
        pin.framesForwardKinematics(model, data, q)
        phase = phase_at(t)
        single = phase != Phase.DOUBLE
        log.append(
            t=t,
            q=q,
            v=np.zeros(18),
            tau=np.zeros(12),
            trunk_ref=stand[0:3] + [0.04 * t + 0.003, -0.03 * np.sin(np.pi * t / 1.5), 0.0],
            trunk_ref_vel=np.zeros(3),
            trunk_ref_rpy=np.zeros(3),
            corner_force=corner_forces(phase),
            corner_contact=corner_forces(phase)[:, 2] > 0,
            phase=int(phase),
            qp_status=(-1, 0, 0, 1)[k % 4],
            qp_solve_time=1e-4 * (1 + k % 5),
            swing_gravity=np.array([0.4, 0.08 * np.cos(0.3 * t), 12.0]) * single,
            sole_pos=np.array([data.oMf[f].translation for f in soles]),
            saturated=np.zeros(12, dtype=int),
        )
    return log


@pytest.fixture(scope="module")
def log() -> RunLog:
    return synthetic_log()


def lines_by_label(fig: Figure) -> dict[str, Line2D]:
    found: dict[str, Line2D] = {}
    for ax in fig.axes:
        for line in ax.get_lines():
            assert line.get_label() not in found, f"two lines labelled {line.get_label()}"
            found[line.get_label()] = line
    return found


def assert_plotted(lines: dict[str, Line2D], label: str, t: np.ndarray, y: np.ndarray) -> None:
    np.testing.assert_array_equal(lines[label].get_xdata(), t, err_msg=label)
    np.testing.assert_allclose(lines[label].get_ydata(), y, rtol=0, atol=1e-12, err_msg=label)


def expected_spans() -> list[tuple[int, float, float]]:
    starts = [s for s, _ in SCHEDULE] + [DURATION]
    return [
        (int(p), a, b) for (a, p), b in zip(SCHEDULE, starts[1:], strict=True) if p != Phase.DOUBLE
    ]


# --- figures -----------------------------------------------------------------------------


def test_every_figure_is_written_as_png(log: RunLog, tmp_path: Path) -> None:
    paths = write_figures(log, tmp_path / "figures")
    assert set(paths) == set(FIGURES)
    for name, path in paths.items():
        assert path == tmp_path / "figures" / f"{name}.png"
        image = matplotlib.image.imread(path)
        assert image.shape[0] > 200 and image.shape[1] > 400, name
        assert image[..., :3].std() > 0.05, f"{name} is blank"


def test_trunk_position_plots_reference_and_actual(log: RunLog) -> None:
    lines = lines_by_label(make_figure("trunk_position", log))
    for i, axis in enumerate("xyz"):
        assert_plotted(lines, axis, log["t"], log["q"][:, i])
        assert_plotted(lines, f"{axis} ref", log["t"], log["trunk_ref"][:, i])


def test_feet_plot_soles_and_virtual_gravity(log: RunLog) -> None:
    lines = lines_by_label(make_figure("feet", log))
    for i, axis in enumerate("xyz"):
        assert_plotted(lines, f"right sole {axis}", log["t"], log["sole_pos"][:, 0, i])
        assert_plotted(lines, f"left sole {axis}", log["t"], log["sole_pos"][:, 1, i])
        assert_plotted(lines, f"swing gravity {axis}", log["t"], log["swing_gravity"][:, i])


def test_trunk_pose_plots_attitude_in_degrees(log: RunLog) -> None:
    lines = lines_by_label(make_figure("trunk_pose", log))
    rpy = Rotation.from_quat(log["q"][:, 3:7]).as_euler("xyz", degrees=True)
    for i, name in enumerate(("roll", "pitch", "yaw")):
        assert_plotted(lines, name, log["t"], rpy[:, i])
        assert_plotted(lines, f"{name} ref", log["t"], np.zeros(len(log)))
    assert_plotted(lines, "z ref", log["t"], log["trunk_ref"][:, 2])
    assert np.ptp(rpy[:, 0]) > 1.0  # the synthetic roll is visible


def test_contact_forces_sum_each_foot(log: RunLog) -> None:
    lines = lines_by_label(make_figure("contact_forces", log))
    right = log["corner_force"][:, 0:4, 2].sum(axis=1)
    left = log["corner_force"][:, 4:8, 2].sum(axis=1)
    assert_plotted(lines, "right foot", log["t"], right)
    assert_plotted(lines, "left foot", log["t"], left)
    assert_plotted(lines, "total", log["t"], right + left)
    assert left.max() > 0 and right.max() > 0


def test_qp_status_and_solve_time(log: RunLog) -> None:
    lines = lines_by_label(make_figure("qp", log))
    assert_plotted(lines, "status", log["t"], log["qp_status"])
    assert lines["status"].get_drawstyle() == "steps-post"
    assert_plotted(lines, "solve time", log["t"], 1e3 * log["qp_solve_time"])
    assert set(np.unique(log["qp_status"])) == {-1, 0, 1}


@pytest.mark.parametrize("name", FIGURES)
def test_support_phases_shaded_on_every_panel(log: RunLog, name: str) -> None:
    fig = make_figure(name, log)
    shaded = []
    for ax in fig.axes:
        bars = [c for c in ax.collections if str(c.get_gid()).startswith("phase-")]
        if bars:
            spans = [
                (int(c.get_gid()[6:]), *(lambda x: (x.min(), x.max()))(path.vertices[:, 0]))
                for c in bars
                for path in c.get_paths()
            ]
            shaded.append(sorted(spans, key=lambda s: s[1]))
    assert len(shaded) == len(figure_data(name, log).panels)
    for spans in shaded:
        assert [c for c, *_ in spans] == [c for c, *_ in expected_spans()]
        np.testing.assert_allclose(
            [s[1:] for s in spans], [s[1:] for s in expected_spans()], atol=1e-9
        )


def test_unknown_figure_is_refused(log: RunLog) -> None:
    with pytest.raises(KeyError, match="trunk_position"):
        figure_data("nope", log)


# --- replay ------------------------------------------------------------------------------


def embedded_commands(html: str) -> list[dict]:
    blobs = re.findall(r"data:application/octet-binary;base64,([A-Za-z0-9+/=]+)", html)
    return [umsgpack.unpackb(base64.b64decode(b)) for b in blobs]


def trunk_block_positions(log: RunLog, samples: np.ndarray) -> tuple[str, np.ndarray]:
    """Viewer node name and world position of the trunk block at ``samples``, by Pinocchio."""
    model, _, visual = pin.buildModelsFromUrdf(str(URDF_PATH), root_joint=pin.JointModelFreeFlyer())
    data, vdata = model.createData(), visual.createData()
    trunk = next(g for g in visual.geometryObjects if g.name.startswith("trunk"))
    positions = []
    for k in samples:
        pin.forwardKinematics(model, data, log["q"][k])
        pin.updateGeometryPlacements(model, data, visual, vdata)
        positions.append(vdata.oMg[visual.getGeometryId(trunk.name)].translation.copy())
    return f"/meshcat/{ROBOT}/visuals/{trunk.name}", np.array(positions)


def test_frames_are_decimated_to_fps() -> None:
    t = np.arange(0.0, 40.0 + 1e-9, 0.0005)
    samples = frame_samples(t, 30.0)
    assert samples[0] == 0 and samples[-1] == len(t) - 1
    assert len(samples) == 1201
    grid = np.append(np.arange(1201 - 1) / 30.0, 40.0)
    np.testing.assert_allclose(t[samples], grid, atol=0.0005)


def test_remote_urls_are_found() -> None:
    assert remote_urls('<script src="https://cdn.example.com/x.js">') == [
        "https://cdn.example.com/x.js"
    ]
    assert remote_urls('<img src="//cdn.example.com/a.png">') == ["//cdn.example.com/a.png"]
    assert remote_urls('xmlns="http://www.w3.org/1999/xhtml"') == []


def test_log_in_another_joint_order_is_refused(log: RunLog) -> None:
    other = RunLog(list(reversed(log.joint_names)))
    other.append(**{key: log[key][0] for key in SAMPLE_KEYS})
    with pytest.raises(ValueError, match="URDF's order"):
        Replay(other)


def test_page_is_self_contained_and_animates_the_run(log: RunLog, tmp_path: Path) -> None:
    path = write_html(log, tmp_path / "replay.html")
    html = path.read_text(encoding="utf-8")
    urls = re.findall(r"\b(?:https?|wss?)://[^\s\"'`<>)]+", html)
    assert {u.split("/")[2] for u in urls} <= {"www.w3.org", "${location.host}"}, urls
    assert not re.search(r"<(?:script|link|img|iframe)[^>]+(?:src|href)=", html)
    (animation,) = [c for c in embedded_commands(html) if c["type"] == "set_animation"]
    clips = {a["path"]: a["clip"] for a in animation["animations"]}
    times = [k["time"] / c["fps"] for c in clips.values() for tr in c["tracks"] for k in tr["keys"]]
    assert min(times) == pytest.approx(log["t"][0]) and max(times) == pytest.approx(DURATION)
    samples = frame_samples(log["t"], clips[next(iter(clips))]["fps"])
    node, expected = trunk_block_positions(log, samples)
    track = next(tr for tr in clips[node]["tracks"] if tr["name"] == ".position")
    np.testing.assert_allclose([k["value"] for k in track["keys"]], expected, atol=1e-9)
    assert path.stat().st_size < 3e6


def test_page_for_a_40_s_run_stays_small(tmp_path: Path) -> None:
    path = write_html(synthetic_log(duration=40.0, dt=0.02), tmp_path / "long.html")
    assert path.stat().st_size < 8e6


def test_replay_serves_a_live_viewer(log: RunLog, capsys: pytest.CaptureFixture) -> None:
    url = replay(log)
    assert url in capsys.readouterr().out
    with urllib.request.urlopen(url, timeout=10) as response:
        assert response.status == 200 and b"meshcat" in response.read().lower()


def run_chromium(page: Path, *flags: str) -> str:
    profile = page.parent / f"profile-{page.stem}"
    profile.mkdir()
    command = [
        str(CHROMIUM),
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--enable-unsafe-swiftshader",
        "--use-angle=swiftshader",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        f"--user-data-dir={profile}",
        "--window-size=800,600",
        "--virtual-time-budget=8000",
        *flags,
        page.as_uri(),
    ]
    return subprocess.run(command, capture_output=True, text=True, timeout=120, check=True).stdout


def screenshot(html: str, path: Path) -> np.ndarray:
    page = path.with_suffix(".html")
    page.write_text(html, encoding="utf-8")
    run_chromium(page, f"--screenshot={path}")
    return (matplotlib.image.imread(path)[..., :3] * 255).astype(int)


@needs_chromium
def test_browser_draws_the_robot_and_its_markers(log: RunLog, tmp_path: Path) -> None:
    with Replay(log) as scene:
        shown = scene.html()
        scene.vis[ROBOT].set_property("visible", False)
        hidden = scene.html()
    with_robot = screenshot(shown, tmp_path / "robot.png")
    without = screenshot(hidden, tmp_path / "no_robot.png")
    robot = np.abs(with_robot - without).sum(axis=2) > 40
    rows, cols = np.nonzero(robot)
    assert robot.mean() > 0.05, f"robot covers {robot.mean():.1%} of the picture"
    assert 0.3 < rows.mean() / robot.shape[0] < 0.7 and 0.3 < cols.mean() / robot.shape[1] < 0.7
    assert np.ptp(rows) > 0.4 * robot.shape[0], "the robot should fill a useful part of the view"
    r, g, b = (with_robot[..., i][robot] for i in range(3))
    assert np.sum(b > r + 60) > 500, "right leg (blue) not drawn"
    assert np.sum(r > b + 60) > 500, "left leg (orange) not drawn"
    r, g, b = (without[..., i] for i in range(3))
    assert np.sum((r > 150) & (g < 60) & (b < 60)) > 50, "force arrows (red) not drawn"
    assert np.sum((g > r + 60) & (g > b + 60)) > 50, "support pads (green) not drawn"


@needs_chromium
def test_browser_plays_the_log_in_time(log: RunLog, tmp_path: Path) -> None:
    samples = frame_samples(log["t"], 30.0)
    k = int(samples[len(samples) // 2])
    node, (expected,) = trunk_block_positions(log, np.array([k]))
    probe = f"""<script>
    setTimeout(() => {{
      const animator = viewer.animator;
      animator.pause();
      animator.seek({float(log["t"][k])!r});
      const node = viewer.scene_tree.find({json.dumps(node.split("/")[1:])}).object;
      const out = {{duration: animator.duration, position: node.position.toArray()}};
      const pre = document.createElement("pre");
      pre.id = "probe";
      pre.textContent = JSON.stringify(out);
      document.body.appendChild(pre);
    }}, 2000);
    </script></body>"""
    with Replay(log) as scene:
        html = scene.html()
    page = tmp_path / "probe.html"
    page.write_text(html.replace("</body>", probe), encoding="utf-8")
    dom = run_chromium(page, "--dump-dom")
    found = re.search(r'<pre id="probe">([^<]*)</pre>', dom)
    assert found, "the page's script did not run"
    result = json.loads(found.group(1))
    assert result["duration"] == pytest.approx(DURATION)
    np.testing.assert_allclose(result["position"], expected, atol=1e-9)


def test_page_is_written_without_a_server(log: RunLog, tmp_path: Path, monkeypatch) -> None:
    import meshcat.visualizer

    def no_server(*args, **kwargs):
        raise AssertionError("write_html started a meshcat server")

    monkeypatch.setattr(meshcat.visualizer, "start_zmq_server_as_subprocess", no_server)
    assert write_html(log, tmp_path / "page.html").stat().st_size > 100_000


def test_page_arrows_and_blocks_follow_the_log(log: RunLog, tmp_path: Path) -> None:
    """The vectorized keyframes against arrow_placement and Pinocchio, sample by sample."""
    from viz.replay import FORCES, arrow_placement

    html = write_html(log, tmp_path / "replay.html").read_text(encoding="utf-8")
    (animation,) = [c for c in embedded_commands(html) if c["type"] == "set_animation"]
    clips = {a["path"]: a["clip"] for a in animation["animations"]}
    samples = frame_samples(log["t"], clips[next(iter(clips))]["fps"])
    model = pin.buildModelFromUrdf(str(URDF_PATH), pin.JointModelFreeFlyer())
    data = model.createData()
    corner = model.getFrameId("l_corner_2")
    tracks = {t["name"]: t["keys"] for t in clips[f"/meshcat/{FORCES}/l_corner_2"]["tracks"]}
    for i, k in enumerate(samples):
        pin.framesForwardKinematics(model, data, log["q"][k])
        pose, scale = arrow_placement(data.oMf[corner].translation, log["corner_force"][k, 7], 1e-3)
        x, y, z, w = tracks[".quaternion"][i]["value"]
        rotation = pin.Quaternion(w, x, y, z).toRotationMatrix()
        np.testing.assert_allclose(tracks[".position"][i]["value"], pose[:3, 3], atol=1e-12)
        np.testing.assert_allclose(rotation @ [0, 1, 0], pose[:3, 1], atol=1e-12)
        np.testing.assert_allclose(tracks[".scale"][i]["value"], scale, atol=1e-12)
    node, _ = trunk_block_positions(log, samples)
    tracks = {t["name"]: t["keys"] for t in clips[node]["tracks"]}
    for i, k in enumerate(samples):
        x, y, z, w = tracks[".quaternion"][i]["value"]
        trunk = pin.Quaternion(log["q"][k][3:7]).toRotationMatrix()  # (x, y, z, w)
        np.testing.assert_allclose(pin.Quaternion(w, x, y, z).toRotationMatrix(), trunk, atol=1e-12)
