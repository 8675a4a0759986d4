"""Scene pieces of the replay: tubes, markers, the force arrow and the obstacles.

Everything here is in world coordinates [m]. The sizes of what is drawn (tube radius,
markers, arrow, obstacle volume) are fractions of the view's extent
(:class:`~phantom_ctrl.viz.camera.View`), so a 40 mm figure-eight and a 0.4 m UR5 path read
the same on screen. Colours come from :mod:`phantom_ctrl.viz.palette`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from phantom_ctrl.disturbances.virtual_fixture import FixtureRegion
from phantom_ctrl.errors import PhantomCtrlError
from phantom_ctrl.viz.camera import (
    ARROW_FRACTION,
    FOV_DEG,
    View,
    away_from_arm,
    frame_view,
    set_camera,
)
from phantom_ctrl.viz.palette import meshcat_color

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
    "EE_POINT",
    "FORCE_PATH",
    "FORCE_MARKER",
    "obstacle_box",
    "obstacle_corners",
    "inside_direction",
]

OBSTACLE_PATH = "obstacle"
PATH_DESIRED = "path/desired"
PATH_ACTUAL = "path/actual"
DESIRED_POINT = "path/desired_point"
EE_POINT = "path/end_effector"
FORCE_PATH = "contact_force"
FORCE_MARKER = "contact_force/marker"  # a force too small for the arrow scale
COLORS = {  # Meshcat colours 0xRRGGBB of the palette, and the legend's CSS colours from them
    key: meshcat_color(key) for key in ("actual", "desired", "obstacle", "force", "robot")
}
_TINY = 1e-6  # scale of a hidden part (an exactly singular matrix upsets three.js)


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
    region: FixtureRegion, R: np.ndarray, p: np.ndarray, anchor: np.ndarray, extent: float
) -> tuple[list[float], np.ndarray]:
    """Side lengths [m] and world pose (4, 4) of the volume that stands for an obstacle.

    A half-space becomes a box on the obstacle's side of the boundary, its face on the
    boundary plane centred next to ``anchor`` (the paths' centre), 1.5 ``extent`` wide and
    half an ``extent`` deep; a box is itself.
    """
    if region.kind == "halfspace":
        n_task, point = np.asarray(region.normal), np.asarray(region.point)
        n = R @ n_task  # the free side's normal in the world; the obstacle lies along -n
        plane = R @ point + p
        on_plane = anchor - ((anchor - plane) @ n) * n
        depth = 0.5 * extent
        return [1.5 * extent, 1.5 * extent, depth], pose(
            frame_with_z(n), on_plane - 0.5 * depth * n
        )
    if region.kind == "box":
        lower, upper = np.asarray(region.lower), np.asarray(region.upper)
        return list(upper - lower), pose(R, R @ (0.5 * (lower + upper)) + p)
    raise PhantomCtrlError(f"unknown obstacle kind {region.kind!r}")


def obstacle_corners(regions: Sequence[FixtureRegion], task_pose: tuple, anchor: np.ndarray,
                     extent: float) -> np.ndarray:
    """The 8 corners of every obstacle's drawn volume, (8·len(regions), 3) world [m]."""
    R, p = task_pose
    signs = np.array([[i, j, k] for i in (-0.5, 0.5) for j in (-0.5, 0.5) for k in (-0.5, 0.5)])
    out = [np.zeros((0, 3))]
    for region in regions:
        size, T = obstacle_box(region, R, p, anchor, extent)
        out.append((signs * np.asarray(size)) @ T[:3, :3].T + T[:3, 3])
    return np.vstack(out)


def inside_direction(region: FixtureRegion, task_pose: tuple, ee: np.ndarray) -> np.ndarray:
    """Unit vector (world) from the end effector ``ee`` [m] into an obstacle region."""
    R, p = task_pose
    if region.kind == "halfspace":
        return -(R @ np.asarray(region.normal, dtype=float))
    center = R @ (0.5 * (np.asarray(region.lower) + np.asarray(region.upper))) + p
    d = center - ee
    n = float(np.linalg.norm(d))
    return d / n if n > 1e-12 else np.zeros(3)


def arrow_frames(
    F_world: np.ndarray, x_world: np.ndarray, view: View, start_offset: float
) -> list[dict[str, np.ndarray]]:
    """Per frame: transforms (4, 4) and scales of the arrow's base, shaft, head and marker.

    The arrow starts ``start_offset`` [m] from the end effector along F (the surface of its
    marker) and is ``view.force_scale · |F|`` long; the head keeps its size (shrinking for
    arrows shorter than 2.5 heads). A force whose arrow would be shorter than one head
    (below the arrow scale) is drawn as a marker touching the end effector on the side of F
    (``small`` true), so it never draws nothing.
    """
    head = arrow_head(view)
    out = []
    for F, x in zip(F_world, x_world, strict=True):
        norm = float(np.linalg.norm(F))
        length = view.force_scale * norm
        u = F / norm if norm > 0 else np.array([0.0, 0.0, 1.0])
        s = max(min(1.0, length / (2.5 * head["length"])), 1e-6)
        shaft = max(length - s * head["length"], 1e-6)
        small = norm > 0 and length < head["length"]
        out.append({
            "base": pose(frame_with_y(u), x + start_offset * u),
            "shaft_T": pose(np.eye(3), [0.0, 0.5 * shaft, 0.0]),
            "shaft_scale": np.array([1.0, shaft, 1.0]),
            "head_T": pose(np.eye(3), [0.0, shaft + 0.5 * s * head["length"], 0.0]),
            "head_scale": np.full(3, s),
            "marker_scale": np.full(3, 1.0 if small else _TINY),
            "length": np.array(length),
            "small": np.array(small),
            # where the value's label goes, along the arrow from its base [m]
            "label_at": np.array(2.0 * head["marker"] if small else max(length, 0.0)),
        })
    return out


def arrow_head(view: View) -> dict[str, float]:
    """Shaft radius, head radius, head length and small-force marker radius [m]."""
    r = 1.6 * view.tube_radius
    return {"shaft_radius": r, "head_radius": 2.6 * r, "length": 7.0 * r, "marker": 1.5 * r}


def draw_paths(vis: Any, x: np.ndarray, x_des: np.ndarray | None, view: View) -> None:
    """The actual and desired paths (K, 3) [m] as tubes, the desired-point and ee markers."""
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
        material = mg.MeshLambertMaterial(color=COLORS["desired"])
        vis[DESIRED_POINT].set_object(mg.Sphere(view.marker_radius), material)
    # the end effector: translucent, so the path and a penetration show through it
    material = mg.MeshLambertMaterial(color=COLORS["actual"], opacity=0.5, transparent=True)
    vis[EE_POINT].set_object(mg.Sphere(view.marker_radius), material)


def draw_obstacles(
    vis: Any, regions: Sequence[FixtureRegion], task_pose: tuple, view: View
) -> None:
    """Each region (task frame) as a translucent volume; a half-space's boundary face too."""
    import meshcat.geometry as mg

    R, p = task_pose
    material = mg.MeshLambertMaterial(color=COLORS["obstacle"], opacity=0.25, transparent=True)
    face = mg.MeshLambertMaterial(color=COLORS["obstacle"], opacity=0.5, transparent=True)
    for i, region in enumerate(regions):
        size, T = obstacle_box(region, R, p, view.anchor, view.extent)
        vis[f"{OBSTACLE_PATH}/{i}"].set_object(mg.Box(size), material)
        vis[f"{OBSTACLE_PATH}/{i}"].set_transform(T)
        if region.kind == "halfspace":  # the boundary (the box's face on the free side)
            thin = view.extent / 200.0
            vis[f"{OBSTACLE_PATH}/{i}/boundary"].set_object(mg.Box([*size[:2], thin]), face)
            vis[f"{OBSTACLE_PATH}/{i}/boundary"].set_transform(
                pose(np.eye(3), [0.0, 0.0, 0.5 * (size[2] - thin)]))


def draw_arrow(vis: Any, view: View) -> None:
    """The contact-force arrow's shaft (unit length, scaled per frame), cone and marker."""
    import meshcat.geometry as mg

    sizes = arrow_head(view)
    material = mg.MeshLambertMaterial(color=COLORS["force"])
    vis[f"{FORCE_PATH}/shaft"].set_object(mg.Cylinder(1.0, sizes["shaft_radius"]), material)
    cone = mg.Cylinder(sizes["length"], radiusTop=0.0, radiusBottom=sizes["head_radius"])
    vis[f"{FORCE_PATH}/head"].set_object(cone, material)
    vis[FORCE_MARKER].set_object(mg.Sphere(sizes["marker"]), material)
    vis[FORCE_MARKER].set_transform(pose(np.eye(3), [0.0, sizes["marker"], 0.0]))
