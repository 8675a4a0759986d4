"""Where a robot's root link is in the world: ``robot.base``.

The toolkit simulates fixed-base arms. A URDF's root link (``base_footprint`` of a mobile
manipulator) is fixed at the world's origin by default (``type: fixed``). A mobile base
(``planar``: ``pose = [x, y, yaw]`` [m, m, rad]) or a floating base (``floating``:
``pose = [x, y, z, roll, pitch, yaw]`` [m, rad], roll-pitch-yaw about the world's x, y, z)
is *locked* at the pose given: the root link stands still there, its wheels locked with it,
and gravity acts on the robot as it stands (a tilted floating base tilts it). Task-space
quantities are in the world frame (or ``robot.task_frame``), so the pose moves them with the
robot.

A planar or floating joint that the URDF itself declares is locked at its neutral pose (the
identity); ``robot.base`` places the whole robot on top of it.
"""

from __future__ import annotations

from typing import Any, Literal

import numpy as np
import pinocchio as pin
from pydantic import model_validator

from phantom_ctrl.components import Strict

__all__ = ["BaseCfg", "place_base"]

_POSE_LENGTH = {"fixed": 0, "planar": 3, "floating": 6}
_POSE_UNITS = {"planar": "[x, y, yaw] in m, m, rad",
               "floating": "[x, y, z, roll, pitch, yaw] in m and rad"}


class BaseCfg(Strict):
    """The robot's base: ``fixed`` at the root (default), or ``planar``/``floating`` at a pose.

    A bare string (``base: planar``) is the type, at the world's origin.

    Attributes:
        type: ``fixed``, ``planar`` or ``floating``.
        pose: ``planar``: [x, y, yaw] [m, m, rad]; ``floating``: [x, y, z, roll, pitch,
            yaw] [m, rad]; default zeros. A fixed base has no pose.
    """

    type: Literal["fixed", "planar", "floating"] = "fixed"
    pose: list[float] | None = None

    @model_validator(mode="before")
    @classmethod
    def _from_name(cls, raw: Any) -> Any:
        return {"type": raw} if isinstance(raw, str) else raw

    @model_validator(mode="after")
    def _pose_length(self) -> BaseCfg:
        n = _POSE_LENGTH[self.type]
        if self.pose is not None and n == 0:
            raise ValueError("a fixed base has no pose; type: planar ([x, y, yaw]) or "
                             "floating ([x, y, z, roll, pitch, yaw]) places the robot")
        if self.pose is not None and len(self.pose) != n:
            raise ValueError(f"a {self.type} base's pose has {n} values, "
                             f"{_POSE_UNITS[self.type]}; got {len(self.pose)}")
        return self

    def placement(self) -> pin.SE3:
        """The root link's pose in the world (identity for a fixed base)."""
        values = np.zeros(6)
        if self.type == "planar" and self.pose is not None:
            values[[0, 1, 5]] = self.pose
        elif self.pose is not None:
            values[:] = self.pose
        rotation = pin.rpy.rpyToMatrix(*values[3:])
        return pin.SE3(rotation, values[:3].copy())


def place_base(model: pin.Model, placement: pin.SE3) -> None:
    """Move the root link of ``model`` to ``placement`` in the world (in place).

    Every joint attached to the root and every frame fixed to it (but the world frame
    itself, ``universe``) is moved; the rest of the tree follows.

    Args:
        model: The Pinocchio model.
        placement: The root link's pose in the world.
    """
    if placement.isIdentity():
        return
    for j in range(1, model.njoints):
        if model.parents[j] == 0:
            model.jointPlacements[j] = placement * model.jointPlacements[j]
    for f in range(1, len(model.frames)):
        if model.frames[f].parentJoint == 0:
            model.frames[f].placement = placement * model.frames[f].placement
