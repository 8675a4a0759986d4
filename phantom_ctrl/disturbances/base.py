"""The Disturbance protocol and the Effect bundle it returns; the compiled loop's contract.

A disturbance is run by both engines. The NumPy engine calls :meth:`Disturbance.apply` every
substep. The compiled loop runs a disturbance that also has the :class:`CompiledDisturbance`
members: :meth:`~CompiledDisturbance.lowered` says, once per run, what the loop evaluates
(:class:`Lowered`: a task force or a joint torque known in advance at the substep times, or a
fixture the loop evaluates on the state), and the optional ``compiled_reason`` why a
particular instance must run in Python. :func:`lowers` checks that the class's ``lowered`` was
written for its ``apply``: a subclass that changes ``apply`` without a ``lowered`` of its own
runs on the NumPy engine (docs/design.md §6).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal, Protocol, runtime_checkable

import numpy as np

from phantom_ctrl.components import compiled_owner
from phantom_ctrl.model.terms import DynamicsTerms

__all__ = ["Effect", "Disturbance", "CompiledDisturbance", "Lowered", "LoweringContext",
           "lowers", "lowering_reason"]


@dataclass(frozen=True)
class Effect:
    """What a disturbance does to the plant at one instant, for B runs.

    Attributes:
        tau: Joint torque acting on the plant, shape (B, n) [N·m]; it enters the plant as
            M q̈ + S q̇ + g + τ_fric = τ + tau.
        force_task: End-effector force in the task frame that produced ``tau`` (τ = Jᵀ F),
            shape (B, 3) [N], or None for pure joint-torque disturbances.
        contact: True if ``force_task`` is an environment contact force (logged as F_contact).
    """

    tau: np.ndarray
    force_task: np.ndarray | None = None
    contact: bool = False


@runtime_checkable
class Disturbance(Protocol):
    """A source of disturbance torque acting on the *true* plant.

    Attributes:
        external: True for external sources (payload, forces, contact, human), False for internal
            ones (they then count in τ_int of the ground truth).
    """

    external: bool

    def reset(self, rng: np.random.Generator) -> None:
        """Re-initialise any random or internal state."""
        ...

    def apply(self, t: float, q: np.ndarray, v: np.ndarray, terms: DynamicsTerms) -> Effect:
        """Evaluate the disturbance at time t [s] on the true state (B, n) and true terms."""
        ...


@dataclass(frozen=True)
class LoweringContext:
    """What a disturbance's compiled form may depend on besides itself.

    Attributes:
        ts: The substep times of the whole run, shape (K·S,) [s].
        trajectory: The run's reference (``sample(t)`` gives its positions).
    """

    ts: np.ndarray
    trajectory: Any


@dataclass(frozen=True)
class Lowered:
    """A disturbance as the compiled loop runs it.

    Attributes:
        kind: ``task_force``: ``profile`` (K·S, 1 | B, 3) [N] at the substep times, applied
            through Jᵀ at the state; ``joint_torque``: ``profile`` (K·S | 1, 1 | B, n) [N·m];
            ``fixture``: a virtual fixture, evaluated on the state every substep from its
            ``geometry()``, ``stiffness`` [N/m] and ``damping`` [N·s/m] (no profile).
        profile: The known-in-advance values, or None for a fixture.
    """

    kind: Literal["task_force", "joint_torque", "fixture"]
    profile: np.ndarray | None = None

    @classmethod
    def task_force(cls, F: np.ndarray) -> Lowered:
        """A task force [N] at the substep times, (K·S, 3) for every run or (K·S, B, 3)."""
        return cls("task_force", F[:, None] if F.ndim == 2 else F)


@runtime_checkable
class CompiledDisturbance(Disturbance, Protocol):
    """A disturbance the compiled loop runs (besides the NumPy engine's ``apply``).

    It may also define ``compiled_reason(trajectory) -> str | None``: why this instance runs
    in Python (None, or absent: it compiles).
    """

    def lowered(self, context: LoweringContext) -> Lowered:
        """What the compiled loop evaluates for this disturbance over the whole run."""
        ...


def lowers(d: Any) -> bool:
    """Whether ``d`` has a compiled form written for its own ``apply``.

    :func:`~phantom_ctrl.components.compiled_owner`'s rule: a subclass that overrides
    ``apply`` alone is not lowered.
    """
    return compiled_owner(d, "lowered", ("apply",)) is not None


def lowering_reason(d: Any, trajectory: Any) -> str | None:
    """Why the compiled loop cannot run ``d`` (None: it can)."""
    if not lowers(d):
        return f"disturbance {type(d).__name__} is not compiled"
    reason = getattr(d, "compiled_reason", None)
    return None if reason is None else reason(trajectory)
