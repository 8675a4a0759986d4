"""Stribeck friction in the actuated joints (Eq. (5) of the paper), optionally asymmetric.

A real joint's friction is rarely odd in the velocity: its Coulomb and static levels differ
between the two directions and a constant offset (a torque-sensor bias, gravity of an
unmodelled cable) adds to it. The optional ``Fc_negative``, ``Fs_negative`` and ``offset``
give that; left out, the law is Eq. (5) exactly, to the bit.
"""

from __future__ import annotations

import math
from collections import namedtuple
from collections.abc import Sequence

import numpy as np
from pydantic import Field

from phantom_ctrl.components import Strict
from phantom_ctrl.errors import GainError
from phantom_ctrl.jit import njit
from phantom_ctrl.model.terms import as_batch

__all__ = ["FrictionCfg", "StribeckFriction", "FrictionArrays", "stribeck_torque"]


class FrictionCfg(Strict):
    """Stribeck friction (Eq. 5) of the true plant; None values take the Phantom's Table I.

    Attributes:
        Fc: Coulomb level per joint for q̇ > 0 [N·m].
        Fs: Static level per joint for q̇ > 0 [N·m].
        Fv: Viscous coefficient per joint [N·m·s/rad].
        vs: Stribeck velocity per joint [rad/s].
        smooth_velocity: tanh(q̇ / smooth_velocity) replaces sign(q̇) [rad/s]; null = sign.
        Fc_negative: Coulomb level per joint for q̇ < 0 [N·m]; null = ``Fc`` (symmetric).
        Fs_negative: Static level per joint for q̇ < 0 [N·m]; null = ``Fs`` (symmetric).
        offset: Constant torque per joint added to the friction [N·m]; null = none.
    """

    enabled: bool = True
    Fc: list[float] | None = None
    Fs: list[float] | None = None
    Fv: list[float] | None = None
    vs: list[float] | None = None
    smooth_velocity: float | None = Field(None, gt=0)
    Fc_negative: list[float] | None = None
    Fs_negative: list[float] | None = None
    offset: list[float] | None = None

#: The law's parameters as the compiled step takes them; ``has`` False: no friction. ``dF``,
#: ``Fc`` act for q̇ ≥ 0 and ``dF_neg``, ``Fc_neg`` for q̇ < 0 (equal for a symmetric law).
FrictionArrays = namedtuple("FrictionArrays",
                            "has smooth sigma vs dF Fc Fv dF_neg Fc_neg offset")


@njit(cache=True, _nrt=False)
def stribeck_torque(fr, v, out):  # pragma: no cover - compiled
    """τ_fric of Eq. (5) [N·m] of one run into ``out`` (zero when ``fr.has`` is False).

    (Fc + (Fs − Fc) exp(−|v/vs|^σ)) sign(v) + Fv v + offset, with tanh(v / smooth) for
    sign(v) when ``smooth`` > 0, and the negative-direction levels for v < 0.
    """
    # fields are read into locals once
    has, smooth, sigma, vs, dF_pos, Fc_pos, Fv, dF_neg, Fc_neg, offset = fr
    for i in range(v.shape[0]):
        if not has:
            out[i] = 0.0
            continue
        if smooth > 0.0:
            s = math.tanh(v[i] / smooth)
        else:
            s = 1.0 if v[i] > 0.0 else (-1.0 if v[i] < 0.0 else 0.0)
        r = v[i] / vs[i]
        r = r * r if sigma == 2.0 else abs(r) ** sigma
        if v[i] < 0.0:
            dF, Fc = dF_neg[i], Fc_neg[i]
        else:
            dF, Fc = dF_pos[i], Fc_pos[i]
        out[i] = (math.exp(-r) * dF + Fc) * s + Fv[i] * v[i]
        if offset[i] != 0.0:  # no addition without an offset: Eq. (5) to the bit
            out[i] += offset[i]


@njit(cache=True)
def _torque_batch(fr, V):  # pragma: no cover - compiled
    out = np.empty_like(V)
    for b in range(V.shape[0]):
        stribeck_torque(fr, V[b], out[b])
    return out


def _params(
    value: Sequence[float] | np.ndarray, name: str, n: int | None, signed: bool = False
) -> np.ndarray:
    arr = np.array(value, dtype=float).reshape(-1)
    if arr.size == 0 or (n is not None and arr.shape != (n,)):
        raise GainError(f"{name} must have {n or 'at least one'} entries, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)) or (not signed and np.any(arr < 0)):
        raise GainError(f"{name} must be finite{'' if signed else ' and >= 0'}, got {arr}")
    arr.setflags(write=False)
    return arr


class StribeckFriction:
    """Joint friction torque, Eq. (5) of the paper, per actuated joint.

    τ_fric = Fc·sign(v) + (Fs − Fc)·sign(v)·exp(−|v/vs|^σ) + Fv·v

    so that τ_fric → ±Fs as v → 0± and τ_fric ≈ Fc·sign(v) + Fv·v for |v| ≫ vs. With the
    optional asymmetry, Fc and Fs are the levels for v > 0 and ``Fc_negative``,
    ``Fs_negative`` those for v < 0, and a constant ``offset`` is added.

    Args:
        Fc: Coulomb friction per joint [N·m], >= 0.
        Fs: Static (breakaway) friction per joint [N·m], >= 0.
        Fv: Viscous coefficient per joint [N·m·s/rad], >= 0.
        vs: Stribeck velocity per joint [rad/s], > 0.
        sigma: Stribeck shape exponent σ [-], > 0.
        smooth_velocity: If given [rad/s], sign(v) is replaced by tanh(v / smooth_velocity)
            (continuous, for stiff integration); None keeps the discontinuous sign.
        Fc_negative: Coulomb friction per joint for v < 0 [N·m], >= 0; None = ``Fc``.
        Fs_negative: Static friction per joint for v < 0 [N·m], >= 0; None = ``Fs``.
        offset: Constant torque per joint [N·m], any sign; None = 0.

    Raises:
        GainError: On negative, non-finite or mismatched parameters.
    """

    def __init__(
        self,
        Fc: Sequence[float] | np.ndarray,
        Fs: Sequence[float] | np.ndarray,
        Fv: Sequence[float] | np.ndarray,
        vs: Sequence[float] | np.ndarray,
        sigma: float = 2.0,
        smooth_velocity: float | None = None,
        Fc_negative: Sequence[float] | np.ndarray | None = None,
        Fs_negative: Sequence[float] | np.ndarray | None = None,
        offset: Sequence[float] | np.ndarray | None = None,
    ):
        self.Fc = _params(Fc, "Fc", None)
        n = self.Fc.size
        self.Fs = _params(Fs, "Fs", n)
        self.Fv = _params(Fv, "Fv", n)
        self.vs = _params(vs, "vs", n)
        self.Fc_negative = self.Fc if Fc_negative is None else _params(Fc_negative, "Fc_negative",
                                                                      n)
        self.Fs_negative = self.Fs if Fs_negative is None else _params(Fs_negative, "Fs_negative",
                                                                      n)
        self.offset = _params(np.zeros(n) if offset is None else offset, "offset", n, signed=True)
        if np.any(self.vs == 0):
            raise GainError(f"vs must be > 0 [rad/s], got {self.vs}")
        if not np.isfinite(sigma) or sigma <= 0:
            raise GainError(f"sigma must be finite and > 0, got {sigma}")
        if smooth_velocity is not None and not (
            np.isfinite(smooth_velocity) and smooth_velocity > 0
        ):
            raise GainError(f"smooth_velocity must be None or > 0 [rad/s], got {smooth_velocity}")
        self.sigma = float(sigma)
        self._dF = self.Fs - self.Fc
        self.smooth_velocity = None if smooth_velocity is None else float(smooth_velocity)
        self._arrays = FrictionArrays(True, self.smooth_velocity or 0.0, self.sigma,
                                      np.array(self.vs), np.array(self._dF), np.array(self.Fc),
                                      np.array(self.Fv), self.Fs_negative - self.Fc_negative,
                                      np.array(self.Fc_negative), np.array(self.offset))

    @classmethod
    def phantom(cls, sigma: float = 2.0, smooth_velocity: float | None = None) -> StribeckFriction:
        """The PHANToM friction of Table I of the paper."""
        return cls(
            Fc=[0.0049, 0.0031, 0.001],
            Fs=[0.0035, 0.0028, 0.00165],
            Fv=[0.06, 0.048, 0.032],
            vs=[0.00038, 0.0003, 0.00024],
            sigma=sigma,
            smooth_velocity=smooth_velocity,
        )

    @property
    def nv(self) -> int:
        """Number of joints n."""
        return int(self.Fc.size)

    def torque(self, v: np.ndarray) -> np.ndarray:
        """Friction torque τ_fric of Eq. (5) (it acts against τ in M q̈ + ... + τ_fric = τ).

        Args:
            v: Actuated joint velocities, shape (n,) or (B, n) [rad/s].

        Returns:
            τ_fric of shape (B, n) [N·m] (B = 1 for an (n,) input).

        Raises:
            ShapeError: On a wrong shape or non-finite velocities.
        """
        if (
            type(v) is np.ndarray
            and v.ndim == 2
            and v.shape[1] == self.Fc.size
            and v.dtype == np.float64
            and np.isfinite(v).all()
        ):
            V = v  # the simulator's case: skip the general validation (hot path)
        else:
            V = as_batch(v, self.nv, "v")
        return _torque_batch(self._arrays, np.ascontiguousarray(V))

    def arrays(self) -> FrictionArrays:
        """The parameters as the compiled step :func:`stribeck_torque` takes them."""
        return self._arrays

    @staticmethod
    def none(n: int) -> FrictionArrays:
        """The compiled step's parameters for no friction on n joints."""
        z = np.zeros(n)
        return FrictionArrays(False, 0.0, 2.0, np.ones(n), z, z, z, z, z, z)

    @property
    def symmetric(self) -> bool:
        """Whether the law is odd in v (equal levels both ways, no offset): Eq. (5) itself."""
        return (np.array_equal(self.Fc, self.Fc_negative)
                and np.array_equal(self.Fs, self.Fs_negative) and not self.offset.any())

    def __repr__(self) -> str:
        return f"StribeckFriction(n={self.nv}, sigma={self.sigma}, smooth={self.smooth_velocity})"
