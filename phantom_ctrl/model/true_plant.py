"""A true plant that differs from its URDF as a real robot's does.

Every moving body's inertial parameters are perturbed by a seeded relative amount δ drawn from
U(low, high) (20–30 % by default), each kind on its own draw, and an unmodelled load is
rigidly attached to a frame (a tool on the flange):

* **mass** m' = (1 ± δ_m) m;
* **centre of mass** c' = c + δ_c L u, with u a random unit vector and L = √(tr Σ / m) the
  body's RMS radius of gyration (Σ = ½ tr(I) 1 − I, the second moment of its mass about the
  centre of mass);
* **rotational inertia** about the centre of mass, I' = I + λ (I_c − I) with ‖I' − I‖_F =
  δ_I ‖I‖_F: I_c is a random body of its own (Σ's principal moments scaled by 1 ± U(0.3, 0.6),
  its principal axes rotated by 20–45° about a random axis), and λ < 1. Valid rotational
  inertias form a convex set (Σ ⪰ 0 is linear in I), so I' is one: positive definite, with the
  triangle inequality of its principal moments (:func:`~phantom_ctrl.model.inertia.check_inertias`
  checks it).

The perturbed bodies keep the kinematics (joints, frames, limits): the error is dynamic only.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from pydantic import Field, model_validator

from phantom_ctrl.components import Strict, Vec3
from phantom_ctrl.errors import ConfigError, FrameNotFound, GainError
from phantom_ctrl.model.inertia import check_inertias
from phantom_ctrl.model.robot import RobotModel
from phantom_ctrl.model.variants import add_body

__all__ = ["LoadCfg", "TruePlantCfg", "BodyChange", "perturb_inertia", "perturb_bodies",
           "body_changes", "true_plant"]

_MAX_DRAWS = 1000  # candidate bodies drawn before giving up (one suffices in practice)


class LoadCfg(Strict):
    """An unmodelled rigid load: a uniform box of ``mass`` [kg] and ``size`` [m].

    Its centre sits at ``offset`` [m] in ``frame``'s axes from that frame's origin.
    """

    mass: float = Field(0.8, gt=0)
    frame: str = "panda_link8"
    offset: Vec3 = [0.0, 0.0, 0.05]
    size: Vec3 = [0.08, 0.08, 0.1]


class TruePlantCfg(Strict):
    """The true plant's difference from the URDF: per-body perturbation and the load.

    Attributes:
        spread: The relative perturbation δ [-] of every body's mass, centre of mass (in
            radii of gyration) and rotational inertia is drawn from U(spread[0], spread[1]).
        seed: Seed of the draws.
        load: The unmodelled load, or null for none.
    """

    spread: tuple[float, float] = (0.2, 0.3)
    seed: int = Field(0, ge=0)
    load: LoadCfg | None = Field(default_factory=LoadCfg)

    @model_validator(mode="after")
    def _check_spread(self) -> TruePlantCfg:
        low, high = self.spread
        if not 0.0 <= low <= high < 0.9:
            raise ValueError(f"spread must satisfy 0 ≤ low ≤ high < 0.9, got {self.spread}")
        return self


@dataclass(frozen=True)
class BodyChange:
    """How one body of the true plant differs from the URDF's.

    Attributes:
        body: The body's name.
        mass: Relative mass change m'/m − 1 [-].
        com: Centre-of-mass shift over the URDF body's RMS radius of gyration [-].
        inertia: Relative change of the rotational inertia about the centre of mass,
            ‖I' − I‖_F / ‖I‖_F [-].
    """

    body: str
    mass: float
    com: float
    inertia: float


def _radius(inertia: pin.Inertia) -> float:
    """RMS radius of gyration √(tr Σ / m) = √(tr I / 2m) about the centre of mass [m]."""
    return float(np.sqrt(np.trace(inertia.inertia) / (2.0 * inertia.mass)))


def _rotation(rng: np.random.Generator, low_deg: float, high_deg: float) -> np.ndarray:
    axis = rng.normal(size=3)
    angle = np.deg2rad(rng.uniform(low_deg, high_deg))
    return pin.exp3(angle * axis / np.linalg.norm(axis))


def _candidate(I_c: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """A random valid rotational inertia: Σ's moments scaled, its axes rotated [kg·m²]."""
    sigma = 0.5 * np.trace(I_c) * np.eye(3) - I_c
    moments, axes = np.linalg.eigh(sigma)
    scale = 1.0 + rng.choice([-1.0, 1.0], 3) * rng.uniform(0.3, 0.6, 3)
    R = _rotation(rng, 20.0, 45.0) @ axes
    sigma_c = R @ np.diag(np.clip(moments, 0.0, None) * scale) @ R.T
    return np.trace(sigma_c) * np.eye(3) - sigma_c


def _rotational(I_c: np.ndarray, delta: float, rng: np.random.Generator) -> np.ndarray:
    """I + λ(I_cand − I) with ‖·− I‖_F = δ‖I‖_F, λ < 1 (a valid inertia by convexity)."""
    norm = np.linalg.norm(I_c)
    for _ in range(_MAX_DRAWS):
        step = _candidate(I_c, rng) - I_c
        reach = np.linalg.norm(step) / norm
        if reach > delta:
            out = I_c + (delta / reach) * step
            return 0.5 * (out + out.T)
    raise GainError(f"no rotational inertia {100 * delta:.0f} % from {I_c.tolist()} kg·m² "
                    f"found in {_MAX_DRAWS} draws")


def perturb_inertia(
    inertia: pin.Inertia, rng: np.random.Generator, low: float = 0.2, high: float = 0.3
) -> pin.Inertia:
    """One body's inertia with mass, COM and rotational inertia each perturbed (module doc).

    Args:
        inertia: The URDF body (mass > 0, valid rotational inertia).
        rng: The generator the draws come from.
        low: Smallest relative perturbation δ [-].
        high: Largest relative perturbation δ [-], < 0.9.

    Returns:
        A physically consistent body.
    """
    d_mass, d_com, d_rot = rng.uniform(low, high, 3)
    mass = inertia.mass * (1.0 + rng.choice([-1.0, 1.0]) * d_mass)
    u = rng.normal(size=3)
    lever = inertia.lever + d_com * _radius(inertia) * u / np.linalg.norm(u)
    rot = _rotational(np.asarray(inertia.inertia), d_rot, rng)
    return pin.Inertia(float(mass), lever, rot)


def perturb_bodies(
    model: pin.Model, rng: np.random.Generator, low: float = 0.2, high: float = 0.3
) -> pin.Model:
    """Copy of ``model`` with every moving body perturbed (:func:`perturb_inertia`)."""
    out = pin.Model(model)
    for j in range(1, out.njoints):
        out.inertias[j] = perturb_inertia(out.inertias[j], rng, low, high)
    return out


def body_changes(nominal: RobotModel, perturbed: RobotModel) -> list[BodyChange]:
    """Per body of ``nominal``, how ``perturbed`` differs from it (:class:`BodyChange`)."""
    out = []
    for j, name in enumerate(nominal.body_names, start=1):
        a, b = nominal.pin_model.inertias[j], perturbed.pin_model.inertias[j]
        I_a, I_b = np.asarray(a.inertia), np.asarray(b.inertia)
        out.append(BodyChange(
            body=name, mass=float(b.mass / a.mass - 1.0),
            com=float(np.linalg.norm(b.lever - a.lever) / _radius(a)),
            inertia=float(np.linalg.norm(I_b - I_a) / np.linalg.norm(I_a))))
    return out


def true_plant(robot: RobotModel, cfg: TruePlantCfg) -> tuple[RobotModel, RobotModel]:
    """The true plant of ``robot`` (the URDF model) that ``cfg`` describes.

    Returns:
        (the plant with its load, the perturbed bodies without the load), both checked
        physically consistent.

    Raises:
        FrameNotFound: If the load's frame does not exist.
        ConfigError: If a perturbed body is not physically consistent (never expected).
    """
    model = perturb_bodies(robot.pin_model, np.random.default_rng(cfg.seed), *cfg.spread)
    bodies = _like(robot, model)
    if cfg.load is not None:
        load = cfg.load
        if not model.existFrame(load.frame):
            raise FrameNotFound(load.frame, robot.frame_names())
        box = pin.Inertia.FromBox(load.mass, *load.size)
        model = add_body(model, model.getFrameId(load.frame), box, load.offset)
    try:
        check_inertias(model, f"the true plant of {robot.name}")
    except Exception as exc:  # noqa: BLE001 - re-raised as the config's error
        raise ConfigError(str(exc)) from None
    return _like(robot, model), bodies


def _like(robot: RobotModel, model: pin.Model) -> RobotModel:
    """A RobotModel of ``model`` with ``robot``'s coupling, frames and names."""
    return RobotModel(model, robot.G, robot.ee_frame, robot.task_frame, robot.name,
                      robot.urdf_path, robot.actuated_names)
