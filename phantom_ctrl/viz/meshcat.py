"""Meshcat replay of a RunLog: the robot, the obstacle, the paths and the contact force.

One run of a log becomes a ``meshcat.animation.Animation`` with one frame per (downsampled)
log row, at the log rate. Task-frame signals (x, x_des, F_contact) and the obstacle are
mapped to the world with the robot's task pose, ``x_world = R x + p``. Two ways to view it:

* :func:`show` draws into a live server on 127.0.0.1 and returns its URL;
* :func:`write_html` writes a self-contained HTML page (no server, no network).
"""

from __future__ import annotations

import os
import uuid
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from phantom_ctrl.disturbances.virtual_fixture import FixtureRegion, VirtualFixture
from phantom_ctrl.errors import PhantomCtrlError, ShapeError
from phantom_ctrl.log import RunLog
from phantom_ctrl.model.robot import RobotModel
from phantom_ctrl.viz.robot_visuals import RobotVisuals

__all__ = [
    "html_page",
    "notebook_view",
    "Replay",
    "replay",
    "show",
    "write_html",
    "OBSTACLE_PATH",
    "PATH_DESIRED",
    "PATH_ACTUAL",
    "FORCE_PATH",
]

OBSTACLE_PATH = "obstacle"
PATH_DESIRED = "path/desired"
PATH_ACTUAL = "path/actual"
FORCE_PATH = "contact_force"
Obstacles = VirtualFixture | FixtureRegion | Sequence[VirtualFixture | FixtureRegion] | None
_TINY = 1e-6  # scale of a zero-length force arrow (an exactly singular matrix upsets three.js)


@dataclass(frozen=True)
class Replay:
    """What :func:`replay` drew and animated.

    Attributes:
        t: Time of each animation frame, shape (K',) [s].
        q_tree: Pinocchio configuration of each frame, shape (K', nq).
        fps: Animation frame rate [1/s] (the log rate over ``downsample``).
        animation: The ``meshcat.animation.Animation`` sent to the viewer.
        visual_nodes: Meshcat path of each robot visual (carries its world placement).
    """

    t: np.ndarray
    q_tree: np.ndarray
    fps: float
    animation: Any
    visual_nodes: tuple[str, ...]


def _regions(obstacle: Obstacles) -> list[FixtureRegion]:
    """The obstacle regions (task frame) of None, one obstacle or a sequence of them."""
    if obstacle is None:
        return []
    items = [obstacle] if isinstance(obstacle, (VirtualFixture, FixtureRegion)) else obstacle
    out = []
    for item in items:
        if isinstance(item, VirtualFixture):
            item = item.region()
        if not isinstance(item, FixtureRegion):
            raise PhantomCtrlError(f"obstacle must be a VirtualFixture or FixtureRegion: {item!r}")
        out.append(item)
    return out


def _frame_with_z(n: np.ndarray) -> np.ndarray:
    """Rotation (3, 3) whose third column is the unit vector n."""
    helper = np.eye(3)[int(np.argmin(np.abs(n)))]
    u = np.cross(n, helper)
    u /= np.linalg.norm(u)
    return np.column_stack([u, np.cross(n, u), n])


def _frame_with_y(d: np.ndarray) -> np.ndarray:
    """Rotation (3, 3) whose second column is the unit vector d (Meshcat cylinder axis)."""
    R = _frame_with_z(d)
    return R[:, [1, 2, 0]]


def _pose(R: np.ndarray, p: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, p
    return T


def _draw_obstacle(
    vis: Any, path: str, region: FixtureRegion, task_pose: tuple, center: np.ndarray, size: float
) -> None:
    """Half-space: a size × size × size/50 slab inside the obstacle; box: the box [m]."""
    import meshcat.geometry as mg

    R, p = task_pose
    material = mg.MeshLambertMaterial(color=0xD62728, opacity=0.35, transparent=True)
    if region.kind == "halfspace":
        n, point = np.asarray(region.normal), np.asarray(region.point)
        thick = size / 50.0
        on_plane = center - ((center - point) @ n) * n
        T = _pose(R @ _frame_with_z(n), R @ (on_plane - 0.5 * thick * n) + p)
        geometry = mg.Box([size, size, thick])
    elif region.kind == "box":
        lower, upper = np.asarray(region.lower), np.asarray(region.upper)
        T = _pose(R, R @ (0.5 * (lower + upper)) + p)
        geometry = mg.Box(list(upper - lower))
    else:
        raise PhantomCtrlError(f"unknown obstacle kind {region.kind!r}")
    vis[path].set_object(geometry, material)
    vis[path].set_transform(T)


def _draw_line(vis: Any, path: str, points_world: np.ndarray, color: int) -> None:
    import meshcat.geometry as mg

    geometry = mg.PointsGeometry(np.ascontiguousarray(points_world.T, dtype=np.float32))
    vis[path].set_object(mg.Line(geometry, mg.LineBasicMaterial(color=color, linewidth=2)))


def _force_frames(
    F_world: np.ndarray, x_world: np.ndarray, scale: float
) -> list[tuple[np.ndarray, float]]:
    """Arrow pose (4, 4) (y axis along F, centred on the shaft) and length [m] = scale · |F|."""
    out = []
    for F, x in zip(F_world, x_world, strict=True):
        norm = float(np.linalg.norm(F))
        if norm == 0.0:
            out.append((_pose(np.eye(3), x), 0.0))
            continue
        length = scale * norm
        out.append((_pose(_frame_with_y(F / norm), x + 0.5 * length * F / norm), length))
    return out


def _set_camera(vis: Any, target: np.ndarray, distance: float) -> None:
    """Look at ``target`` [m] (world) from ``distance`` [m], obliquely from above."""
    T = np.eye(4)
    T[:3, 3] = target
    vis["/Cameras/default"].set_transform(T)
    # The camera's own position is in Meshcat's y-up "rotated" frame.
    offset = distance * np.array([0.8, 0.5, 0.6]) / np.linalg.norm([0.8, 0.5, 0.6])
    vis["/Cameras/default/rotated/<object>"].set_property("position", offset.tolist())


def _rows(log: RunLog, b: int, downsample: int) -> np.ndarray:
    if not isinstance(downsample, int) or downsample < 1:
        raise ShapeError(f"downsample must be an integer >= 1, got {downsample!r}")
    if not 0 <= b < log.n_runs:
        raise ShapeError(f"run b={b} out of range: the log has {log.n_runs} run(s)")
    if log.t.shape[0] < 1:
        raise ShapeError("the log has no samples")
    return np.arange(0, log.t.shape[0], downsample)


def _animate(vis: Any, visuals: RobotVisuals, q_tree: np.ndarray, arrows: list, fps: float) -> Any:
    """One animation frame per configuration: visual placements and the force arrow."""
    from meshcat.animation import Animation

    anim = Animation(default_framerate=fps)
    for k, qc in enumerate(q_tree):
        with anim.at_frame(vis, k) as frame:
            for i, M in enumerate(visuals.placements(qc)):
                frame[visuals.node(i)].set_transform(M)
            if arrows:
                T, length = arrows[k]
                frame[FORCE_PATH].set_transform(T)
                frame[FORCE_PATH].set_property("scale", "vector3", [1.0, max(length, _TINY), 1.0])
    return anim


def replay(
    vis: Any,
    log: RunLog,
    robot: RobotModel,
    obstacle: Obstacles = None,
    b: int = 0,
    downsample: int = 1,
    force_scale: float = 0.02,
    halfspace_size: float = 0.3,
    play: bool = True,
) -> Replay:
    """Draw run ``b`` of a log into a Meshcat visualizer and set its animation.

    Args:
        vis: A ``meshcat.Visualizer`` (live, or a :class:`SceneRecorder`'s).
        log: The log; needs signal ``q`` (K, B, n) [rad]; ``x``, ``x_des`` (K, B, 3) [m] and
            ``F_contact`` (K, B, 3) [N] (task frame) are drawn when present.
        robot: The robot that produced the log (its URDF visuals are drawn).
        obstacle: The virtual fixture(s) or region(s) (task frame) to draw, or None; the
            i-th is drawn at ``obstacle/<i>``.
        b: Which run of the log.
        downsample: Keep every ``downsample``-th log row; one animation frame per kept row.
        force_scale: Contact-force arrow length per newton [m/N].
        halfspace_size: Side of the square slab that stands for a half-space [m].
        play: Start playing the animation when the viewer opens.

    Returns:
        The frame times, configurations and animation.

    Raises:
        ShapeError: On a bad ``b`` or ``downsample`` or a log whose q does not fit the robot.
        ModelError: If the robot's visuals cannot be built.
    """
    rows = _rows(log, b, downsample)
    theta = np.asarray(log["q"][rows, b], dtype=float)
    if theta.shape[1] != robot.nv:
        raise ShapeError(f"log q has {theta.shape[1]} coordinates, robot {robot.name} {robot.nv}")
    visuals = RobotVisuals(robot)
    visuals.draw(vis)
    q_tree = visuals.tree_configurations(theta)
    R, p = robot.task_pose
    to_world = lambda key: np.asarray(log[key][rows, b]) @ R.T + p  # noqa: E731
    x_task = np.asarray(log["x"][rows, b]) if "x" in log.signals else robot.fk(theta)
    x_world = x_task @ R.T + p
    for key, path, color in (("x_des", PATH_DESIRED, 0x2CA02C), ("x", PATH_ACTUAL, 0x1F77B4)):
        if key in log.signals:
            _draw_line(vis, path, to_world(key), color)
    for i, region in enumerate(_regions(obstacle)):
        path = f"{OBSTACLE_PATH}/{i}"
        _draw_obstacle(vis, path, region, (R, p), x_task.mean(axis=0), halfspace_size)
    arrows: list[tuple[np.ndarray, float]] = []
    if "F_contact" in log.signals:
        import meshcat.geometry as mg

        F_world = np.asarray(log["F_contact"][rows, b]) @ R.T
        arrows = _force_frames(F_world, x_world, force_scale)
        arrow = mg.MeshLambertMaterial(color=0xFF7F0E)
        vis[FORCE_PATH].set_object(mg.Cylinder(1.0, 0.003), arrow)
    t = np.asarray(log.t[rows], dtype=float)
    fps = 1.0 / float(np.median(np.diff(t))) if t.size > 1 else 1.0
    anim = _animate(vis, visuals, q_tree, arrows, fps)
    extent = float(np.ptp(x_world, axis=0).max()) if x_world.size else 0.0
    _set_camera(vis, x_world.mean(axis=0), max(4.0 * extent, 0.5, 1.5 * _reach(visuals, q_tree)))
    vis.set_animation(anim, play=play, repetitions=1)
    return Replay(t, q_tree, fps, anim, tuple(visuals.node(i) for i in range(len(visuals.names))))


def _reach(visuals: RobotVisuals, q_tree: np.ndarray) -> float:
    """Largest distance of a visual's origin from the world origin at the first frame [m]."""
    placements = visuals.placements(q_tree[0])
    return float(np.linalg.norm(placements[:, :3, 3], axis=1).max()) if len(placements) else 0.0


def write_html(
    log: RunLog,
    robot: RobotModel,
    path: str | Path,
    obstacle: Obstacles = None,
    **kwargs: Any,
) -> Path:
    """Write a self-contained HTML animation of one run (opens without a server).

    The file is written atomically (a temporary file in the same directory, then renamed),
    so a failure never leaves a partial file.

    Args:
        log: The log (see :func:`replay`).
        robot: The robot that produced it.
        path: Output HTML file.
        obstacle: Virtual fixture(s) or region(s) to draw, or None.
        **kwargs: Passed to :func:`replay` (``b``, ``downsample``, ``force_scale``, ...).

    Returns:
        The path written.
    """
    path = Path(path)
    if not path.parent.is_dir():
        raise PhantomCtrlError(f"output folder does not exist: {path.parent}")
    page = html_page(log, robot, obstacle, **kwargs)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.{uuid.uuid4().hex[:8]}.tmp")
    try:
        with open(tmp, "x", encoding="utf-8") as f:  # mode 0o666 & ~umask, like any file
            f.write(page)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


def html_page(log: RunLog, robot: RobotModel, obstacle: Obstacles = None, **kwargs: Any) -> str:
    """The self-contained HTML animation of one run, as a string (see :func:`write_html`)."""
    from phantom_ctrl.viz.recorder import SceneRecorder

    recorder = SceneRecorder()
    replay(recorder.visualizer(), log, robot, obstacle, **kwargs)
    return recorder.html(title=f"phantom_ctrl: {robot.name}")


def notebook_view(
    log: RunLog, robot: RobotModel, obstacle: Obstacles = None, height: int = 480, **kwargs: Any
) -> Any:
    """An IPython display object embedding the animation (an iframe with ``srcdoc``)."""
    import html

    from IPython.display import HTML

    page = html.escape(html_page(log, robot, obstacle, **kwargs), quote=True)
    return HTML(f'<iframe srcdoc="{page}" style="width:100%;height:{height}px;border:0">'
                "</iframe>")


def show(
    log: RunLog,
    robot: RobotModel,
    obstacle: Obstacles = None,
    server: Any = None,
    **kwargs: Any,
) -> str:
    """Replay one run in a live Meshcat server on 127.0.0.1 and return the viewer's URL.

    Args:
        log: The log (see :func:`replay`).
        robot: The robot that produced it.
        obstacle: Virtual fixture(s) or region(s) to draw, or None.
        server: A :class:`~phantom_ctrl.viz.server.MeshcatServer` to draw into; default a
            new persistent one, which keeps serving until the interpreter exits.
        **kwargs: Passed to :func:`replay`.

    Returns:
        The URL to open in a browser (``http://127.0.0.1:<port>/static/``).
    """
    from phantom_ctrl.viz.server import MeshcatServer

    server = MeshcatServer(persistent=True) if server is None else server
    server.visualizer.delete()
    replay(server.visualizer, log, robot, obstacle, **kwargs)
    return str(server.web_url)
