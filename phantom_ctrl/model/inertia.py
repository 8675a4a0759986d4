"""Physical validity of a model's rigid-body inertias, checked when a model is loaded.

Every moving body needs a positive mass and a rotational inertia (about its centre of mass)
that is positive definite and satisfies the triangle inequality of its principal moments,
I_a + I_b ≥ I_c: no physical mass distribution gives anything else. A manufacturer's URDF
often breaks it (CAD exports), and identification is what corrects it, so what a load does
with such a body is a choice (``robot.inertia``, :data:`InertiaPolicy`):

* ``warn`` (default): one warning naming the link and its principal moments; the body is
  simulated as given (Pinocchio accepts it; a triangle-breaking but positive definite body
  keeps M(q) positive definite);
* ``project``: the body's rotational inertia is replaced by the nearest physically consistent
  one (:func:`nearest_consistent`), and the warning reports the change;
* ``strict``: a :class:`~phantom_ctrl.errors.ModelError`, as before the choice existed.

A non-positive or non-finite mass, or a non-symmetric inertia matrix, is always an error.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Literal

import numpy as np
import pinocchio as pin

from phantom_ctrl.errors import ModelError

__all__ = ["InertiaPolicy", "check_inertias", "review_inertias", "check_masses",
           "nearest_consistent", "inertia_problem"]

InertiaPolicy = Literal["warn", "project", "strict"]

_TOL = 1e-12  # [kg·m²] rounding allowance of the triangle inequality
_MARGIN = 1e-6  # share of the largest moment a projected body keeps from the boundary
# principal moments from the second moments σ along the principal axes: I_a = σ_b + σ_c, …
_T = np.ones((3, 3)) - np.eye(3)


def body_name(model: pin.Model, joint: int) -> str:
    """``link 'name'`` of the body a joint moves (its first body frame), for messages."""
    bodies = [f.name for f in model.frames
              if f.parentJoint == joint and f.type == pin.FrameType.BODY]
    return f"link {bodies[0]!r}" if bodies else f"the body of joint {model.names[joint]!r}"


def _fatal(inertia: pin.Inertia) -> str | None:
    """What no policy accepts: a negative or non-finite mass, a non-symmetric matrix."""
    if not np.isfinite(inertia.mass) or inertia.mass < 0.0:
        return f"mass {inertia.mass:g} kg is not positive"
    I_c = np.asarray(inertia.inertia)
    if not np.all(np.isfinite(I_c)) or not np.allclose(I_c, I_c.T, atol=_TOL):
        return "inertia matrix is not symmetric and finite"
    return None


def inertia_problem(I_c: np.ndarray) -> str | None:
    """Why a rotational inertia [kg·m²] is not physically consistent, or None if it is."""
    moments = np.linalg.eigvalsh(np.asarray(I_c, dtype=float))
    if moments[0] <= 0.0:
        listed = ", ".join(f"{m:.3g}" for m in moments)
        return f"inertia is not positive definite (principal moments {listed} kg·m²)"
    a, b, c = moments
    if a + b < c - _TOL:
        return (f"principal moments {a:.3g}, {b:.3g}, {c:.3g} kg·m² break the triangle "
                f"inequality (I_a + I_b ≥ I_c)")
    return None


def nearest_consistent(I_c: np.ndarray, margin: float = _MARGIN) -> np.ndarray:
    """The physically consistent rotational inertia nearest to ``I_c`` (Frobenius norm) [kg·m²].

    Consistent principal moments are λ = T σ with σ ≥ 0 the second moments of the mass along
    the principal axes (I_a = σ_b + σ_c, ...): a polyhedral cone, invariant under permuting
    the axes, so the nearest matrix keeps the principal axes and moves λ to the cone's nearest
    point, a three-variable non-negative least squares. ``margin`` keeps σ ≥ margin·max|λ|, so
    the result is positive definite with the triangle inequality strict.

    Args:
        I_c: Symmetric 3×3 rotational inertia about the centre of mass [kg·m²].
        margin: Share of the largest principal moment kept from the boundary.

    Returns:
        A fresh symmetric 3×3 array; ``I_c`` itself (copied) if it is consistent already.
    """
    I_c = np.asarray(I_c, dtype=float)
    if inertia_problem(I_c) is None:
        return I_c.copy()
    moments, axes = np.linalg.eigh(0.5 * (I_c + I_c.T))
    floor = np.full(3, margin * max(float(np.abs(moments).max()), 1e-300))
    from scipy.optimize import nnls  # (imported here: scipy.optimize takes ≈ 0.5 s to import)

    sigma, _ = nnls(_T, moments - _T @ floor)
    projected = _T @ (sigma + floor)
    return (axes * projected) @ axes.T


def check_inertias(model: pin.Model, source: str) -> None:
    """Raise if a moving body of ``model`` has a non-physical mass or inertia (``strict``).

    Args:
        model: The Pinocchio model (each joint's body lumps the links fixed to it).
        source: What the model came from (URDF path or robot name), for the message.

    Raises:
        ModelError: Naming the link and what is wrong with it.
    """
    for joint in range(1, model.njoints):
        inertia = model.inertias[joint]
        problem = _fatal(inertia) or (f"mass {inertia.mass:g} kg is not positive"
                                      if inertia.mass <= 0.0 else None)
        problem = problem or inertia_problem(inertia.inertia)
        if problem is not None:
            raise ModelError(f"{source}: {body_name(model, joint)}: {problem}")


def _projected(model: pin.Model, joint: int) -> str:
    """Replace a body's rotational inertia by the nearest consistent one; the change, as text."""
    body = model.inertias[joint]
    I_old = np.asarray(body.inertia)
    I_new = nearest_consistent(I_old)
    model.inertias[joint] = pin.Inertia(body.mass, np.array(body.lever), I_new)
    moments = ", ".join(f"{m:.3g}" for m in np.linalg.eigvalsh(I_new))
    change = float(np.linalg.norm(I_new - I_old))
    share = 100.0 * change / max(float(np.linalg.norm(I_old)), 1e-300)
    return (f"projected to the nearest consistent inertia, principal moments {moments} kg·m² "
            f"(changed by {change:.3g} kg·m², {share:.2g} % in Frobenius norm)")


def review_inertias(model: pin.Model, source: str, policy: InertiaPolicy,
                    joints: Iterable[int] | None = None) -> list[str]:
    """Check the bodies of ``joints`` (default all) under a policy (module docstring).

    A body without mass and inertia (a virtual link) is skipped; masses are checked on the
    bodies that move after joints are locked (:func:`check_masses`).

    Args:
        model: The Pinocchio model; ``project`` changes its inertias in place.
        source: What the model came from (URDF path or robot name), for the messages.
        policy: ``warn``, ``project`` or ``strict``.
        joints: Joint ids whose bodies move (the others end up fixed to the world).

    Returns:
        One warning line per inconsistent body (``warn``, ``project``).

    Raises:
        ModelError: On a negative or non-finite mass or a non-symmetric inertia, or under
            ``strict`` on an inconsistent body, naming the link.
    """
    found = []
    for joint in range(1, model.njoints) if joints is None else joints:
        inertia = model.inertias[joint]
        where = f"{source}: {body_name(model, joint)}"
        fatal = _fatal(inertia)
        if fatal is not None:
            raise ModelError(f"{where}: {fatal}")
        I_c = np.asarray(inertia.inertia)
        problem = None if inertia.mass == 0.0 and not I_c.any() else inertia_problem(I_c)
        if problem is None:
            continue
        if policy == "strict":
            raise ModelError(f"{where}: {problem}")
        if policy == "project":
            found.append(f"{where}: {problem}; {_projected(model, joint)} (robot.inertia: "
                         "project)")
        else:
            found.append(f"{where}: {problem}; simulated as given (robot.inertia: warn; "
                         "'project' makes it consistent, 'strict' refuses it)")
    return found


def check_masses(model: pin.Model, source: str) -> None:
    """Raise if a body that moves has no positive mass (after locking: lumped bodies).

    Raises:
        ModelError: Naming the link and its mass [kg].
    """
    for joint in range(1, model.njoints):
        mass = model.inertias[joint].mass
        if not mass > 0.0:
            raise ModelError(f"{source}: {body_name(model, joint)}: mass {mass:g} kg is not "
                             "positive")
