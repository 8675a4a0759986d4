"""Inertial variants of a Pinocchio model: an added point mass or body, scaled bodies.

Pure functions on ``pinocchio.Model`` (the input is never modified); :class:`RobotModel`'s
``with_point_mass`` and ``with_scaled_inertias`` wrap them.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from phantom_ctrl.errors import GainError, ShapeError

__all__ = ["add_point_mass", "add_body", "scale_inertias"]


def add_point_mass(
    model: pin.Model, frame_id: int, mass: float, offset: Sequence[float] = (0.0, 0.0, 0.0)
) -> pin.Model:
    """Copy of ``model`` with a point mass [kg] rigidly attached at a frame (+ offset [m]).

    Raises:
        GainError: On a negative or non-finite mass.
        ShapeError: On an offset that is not 3 finite numbers.
    """
    if not np.isfinite(mass) or mass < 0:
        raise GainError(f"mass must be finite and >= 0 [kg], got {mass}")
    return add_body(model, frame_id, pin.Inertia.FromSphere(float(mass), 0.0), offset)


def add_body(
    model: pin.Model,
    frame_id: int,
    inertia: pin.Inertia,
    offset: Sequence[float] = (0.0, 0.0, 0.0),
) -> pin.Model:
    """Copy of ``model`` with a rigid body rigidly attached at a frame.

    Args:
        model: The model (unchanged).
        frame_id: The frame the body is fixed to.
        inertia: The body's inertia, about its own origin and in its own axes, which are
            placed at ``offset`` [m] from the frame's origin in the frame's axes.
        offset: Where the body's origin sits in the frame [m].

    Raises:
        GainError: On a negative or non-finite mass.
        ShapeError: On an offset that is not 3 finite numbers.
    """
    if not np.isfinite(inertia.mass) or inertia.mass < 0:
        raise GainError(f"mass must be finite and >= 0 [kg], got {inertia.mass}")
    off = np.asarray(offset, dtype=float)
    if off.shape != (3,) or not np.all(np.isfinite(off)):
        raise ShapeError(f"offset must be 3 finite numbers [m], got {offset!r}")
    out = pin.Model(model)
    f = out.frames[frame_id]
    where = f.placement * pin.SE3(np.eye(3), off)
    out.inertias[f.parentJoint] = out.inertias[f.parentJoint] + where.act(inertia)
    return out


def scale_inertias(model: pin.Model, factors: Sequence[float] | np.ndarray) -> pin.Model:
    """Copy of ``model`` with each body's mass and rotational inertia scaled (COM unchanged).

    Scaling mass and inertia by one positive factor keeps a body physically consistent.

    Raises:
        ShapeError: Unless there is one factor per body.
        GainError: On a non-positive or non-finite factor.
    """
    f = np.asarray(factors, dtype=float)
    nb = model.njoints - 1
    if f.shape != (nb,):
        raise ShapeError(f"factors must have shape ({nb},) (one per body), got {f.shape}")
    if not np.all(np.isfinite(f)) or np.any(f <= 0):
        raise GainError(f"inertia scale factors must be finite and > 0, got {f}")
    out = pin.Model(model)
    for j, k in enumerate(f, start=1):
        inertia = out.inertias[j]
        out.inertias[j] = pin.Inertia(k * inertia.mass, inertia.lever, k * inertia.inertia)
    return out
