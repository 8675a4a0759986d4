"""The replay's camera: what it is framed on, from where it looks, how far, and drawn sizes.

Two framings (world coordinates [m]):

* ``arm`` (default): the whole arm over the run (its joints), the paths and the obstacles'
  drawn volumes, seen from above, from where most of the arm's length shows and the
  obstacles' boundaries are seen edge-on from their free side (:func:`arm_direction`). The
  direction depends only on the arm's start posture and the obstacles, so a short run and a
  long one are seen alike.
* ``motion``: a close-up on the paths (a small motion of a large device, as the PHANToM's
  40 mm figure-eight), looking across the paths' plane when they clearly span one, else
  from the ``arm`` direction.

Drawn sizes (tube radius, arrow, markers) are fractions of :attr:`View.size`: the motion's
extent, and at least a third of the view's height, so the paths stay visible beside a whole
arm; an obstacle's drawn volume is sized on :attr:`View.extent` (the motion's extent, at
least a fifth of the framed scene).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from phantom_ctrl.errors import ShapeError

__all__ = [
    "View",
    "frame_view",
    "away_from_arm",
    "arm_direction",
    "set_camera",
    "FOV_DEG",
    "ARROW_FRACTION",
    "FRAMES",
]

FOV_DEG = 30.0  # vertical field of view [deg] (Meshcat's 75° distorts a close-up)
ARROW_FRACTION = 0.5  # the largest |F| draws an arrow this fraction of View.size long
FRAMES = ("arm", "motion")
_FILL = {"motion": 0.55, "arm": 0.8}  # share of the view height the framed points take
_MIN_EXTENT = 0.01  # [m]: a set point (no motion) is framed as a 10 mm scene
_SIZE_SHARE = 0.2  # View.extent: at least this share of the framed scene's extent
_SIZE_OF_VIEW = 0.35  # View.size: at least this share of the view's height
_ELEVATION = np.radians(40.0)
_Z = np.array([0.0, 0.0, 1.0])


@dataclass(frozen=True)
class View:
    """Camera and sizes shared by every pane of a page.

    Attributes:
        target: Point the camera looks at, world frame, shape (3,) [m].
        direction: Unit vector from the target to the camera, world frame, shape (3,).
        distance: Camera distance from the target [m].
        extent: Size of reference for what is drawn (the motion's extent, at least a fifth
            of the framed scene's, at least 10 mm) [m].
        force_scale: Contact-force arrow length per newton [m/N].
        anchor: Centre of the paths, world frame, shape (3,) [m] (obstacle volumes are
            centred on it).
        frame: ``"arm"`` or ``"motion"`` (what the camera was framed on).
    """

    target: np.ndarray
    direction: np.ndarray
    distance: float
    extent: float
    force_scale: float
    anchor: np.ndarray
    frame: str = "arm"

    @property
    def view_height(self) -> float:
        """Height of the visible scene at the target's depth [m]."""
        return 2.0 * self.distance * float(np.tan(np.radians(FOV_DEG) / 2.0))

    @property
    def size(self) -> float:
        """Size of reference of the tubes, markers and arrow [m].

        The extent, at least 35 % of the view's height (so they stay visible beside a whole
        arm).
        """
        return max(self.extent, _SIZE_OF_VIEW * self.view_height)

    @property
    def tube_radius(self) -> float:
        """Radius of the drawn paths [m] (1 % of :attr:`size`)."""
        return self.size / 100.0

    @property
    def marker_radius(self) -> float:
        """Radius of the end-effector and desired-point markers [m]."""
        return 3.0 * self.tube_radius


def _unit(v: np.ndarray) -> np.ndarray:
    n = float(np.linalg.norm(v))
    return v / n if n > 1e-12 else np.zeros(3)


def away_from_arm(ee: np.ndarray, base: np.ndarray, last_joint: np.ndarray) -> np.ndarray:
    """Direction off the arm at the end effector: away from the base, mostly beyond the tool.

    Args:
        ee: End-effector position [m].
        base: Position of the first joint [m].
        last_joint: Position of the joint that carries the end effector [m].
    """
    return _unit(ee - base) + 2.0 * _unit(ee - last_joint)


def _projected_area(chain: np.ndarray, d: np.ndarray) -> float:
    """Area [m²] of the arm's bounding box as a camera along ``d`` sees it."""
    up = _unit(_Z - (_Z @ d) * d)
    right = np.cross(up, d)
    return float(np.ptp(chain @ right) * np.ptp(chain @ up))


def arm_direction(chain: np.ndarray, ee: np.ndarray,
                  normals: Sequence[np.ndarray] = (), inside: Sequence[np.ndarray] = ()
                  ) -> np.ndarray:
    """A view of the whole arm, chosen on the arm and the obstacles alone (not the path).

    Among directions 40° above the horizon (or 25° below, only if every view from above
    looks from inside an obstacle), every 15° around the vertical, the one that scores best
    on: the arm's projected size (``chain``: its joints in order at the start, broadside
    views first), every half-space boundary seen edge-on (the contact force and the
    penetration across the view) from its free side, and a view from in front of the end
    effector rather than from behind the base.

    Args:
        chain: Joint positions at the start, base first, (N, 3) [m].
        ee: End-effector position at the start [m].
        normals: Unit normals (free side, world) of the half-space obstacles.
        inside: Unit vectors from the end effector into each box obstacle.

    Returns:
        Unit vector from the scene towards the camera.
    """
    chain = np.vstack([np.asarray(chain, dtype=float).reshape(-1, 3), ee])
    reach = chain[-1] - chain[0]
    reach[2] = 0.0
    r = _unit(reach) if _unit(reach).any() else np.array([1.0, 0.0, 0.0])
    candidates = [np.cos(el) * np.array([np.cos(az), np.sin(az), 0.0]) + np.sin(el) * _Z
                  for el in (_ELEVATION, -np.radians(25.0))
                  for az in np.radians(np.arange(0.0, 360.0, 15.0))]
    areas = np.array([_projected_area(chain, d) for d in candidates])
    areas = areas / areas.max() if areas.max() > 0 else np.ones(len(candidates))
    best, score = candidates[0], -np.inf
    for d, area in zip(candidates, areas, strict=True):
        value = float(area) + 0.6 * float(d @ r) - (1.0 if d[2] < 0 else 0.0)
        for n in normals:
            value += 0.5 * (1.0 - float(d @ n) ** 2) - (3.0 if d @ n < -0.05 else 0.0)
        for u in inside:
            value -= 1.0 if d @ u > 0.3 else 0.0
        if value > score + 1e-9:
            best, score = d, value
    return best


def _across_plane(points: np.ndarray, away: np.ndarray,
                  normals: Sequence[np.ndarray] = ()) -> np.ndarray | None:
    """Across the paths' plane on the side of ``away``, tilted; None if no clear plane.

    The tilt is towards the free side of the half-space obstacles (``normals``), so no
    obstacle volume lies between the camera and the end effector; without obstacles,
    up and sideways.
    """
    if points.shape[0] < 3:
        return None
    _, s, vt = np.linalg.svd(points - points.mean(axis=0), full_matrices=False)
    if s.size < 3 or s[0] <= 0 or s[1] < 0.2 * s[0] or s[2] > 0.25 * s[1]:
        return None  # a line, a point or a 3D tangle: the plane is not robust
    normal = vt[-1] if float(vt[-1] @ away) >= 0.0 else -vt[-1]
    free = _unit(np.sum([_unit(n - (n @ normal) * normal) for n in normals], axis=0)) \
        if normals else np.zeros(3)
    if free.any():
        return _unit(normal + 0.45 * free)
    side = _unit(np.cross(_Z, normal))
    return _unit(normal + 0.3 * _Z + 0.3 * side)  # oblique: depth reads


def _fit(points: np.ndarray, direction: np.ndarray, fill: float) -> tuple[np.ndarray, float]:
    """Target and distance at which ``points`` fill ``fill`` of the view (aspect 1)."""
    up = _unit(_Z - (_Z @ direction) * direction)
    if not up.any():  # looking straight down
        up = _unit(np.cross(direction, [1.0, 0.0, 0.0]))
    right = np.cross(up, direction)
    c = points.mean(axis=0)
    a, b, depth = ((points - c) @ axis for axis in (right, up, direction))
    target = c + right * 0.5 * (a.max() + a.min()) + up * 0.5 * (b.max() + b.min()) \
        + direction * 0.5 * (depth.max() + depth.min())
    half = 0.5 * max(float(np.ptp(a)), float(np.ptp(b)), _MIN_EXTENT)
    nearest = 0.5 * float(np.ptp(depth))  # points nearer the camera look larger
    distance = half / (fill * np.tan(np.radians(FOV_DEG) / 2.0)) + nearest
    return target, float(distance)


def frame_view(
    paths_world: Sequence[np.ndarray],
    F_max_N: float,
    away_world: np.ndarray,
    force_scale: float | None = None,
    *,
    arm_world: np.ndarray | None = None,
    chain_world: np.ndarray | None = None,
    normals: Sequence[np.ndarray] = (),
    inside: Sequence[np.ndarray] = (),
    volumes: Any = None,
    frame: str = "arm",
) -> View:
    """The view of one or more runs: camera on the arm or the motion, arrow scaled to |F|.

    Args:
        paths_world: Points of the actual and desired paths of every run, each (K, 3) [m].
        F_max_N: Largest contact-force magnitude over the runs [N].
        away_world: Direction (world) off the arm at the end effector (see
            :func:`away_from_arm`): the side of the paths' plane in ``motion`` framing.
        force_scale: Fixed arrow length per newton [m/N] (to compare pages), or None: the
            largest |F| draws an arrow ``ARROW_FRACTION`` of :attr:`View.size` long.
        arm_world: Joint positions of the arm over the run, (N, 3) [m]; None: the paths only.
        chain_world: The arm's joints at the start, base first, (J, 3) [m] (the camera's
            direction, see :func:`arm_direction`); default the first arm point.
        normals: Free-side unit normals of the half-space obstacles (world).
        inside: Unit vectors from the end effector into each box obstacle (world).
        volumes: ``volumes(anchor, extent) -> (M, 3)``: corners [m] of the obstacles' drawn
            volumes, framed with the arm in ``arm`` framing.
        frame: ``"arm"`` (the whole arm, the paths and the obstacles) or ``"motion"``.

    Raises:
        ShapeError: If a fixed ``force_scale`` is not positive and finite, or ``frame`` is
            unknown.
    """
    if frame not in FRAMES:
        raise ShapeError(f"frame must be one of {FRAMES}, got {frame!r}")
    paths = np.concatenate([np.asarray(p, dtype=float).reshape(-1, 3) for p in paths_world])
    anchor = 0.5 * (paths.min(axis=0) + paths.max(axis=0))
    extent = max(float(np.ptp(paths, axis=0).max()), _MIN_EXTENT)
    arm = None if arm_world is None else np.asarray(arm_world, dtype=float).reshape(-1, 3)
    if chain_world is not None:
        chain = np.asarray(chain_world, dtype=float).reshape(-1, 3)
    else:
        chain = (anchor if arm is None else arm[0]).reshape(1, 3)
    direction = arm_direction(chain, paths[0], normals, inside)
    points = paths
    if frame == "arm" and arm is not None:
        whole = np.vstack([paths, arm])
        extent = max(extent, _SIZE_SHARE * float(np.ptp(whole, axis=0).max()))
        extra = np.zeros((0, 3)) if volumes is None else np.asarray(volumes(anchor, extent))
        points = np.vstack([whole, extra.reshape(-1, 3)])
    elif frame == "motion":
        across = _across_plane(paths, np.asarray(away_world, dtype=float), normals)
        direction = direction if across is None else across
    if force_scale is not None and not (np.isfinite(force_scale) and force_scale > 0):
        raise ShapeError(f"force_scale must be a positive number [m/N], got {force_scale!r}")
    target, distance = _fit(points, direction, _FILL[frame])
    view = View(target, direction, distance, extent, 0.0, anchor, frame)
    if force_scale is None:
        force_scale = ARROW_FRACTION * view.size / F_max_N if F_max_N > 0 else 0.0
    return dataclasses.replace(view, force_scale=float(force_scale))


def set_camera(vis: Any, view: View) -> None:
    """Look at ``view.target`` from ``view.direction``; hide the grid and axes.

    Meshcat's orbit controls turn about the world origin, so the scene (``/meshcat``) is
    shifted by ``-view.target`` rather than the camera moved: the target appears at the
    origin, and orbiting turns about it.
    """
    T = np.eye(4)
    T[:3, 3] = -np.asarray(view.target)
    vis["/meshcat"].set_transform(T)
    d = view.distance * view.direction
    # The camera's own position is in Meshcat's y-up "rotated" frame: (x, y, z) -> (x, z, -y).
    camera = vis["/Cameras/default/rotated/<object>"]
    camera.set_property("position", [float(d[0]), float(d[2]), float(-d[1])])
    camera.set_property("fov", FOV_DEG)
    camera.set_property("near", view.distance / 50.0)
    vis["/Grid"].set_property("visible", False)  # the grid and axes sit at the world origin,
    vis["/Axes"].set_property("visible", False)  # i.e. through the PHANToM's path
