"""Meshcat replay of a RunLog: the robot, the obstacle, the paths and the contact force.

One run of a log becomes a ``meshcat.animation.Animation`` with one frame per (downsampled)
log row, at the log rate. Task-frame signals (x, x_des, F_contact) and the obstacle are
mapped to the world with the robot's task pose, ``x_world = R x + p``. Two ways to view it:

* :func:`show` draws into a live server on 127.0.0.1 and returns its URL;
* :func:`write_html` writes a self-contained HTML page (no server, no network), and
  :func:`write_comparison` one with two or more runs side by side (same camera, same force
  scale, time in sync), e.g. NDOB | fNN of Fig. 7.
"""

from __future__ import annotations

import os
import uuid
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from phantom_ctrl.errors import PhantomCtrlError
from phantom_ctrl.io.log import RunLog
from phantom_ctrl.model.robot import RobotModel
from phantom_ctrl.viz.robot_visuals import RobotVisuals
from phantom_ctrl.viz.run_signals import Obstacles, RunSignals, regions, run_signals
from phantom_ctrl.viz.scene import (
    COLORS,
    DESIRED_POINT,
    EE_POINT,
    FORCE_MARKER,
    FORCE_PATH,
    OBSTACLE_PATH,
    PATH_ACTUAL,
    PATH_DESIRED,
    View,
    arrow_frames,
    draw_arrow,
    draw_obstacles,
    draw_paths,
    frame_view,
    inside_direction,
    obstacle_corners,
    pose,
    set_camera,
)

__all__ = [
    "comparison_page",
    "frame_panels",
    "html_page",
    "Panel",
    "write_comparison",
    "DESIRED_POINT",
    "EE_POINT",
    "FORCE_MARKER",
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



@dataclass(frozen=True)
class Replay:
    """What :func:`replay` drew and animated.

    Attributes:
        t: Time of each animation frame, shape (K',) [s].
        q_tree: Pinocchio configuration of each frame, shape (K', nq).
        fps: Animation frame rate [1/s] (the log rate over ``downsample``).
        animation: The ``meshcat.animation.Animation`` sent to the viewer.
        visual_nodes: Meshcat path of each robot visual (carries its world placement).
        view: The camera, drawn sizes and force scale used.
        force_N: |F_contact| at each frame [N] (zeros if the log has no contact force).
        arrow_length: Drawn force-arrow length at each frame [m].
        force_small: Whether each frame's force is below the arrow scale (drawn as a
            marker beside the end effector, its value labelled).
        label_at: Where each frame's force label goes along the arrow from its base [m].
    """

    t: np.ndarray
    q_tree: np.ndarray
    fps: float
    animation: Any
    visual_nodes: tuple[str, ...]
    view: View
    force_N: np.ndarray
    arrow_length: np.ndarray
    force_small: np.ndarray
    label_at: np.ndarray


@dataclass(frozen=True)
class Panel:
    """One run of a side-by-side page: a label, the log, its robot and obstacles."""

    label: str
    log: RunLog
    robot: RobotModel
    obstacle: Obstacles = None


def frame_panels(
    panels: Sequence[Panel], b: int = 0, downsample: int = 1, force_scale: float | None = None,
    frame: str = "arm",
) -> View:
    """One view for every panel, one force scale for all.

    Framed on all their arms, paths and obstacles (``frame="arm"``) or on their paths
    (``frame="motion"``); see :func:`~phantom_ctrl.viz.camera.frame_view`.
    """
    sig = [run_signals(pn.log, pn.robot, b, downsample) for pn in panels]
    paths = [s.x for s in sig] + [s.x_des for s in sig if s.x_des is not None]
    F_max = max(float(np.linalg.norm(s.F, axis=1).max()) for s in sig)
    obstacles = [(r, pn.robot.task_pose) for pn in panels for r in regions(pn.obstacle)]
    normals = [pose_[0] @ np.asarray(r.normal, dtype=float) for r, pose_ in obstacles
               if r.kind == "halfspace"]
    inside = [inside_direction(r, pose_, sig[0].x[0]) for r, pose_ in obstacles
              if r.kind != "halfspace"]

    def volumes(anchor: np.ndarray, extent: float) -> np.ndarray:
        return np.vstack([np.zeros((0, 3))] + [
            obstacle_corners([r], pose_, anchor, extent) for r, pose_ in obstacles])

    return frame_view(paths, F_max, sig[0].away, force_scale,
                      arm_world=np.vstack([s.arm for s in sig]), chain_world=sig[0].chain,
                      normals=normals, inside=inside, volumes=volumes, frame=frame)


def _animate(vis: Any, visuals: RobotVisuals, drawn: tuple[int, ...], q_tree: np.ndarray,
             sig: RunSignals, arrows: list, fps: float) -> Any:
    """One animation frame per configuration: visuals, markers and the force arrow."""
    from meshcat.animation import Animation

    anim = Animation(default_framerate=fps)
    for k, qc in enumerate(q_tree):
        with anim.at_frame(vis, k) as frame:
            placements = visuals.placements(qc)
            for i in drawn:
                frame[visuals.node(i)].set_transform(placements[i])
            if sig.x_des is not None:
                frame[DESIRED_POINT].set_transform(pose(np.eye(3), sig.x_des[k]))
            frame[EE_POINT].set_transform(pose(np.eye(3), sig.x[k]))
            a = arrows[k]
            frame[FORCE_PATH].set_transform(a["base"])
            frame[f"{FORCE_PATH}/shaft"].set_transform(a["shaft_T"])
            frame[f"{FORCE_PATH}/shaft"].set_property("scale", "vector3", a["shaft_scale"].tolist())
            frame[f"{FORCE_PATH}/head"].set_transform(a["head_T"])
            frame[f"{FORCE_PATH}/head"].set_property("scale", "vector3", a["head_scale"].tolist())
            frame[FORCE_MARKER].set_property("scale", "vector3", a["marker_scale"].tolist())
    return anim


def replay(
    vis: Any,
    log: RunLog,
    robot: RobotModel,
    obstacle: Obstacles = None,
    b: int = 0,
    downsample: int = 1,
    force_scale: float | None = None,
    view: View | None = None,
    robot_opacity: float = 0.6,
    play: bool = True,
    frame: str = "arm",
    robot_color: int | None = COLORS["robot"],
) -> Replay:
    """Draw run ``b`` of a log into a Meshcat visualizer and set its animation.

    The camera is framed on the whole arm, the paths and the obstacles, or on the paths
    alone (see :func:`~phantom_ctrl.viz.camera.frame_view`); the paths are tubes, the
    obstacle a translucent volume on its side of the boundary, the end effector a
    translucent sphere (it replaces a URDF sphere centred there), the moving desired point
    a sphere and the contact force an arrow from the end effector's sphere (a force below
    the arrow scale: a marker beside it). Meshcat's grid and axes (at the world origin) are
    hidden.

    Args:
        vis: A ``meshcat.Visualizer`` (live, or a :class:`SceneRecorder`'s).
        log: The log; needs signal ``q`` (K, B, n) [rad]; ``x``, ``x_des`` (K, B, 3) [m] and
            ``F_contact`` (K, B, 3) [N] (task frame) are drawn when present.
        robot: The robot that produced the log (its URDF visuals are drawn).
        obstacle: The virtual fixture(s) or region(s) (task frame) to draw, or None; the
            i-th is drawn at ``obstacle/<i>``.
        b: Which run of the log.
        downsample: Keep every ``downsample``-th log row; one animation frame per kept row.
        force_scale: Fixed arrow length per newton [m/N] to compare pages; None: the log's
            largest |F| draws an arrow half the view's extent long.
        view: A view shared with other panes (camera, sizes, force scale); overrides
            ``force_scale`` and ``frame``.
        robot_opacity: Opacity of the robot's links, so the paths show through them.
        play: Start playing the animation when the viewer opens.
        frame: ``"arm"`` (the whole arm and the obstacles in view) or ``"motion"`` (a
            close-up on the paths).
        robot_color: One colour 0xRRGGBB for the links (default the palette's neutral
            ``robot``, so no link takes a signal's colour); None: the URDF's colours.

    Returns:
        The frame times, configurations, animation, view and arrow lengths.

    Raises:
        ShapeError: On a bad ``b``, ``downsample``, ``force_scale`` or ``frame``, or a log
            whose q does not fit the robot.
        ModelError: If the robot's visuals cannot be built.
    """
    sig = run_signals(log, robot, b, downsample)
    if view is None:
        view = frame_panels([Panel("", log, robot, obstacle)], b, downsample, force_scale,
                            frame)
    visuals = RobotVisuals(robot)
    q_tree = visuals.tree_configurations(sig.theta)
    drawn = visuals.draw(vis, opacity=robot_opacity, color=robot_color,
                         skip=visuals.spheres_at(q_tree[0], sig.x[0]))
    draw_paths(vis, sig.x, sig.x_des, view)
    draw_obstacles(vis, regions(obstacle), robot.task_pose, view)
    draw_arrow(vis, view)
    arrows = arrow_frames(sig.F, sig.x, view, view.marker_radius)
    t = np.asarray(log.t[sig.rows], dtype=float)
    fps = 1.0 / float(np.median(np.diff(t))) if t.size > 1 else 1.0
    anim = _animate(vis, visuals, drawn, q_tree, sig, arrows, fps)
    set_camera(vis, view)
    vis.set_animation(anim, play=play, repetitions=1)
    nodes = tuple(visuals.node(i) for i in drawn)
    return Replay(t, q_tree, fps, anim, nodes, view, np.linalg.norm(sig.F, axis=1),
                  np.array([float(a["length"]) for a in arrows]),
                  np.array([bool(a["small"]) for a in arrows]),
                  np.array([float(a["label_at"]) for a in arrows]))


def _write_atomic(path: Path, text: str) -> Path:
    """Write ``text`` via a temporary file in the same folder, then rename: never partial."""
    if not path.parent.is_dir():
        raise PhantomCtrlError(f"output folder does not exist: {path.parent}")
    tmp = path.with_name(f".{path.name}.{os.getpid()}.{uuid.uuid4().hex[:8]}.tmp")
    try:
        with open(tmp, "x", encoding="utf-8") as f:  # mode 0o666 & ~umask, like any file
            f.write(text)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


def comparison_page(
    panels: Sequence[Panel],
    b: int = 0,
    downsample: int = 1,
    force_scale: float | None = None,
    at_time: float | None = None,
    frame: str = "arm",
    loop: bool = False,
    **kwargs: Any,
) -> str:
    """One page, the panels side by side: same camera, same force scale, time in sync.

    Args:
        panels: The runs to show (one or more).
        b: Which run of each log.
        downsample: Keep every ``downsample``-th log row.
        force_scale: Fixed arrow length per newton [m/N]; None: the largest |F| of all
            panels draws an arrow half the view's extent long.
        at_time: Open paused at this log time [s] (the URL's ``#t=`` does the same).
        frame: ``"arm"`` (the whole arms and the obstacles) or ``"motion"`` (the paths).
        loop: Play in a loop (default: stop on the last frame).
        **kwargs: Passed to :func:`replay` (``robot_opacity``, ``play``, ``robot_color``).
    """
    from phantom_ctrl.viz.page import Pane, page_html
    from phantom_ctrl.viz.recorder import SceneRecorder

    if not panels:
        raise PhantomCtrlError("no run to show")
    view = frame_panels(panels, b, downsample, force_scale, frame)
    panes = []
    for pn in panels:
        recorder = SceneRecorder()
        rep = replay(recorder.visualizer(), pn.log, pn.robot, pn.obstacle, b=b,
                     downsample=downsample, view=view, **kwargs)
        panes.append(Pane(recorder.encoded_commands(), pn.label, rep.t, rep.force_N,
                          view.force_scale, rep.label_at))
    title = "phantom_ctrl: " + " | ".join(pn.label or pn.robot.name for pn in panels)
    return page_html(panes, title, at_time, loop)


def write_comparison(panels: Sequence[Panel], path: str | Path, **kwargs: Any) -> Path:
    """Write :func:`comparison_page` atomically to ``path``; returns the path."""
    return _write_atomic(Path(path), comparison_page(panels, **kwargs))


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
        **kwargs: Passed to :func:`comparison_page` (``b``, ``downsample``, ``force_scale``,
            ``at_time``, ``frame``, ``loop``, ``label``, ...).

    Returns:
        The path written.
    """
    return _write_atomic(Path(path), html_page(log, robot, obstacle, **kwargs))


def html_page(log: RunLog, robot: RobotModel, obstacle: Obstacles = None, **kwargs: Any) -> str:
    """The self-contained HTML animation of one run, as a string (see :func:`write_html`).

    The page has the overlay of :mod:`phantom_ctrl.viz.page`: label (``label=``, default the
    robot's name), time, |F_contact|, the force scale, the colour legend and the player.
    """
    label = kwargs.pop("label", robot.name)
    return comparison_page([Panel(label, log, robot, obstacle)], **kwargs)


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
