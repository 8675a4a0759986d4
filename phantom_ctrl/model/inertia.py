"""Physical validity of a model's rigid-body inertias, checked when a model is loaded.

Every moving body needs a positive mass and a rotational inertia (about its centre of mass)
that is symmetric positive definite and satisfies the triangle inequality of its principal
moments, I_a + I_b ≥ I_c: no physical mass distribution gives anything else, and a model that
breaks it makes M(q) indefinite (a LinAlgError in Pinocchio, nonsense in the closed form).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from phantom_ctrl.errors import ModelError

__all__ = ["check_inertias"]

_TOL = 1e-12  # [kg·m²] rounding allowance of the triangle inequality


def _body_name(model: pin.Model, joint: int) -> str:
    bodies = [f.name for f in model.frames
              if f.parentJoint == joint and f.type == pin.FrameType.BODY]
    return f"link {bodies[0]!r}" if bodies else f"the body of joint {model.names[joint]!r}"


def _problem(inertia: pin.Inertia) -> str | None:
    if not np.isfinite(inertia.mass) or inertia.mass <= 0.0:
        return f"mass {inertia.mass:g} kg is not positive"
    I_c = np.asarray(inertia.inertia)
    if not np.all(np.isfinite(I_c)) or not np.allclose(I_c, I_c.T, atol=_TOL):
        return "inertia matrix is not symmetric and finite"
    moments = np.linalg.eigvalsh(I_c)
    if moments[0] <= 0.0:
        return f"inertia is not positive definite (principal moments {moments} kg·m²)"
    a, b, c = moments
    if a + b < c - _TOL:
        return (f"principal moments {a:.3g}, {b:.3g}, {c:.3g} kg·m² break the triangle "
                f"inequality (I_a + I_b ≥ I_c)")
    return None


def check_inertias(model: pin.Model, source: str) -> None:
    """Raise if a moving body of ``model`` has a non-physical mass or inertia.

    Args:
        model: The Pinocchio model (each joint's body lumps the links fixed to it).
        source: What the model came from (URDF path or robot name), for the message.

    Raises:
        ModelError: Naming the link and what is wrong with it.
    """
    for joint in range(1, model.njoints):
        problem = _problem(model.inertias[joint])
        if problem is not None:
            raise ModelError(f"{source}: {_body_name(model, joint)}: {problem}")
