"""Defaults that depend on the robot: Table I's numbers on the PHANToM, scaled ones elsewhere.

The schema's defaults are the paper's (Table I, the PHANToM): M̂ = 1e-3·I, K_m = 7.5 N/m, no
null-space term. On any other robot (``robot.urdf``, or a ``robot.name`` other than
``phantom``) a config that leaves them out gets, when it is validated:

* ``estimate.mass_matrix: null`` — M̂ is the estimate's own M(q) (the robot's, or its
  perturbed or identified model's), not a PHANToM-sized constant;
* ``controller.stiffness: null`` (impedance, PD) — K_m and D_m derived from the task inertia at
  the start posture (:mod:`phantom_ctrl.controllers.scaled_gains`);
* ``controller.null_space: {stiffness: null, damping: null}`` (impedance) — the derived
  posture term of a redundant arm (none on a 3-joint arm, whose J is square).

So the resolved config (``config.yaml``) says what ran; the derived numbers are in the log's
metadata (``derived``). Anything a config gives wins.
"""

from __future__ import annotations

from typing import Any

from pydantic import BaseModel

__all__ = ["is_phantom", "apply_robot_defaults"]

_PHANTOM_NAMES = ("phantom", "phantom_premium")
_DERIVED_NULL_SPACE = {"stiffness": None, "damping": None}


def _get(section: Any, key: str, default: Any = None) -> Any:
    if isinstance(section, dict):
        return section.get(key, default)
    return getattr(section, key, default)


def is_phantom(robot: Any) -> bool:
    """Whether a ``robot:`` section (a mapping, a RobotCfg or None) is the PHANToM preset."""
    if robot is None:
        return True
    return _get(robot, "urdf") is None and _get(robot, "name", "phantom") in _PHANTOM_NAMES


def _with(section: Any, values: dict[str, Any]) -> Any:
    """``section`` with ``values`` for the keys it does not give (a mapping or a model)."""
    if isinstance(section, BaseModel):
        missing = {k: v for k, v in values.items() if k not in section.model_fields_set}
        return section.model_copy(update=missing) if missing else section
    if isinstance(section, dict):
        return {**values, **section}
    return section  # not a section: the validation names it


def _controller(section: Any) -> Any:
    kind = _get(section, "type", "impedance")
    if kind == "pd_gravity":
        return _with(section, {"stiffness": None})
    if kind != "impedance":
        return section
    if isinstance(section, BaseModel):
        from phantom_ctrl.controllers.null_space import NullSpaceCfg

        derived = {"stiffness": None, "null_space": NullSpaceCfg(**_DERIVED_NULL_SPACE)}
        return _with(section, derived)
    return _with(section, {"stiffness": None, "null_space": dict(_DERIVED_NULL_SPACE)})


def apply_robot_defaults(raw: Any) -> Any:
    """The raw SimConfig input with the defaults of its robot (module docstring)."""
    if not isinstance(raw, dict) or is_phantom(raw.get("robot")):
        return raw
    out = dict(raw)
    out["estimate"] = _with(raw.get("estimate", {}), {"mass_matrix": None})
    out["controller"] = _controller(raw.get("controller", {}))
    return out
