"""Loading robot models: the PHANToM preset, any URDF file, or an example-robot-data robot.

Default end-effector frame (when ``ee_frame`` is None): the *last frame attached to the deepest
joint* (most ancestors; the highest Pinocchio index on ties), looked up before any joint is
locked. This gives ``"ee"`` for the PHANToM, ``"tool0"`` for ``ur5`` and ``"panda_hand_tcp"``
for ``panda``. The default task frame is the world frame (the PHANToM preset uses ``"device"``).
"""

from __future__ import annotations

import functools
from pathlib import Path
from typing import Literal

import numpy as np
import pinocchio as pin

from phantom_ctrl.components import Strict
from phantom_ctrl.errors import ModelError
from phantom_ctrl.model.coupling import apply_armature, build_coupling, parse_coupling
from phantom_ctrl.model.inertia import check_inertias
from phantom_ctrl.model.robot import RobotModel
from phantom_ctrl.resources import PACKAGE_ROBOTS, package_file

__all__ = ["RobotCfg", "PHANTOM_URDF", "load_phantom", "load_robot", "default_ee_frame"]


class RobotCfg(Strict):
    """Which robot: ``phantom``, an example-robot-data name, or ``urdf: path``.

    ``backend``: ``pinocchio`` evaluates every term with Pinocchio; ``compiled`` with the
    compiled rigid-body algorithms (any tree of revolute/prismatic joints), ``analytic``
    (phantom only) with the closed-form Cavusoglu model; both are checked against Pinocchio at
    load and are what the compiled loop (``sim.engine``) runs on. ``auto`` (default) is
    ``analytic`` for the phantom preset and ``compiled`` otherwise.
    """

    name: str = "phantom"
    backend: Literal["auto", "pinocchio", "analytic", "compiled"] = "auto"
    urdf: str | None = None
    ee_frame: str | None = None
    task_frame: str | None = None
    q0: list[float] | None = None

PHANTOM_URDF = package_file(*PACKAGE_ROBOTS["phantom_premium"])  # shipped with the package
_PHANTOM_NAMES = ("phantom", "phantom_premium")
# Joints locked at 0 when a robot is loaded by name (gripper fingers), so nv is the arm's.
_LOCKED_JOINTS = {"panda": ("panda_finger_joint1", "panda_finger_joint2")}


def default_ee_frame(model: pin.Model, exclude: tuple[int, ...] = ()) -> str:
    """Name of the last frame attached to the deepest joint of a model.

    Args:
        model: The Pinocchio model.
        exclude: Joint ids not to consider (joints about to be locked).
    """

    def depth(j: int) -> int:
        k = 0
        while j:
            j, k = model.parents[j], k + 1
        return k

    candidates = [j for j in range(model.njoints) if j not in exclude]
    deepest = max(candidates, key=lambda j: (depth(j), j))
    names = [f.name for f in model.frames if f.parentJoint == deepest]
    return names[-1]


def _build_from_urdf(path: Path) -> pin.Model:
    try:
        return pin.buildModelFromUrdf(str(path))
    except (RuntimeError, ValueError) as exc:
        raise ModelError(f"cannot parse URDF {path}: {exc}") from None


def _load_urdf(path: Path, ee_frame: str | None, task_frame: str | None) -> RobotModel:
    if not path.is_file():
        raise ModelError(f"URDF file not found: {path}")
    spec = parse_coupling(path)  # also rejects malformed XML, naming the file
    model = _build_from_urdf(path)
    check_inertias(model, str(path))
    coupling = build_coupling(model, spec)
    apply_armature(model, coupling.armature)
    return RobotModel(
        model,
        coupling.G,
        ee_frame or default_ee_frame(model),
        task_frame,
        name=path.stem,
        urdf_path=str(path),
        actuated_names=coupling.actuated_names,
    )


@functools.lru_cache(maxsize=16)
def _parsed_named(name: str) -> tuple[pin.Model, str]:
    """example-robot-data's model of ``name`` and its URDF path, parsed once per process.

    Parsing a URDF takes ≈ 0.5 s (the Panda); the parsed model is never handed out, only
    copies of it, so nothing is shared between robots.
    """
    import example_robot_data

    try:
        robot = example_robot_data.load(name)
    except ValueError:
        known = ", ".join(("phantom", "ur5", "ur10", "panda", "kinova", "z1", "double_pendulum"))
        raise ModelError(
            f"unknown robot {name!r}; give a URDF path or a known name, e.g. {known}"
        ) from None
    return robot.model, str(robot.urdf)


def _load_named(name: str, ee_frame: str | None, task_frame: str | None) -> RobotModel:
    parsed, urdf = _parsed_named(name)
    model = pin.Model(parsed)  # a copy: the parsed model stays as parsed
    check_inertias(model, name)
    locked = [model.getJointId(j) for j in _LOCKED_JOINTS.get(name, ()) if model.existJointName(j)]
    ee = ee_frame or default_ee_frame(model, tuple(locked))
    if locked:
        model = pin.buildReducedModel(model, locked, np.zeros(model.nq))
    return RobotModel(model, np.eye(model.nv), ee, task_frame, name=name, urdf_path=urdf)


def load_phantom(backend: str = "pinocchio") -> RobotModel:
    """The PHANToM Premium 1.5A: 5-joint tree with coupling G, in Cavusoglu angles θ1..θ3.

    The end-effector frame is ``"ee"`` (gimbal centre) and the task frame ``"device"``
    (x user's right, y up, z toward the user; origin at the end effector at θ = 0).

    Args:
        backend: ``"pinocchio"`` (default), or ``"analytic"`` for the closed form of
            :class:`~phantom_ctrl.model.phantom_analytic.PhantomAnalyticModel` (checked
            against Pinocchio at load; same interface), which the compiled simulation loop
            needs. A config's ``robot.backend: auto`` (its default) loads ``"analytic"``.

    Returns:
        The Phantom model, with the armature declared in its URDF.

    Raises:
        ModelError: On an unknown backend.
    """
    robot = _load_urdf(PHANTOM_URDF, "ee", "device")
    if backend == "pinocchio":
        return robot
    if backend == "analytic":
        from phantom_ctrl.model.phantom_analytic import PhantomAnalyticModel

        return PhantomAnalyticModel(robot)
    raise ModelError(f"unknown backend {backend!r}; choose 'pinocchio' or 'analytic'")


def load_robot(
    spec: str | Path, ee_frame: str | None = None, task_frame: str | None = None
) -> RobotModel:
    """Load a robot from a URDF path or an example-robot-data name.

    Args:
        spec: A URDF file path (``str`` or ``Path``; ``.urdf`` suffix or an existing file), or a
            robot name: ``"phantom"`` (the preset of :func:`load_phantom`) or an
            example-robot-data name such as ``"ur5"`` or ``"panda"`` (fingers locked at 0).
        ee_frame: End-effector frame; default: see the module docstring.
        task_frame: Frame fixed to the world for task-space quantities; default the world.

    Returns:
        The loaded model. A URDF with a ``<phantom_ctrl_coupling>`` element gets its G and
        armature; otherwise G = I.

    Raises:
        ModelError: Missing or malformed URDF, unknown robot name, or a bad coupling.
        FrameNotFound: If a requested frame does not exist.
    """
    text = str(spec)
    is_path = isinstance(spec, Path) or text.endswith(".urdf") or Path(text).is_file()
    if is_path:
        return _load_urdf(Path(text).expanduser(), ee_frame, task_frame)
    if text in _PHANTOM_NAMES:
        return _load_urdf(PHANTOM_URDF, ee_frame or "ee", task_frame or "device")
    return _load_named(text, ee_frame, task_frame)
