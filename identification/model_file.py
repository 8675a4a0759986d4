"""Writing the identified-model file read by :func:`phantom_ctrl.model.identified.load_identified`.

The format (YAML) is documented in :mod:`phantom_ctrl.model.identified`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import yaml

from identification.base import BaseParameters
from identification.consistent import ConsistentEstimate
from identification.estimation import Estimate
from identification.regressor import Regressor
from identification.stribeck import StribeckFit
from phantom_ctrl.model.coupling import movable_joint_names
from phantom_ctrl.model.identified import FORMAT, VERSION, portable_urdf

__all__ = ["identified_document", "write_identified"]


def _floats(x: np.ndarray) -> list:
    return np.asarray(x, dtype=float).tolist()


def _friction(regressor: Regressor, pi_hat: np.ndarray, fit: StribeckFit | None) -> dict:
    names = regressor.names
    out: dict[str, Any] = {"smooth_velocity": regressor.friction.smooth_velocity}
    for kind in ("viscous", "coulomb", "offset"):
        idx = [
            names.index(f"{kind}.{c}")
            for c in regressor.robot.actuated_names
            if f"{kind}.{c}" in names
        ]
        out[kind] = _floats(pi_hat[idx]) if idx else None
    out["stribeck"] = (
        None
        if fit is None
        else {
            "Fc": _floats(fit.friction.Fc),
            "Fs": _floats(fit.friction.Fs),
            "Fv": _floats(fit.friction.Fv),
            "vs": _floats(fit.friction.vs),
            "sigma": fit.friction.sigma,
            "rms": _floats(fit.rms),
        }
    )
    return out


def identified_document(
    regressor: Regressor,
    base: BaseParameters,
    estimate: Estimate,
    stribeck: StribeckFit | None = None,
    extra: dict[str, Any] | None = None,
    consistent: ConsistentEstimate | None = None,
) -> dict[str, Any]:
    """The identified-model file as a plain mapping (see the format in phantom_ctrl).

    With ``consistent``, the file gains a ``standard`` section (the SDP's physically consistent
    standard parameters, which the loader then uses instead of the minimal-norm correction) and
    its friction coefficients are those of that solution.
    """
    robot = regressor.robot
    ref = np.asarray(regressor.reference)
    pi_hat = ref + np.linalg.pinv(base.K_b) @ (estimate.beta - base.K_b @ ref)
    if consistent is not None:
        pi_hat = np.asarray(consistent.parameters)
    doc = {
        "format": FORMAT,
        "version": VERSION,
        "robot": {
            "name": robot.name,
            "urdf": robot.urdf_path,
            "actuated_names": list(robot.actuated_names),
            "tree_joints": movable_joint_names(robot.pin_model),
            "G": _floats(robot.G),
        },
        "parameters": {
            "names": list(regressor.names),
            "units": list(regressor.units),
            "reference": _floats(ref),
        },
        "base": {
            "names": list(base.names),
            "units": list(base.units),
            "K_b": _floats(base.K_b),
            "beta": _floats(estimate.beta),
            "std_error": _floats(estimate.std_error),
        },
        "friction": _friction(regressor, pi_hat, stribeck),
        "estimation": {
            "method": estimate.method,
            "n_samples": estimate.n_samples,
            "sigma": _floats(estimate.sigma),
            "condition_number": estimate.condition_number,
            "condition_convention": "cond of the stacked base regressor, unit-norm columns",
            **(extra or {}),
        },
    }
    if consistent is not None:
        doc["standard"] = _standard(consistent)
    return doc


def _standard(c: ConsistentEstimate) -> dict[str, Any]:
    return {
        "method": "sdp_pseudo_inertia",
        "values": _floats(c.parameters),
        "beta": _floats(c.beta),
        "margin": c.margin,
        "prior_weight": c.prior_weight,
        "solver": c.solver,
        "physically_consistent": c.physically_consistent,
    }


def write_identified(path: str | Path, document: dict[str, Any]) -> Path:
    """Write a document atomically (temporary file, then rename).

    The robot's URDF is recorded by the package robot's name or relative to the file
    (:func:`phantom_ctrl.model.identified.portable_urdf`), so the file can be moved with it.
    """
    path = Path(path)
    robot = document.get("robot") or {}
    if robot.get("urdf") is not None:
        robot = dict(robot, urdf=portable_urdf(robot["urdf"], path.parent))
        document = dict(document, robot=robot)
    tmp = path.with_suffix(path.suffix + ".tmp")
    header = f"# {FORMAT} v{VERSION}: see phantom_ctrl/model/identified.py for the format\n"
    tmp.write_text(header + yaml.safe_dump(document, sort_keys=False, width=100))
    tmp.replace(path)
    return path
