"""RobotVisuals: a robot's URDF visual geometry as Meshcat objects, posed by configuration.

Each Pinocchio visual geometry object becomes two Meshcat nodes: ``<root>/<name>`` carries
the object's world placement (animated), and its child ``<root>/<name>/shape`` a constant
local transform (mesh scale, and the quarter turn that takes Meshcat's y-axis cylinders to
URDF's z-axis cylinders). Primitive boxes, spheres, cylinders and capsules (drawn as
cylinders) and mesh files (``.dae``, ``.stl``, ``.obj``) are supported.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from phantom_ctrl.errors import ModelError
from phantom_ctrl.model.coupling import CoordinateMap
from phantom_ctrl.model.robot import RobotModel

__all__ = ["RobotVisuals"]

# Meshcat cylinders lie along y; URDF / coal cylinders along z: rotate +90° about x.
_Y_TO_Z = np.array([[1.0, 0, 0, 0], [0, 0, -1.0, 0], [0, 1.0, 0, 0], [0, 0, 0, 1.0]])
_MESH_TYPES = {".dae": "DaeMeshGeometry", ".stl": "StlMeshGeometry", ".obj": "ObjMeshGeometry"}


def _package_dirs(urdf_path: Path) -> list[str]:
    """Ancestor directories of a URDF, where ``package://`` mesh URIs are looked up."""
    return [str(p) for p in list(urdf_path.resolve().parents)[:6]]


def _color(rgba: np.ndarray) -> tuple[int, float]:
    """Meshcat colour integer 0xRRGGBB and opacity from an RGBA in [0, 1]."""
    r, g, b, a = (float(np.clip(c, 0.0, 1.0)) for c in rgba)
    return (int(r * 255) << 16) | (int(g * 255) << 8) | int(b * 255), a


def _mesh_geometry(path: str, name: str) -> Any:
    import meshcat.geometry as mg

    kind = _MESH_TYPES.get(Path(path).suffix.lower())
    if kind is None or not Path(path).is_file():
        raise ModelError(f"visual {name!r}: mesh {path!r} is missing or not .dae/.stl/.obj")
    return getattr(mg, kind).from_file(path)


def _shape(obj: pin.GeometryObject) -> tuple[Any, np.ndarray]:
    """Meshcat geometry of one visual and its constant local transform (4, 4)."""
    import meshcat.geometry as mg

    geom, kind = obj.geometry, type(obj.geometry).__name__
    if kind == "Box":
        return mg.Box(list(2.0 * np.asarray(geom.halfSide))), np.eye(4)
    if kind == "Sphere":
        return mg.Sphere(float(geom.radius)), np.eye(4)
    if kind in ("Cylinder", "Capsule"):
        height = 2.0 * float(geom.halfLength) + (2.0 * geom.radius if kind == "Capsule" else 0.0)
        return mg.Cylinder(height, float(geom.radius)), _Y_TO_Z
    if obj.meshPath and Path(obj.meshPath).suffix:
        scale = np.diag([*np.asarray(obj.meshScale, dtype=float), 1.0])
        return _mesh_geometry(obj.meshPath, obj.name), scale
    raise ModelError(f"visual {obj.name!r}: unsupported geometry type {kind}")


class RobotVisuals:
    """The visual geometry of a RobotModel, as Meshcat objects posed by θ.

    Args:
        robot: The robot; its ``urdf_path`` must name the URDF it was loaded from.
        root: Meshcat path under which the visuals are drawn.

    Raises:
        ModelError: If the robot has no URDF, the URDF's visuals cannot be built, or a
            visual's geometry is unsupported or its mesh file is missing.
    """

    def __init__(self, robot: RobotModel, root: str = "robot"):
        if robot.urdf_path is None:
            raise ModelError(f"robot {robot.name!r} has no URDF to draw its visuals from")
        urdf = Path(robot.urdf_path)
        model = robot.pin_model
        try:
            self._geom = pin.buildGeomFromUrdf(
                model, str(urdf), pin.GeometryType.VISUAL, package_dirs=_package_dirs(urdf)
            )
        except (RuntimeError, ValueError) as exc:
            raise ModelError(f"cannot build the visuals of {urdf}: {exc}") from None
        self._model, self._data = model, model.createData()
        self._gdata = self._geom.createData()
        self._map = CoordinateMap(model, robot.G)
        self.root = root.strip("/")
        self.names: tuple[str, ...] = tuple(o.name for o in self._geom.geometryObjects)

    def node(self, i: int) -> str:
        """Meshcat path of visual ``i`` (the node that carries its world placement)."""
        return f"{self.root}/{self.names[i]}"

    def draw(self, vis: Any, opacity: float = 1.0, color: int | None = None,
             skip: tuple[int, ...] = ()) -> tuple[int, ...]:
        """Create every visual's Meshcat object under ``vis`` (placed at the identity).

        Args:
            vis: The Meshcat visualizer.
            opacity: At most this opacity in [0, 1] (below 1 the paths show through links).
            color: One colour 0xRRGGBB for every visual (None: the URDF's colours).
            skip: Indices of visuals not to draw (the replay draws its own markers).

        Returns:
            The indices of the visuals drawn.
        """
        import meshcat.geometry as mg

        drawn = []
        for i, obj in enumerate(self._geom.geometryObjects):
            if i in skip:
                continue
            shape, local = _shape(obj)
            own_color, own = _color(np.asarray(obj.meshColor))
            alpha = min(own, float(opacity))
            material = mg.MeshLambertMaterial(
                color=own_color if color is None else color, opacity=alpha,
                transparent=alpha < 1.0
            )
            vis[f"{self.node(i)}/shape"].set_object(shape, material)
            vis[f"{self.node(i)}/shape"].set_transform(local)
            drawn.append(i)
        return tuple(drawn)

    def tree_configurations(self, theta: np.ndarray) -> np.ndarray:
        """Pinocchio configurations (K, nq) of actuated positions θ (K, n) [rad]."""
        return self._map.config(np.atleast_2d(np.asarray(theta, dtype=float)))

    def placements(self, q_tree: np.ndarray) -> np.ndarray:
        """World placements (n_visuals, 4, 4) of every visual at one tree configuration."""
        pin.forwardKinematics(self._model, self._data, q_tree)
        pin.updateGeometryPlacements(self._model, self._data, self._geom, self._gdata)
        return np.array([M.homogeneous for M in self._gdata.oMg])

    def spheres_at(self, q_tree: np.ndarray, point_world: np.ndarray) -> tuple[int, ...]:
        """Indices of the sphere visuals centred on ``point_world`` [m] (a marker there)."""
        placements = self.placements(q_tree)
        return tuple(
            i for i, (obj, M) in enumerate(zip(self._geom.geometryObjects, placements,
                                              strict=True))
            if type(obj.geometry).__name__ == "Sphere"
            and np.linalg.norm(M[:3, 3] - point_world) < 1e-6
        )

    def sphere_radius_at(self, q_tree: np.ndarray, point_world: np.ndarray) -> float:
        """Radius [m] of the largest sphere visual centred on ``point_world`` [m], else 0."""
        objs = self._geom.geometryObjects
        return max((float(objs[i].geometry.radius) for i in self.spheres_at(q_tree, point_world)),
                   default=0.0)

    def parent_joints(self) -> tuple[int, ...]:
        """Pinocchio joint each visual is attached to."""
        return tuple(int(o.parentJoint) for o in self._geom.geometryObjects)
