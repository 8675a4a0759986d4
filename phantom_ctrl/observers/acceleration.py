"""Interval averages of the estimate model's inverse inertia and acceleration.

The observers that work in velocity or acceleration coordinates (NDOB, ESO, DKF) need, for one
zero-order-hold period [t_{k-1}, t_k] with the applied torque τ_{k-1}, the trapezoidal averages

    Ā_k = ½ (M̂_{k-1}⁻¹ + M̂_k⁻¹)                                   [1/(kg·m²)]
    ā_k = ½ [M̂_{k-1}⁻¹ (τ_{k-1} − n_{k-1}) + M̂_k⁻¹ (τ_{k-1} − n_k)],  n = Ŝ q̇ + ĝ  [rad/s²]

so that the measured velocity increment is q̇_k − q̇_{k-1} = h (ā_k + Ā_k τ_dist) + O(h³).
The position increment needs the endpoint-weighted ⅔a_{k-1} + ⅓a_k = ā_k − δ_k/6, with
δ_k = a_k − a_{k-1} the change of the model acceleration over the period.
Averaging the state-dependent terms (algorithms.md §0) keeps the discrete observers unbiased
along a moving trajectory; evaluating them at one end of the period would leave an O(h) bias.
"""

from __future__ import annotations

import numpy as np

from phantom_ctrl.model.terms import DynamicsTerms

from .conformance import matvec

__all__ = ["ModelAcceleration"]


class ModelAcceleration:
    """Track M̂⁻¹ and n = Ŝq̇ + ĝ between updates and form the interval averages.

    M̂⁻¹ is recomputed only when M̂ changes (the paper's M̂ = 1e-3·I is inverted once).

    Attributes:
        M: Inertia at the latest sample, (n, n) if constant else (B, n, n) [kg·m²].
        A: Its inverse at the latest sample [1/(kg·m²)].
        changed: Whether M̂ changed at the latest :meth:`step`.
    """

    def __init__(self, M_const: np.ndarray | None = None):
        """Create the tracker.

        Args:
            M_const: A constant inertia (n, n) [kg·m²] to use instead of ``terms.M``.
        """
        self._const = M_const
        self.M: np.ndarray = np.empty((0, 0))
        self.A: np.ndarray = np.empty((0, 0))
        self.changed = False
        self._n_prev = np.empty((0, 0))

    def reset(self, terms0: DynamicsTerms) -> None:
        """Start from the terms at t = 0."""
        self.M = np.array(self._const if self._const is not None else terms0.M, dtype=float)
        self.A = np.linalg.inv(self.M)
        self.changed = True
        self._n_prev = terms0.Cv + terms0.g

    def step(
        self, tau: np.ndarray, terms: DynamicsTerms, increment: bool = False
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        """Advance to the new sample.

        Args:
            tau: Torque applied over the period, (B, n) [N·m].
            terms: Estimate-model terms at the new sample.
            increment: Also return δ_k = a_k − a_{k-1}.

        Returns:
            (Ā, ā, δ): average inverse inertia, (n, n) or (B, n, n) [1/(kg·m²)]; average model
            acceleration, (B, n) [rad/s²]; δ_k (B, n) [rad/s²] or None.
        """
        n_new = terms.Cv + terms.g
        n_prev, self._n_prev = self._n_prev, n_new
        self.changed = self._const is None and not np.array_equal(terms.M, self.M)
        if not self.changed:
            delta = matvec(self.A, n_prev - n_new) if increment else None
            return self.A, matvec(self.A, tau - 0.5 * (n_prev + n_new)), delta
        A_prev = self.A
        self.M = terms.M.copy()
        self.A = np.linalg.inv(self.M)
        a_prev, a_new = matvec(A_prev, tau - n_prev), matvec(self.A, tau - n_new)
        delta = a_new - a_prev if increment else None
        return 0.5 * (A_prev + self.A), 0.5 * (a_prev + a_new), delta
