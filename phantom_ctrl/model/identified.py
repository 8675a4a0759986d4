"""Identified-model files: a RobotModel whose dynamics follow identified base parameters.

The file (YAML, written by the ``identification`` package; format ``phantom_ctrl.identified_model``
version 1) holds::

    format: phantom_ctrl.identified_model
    version: 1
    robot:                      # what was identified (checked against the robot at load time)
      name: phantom_premium     # informational
      urdf: phantom_premium     # informational: a package robot's name, or the URDF's path
                                # relative to this file (absolute in older files)
      actuated_names: [theta1, theta2, theta3]
      tree_joints: [yaw, drive3, parallel, shoulder, elbow]   # Pinocchio order
      G: [[...], ...]           # coupling (nv_tree, n), q_tree = G θ
    parameters:                 # the modelled standard parameters π (p of them)
      names: [shoulder.m, shoulder.mx, ..., armature.shoulder, viscous.theta1, coulomb.theta1]
      units: [kg, kg·m, ...]
      reference: [...]          # π_ref: the URDF's nominal values (friction: 0)
    base:                       # β = K_b π (Gautier's QR base parameters)
      names: [...]              # readable combination of each row of K_b
      K_b: [[...], ...]         # (b, p)
      beta: [...]               # identified β̂ (b,)
      std_error: [...]          # standard errors of β̂ (b,)
    friction: {viscous: [...], coulomb: [...], offset: [...], smooth_velocity: null, stribeck: null}
    estimation: {...}           # method, per-joint σ, condition number, consistency (informational)
    standard:                   # optional: physically consistent standard parameters (SDP)
      method: sdp_pseudo_inertia
      values: [...]             # π̂ (p,), every body's pseudo-inertia positive definite
      beta: [...]               # K_b π̂, the base parameters the loaded model follows
      margin: 1.0e-06           # informational: solver settings and the check's verdict

Parameter names: ``<tree joint>.<field>`` for the inertia of the body moved by that joint, field
in :data:`INERTIAL_FIELDS` (Pinocchio's ``toDynamicParameters`` order, inertia about the joint
frame origin); ``armature.<tree joint>``; ``viscous.<coord>``, ``coulomb.<coord>``,
``offset.<coord>`` for friction in actuated coordinates. Standard parameters not listed keep the
robot's nominal values.

The standard parameters written into the model are those of the ``standard`` section when the
file has one (physically consistent; K_b π̂ is within the noise of β̂), otherwise the
minimal-norm correction of the nominal ones that reproduces β̂ exactly:
π̂ = π_ref + K_b⁺ (β̂ − K_b π_ref). Files without the section (the first files) load as before.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import yaml

from phantom_ctrl.errors import ModelError
from phantom_ctrl.model.coupling import movable_joint_names
from phantom_ctrl.model.robot import RobotModel
from phantom_ctrl.resources import PACKAGE_ROBOTS, package_file, package_robot_name

__all__ = [
    "FORMAT",
    "VERSION",
    "INERTIAL_FIELDS",
    "IdentifiedModel",
    "read_identified",
    "standard_parameters",
    "with_parameters",
    "load_identified",
    "portable_urdf",
    "resolve_urdf",
]

FORMAT = "phantom_ctrl.identified_model"
VERSION = 1
INERTIAL_FIELDS = ("m", "mx", "my", "mz", "ixx", "ixy", "iyy", "ixz", "iyz", "izz")
_FRICTION_KINDS = ("viscous", "coulomb", "offset")


@dataclass(frozen=True)
class IdentifiedModel:
    """Contents of an identified-model file.

    Attributes:
        robot: The ``robot`` section (name, urdf, actuated_names, tree_joints, G).
        parameter_names: Names of the p modelled standard parameters.
        reference: Nominal standard parameters π_ref, shape (p,) (SI units).
        K_b: Base-parameter map β = K_b π, shape (b, p).
        beta: Identified base parameters β̂, shape (b,).
        base_names: Readable description of each base parameter.
        friction: The ``friction`` section (coefficients in actuated coordinates).
        estimation: The ``estimation`` section (informational).
        standard: Physically consistent standard parameters π̂, shape (p,), or None when the
            file has no ``standard`` section.
    """

    robot: dict[str, Any]
    parameter_names: tuple[str, ...]
    reference: np.ndarray
    K_b: np.ndarray
    beta: np.ndarray
    base_names: tuple[str, ...] = ()
    friction: dict[str, Any] = field(default_factory=dict)
    estimation: dict[str, Any] = field(default_factory=dict)
    standard: np.ndarray | None = None

    def standard_estimate(self, reference: np.ndarray | None = None) -> np.ndarray:
        """Standard parameters consistent with β̂, nearest to ``reference`` (default π_ref).

        π̂ = π_ref + K_b⁺ (β̂ − K_b π_ref), so K_b π̂ = β̂ (minimal-norm correction).
        """
        ref = self.reference if reference is None else np.asarray(reference, dtype=float)
        return ref + np.linalg.pinv(self.K_b) @ (self.beta - self.K_b @ ref)


def portable_urdf(urdf: str | None, folder: str | Path) -> str | None:
    """How an identified-model file in ``folder`` records the robot's URDF.

    A URDF shipped with the package is recorded by its robot name (``phantom_premium``), any
    other existing file by its path relative to ``folder``; anything else unchanged.
    """
    if urdf is None or not Path(urdf).is_file():
        return urdf
    name = package_robot_name(urdf)
    if name is not None:
        return name
    return Path(os.path.relpath(Path(urdf).resolve(), Path(folder).resolve())).as_posix()


def resolve_urdf(recorded: str | None, file: str | Path) -> str | None:
    """The URDF an identified-model file records, as a path usable from anywhere.

    A package robot's name gives the shipped URDF, a relative path is taken relative to the
    file's folder, and an absolute path (older files) is kept as written.
    """
    if recorded is None:
        return None
    if recorded in PACKAGE_ROBOTS:
        return str(package_file(*PACKAGE_ROBOTS[recorded]))
    path = Path(recorded)
    return recorded if path.is_absolute() else str(Path(file).parent / path)


def _section(raw: dict, key: str, source: str) -> dict:
    value = raw.get(key)
    if not isinstance(value, dict):
        raise ModelError(f"{source}: missing or malformed section {key!r}")
    return value


def _array(sec: dict, key: str, source: str, ndim: int) -> np.ndarray:
    try:
        arr = np.array(sec[key], dtype=float)
    except (KeyError, TypeError, ValueError):
        raise ModelError(f"{source}: missing or non-numeric entry {key!r}") from None
    if arr.ndim != ndim or not np.all(np.isfinite(arr)):
        raise ModelError(f"{source}: {key!r} must be a finite {ndim}-D array, got {arr.shape}")
    return arr


def read_identified(path: str | Path) -> IdentifiedModel:
    """Read and validate an identified-model file.

    Raises:
        ModelError: If the file is missing, not YAML, of another format/version, or malformed.
    """
    path = Path(path)
    if not path.is_file():
        raise ModelError(f"identified-model file not found: {path}")
    try:
        raw = yaml.safe_load(path.read_text())
    except yaml.YAMLError:
        raise ModelError(f"identified-model file {path} is not valid YAML") from None
    src = str(path)
    if not isinstance(raw, dict) or raw.get("format") != FORMAT:
        raise ModelError(f"{src}: not a {FORMAT} file (missing 'format: {FORMAT}')")
    if raw.get("version") != VERSION:
        raise ModelError(f"{src}: unsupported version {raw.get('version')!r} (expected {VERSION})")
    robot, params, base = (_section(raw, k, src) for k in ("robot", "parameters", "base"))
    robot = dict(robot, urdf=resolve_urdf(robot.get("urdf"), path))
    names = tuple(str(n) for n in params.get("names") or ())
    ref = _array(params, "reference", src, 1)
    K_b, beta = _array(base, "K_b", src, 2), _array(base, "beta", src, 1)
    if len(names) != ref.size or K_b.shape != (beta.size, ref.size):
        raise ModelError(
            f"{src}: inconsistent sizes: {len(names)} names, {ref.size} reference values, "
            f"K_b {K_b.shape}, {beta.size} base parameters"
        )
    standard = None
    if raw.get("standard") is not None:
        standard = _array(_section(raw, "standard", src), "values", src, 1)
        if standard.size != ref.size:
            raise ModelError(f"{src}: standard.values has {standard.size} entries, not {ref.size}")
    return IdentifiedModel(
        robot=robot,
        parameter_names=names,
        reference=ref,
        K_b=K_b,
        beta=beta,
        base_names=tuple(str(n) for n in base.get("names") or ()),
        friction=dict(raw.get("friction") or {}),
        estimation=dict(raw.get("estimation") or {}),
        standard=standard,
    )


def _check_robot(ident: IdentifiedModel, robot: RobotModel, source: str) -> None:
    spec = ident.robot
    joints = movable_joint_names(robot.pin_model)
    if list(spec.get("tree_joints") or []) != joints:
        raise ModelError(
            f"{source}: identified for tree joints {spec.get('tree_joints')}, "
            f"but robot {robot.name!r} has {joints}"
        )
    if list(spec.get("actuated_names") or []) != list(robot.actuated_names):
        raise ModelError(
            f"{source}: identified for coordinates {spec.get('actuated_names')}, "
            f"but robot {robot.name!r} has {list(robot.actuated_names)}"
        )
    G = np.array(spec.get("G", []), dtype=float)
    if G.shape != robot.G.shape or not np.allclose(G, robot.G, atol=1e-12):
        raise ModelError(f"{source}: coupling G of the file does not match robot {robot.name!r}")


def _locate(name: str, robot: RobotModel) -> tuple[str, int, int]:
    """(kind, joint id or coordinate index, field index) of a parameter name."""
    head, _, tail = name.rpartition(".")
    m = robot.pin_model
    if head in ("armature",) and m.existJointName(tail):
        return "armature", int(m.joints[m.getJointId(tail)].idx_v), 0
    if head in _FRICTION_KINDS and tail in robot.actuated_names:
        return "friction", robot.actuated_names.index(tail), _FRICTION_KINDS.index(head)
    if tail in INERTIAL_FIELDS and m.existJointName(head):
        return "inertia", int(m.getJointId(head)), INERTIAL_FIELDS.index(tail)
    raise ModelError(f"unknown standard parameter {name!r} for robot {robot.name!r}")


def standard_parameters(robot: RobotModel, names: tuple[str, ...] | list[str]) -> np.ndarray:
    """Nominal values of named standard parameters of a robot (friction terms: 0).

    Raises:
        ModelError: On a name that does not resolve for this robot.
    """
    m = robot.pin_model
    out = np.zeros(len(names))
    for k, name in enumerate(names):
        kind, idx, fld = _locate(name, robot)
        if kind == "inertia":
            out[k] = m.inertias[idx].toDynamicParameters()[fld]
        elif kind == "armature":
            out[k] = m.armature[idx]
    return out


def with_parameters(
    robot: RobotModel, names: tuple[str, ...] | list[str], values: np.ndarray, name: str
) -> RobotModel:
    """Copy of ``robot`` with the named inertial/armature standard parameters set (SI units).

    Friction entries are ignored (a RobotModel carries no friction).

    Raises:
        ModelError: If a body would get a non-positive mass or a parameter name is unknown.
    """
    model = pin.Model(robot.pin_model)
    dyn = {j: model.inertias[j].toDynamicParameters() for j in range(1, model.njoints)}
    armature = np.array(model.armature, dtype=float)
    for pname, value in zip(names, np.asarray(values, dtype=float), strict=True):
        kind, idx, fld = _locate(pname, robot)
        if kind == "inertia":
            dyn[idx][fld] = value
        elif kind == "armature":
            armature[idx] = value
    for j, pi in dyn.items():
        if pi[0] <= 0.0:
            raise ModelError(
                f"identified parameters give body of joint {model.names[j]!r} a non-positive "
                f"mass ({pi[0]:.3g} kg); it cannot be written into a Pinocchio model"
            )
        model.inertias[j] = pin.Inertia.FromDynamicParameters(pi)
    model.armature = armature
    return RobotModel(
        model,
        robot.G,
        robot.ee_frame,
        robot.task_frame,
        name=name,
        urdf_path=robot.urdf_path,
        actuated_names=robot.actuated_names,
    )


def load_identified(path: str | Path, robot: RobotModel) -> RobotModel:
    """A copy of ``robot`` whose dynamics follow the identified base parameters of a file.

    The inertias and armature take the file's physically consistent ``standard`` values when it
    has them, else π̂ = π_ref + K_b⁺(β̂ − K_b π_ref) with π_ref the robot's nominal parameters
    (minimal-norm correction); the result is checked to reproduce K_b π̂ (= β̂ for the latter).
    Kinematics, limits and frames are the robot's.

    Args:
        path: Identified-model file (see the module docstring).
        robot: The robot that was identified (structure must match the file).

    Returns:
        The identified RobotModel (friction is not part of it; see :func:`read_identified`).

    Raises:
        ModelError: On a missing or malformed file, a robot mismatch, or a π̂ that cannot be
            written into a Pinocchio model.
    """
    ident = read_identified(path)
    _check_robot(ident, robot, str(path))
    names = ident.parameter_names
    pi_ref = standard_parameters(robot, names)
    pi_hat = ident.standard_estimate(pi_ref) if ident.standard is None else ident.standard
    target = ident.beta if ident.standard is None else ident.K_b @ pi_hat
    out = with_parameters(robot, names, pi_hat, name=f"{robot.name} (identified)")
    written = standard_parameters(out, names)
    friction = np.array([_locate(n, robot)[0] == "friction" for n in names])
    written[friction] = pi_hat[friction]
    err = np.abs(ident.K_b @ written - target)
    scale = np.abs(ident.K_b) @ np.abs(written) + np.abs(target)
    if np.any(err > 1e-9 * scale + 1e-15):
        raise ModelError(f"{path}: the rebuilt model does not reproduce the identified β̂")
    return out
