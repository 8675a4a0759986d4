"""Scene pieces of the replay: the view (camera, sizes, force scale), tubes, arrows, obstacles.

Everything here is in world coordinates [m]. A :class:`View` is framed on the task-space
motion: the camera looks at the centre of the paths from a distance proportional to their
extent, and the sizes of what is drawn (tube radius, arrow, obstacle volume) are fractions of
that extent, so a 40 mm figure-eight and a 0.4 m UR5 path read the same on screen.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from phantom_ctrl.disturbances.virtual_fixture import FixtureRegion
from phantom_ctrl.errors import PhantomCtrlError, ShapeError

__all__ = [
    "View",
    "frame_view",
    "away_from_arm",
    "set_camera",
    "draw_paths",
    "draw_obstacles",
    "draw_arrow",
    "arrow_frames",
    "FOV_DEG",
    "ARROW_FRACTION",
    "COLORS",
    "OBSTACLE_PATH",
    "PATH_DESIRED",
    "PATH_ACTUAL",
    "DESIRED_POINT",
    "FORCE_PATH",
]

FOV_DEG = 30.0  # vertical field of view [deg] (Meshcat's 75° distorts a close-up)
ARROW_FRACTION = 0.5  # the largest |F| draws an arrow this fraction of the path extent long
_FILL = 0.55  # the path extent takes about this fraction of the view height
_MIN_EXTENT = 0.01  # [m]: a set point (no motion) is framed as a 10 mm scene
OBSTACLE_PATH = "obstacle"
PATH_DESIRED = "path/desired"
PATH_ACTUAL = "path/actual"
DESIRED_POINT = "path/desired_point"
FORCE_PATH = "contact_force"
COLORS = {  # Meshcat colours 0xRRGGBB, and the legend's CSS colours from them
    "actual": 0x1F77B4,  # end-effector path (blue)
    "desired": 0x2CA02C,  # desired path and point (green)
    "obstacle": 0xD62728,  # obstacle volume (red, translucent)
    "force": 0x9C27B0,  # contact-force arrow (purple; the PHANToM's end effector is orange)
}


@dataclass(frozen=True)
class View:
    """Camera and sizes shared by every pane of a page.

    Attributes:
        target: Point the camera looks at, world frame, shape (3,) [m].
        direction: Unit vector from the target to the camera, world frame, shape (3,).
        distance: Camera distance from the target [m].
        extent: Largest side of the paths' bounding box (at least 10 mm) [m].
        force_scale: Contact-force arrow length per newton [m/N].
    """

    target: np.ndarray
    direction: np.ndarray
    distance: float
    extent: float
    force_scale: float

    @property
    def view_height(self) -> float:
        """Height of the visible scene at the target's depth [m]."""
        return 2.0 * self.distance * float(np.tan(np.radians(FOV_DEG) / 2.0))

    @property
    def tube_radius(self) -> float:
        """Radius of the drawn paths [m]."""
        return self.extent / 100.0


def _camera_direction(points: np.ndarray, away: np.ndarray) -> np.ndarray:
    """Across the paths' plane, on the side of ``away`` (off the arm), tilted from above."""
    center = points.mean(axis=0)
    if points.shape[0] >= 3 and np.ptp(points, axis=0).max() > 0:
        _, s, vt = np.linalg.svd(points - center, full_matrices=False)
        normal = vt[-1] if s[1] > 1e-3 * s[0] else away
    else:
        normal = away
    if np.linalg.norm(normal) < 1e-12:
        normal = np.array([1.0, 0.0, 0.0])
    normal = normal / np.linalg.norm(normal)
    if normal @ away < 0:
        normal = -normal
    side = np.cross([0.0, 0.0, 1.0], normal)
    side = side / np.linalg.norm(side) if np.linalg.norm(side) > 1e-9 else np.zeros(3)
    d = normal + 0.3 * np.array([0.0, 0.0, 1.0]) + 0.3 * side  # oblique: depth reads
    return d / np.linalg.norm(d)


def frame_view(
    paths_world: Sequence[np.ndarray],
    F_max_N: float,
    away_world: np.ndarray,
    force_scale: float | None = None,
) -> View:
    """The view of one or more runs: camera on the motion, arrow scaled to the largest |F|.

    Args:
        paths_world: Points of the actual and desired paths of every run, each (K, 3) [m].
        F_max_N: Largest contact-force magnitude over the runs [N].
        away_world: Direction (world) off the arm: the camera goes on this side of the paths'
            plane (see :func:`away_from_arm`).
        force_scale: Fixed arrow length per newton [m/N] (to compare pages), or None: the
            largest |F| draws an arrow ``ARROW_FRACTION`` of the path extent long.

    Raises:
        ShapeError: If a fixed ``force_scale`` is not positive and finite.
    """
    points = np.concatenate([np.asarray(p, dtype=float).reshape(-1, 3) for p in paths_world])
    lo, hi = points.min(axis=0), points.max(axis=0)
    extent = max(float((hi - lo).max()), _MIN_EXTENT)
    if force_scale is None:
        force_scale = ARROW_FRACTION * extent / F_max_N if F_max_N > 0 else 0.0
    elif not (np.isfinite(force_scale) and force_scale > 0):
        raise ShapeError(f"force_scale must be a positive number [m/N], got {force_scale!r}")
    half_fov = np.radians(FOV_DEG) / 2.0
    distance = extent / (_FILL * 2.0 * np.tan(half_fov))
    direction = _camera_direction(points, np.asarray(away_world, dtype=float))
    return View(0.5 * (lo + hi), direction, float(distance), extent, float(force_scale))


def away_from_arm(ee: np.ndarray, base: np.ndarray, last_joint: np.ndarray) -> np.ndarray:
    """Direction off the arm at the end effector: away from the base, mostly beyond the tool.

    Args:
        ee: End-effector position [m].
        base: Position of the first joint [m].
        last_joint: Position of the joint that carries the end effector [m].
    """
    def unit(v: np.ndarray) -> np.ndarray:
        n = float(np.linalg.norm(v))
        return v / n if n > 1e-12 else np.zeros(3)

    return unit(ee - base) + 2.0 * unit(ee - last_joint)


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


def frame_with_z(n: np.ndarray) -> np.ndarray:
    """Rotation (3, 3) whose third column is the unit vector n."""
    helper = np.eye(3)[int(np.argmin(np.abs(n)))]
    u = np.cross(n, helper)
    u /= np.linalg.norm(u)
    return np.column_stack([u, np.cross(n, u), n])


def frame_with_y(d: np.ndarray) -> np.ndarray:
    """Rotation (3, 3) whose second column is the unit vector d (Meshcat cylinder axis)."""
    return frame_with_z(d)[:, [1, 2, 0]]


def pose(R: np.ndarray, p: Any) -> np.ndarray:
    """Homogeneous transform (4, 4) of a rotation and a translation."""
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, p
    return T


def tube_mesh(points: np.ndarray, radius: float, sides: int = 8) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (N·sides, 3) and triangles (M, 3) of a tube of ``radius`` [m] along a polyline."""
    keep = np.concatenate([[True], np.linalg.norm(np.diff(points, axis=0), axis=1) > 1e-3 * radius])
    p = points[keep]
    if p.shape[0] < 2:
        p = np.vstack([p[:1], p[:1] + [radius, 0.0, 0.0]])
    tangent = np.gradient(p, axis=0)
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    u = frame_with_z(tangent[0])[:, 0]
    rings = []
    angles = np.linspace(0.0, 2 * np.pi, sides, endpoint=False)
    for tk in tangent:  # parallel transport: no twist where the tangent turns
        u = u - (u @ tk) * tk
        u /= np.linalg.norm(u)
        w = np.cross(tk, u)
        rings.append(np.outer(np.cos(angles), u) + np.outer(np.sin(angles), w))
    vertices = (p[:, None, :] + radius * np.asarray(rings)).reshape(-1, 3)
    i = np.arange(p.shape[0] - 1)[:, None] * sides
    j = np.arange(sides)[None, :]
    a, b = i + j, i + (j + 1) % sides
    faces = np.concatenate([np.stack([a, b, a + sides], -1), np.stack([b, b + sides, a + sides],
                                                                       -1)]).reshape(-1, 3)
    return vertices.astype(np.float32), faces.astype(np.uint32)


def obstacle_box(
    region: FixtureRegion, R: np.ndarray, p: np.ndarray, view: View
) -> tuple[list[float], np.ndarray]:
    """Side lengths [m] and world pose (4, 4) of the volume that stands for an obstacle.

    A half-space becomes a box on the obstacle's side of the boundary, its face on the
    boundary plane, 1.5 path extents wide and half an extent deep; a box is itself.
    """
    if region.kind == "halfspace":
        n_task, point = np.asarray(region.normal), np.asarray(region.point)
        n = R @ n_task  # the free side's normal in the world; the obstacle lies along -n
        plane = R @ point + p
        on_plane = view.target - ((view.target - plane) @ n) * n
        depth = 0.5 * view.extent
        return [1.5 * view.extent, 1.5 * view.extent, depth], pose(
            frame_with_z(n), on_plane - 0.5 * depth * n
        )
    if region.kind == "box":
        lower, upper = np.asarray(region.lower), np.asarray(region.upper)
        return list(upper - lower), pose(R, R @ (0.5 * (lower + upper)) + p)
    raise PhantomCtrlError(f"unknown obstacle kind {region.kind!r}")


def arrow_frames(
    F_world: np.ndarray, x_world: np.ndarray, view: View, start_offset: float
) -> list[dict[str, np.ndarray]]:
    """Per frame: transforms (4, 4) and scales of the arrow's base, shaft and head.

    The arrow starts ``start_offset`` [m] from the end effector along F (the surface of its
    sphere) and is ``view.force_scale · |F|`` long; the head keeps its size (shrinking for
    arrows shorter than 2.5 heads).
    """
    head = arrow_head(view)
    out = []
    for F, x in zip(F_world, x_world, strict=True):
        norm = float(np.linalg.norm(F))
        length = view.force_scale * norm
        u = F / norm if norm > 0 else np.array([0.0, 0.0, 1.0])
        s = max(min(1.0, length / (2.5 * head["length"])), 1e-6)
        shaft = max(length - s * head["length"], 1e-6)
        out.append({
            "base": pose(frame_with_y(u), x + start_offset * u),
            "shaft_T": pose(np.eye(3), [0.0, 0.5 * shaft, 0.0]),
            "shaft_scale": np.array([1.0, shaft, 1.0]),
            "head_T": pose(np.eye(3), [0.0, shaft + 0.5 * s * head["length"], 0.0]),
            "head_scale": np.full(3, s),
            "length": np.array(length),
        })
    return out


def arrow_head(view: View) -> dict[str, float]:
    """Shaft radius, head radius and head length of the force arrow [m]."""
    r = 1.6 * view.tube_radius
    return {"shaft_radius": r, "head_radius": 2.6 * r, "length": 7.0 * r}


def draw_paths(vis: Any, x: np.ndarray, x_des: np.ndarray | None, view: View) -> None:
    """The actual and desired paths (K, 3) [m] as tubes, and the desired-point marker."""
    import meshcat.geometry as mg

    for points, path, key, r in ((x_des, PATH_DESIRED, "desired", 0.8),
                                 (x, PATH_ACTUAL, "actual", 1.0)):
        if points is None:
            continue
        step = max(1, points.shape[0] // 1500)  # a smooth tube needs no more rings
        vertices, faces = tube_mesh(points[::step], r * view.tube_radius)
        material = mg.MeshLambertMaterial(color=COLORS[key])
        vis[path].set_object(mg.TriangularMeshGeometry(vertices, faces), material)
    if x_des is not None:
        material = mg.MeshLambertMaterial(color=COLORS["desired"], opacity=0.8, transparent=True)
        vis[DESIRED_POINT].set_object(mg.Sphere(3.5 * view.tube_radius), material)


def draw_obstacles(
    vis: Any, regions: Sequence[FixtureRegion], task_pose: tuple, view: View
) -> None:
    """Each region (task frame) as a translucent volume; a half-space's boundary face too."""
    import meshcat.geometry as mg

    R, p = task_pose
    material = mg.MeshLambertMaterial(color=COLORS["obstacle"], opacity=0.25, transparent=True)
    face = mg.MeshLambertMaterial(color=COLORS["obstacle"], opacity=0.5, transparent=True)
    for i, region in enumerate(regions):
        size, T = obstacle_box(region, R, p, view)
        vis[f"{OBSTACLE_PATH}/{i}"].set_object(mg.Box(size), material)
        vis[f"{OBSTACLE_PATH}/{i}"].set_transform(T)
        if region.kind == "halfspace":  # the boundary (the box's face on the free side)
            thin = view.extent / 200.0
            vis[f"{OBSTACLE_PATH}/{i}/boundary"].set_object(mg.Box([*size[:2], thin]), face)
            vis[f"{OBSTACLE_PATH}/{i}/boundary"].set_transform(
                pose(np.eye(3), [0.0, 0.0, 0.5 * (size[2] - thin)]))


def draw_arrow(vis: Any, view: View) -> None:
    """The contact-force arrow's shaft (unit length, scaled per frame) and cone."""
    import meshcat.geometry as mg

    sizes = arrow_head(view)
    material = mg.MeshLambertMaterial(color=COLORS["force"])
    vis[f"{FORCE_PATH}/shaft"].set_object(mg.Cylinder(1.0, sizes["shaft_radius"]), material)
    cone = mg.Cylinder(sizes["length"], radiusTop=0.0, radiusBottom=sizes["head_radius"])
    vis[f"{FORCE_PATH}/head"].set_object(cone, material)
