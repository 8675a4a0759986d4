"""Loading robot models: the PHANToM preset, any URDF file, or an example-robot-data robot.

Default end-effector frame (when ``ee_frame`` is None): the *last frame attached to the deepest
joint* (most ancestors; the highest Pinocchio index on ties) that is not locked, looked up
before any joint is locked. This gives ``"ee"`` for the PHANToM, ``"tool0"`` for ``ur5`` and
``"panda_hand_tcp"`` for ``panda``. The default task frame is the world frame (the PHANToM
preset uses ``"device"``).

Which joints are actuated and which locked (``joints``, ``locked``) is
:mod:`phantom_ctrl.model.selection`; where the root link is (``base``)
:mod:`phantom_ctrl.model.base_pose`; what an inconsistent CAD inertia does (``inertia``)
:mod:`phantom_ctrl.model.inertia`. Inertias are reviewed before joints are locked, on the links
that move, so a warning names the URDF's link.
"""

from __future__ import annotations

import functools
import warnings
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, Literal

import pinocchio as pin
from pydantic import Field, SerializerFunctionWrapHandler, ValidationError, model_serializer

from phantom_ctrl.components import Strict
from phantom_ctrl.errors import ConfigError, FrameNotFound, ModelError, ModelWarning
from phantom_ctrl.model.base_pose import BaseCfg, place_base
from phantom_ctrl.model.coupling import apply_armature, build_coupling, parse_coupling
from phantom_ctrl.model.inertia import InertiaPolicy, check_masses, review_inertias
from phantom_ctrl.model.robot import RobotModel
from phantom_ctrl.model.selection import Mimic, parse_mimics, reduce_model, select_joints
from phantom_ctrl.resources import PACKAGE_ROBOTS, package_file

__all__ = ["RobotCfg", "PHANTOM_URDF", "load_phantom", "load_robot", "load_configured",
           "default_ee_frame"]


class RobotCfg(Strict):
    """Which robot: ``phantom``, an example-robot-data name, or ``urdf: path``.

    ``backend``: ``pinocchio`` evaluates every term with Pinocchio; ``compiled`` with the
    compiled rigid-body algorithms (any tree of revolute/prismatic joints), ``analytic``
    (phantom only) with the closed-form Cavusoglu model; both are checked against Pinocchio at
    load and are what the compiled loop (``sim.engine``) runs on. ``auto`` (default) is
    ``analytic`` for the phantom preset and ``compiled`` otherwise.

    ``joints``: the actuated joints, in order (default: every 1-dof joint that mimics none and
    is not in ``locked``; a robot loaded by name keeps its fingers locked); every other joint
    is locked at its ``locked`` value [rad] or [m], else 0
    (:mod:`phantom_ctrl.model.selection`). ``base``: the root link fixed at the world's origin
    (default), or a ``planar``/``floating`` base locked at a pose
    (:mod:`phantom_ctrl.model.base_pose`). ``inertia``: what a CAD inertia that is not
    physically consistent does: ``warn`` (simulated as given), ``project`` (the nearest
    consistent one) or ``strict`` (an error) (:mod:`phantom_ctrl.model.inertia`).
    """

    name: str = "phantom"
    backend: Literal["auto", "pinocchio", "analytic", "compiled"] = "auto"
    urdf: str | None = None
    ee_frame: str | None = None
    task_frame: str | None = None
    q0: list[float] | None = None
    joints: list[str] | None = None
    locked: dict[str, float] = Field(default_factory=dict)
    base: BaseCfg = Field(default_factory=BaseCfg)
    inertia: InertiaPolicy = "warn"

    @model_serializer(mode="wrap")
    def _dump(self, handler: SerializerFunctionWrapHandler) -> Any:
        """The section as written out (a run's ``config.yaml``): a URDF robot has no name.

        ``name`` is not used when ``urdf`` is given, so it is left out rather than shown as
        the default ``phantom`` beside the URDF; the dump loads back to the same robot.
        """
        out = handler(self)
        if self.urdf is not None and isinstance(out, dict):
            out.pop("name", None)
        return out

    def selects(self) -> bool:
        """Whether the section chooses joints or places the base (not the defaults)."""
        return self.joints is not None or bool(self.locked) or self.base.type != "fixed"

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


def _moving(model: pin.Model, retained: Sequence[str]) -> list[int]:
    """Ids of the joints whose body moves: retained, or below a retained joint."""
    keep = {model.getJointId(n) for n in retained}

    def moves(j: int) -> bool:
        while j:
            if j in keep:
                return True
            j = model.parents[j]
        return False

    return [j for j in range(1, model.njoints) if moves(j)]


def _assemble(model: pin.Model, source: str, name: str, urdf: str | None,
              mimics: Mapping[str, Mimic], default_locked: Sequence[str],
              frames: tuple[str | None, str | None], cfg: RobotCfg) -> RobotModel:
    """Select and lock the joints, place the base, review the inertias: the RobotModel."""
    selection = select_joints(model, cfg.joints, cfg.locked, mimics, default_locked)
    ee = frames[0] or default_ee_frame(model, selection.locked_ids)
    place_base(model, cfg.base.placement())
    found = review_inertias(model, source, cfg.inertia, _moving(model, selection.retained()))
    reduced, G = reduce_model(model, selection)
    check_masses(reduced, source)
    return RobotModel(reduced, G, ee, frames[1], name=name, urdf_path=urdf,
                      actuated_names=selection.actuated, load_warnings=found)


def _load_urdf(path: Path, ee_frame: str | None, task_frame: str | None,
               cfg: RobotCfg) -> RobotModel:
    if not path.is_file():
        raise ModelError(f"URDF file not found: {path}")
    spec = parse_coupling(path)  # also rejects malformed XML, naming the file
    model = _build_from_urdf(path)
    if spec is None:
        return _assemble(model, str(path), path.stem, str(path), parse_mimics(path), (),
                         (ee_frame, task_frame), cfg)
    if cfg.joints is not None or cfg.locked:
        raise ConfigError(f"robot.joints: {path} declares its actuated coordinates "
                          f"({', '.join(spec.actuated_names)}) in <phantom_ctrl_coupling>; "
                          "they cannot be chosen")
    place_base(model, cfg.base.placement())
    found = review_inertias(model, str(path), cfg.inertia)
    check_masses(model, str(path))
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
        load_warnings=found,
    )


@functools.lru_cache(maxsize=16)
def _parsed_named(name: str) -> tuple[pin.Model, str, dict[str, Mimic]]:
    """example-robot-data's model of ``name``, its URDF path and mimics, parsed once.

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
    urdf = str(robot.urdf)
    return robot.model, urdf, parse_mimics(urdf) if Path(urdf).is_file() else {}


def _load_named(name: str, ee_frame: str | None, task_frame: str | None,
                cfg: RobotCfg) -> RobotModel:
    parsed, urdf, mimics = _parsed_named(name)
    model = pin.Model(parsed)  # a copy: the parsed model stays as parsed
    return _assemble(model, name, name, urdf, mimics, _LOCKED_JOINTS.get(name, ()),
                     (ee_frame, task_frame), cfg)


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
    robot = _load_urdf(PHANTOM_URDF, "ee", "device", RobotCfg())
    if backend == "pinocchio":
        return robot
    if backend == "analytic":
        from phantom_ctrl.model.phantom_analytic import PhantomAnalyticModel

        return PhantomAnalyticModel(robot)
    raise ModelError(f"unknown backend {backend!r}; choose 'pinocchio' or 'analytic'")


def load_robot(
    spec: str | Path,
    ee_frame: str | None = None,
    task_frame: str | None = None,
    *,
    joints: Sequence[str] | None = None,
    locked: Mapping[str, float] | None = None,
    base: BaseCfg | str | Mapping[str, Any] | None = None,
    inertia: InertiaPolicy = "warn",
) -> RobotModel:
    """Load a robot from a URDF path or an example-robot-data name.

    Args:
        spec: A URDF file path (``str`` or ``Path``; ``.urdf`` suffix or an existing file), or a
            robot name: ``"phantom"`` (the preset of :func:`load_phantom`) or an
            example-robot-data name such as ``"ur5"`` or ``"panda"`` (fingers locked at 0).
        ee_frame: End-effector frame; default: see the module docstring.
        task_frame: Frame fixed to the world for task-space quantities; default the world.
        joints: The actuated joints, in order; default every 1-dof joint that mimics none
            and is not in ``locked`` (:mod:`phantom_ctrl.model.selection`).
        locked: Values of locked joints [rad] or [m]; the others not in ``joints`` keep 0.
        base: ``fixed`` (default), or ``{type: planar | floating, pose: [...]}``
            (:class:`~phantom_ctrl.model.base_pose.BaseCfg`).
        inertia: ``warn`` (default), ``project`` or ``strict``
            (:mod:`phantom_ctrl.model.inertia`); a warning is a
            :class:`~phantom_ctrl.errors.ModelWarning`, and stays in ``load_warnings``.

    Returns:
        The loaded model. A URDF with a ``<phantom_ctrl_coupling>`` element gets its G and
        armature; otherwise G maps the actuated joints (and their mimics) to the tree.

    Raises:
        ModelError: Missing or malformed URDF, unknown robot name, or a bad coupling.
        ConfigError: An unknown joint in ``joints`` or ``locked`` (the 1-dof joints listed),
            a bad locked value or base.
        FrameNotFound: If a requested frame does not exist.
    """
    try:
        cfg = RobotCfg(joints=None if joints is None else list(joints),
                       locked=dict(locked or {}), base=BaseCfg() if base is None else base,
                       inertia=inertia)
    except ValidationError as exc:
        err = exc.errors()[0]
        where = ".".join(str(p) for p in err["loc"])
        raise ConfigError(f"robot.{where}: {err['msg'].removeprefix('Value error, ')}") from None
    robot = _load(spec, ee_frame, task_frame, cfg)
    _warn(robot)
    return robot


def _load(spec: str | Path, ee_frame: str | None, task_frame: str | None,
          cfg: RobotCfg) -> RobotModel:
    text = str(spec)
    is_path = isinstance(spec, Path) or text.endswith(".urdf") or Path(text).is_file()
    if is_path:
        return _load_urdf(Path(text).expanduser(), ee_frame, task_frame, cfg)
    if text in _PHANTOM_NAMES:
        return _load_urdf(PHANTOM_URDF, ee_frame or "ee", task_frame or "device", cfg)
    return _load_named(text, ee_frame, task_frame, cfg)


def _warn(robot: RobotModel) -> None:
    for line in robot.load_warnings:
        warnings.warn(line, ModelWarning, stacklevel=3)


def load_configured(cfg: RobotCfg) -> RobotModel:
    """The Pinocchio model a config's ``robot:`` section names (URDF, name or the preset).

    Its load warnings are issued as :class:`~phantom_ctrl.errors.ModelWarning` s (the tools
    silence those and print the model's ``load_warnings`` as ``warning:`` lines).

    Args:
        cfg: The section (``backend`` and ``q0`` are the caller's).

    Raises:
        ModelError: As :func:`load_robot` (a URDF's message starts with ``robot.urdf:``).
        ConfigError: As :func:`load_robot`.
    """
    if cfg.urdf is None:
        robot = _load(cfg.name, cfg.ee_frame, cfg.task_frame, cfg)
    else:
        try:
            robot = _load(Path(cfg.urdf), cfg.ee_frame, cfg.task_frame, cfg)
        except FrameNotFound:
            raise
        except ModelError as exc:
            raise ModelError(f"robot.urdf: {exc}") from None
    _warn(robot)
    return robot
