"""Which joints are the robot: ``robot.joints`` actuated, every other joint locked.

A manufacturer's URDF describes the whole machine (wheels, a torso, an arm, a head, a hand);
the toolkit controls the joints a config lists in ``robot.joints``, in that order (the
actuated coordinates θ), and locks the rest:

* a 1-dof joint (revolute, continuous, prismatic) not listed is locked at its
  ``robot.locked`` value [rad] or [m], else at 0 (the nearest limit when 0 is outside its
  range); a continuous joint's value is its angle;
* a planar or floating joint is locked at its neutral pose (``robot.base`` places the robot);
* a **mimic** joint (``<mimic joint="leader" multiplier="a" offset="b"/>``, q = a·q_leader +
  b, chains followed to the first joint that mimics none) follows its leader: locked at
  a·value + b when the leader is locked; when the leader is actuated it moves with it, a row
  a·e_leader of the coupling matrix G (``q_tree = G θ``) with b folded into the joint's
  placement (exact: a joint's motion at b + q is its motion at b composed with its motion at
  q), so its inertia is in M = Gᵀ M_tree G. A mimic joint is never listed in
  ``robot.joints`` or ``robot.locked`` itself: its leader is.

Locking is Pinocchio's ``buildReducedModel``: a locked joint's subtree becomes part of its
parent's body, so the inertias of the hand add to the last arm link's. Without
``robot.joints`` every 1-dof joint that mimics none and is not in ``robot.locked`` is
actuated, in Pinocchio's order (the behaviour before the choice existed, for a URDF; a robot
loaded by name keeps its gripper fingers locked).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Collection, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from phantom_ctrl.errors import ConfigError, ModelError

__all__ = ["Mimic", "JointSelection", "parse_mimics", "select_joints", "reduce_model"]


@dataclass(frozen=True)
class Mimic:
    """q = multiplier · q_leader + offset [rad] or [m] (leader: a joint that mimics none)."""

    leader: str
    multiplier: float = 1.0
    offset: float = 0.0


@dataclass(frozen=True)
class JointSelection:
    """The joints of a model sorted into actuated, following and locked.

    Attributes:
        actuated: The actuated joints, in the order of θ.
        followers: Mimic joints that move with an actuated leader.
        locked: Full Pinocchio configuration the locked joints keep (nq,).
        locked_ids: Pinocchio ids of the joints to lock.
        locked_values: Locked 1-dof joint name → its value [rad] or [m].
    """

    actuated: tuple[str, ...]
    followers: dict[str, Mimic] = field(default_factory=dict)
    locked: np.ndarray = field(default_factory=lambda: np.zeros(0))
    locked_ids: tuple[int, ...] = ()
    locked_values: dict[str, float] = field(default_factory=dict)

    def retained(self) -> tuple[str, ...]:
        """Joints that stay in the model: actuated and following."""
        return (*self.actuated, *self.followers)


def _number(elem: ET.Element, key: str, default: float, source: str) -> float:
    text = elem.get(key)
    try:
        value = default if text is None else float(text)
    except ValueError:
        raise ModelError(f"{source}: mimic {key} must be a number, got {text!r}") from None
    if not np.isfinite(value):
        raise ModelError(f"{source}: mimic {key} must be finite, got {text!r}")
    return value


def parse_mimics(urdf_path: str | Path) -> dict[str, Mimic]:
    """The mimic joints of a URDF file, each resolved to the joint that mimics none.

    Raises:
        ModelError: On malformed XML, a mimic without a leader, or a cycle of mimics.
    """
    source = str(urdf_path)
    try:
        root = ET.parse(source).getroot()
    except ET.ParseError as exc:
        raise ModelError(f"malformed URDF {source}: {exc}") from None
    direct: dict[str, Mimic] = {}
    for joint in root.findall("joint"):
        mimic = joint.find("mimic")
        if mimic is None:
            continue
        name, leader = joint.get("name", ""), mimic.get("joint", "")
        if not leader:
            raise ModelError(f"{source}: the mimic of joint {name!r} names no joint")
        direct[name] = Mimic(leader, _number(mimic, "multiplier", 1.0, source),
                             _number(mimic, "offset", 0.0, source))
    return {name: _resolve(name, direct, source) for name in direct}


def _resolve(name: str, direct: Mapping[str, Mimic], source: str) -> Mimic:
    a, b, seen, leader = 1.0, 0.0, [name], name
    while leader in direct:
        step = direct[leader]
        a, b, leader = a * step.multiplier, a * step.offset + b, step.leader
        if leader in seen:
            raise ModelError(f"{source}: mimic joints form a cycle: {' → '.join(seen)}")
        seen.append(leader)
    return Mimic(leader, a, b)


def _unit(joint: pin.JointModel) -> str:
    kind = joint.shortname()
    return "m" if kind.startswith("JointModelP") and "Planar" not in kind else "rad"


def _available(model: pin.Model, mimics: Mapping[str, Mimic]) -> str:
    names = [model.names[j] for j in range(1, model.njoints)
             if model.joints[j].nv == 1 and model.names[j] not in mimics]
    return ", ".join(names)


def _check_name(model: pin.Model, name: str, key: str, mimics: Mapping[str, Mimic]) -> int:
    """Id of a 1-dof, non-mimic joint named in ``robot.<key>``; ConfigError otherwise."""
    if not isinstance(name, str) or not model.existJointName(name):
        raise ConfigError(f"robot.{key}: no joint {name!r}; the joints to choose from are "
                          f"{_available(model, mimics)}")
    if name in mimics:
        raise ConfigError(f"robot.{key}: joint {name!r} mimics {mimics[name].leader!r} "
                          f"(it follows it); name {mimics[name].leader!r} instead")
    j = model.getJointId(name)
    if model.joints[j].nv != 1:
        raise ConfigError(f"robot.{key}: joint {name!r} is a {model.joints[j].shortname()} "
                          "joint, not a 1-dof one; it is locked at its neutral pose "
                          "(robot.base places the robot)")
    return int(j)


def _actuated(model: pin.Model, joints: Sequence[str] | None, mimics: Mapping[str, Mimic],
              not_actuated: Collection[str]) -> tuple[str, ...]:
    if joints is None:
        return tuple(model.names[j] for j in range(1, model.njoints)
                     if model.joints[j].nv == 1 and model.names[j] not in mimics
                     and model.names[j] not in not_actuated)
    if not joints:
        raise ConfigError("robot.joints: needs at least one joint")
    twice = sorted({n for n in joints if list(joints).count(n) > 1})
    if twice:
        raise ConfigError(f"robot.joints: {', '.join(twice)} listed more than once")
    for name in joints:
        _check_name(model, name, "joints", mimics)
    return tuple(joints)


def _lock_value(model: pin.Model, j: int, value: float | None) -> float:
    """The value a locked 1-dof joint keeps; ConfigError if a given one is out of range."""
    jm = model.joints[j]
    lo, hi = model.lowerPositionLimit[jm.idx_q], model.upperPositionLimit[jm.idx_q]
    bounded = jm.nq == 1 and lo < hi
    if value is None:
        return float(np.clip(0.0, lo, hi)) if bounded else 0.0
    if bounded and not lo <= value <= hi:
        unit = _unit(jm)
        raise ConfigError(f"robot.locked: {model.names[j]} = {value:g} {unit} is outside its "
                          f"limits [{lo:.4g}, {hi:.4g}] {unit}")
    return float(value)


def _set(model: pin.Model, q: np.ndarray, j: int, value: float) -> None:
    jm = model.joints[j]
    if jm.nq == 2:  # continuous: (cos, sin)
        q[jm.idx_q:jm.idx_q + 2] = np.cos(value), np.sin(value)
    else:
        q[jm.idx_q] = value


def select_joints(model: pin.Model, joints: Sequence[str] | None,
                  locked: Mapping[str, float], mimics: Mapping[str, Mimic],
                  default_locked: Sequence[str] = ()) -> JointSelection:
    """Sort the joints of ``model`` into actuated, following and locked (module docstring).

    Args:
        model: The full Pinocchio model (mimic joints as independent joints).
        joints: ``robot.joints``, or None for every 1-dof joint that mimics none and is not
            in ``locked`` or ``default_locked``.
        locked: ``robot.locked``: joint name → value [rad] or [m].
        mimics: The URDF's mimic joints (:func:`parse_mimics`).
        default_locked: Joints locked when ``joints`` is None (a named robot's fingers).

    Raises:
        ConfigError: An unknown, repeated, mimic or multi-dof joint in ``joints`` or
            ``locked`` (naming it and listing the 1-dof joints), a joint both actuated and
            locked, or a locked value outside the joint's limits.
        ModelError: A mimic whose leader is not a 1-dof joint of the model.
    """
    actuated = _actuated(model, joints, mimics, {*default_locked, *locked})
    values: dict[str, float] = {}
    for name, value in locked.items():
        j = _check_name(model, name, "locked", mimics)
        if name in actuated:
            raise ConfigError(f"robot.locked: joint {name!r} is also in robot.joints")
        values[name] = _lock_value(model, j, value)
    q = pin.neutral(model)
    followers, ids = {}, []
    for j in range(1, model.njoints):
        name = model.names[j]
        if name in actuated:
            continue
        if name in mimics:
            m = mimics[name]
            if not model.existJointName(m.leader) or \
                    model.joints[model.getJointId(m.leader)].nv != 1:
                raise ModelError(f"joint {name!r} mimics {m.leader!r}, not a 1-dof joint")
            if m.leader in actuated:
                followers[name] = m
                continue
        ids.append(j)
    for j in ids:  # leaders first: a mimic's value follows its leader's
        name = model.names[j]
        if model.joints[j].nv == 1 and name not in mimics:
            values.setdefault(name, _lock_value(model, j, None))
            _set(model, q, j, values[name])
    for j in ids:
        follows = mimics.get(model.names[j])
        if follows is not None:
            _set(model, q, j, follows.multiplier * values[follows.leader] + follows.offset)
    return JointSelection(actuated, followers, q, tuple(ids), values)


def reduce_model(model: pin.Model, selection: JointSelection) -> tuple[pin.Model, np.ndarray]:
    """The model with the selection's joints locked, and its coupling G (nv_tree, n).

    Actuated joint i is column i of G (its row the unit row e_i); a follower's row is its
    multiplier times its leader's, and its offset is folded into its joint placement.
    """
    reduced = (pin.buildReducedModel(model, list(selection.locked_ids), selection.locked)
               if selection.locked_ids else pin.Model(model))
    column = {name: i for i, name in enumerate(selection.actuated)}
    G = np.zeros((reduced.nv, len(selection.actuated)))
    for j in range(1, reduced.njoints):
        name, idx_v = reduced.names[j], reduced.joints[j].idx_v
        m = selection.followers.get(name)
        if m is None:
            G[idx_v, column[name]] = 1.0
            continue
        G[idx_v, column[m.leader]] = m.multiplier
        if m.offset != 0.0:
            _fold_offset(reduced, j, m.offset)
    return reduced, G


def _fold_offset(model: pin.Model, j: int, offset: float) -> None:
    """Joint placement ← placement · (the joint's motion at ``offset``), in place."""
    data = model.createData()
    q = pin.neutral(model)
    _set(model, q, j, offset)
    pin.forwardKinematics(model, data, q)
    model.jointPlacements[j] = pin.SE3(data.liMi[j])
